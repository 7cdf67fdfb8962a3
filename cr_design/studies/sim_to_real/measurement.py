"""What the sim-to-real study does to a synthetic prototype: photograph it, measure its E, calibrate
mu from its photos and record its hysteresis loop.

The prototype is a `cr_design.hardware.synthetic_prototype.Prototype`; it is known only
through its rendered photos and the markers detected on them, as a real robot would be.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

#: Fractions of the calibration design's winding at which its five photos are taken (up, then down).
CALIBRATION_FRACTIONS = (0.5, 0.8, 1.0, 0.8, 0.5)
#: Points per calibration photo.
CALIBRATION_POINTS = 9


def measure(prototype, points: int) -> NDArray[np.float64]:
    """The prototype's representative points from one photo: rendered, markers detected, clamp frame.

    Returns:
        The points, shape (points, 2), mm.
    """
    from cr_design.measure.photo import detect_markers
    from cr_design.measure.points import to_clamp_frame

    photo = prototype.photograph(points)
    pix = detect_markers(photo.rgb, expected_points=points, scale_mm=photo.scale_mm)
    pts, _ = to_clamp_frame(pix, prototype.nominal.length_mm)
    return pts


def measured_E(prototype, winding_mm: float, target, points: int, via_mm: float | None = None
               ) -> tuple[float, NDArray[np.float64]]:
    """E (%) of the prototype wound up from the straight rod to ``winding_mm`` (first to ``via_mm``
    and released from there, when given), from one photo; (inf, no points) where the prototype
    cannot get there (a frictionless design wound past what the built robot, with its friction and
    rigid discs, can reach).

    Returns:
        (E %, the measured points, shape (points, 2) or (0, 2), mm).
    """
    from cr_design.metrics import representative_arclengths, shape_error

    prototype.move_to(0.0)
    path = [winding_mm] if via_mm is None else [via_mm, winding_mm]
    if not all(shape.converged for shape in prototype.follow(path)):  # one replay of the path
        return math.inf, np.empty((0, 2))
    pts = measure(prototype, points)
    L = prototype.nominal.length_mm
    return shape_error(pts, target.points(representative_arclengths(L, points)), L).E_percent, pts


def bench_rewind(prototype, windings_mm, target, points: int) -> tuple[float, float, NDArray[np.float64], int]:
    """Re-wind the prototype on the bench: one photo at each commanded winding, wound up from the
    straight rod in increasing order (the wind branch), keep the winding whose photo fits the
    target best, then measure it afresh (back to the straight rod, wound up to it, a new photo),
    so that the choice's luck with the camera noise is not what is reported.

    Args:
        prototype: the built robot.
        windings_mm: the commanded windings tried, increasing, shape (n,), mm.
        target: the Target; ``points``: its M.

    Returns:
        (the chosen commanded winding mm, its fresh E %, the fresh points (points, 2) mm, photos taken);
        (nan, inf, no points, photos) when no winding converged.
    """
    from cr_design.metrics import representative_arclengths, shape_error

    L = prototype.nominal.length_mm
    ref = target.points(representative_arclengths(L, points))
    prototype.move_to(0.0)
    best, best_e, shots = math.nan, math.inf, 0
    for w in windings_mm:
        if not prototype.move_to(float(w)).converged:
            break  # past what the built robot reaches: so is every larger winding
        e = shape_error(measure(prototype, points), ref, L).E_percent
        shots += 1
        if e < best_e:
            best, best_e = float(w), e
    if not math.isfinite(best_e):
        return math.nan, math.inf, np.empty((0, 2)), shots
    e, pts = measured_E(prototype, best, target, points)
    return best, e, pts, shots + 1


def calibrate(prototype, design, winding_fractions=CALIBRATION_FRACTIONS, replay_step_mm: float = 2.0):
    """Fit mu to photos of ``prototype`` at the given fractions of ``design``'s winding.

    Args:
        prototype: the built robot, photographed with `CALIBRATION_POINTS` markers.
        design: its nominal design (the windings are fractions of its winding).
        winding_fractions: where the photos are taken, in order (wind up, then release).
        replay_step_mm: the fit's replay step, mm.

    Returns:
        (FitResult, the measurement records).
    """
    from cr_design.calibration.fit import FitSettings, fit_calibration, observations_from_records
    from cr_design.measure.score import score

    prototype.move_to(0.0)
    records = []
    for f in winding_fractions:
        w = f * design.winding_mm
        prototype.move_to(w)
        rec = score(design.with_winding(w), measure(prototype, CALIBRATION_POINTS)).to_record()
        records.append({**rec, "direction": prototype.direction})
    # the build's rigid discs and its stated tolerances are known facts; mu_true and the drawn errors are not
    st = prototype.settings
    settings = FitSettings(("friction_coefficient",), rigid_discs=st.rigid_discs, replay_step_mm=replay_step_mm,
                           segment_tolerance_mm=st.segment_tolerance_mm, radius_tolerance_mm=st.radius_tolerance_mm)
    return fit_calibration(observations_from_records(records), settings), records


def hysteresis(prototype, model_design, w_max: float, step_mm: float) -> dict[str, NDArray[np.float64]]:
    """Tip angle (deg) of the prototype and of the calibrated model over 0 -> w_max -> 0.

    Returns:
        ``w_mm`` (the cycle's windings, mm), ``prototype_deg`` and ``model_deg`` there,
        ``w_up_mm`` (the way up) and ``frictionless_deg`` (the frictionless model on it); NaN where
        a model did not converge.
    """
    from cr_design.models import get_model

    up = np.arange(0.0, w_max + 1e-9, step_mm)
    path = np.concatenate([up, up[::-1][1:]])
    prototype.move_to(0.0)
    truth = [math.degrees(sh.disc_angle_rad[-1]) for sh in prototype.follow([float(w) for w in path])]
    model = get_model("reduced").sweep(model_design.with_winding(0.0), path, direction="wind")
    nominal = get_model("reduced").sweep(replace(model_design, tendon=replace(model_design.tendon, friction_coefficient=0.0),
                                                 discs=replace(model_design.discs, rigid=False)).with_winding(0.0), up)
    return {"w_mm": path, "prototype_deg": np.array(truth),
            "model_deg": np.array([math.degrees(s.disc_angle_rad[-1]) if s.converged else math.nan for s in model]),
            "w_up_mm": up, "frictionless_deg": np.array([math.degrees(s.disc_angle_rad[-1]) if s.converged else math.nan
                                                         for s in nominal])}
