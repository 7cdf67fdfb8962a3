"""Measuring the prototype: points clicked on a photo, coloured markers detected in a photo, and
the error E of the measured shape against the target and against the simulation.

- [`cr_design.measure.points`][cr_design.measure.points]: a CSV of labelled pixel points -> [`PixelPoints`][cr_design.measure.points.PixelPoints], and the
  similarity transform ([`ImageFrame`][cr_design.measure.points.ImageFrame]) from image pixels to the clamp frame in mm.
- [`cr_design.measure.photo`][cr_design.measure.photo]: coloured-marker detection (Pillow, scipy.ndimage, numpy) -> [`PixelPoints`][cr_design.measure.points.PixelPoints].
- [`cr_design.measure.render`][cr_design.measure.render]: a simulated shape with markers drawn into a synthetic photo.
- [`cr_design.measure.score`][cr_design.measure.score]: [`Measurement`][cr_design.measure.score.Measurement] (E vs target and vs simulation) and its
  experiment-log record.
- `cr_design.measure.report`: the E table of an experiment log.

Nothing heavy is imported here; Pillow and scipy are imported by the photo modules only.
"""

from __future__ import annotations
