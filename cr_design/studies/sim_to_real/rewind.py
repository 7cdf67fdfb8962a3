"""The winding search of a calibrated design: which winding, reached which way, fits its target best.

With friction a winding has more than one shape: wound up from the straight rod (the wind branch),
or wound past it and released to it (the release branch, the tendon sticking after the
reversal). `rewind` tries both on a grid of windings with the reduced model and keeps the
one with the smallest E, optionally robust over a range of friction coefficients.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

#: Tops of the release approaches tried by `rewind`.
APPROACH_TOPS = 3


def rewind(design, target, points: int, windings_mm: NDArray[np.float64], tops: int = APPROACH_TOPS,
           mus: tuple[float, ...] = ()):
    """The winding of ``design`` (calibrated) and the way to reach it with the smallest simulated E.

    Candidates: every winding of the grid wound up from the straight rod (the wind branch), and
    every grid winding below a top reached by winding up to the top and releasing (the tendon
    sticks after the reversal, then slides back: the release branch, which pulls the tip harder
    than the base). ``tops`` tops: the largest converged grid winding and evenly spaced ones
    between the wind branch's best winding and it. The calibrated model follows each path. With
    ``mus`` (e.g. the ends of the calibration's interval) every candidate is also simulated at
    those friction coefficients and scored by its worst E (a path that fails at one of them, e.g.
    past the design's reach, is out): a choice robust to what the calibration does not know.

    Args:
        design: the calibrated design (its friction and discs as the model sees the robot).
        target: the Target; ``points``: its M.
        windings_mm: the grid of windings, increasing, shape (n,), mm (those at or past the
            tendon length are left out).
        tops: how many release approaches to try (0: the wind branch only).
        mus: friction coefficients that the choice must also hold at.

    Returns:
        (design at that winding, its E % at the design's mu, its Shape, the top or None for the wind branch).
    """
    ws = np.asarray([w for w in windings_mm if abs(w) < design.tendon_length_mm])
    nominal, k_tops = _candidates(design, target, points, ws, tops, None)
    if not nominal:
        raise RuntimeError(f"rewind: no winding of {ws[0]:g}..{ws[-1]:g} mm converged")
    worst = {key: c[0] for key, c in nominal.items()}
    for mu in mus:
        other, _ = _candidates(replace(design, tendon=replace(design.tendon, friction_coefficient=mu)), target,
                               points, ws, tops, k_tops)
        worst = {key: max(e, other[key][0]) if key in other else math.inf for key, e in worst.items()}
    key = min(worst, key=lambda k: (worst[k], nominal[k][0]))
    e, shape = nominal[key]
    return design.with_winding(key[0]), float(e), shape, key[1]


def _candidates(design, target, points: int, ws: NDArray[np.float64], tops: int, k_tops: list[int] | None):
    """{(w, top or None): (E %, Shape)} of `rewind`'s candidates, and the grid indices of the tops
    (``k_tops``: use these instead of choosing them)."""
    from cr_design.metrics import target_error
    from cr_design.models import get_model

    model = get_model("reduced")
    start = design.with_winding(0.0)
    shapes = model.sweep(start, ws, direction="wind")
    ok = [k for k, s in enumerate(shapes) if s.converged]
    out = {(float(ws[k]), None): (target_error(shapes[k], target, points).E_percent, shapes[k]) for k in ok}
    if k_tops is None:
        if not ok:
            return out, []
        best = min(out, key=lambda k: out[k][0])[0]
        first = int(np.searchsorted(ws, best))
        k_tops = sorted({int(round(v)) for v in np.linspace(first, ok[-1], tops + 1)[1:]})
    for k_top in k_tops:
        if k_top not in ok:
            continue
        path = np.concatenate([ws[:k_top + 1], ws[:k_top][::-1]])
        down = model.sweep(start, path, direction="wind")[k_top + 1:]
        for w, sh in zip(path[k_top + 1:], down):
            if sh.converged:
                out[(float(w), float(ws[k_top]))] = (target_error(sh, target, points).E_percent, sh)
    return out, k_tops
