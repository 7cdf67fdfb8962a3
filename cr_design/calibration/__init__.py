"""Model calibration: fitting the prototype's friction (and winding map, E, disc mass) to measurements.

`file` defines the calibration file and `apply_calibration`,
the one helper that applies it to a design; `fit` is the least-squares
fit behind ``cr-design calibrate``. (The pulley calibration, mm to encoder counts, is
[`cr_design.hardware.pulley`][cr_design.hardware.pulley].)
"""

from __future__ import annotations

from cr_design.calibration.file import (KIND, PARAMETERS, ModelCalibration, apply_calibration,
                                        commanded_design, load_calibration_files, load_motor_calibrations)

__all__ = ["KIND", "PARAMETERS", "ModelCalibration", "apply_calibration", "commanded_design", "load_calibration_files",
           "load_motor_calibrations"]
