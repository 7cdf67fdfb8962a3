"""The reach of a design: where two guide holes of a tendon meet (a straight piece of length zero).

Winding shortens the taut tendon's path to l0 - |w|. Along the equilibrium branch its shortest
straight piece shrinks; where it reaches zero, two guide holes meet and the discs touch on the
tendon's side. Further winding would need the holes (and the discs) to pass through each other:
such a "crossed" state solves the model's equations but is no shape of the robot, and no larger
|w| of the same sign is reachable on the branch. `reversed_piece` recognizes a crossed
state, `past_pinch` predicts the reach in a sweep.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def past_pinch(pinch: list[tuple[float, float, int]], w: float) -> tuple[float, int] | None:
    """(winding at which the shortest tendon piece vanishes, its index) if ``w`` is past it, else None.

    Linear extrapolation of that piece's length through the last two converged steps, which must
    be of the same sign as ``w``, about the same piece, and in the direction of ``w``.
    """
    if len(pinch) < 2 or w == 0.0:
        return None
    (w1, l1, i1), (w2, l2, i2) = pinch[-2], pinch[-1]
    if i1 != i2 or not (np.sign(w1) == np.sign(w2) == np.sign(w)) or not (w2 - w1) * (w - w2) > 0 or l2 >= l1:
        return None
    slope = (l2 - l1) / (w2 - w1)
    if l2 + slope * (w - w2) > 0.0:
        return None
    return w2 - l2 / slope, i2


def reversed_piece(prob: Any, out: Any) -> str:
    """Empty unless a tendon piece points backwards (two guide holes have passed each other).

    ``prob`` is a `cr_design.models.reduced.problem.Prepared`; ``out`` the
    `cr_design.models.reduced.compiled.Readout` of the state.

    A straight tendon piece runs from its vertex on one disc (or crossing point) to the next one;
    it points the way the centreline goes between them (positive dot product of the two chords)
    until the two holes meet. Past that point the discs would pass through each other: the
    equilibrium is beyond the design's reach, not a shape the robot can take. The reason begins
    with the kind ``beyond the reach of this design`` (`cr_design.models.reduced.outcome`).
    """
    st = prob.vertex_stations
    X, Y = out.X, out.Y
    cx, cy = np.diff(X[st]), np.diff(Y[st])
    names = ("tendon", "antagonist") if prob.topology.antagonist else ("tendon",)
    for name, v in zip(names, (out.v_main, out.v_ant)):  # (2, P)
        dots = np.diff(v[0]) * cx + np.diff(v[1]) * cy
        i = int(np.argmin(dots))
        if dots[i] <= 0.0:
            return (f"beyond the reach of this design: {name} piece {i + 1} reversed (two guide holes have passed "
                    "each other)")
    return ""
