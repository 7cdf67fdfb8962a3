"""An independent reference for the friction equilibrium: the continuous (extensible) elastica.

Not the reduced model: no Hencky chain, no CasADi. The rod is a planar Euler-Bernoulli rod with
axial strain, clamped at the origin along +x, integrated along its arc length s with scipy's
``solve_ivp`` (adaptive Runge-Kutta at tight tolerances) between the load points, and closed by a
root solve (``scipy.optimize.root``) on the unknowns (clamp moment m_0, first piece tension T_1,
piece directions phi_1..phi_V):

    x' = (1 + eps) cos theta,  y' = (1 + eps) sin theta,  theta' = m / EI,
    m' = -(1 + eps) (cos theta n_y - sin theta n_x),  eps = (n_x cos theta + n_y sin theta) / EA,

with n the force the rod beyond s exerts on the rod before it (constant between load points,
n(0+) the sum of all loads). Loads: the tendon pieces' tensions at their end points, each piece
pulling its two end points toward each other (vertex i of the taut tendon: T_{i+1} u_{i+1} -
T_i u_i, the tip anchor -T_V u_V), applied at the guide holes (offset R along the disc normal,
so they also act as a moment on the disc's cross-section) and at the crossing holes on the
centreline. At each load point n drops by the force and m by its moment about the centreline
point. Equations: m(L+) = 0 (free tip), every u_i parallel to its chord, the tendon's length
l0 - w, and the capstan law T_{g+1} = T_g exp(-/+ mu phi_g) (``wind`` / ``release``) at each guide.
Rigid discs and gravity are not modelled here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cr_design.design import Design, check_direction

RTOL, ATOL = 1e-11, 1e-11


@dataclass(frozen=True, eq=False)
class ElasticaSolution:
    """A reference equilibrium: centreline at ``s_mm``, tendon vertices and piece tensions."""

    converged: bool
    message: str
    s_mm: NDArray[np.float64]
    """Arc lengths of the returned centreline points (undeformed rod), shape (K,), mm."""
    xy_mm: NDArray[np.float64]
    """Centreline points, shape (K, 2), mm."""
    tendon_xy_mm: NDArray[np.float64]
    """Taut tendon's vertices, base guide to tip anchor, shape (V + 1, 2), mm."""
    piece_tensions_N: NDArray[np.float64]
    """Tension of each piece, base to tip, shape (V,), N."""


class _Layout:
    """Load points of a design in the order of s: (s, kind, vertex index, side)."""

    def __init__(self, design: Design, active: float) -> None:
        edges = np.concatenate([[0.0], np.cumsum(design.segments_mm)])
        sides = design.tendon_sides() * active
        self.points: list[tuple[float, float]] = []  # (s_mm, lateral offset of the vertex)
        for n in range(design.n_segments + 1):
            if n in design.crossings:
                self.points.append((0.5 * (edges[n - 1] + edges[n]), 0.0))
            self.points.append((float(edges[n]), float(sides[n]) * design.discs.radius_mm))
        self.length = float(edges[-1])


def _integrate(design: Design, layout: _Layout, m0: float, forces: NDArray, s_eval: NDArray | None):
    """March from the clamp; returns the vertices (V + 1, 2), m(L+) and (if asked) centreline points."""
    from scipy.integrate import solve_ivp

    ei, ea = design.rod.bending_stiffness_Nmm2, design.rod.axial_stiffness_N
    n = forces[1:].sum(axis=0)  # loads beyond s = 0+ (vertex 0 sits on the clamp)
    state = np.array([0.0, 0.0, 0.0, m0])
    s_now = 0.0
    verts = np.zeros((len(layout.points), 2))
    verts[0] = (0.0, layout.points[0][1])
    samples = []
    for i, (s_k, offset) in enumerate(layout.points[1:], start=1):
        nx, ny = n

        def rhs(_s, y, nx=nx, ny=ny):
            c, s = math.cos(y[2]), math.sin(y[2])
            stretch = 1.0 + (nx * c + ny * s) / ea
            return [stretch * c, stretch * s, y[3] / ei, -stretch * (c * ny - s * nx)]

        if s_k > s_now:
            pts = None if s_eval is None else s_eval[(s_eval >= s_now) & (s_eval <= s_k)]
            sol = solve_ivp(rhs, (s_now, s_k), state, method="DOP853", rtol=RTOL, atol=ATOL,
                            t_eval=pts if pts is not None and len(pts) else None)
            if not sol.success:
                raise RuntimeError(sol.message)
            if pts is not None and len(pts):
                samples.append(np.column_stack([sol.t, sol.y[0], sol.y[1]]))
            state = sol.y[:, -1].copy()
            s_now = s_k
        lever = offset * np.array([-np.sin(state[2]), np.cos(state[2])])
        verts[i] = state[:2] + lever
        f = forces[i]
        state[3] -= lever[0] * f[1] - lever[1] * f[0]
        n = n - f
    cl = np.concatenate(samples) if samples else np.zeros((0, 3))
    return verts, state[3], cl


def _forces(tensions: NDArray, phi: NDArray) -> NDArray:
    """Force of the tendon on each vertex, shape (V + 1, 2) (vertex 0's is not applied)."""
    u = np.column_stack([np.cos(phi), np.sin(phi)]) * tensions[:, None]
    f = np.zeros((len(phi) + 1, 2))
    f[1:] -= u
    f[1:-1] += u[1:]
    return f


def solve(design: Design, mu: float | None = None, direction: str = "wind",
          start: tuple[float, float, NDArray] | None = None, s_eval_mm: NDArray | None = None,
          steps: int | None = None) -> ElasticaSolution:
    """The reference equilibrium of ``design`` at its winding (w > 0: the main tendon is taut).

    Args:
        design: the robot (no gravity). mu: friction coefficient (default the design's).
        direction: the slip branch, ``"wind"`` or ``"release"``.
        start: (clamp moment N mm, T_1 N, piece angles (V,) rad) to start the root solve from
            (e.g. from another model's answer); the root found does not depend on it where the
            equilibrium is unique. Without it: continuation in w from the straight rod.
        s_eval_mm: arc lengths at which to return the centreline (default every 1 mm).
        steps: continuation steps without a start (default one per 2 mm of winding).
    """
    from scipy.optimize import root

    sign = -1.0 if check_direction(direction) == "wind" else 1.0
    mu = design.tendon.friction_coefficient if mu is None else float(mu)
    w = design.winding_mm
    active = 1.0 if w >= 0 else -1.0
    layout = _Layout(design, active)
    ei, L = design.rod.bending_stiffness_Nmm2, layout.length
    l0 = design.tendon_length_mm

    def unpack(z: NDArray, mu_now: float) -> tuple[float, NDArray, NDArray]:
        phi = z[2:]
        turns = np.abs(np.diff(phi))
        t = z[1] * ei / L**2 * np.exp(np.concatenate([[0.0], np.cumsum(sign * mu_now * turns)]))
        return z[0] * ei / L, t, phi

    def residual(z: NDArray, target: float, mu_now: float) -> NDArray:
        m0, t, phi = unpack(z, mu_now)
        verts, m_end, _ = _integrate(design, layout, m0, _forces(t, phi), None)
        chords = np.diff(verts, axis=0)
        cross = np.cos(phi) * chords[:, 1] - np.sin(phi) * chords[:, 0]
        length = np.hypot(chords[:, 0], chords[:, 1]).sum()
        return np.concatenate([[m_end * L / ei], cross / L, [(length - target) / L]])

    if start is not None:
        m0, t1, phi = start
        z = np.concatenate([[m0 * L / ei, t1 * L**2 / ei], np.asarray(phi, dtype=float)])
        plan = [(l0 - w, mu)]
    else:
        straight = np.array([(s, off) for s, off in layout.points])
        d = np.diff(straight, axis=0)
        z = np.concatenate([[0.0, 0.0], np.arctan2(d[:, 1], d[:, 0])])
        n_steps = steps or max(2, int(np.ceil(abs(w) / 2.0)))
        plan = [(l0 - abs(w) * k / n_steps, mu) for k in range(1, n_steps + 1)]
    message = "ok"
    ok = True
    for target, mu_now in plan:
        sol = root(residual, z, args=(target, mu_now), method="hybr", options={"xtol": 1e-13})
        ok = bool(sol.success) and float(np.abs(sol.fun).max()) < 1e-9
        if not ok:
            message = f"elastica: {sol.message} (max residual {float(np.abs(sol.fun).max()):.2e})"
            break
        z = sol.x
    m0, t, phi = unpack(z, mu)
    s_eval = np.arange(0.0, L + 1e-9, 1.0) if s_eval_mm is None else np.asarray(s_eval_mm, dtype=float)
    verts, _, cl = _integrate(design, layout, m0, _forces(t, phi), s_eval)
    _, first = np.unique(cl[:, 0], return_index=True)  # points on the load points appear twice
    cl = cl[first]
    return ElasticaSolution(ok, message, cl[:, 0], cl[:, 1:], verts, t)


def start_from_shape(shape) -> tuple[float, float, NDArray[np.float64]]:
    """A root-solve start (clamp moment N mm, T_1 N, piece angles rad) from another model's Shape:
    its tendon path and piece tensions (the clamp moment is the moment of the tendon's loads on
    the rod about the origin)."""
    v = np.asarray(shape.tendon_xy_mm if shape.winding_mm >= 0 else shape.antagonist_xy_mm, dtype=float)
    d = np.diff(v, axis=0)
    phi = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    t = np.asarray(shape.piece_tensions_N, dtype=float)
    if shape.winding_mm < 0:
        t = np.asarray(shape.info.get("antagonist_segment_tensions_N") or np.full(len(phi), shape.antagonist_tension_N))
    f = _forces(t, phi)
    return float(np.sum(v[1:, 0] * f[1:, 1] - v[1:, 1] * f[1:, 0])), float(t[0]), phi
