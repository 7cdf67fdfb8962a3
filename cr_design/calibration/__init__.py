"""Model calibration: fitting the prototype's friction (and winding map, E, disc mass) to measurements.

:mod:`~cr_design.calibration.file` defines the calibration file and :func:`apply_calibration`,
the one helper that applies it to a design; :mod:`~cr_design.calibration.fit` is the least-squares
fit behind ``cr-design calibrate``. (The pulley calibration, mm to encoder counts, is
:mod:`cr_design.hardware.pulley`.)
"""

from __future__ import annotations

from cr_design.calibration.file import (KIND, PARAMETERS, ModelCalibration, apply_calibration,
                                        commanded_design, load_calibration_files)

__all__ = ["KIND", "PARAMETERS", "ModelCalibration", "apply_calibration", "commanded_design", "load_calibration_files"]
