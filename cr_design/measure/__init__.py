"""Measuring the prototype: points clicked on a photo, coloured markers detected in a photo, and
the error E of the measured shape against the target and against the simulation.

- :mod:`cr_design.measure.points`: a CSV of labelled pixel points -> :class:`PixelPoints`, and the
  similarity transform (:class:`ImageFrame`) from image pixels to the clamp frame in mm.
- :mod:`cr_design.measure.photo`: coloured-marker detection (Pillow, scipy.ndimage, numpy) -> :class:`PixelPoints`.
- :mod:`cr_design.measure.render`: a simulated shape with markers drawn into a synthetic photo.
- :mod:`cr_design.measure.score`: :class:`Measurement` (E vs target and vs simulation) and its
  experiment-log record.
- :mod:`cr_design.measure.report`: the E table of an experiment log.

Nothing heavy is imported here; Pillow and scipy are imported by the photo modules only.
"""

from __future__ import annotations
