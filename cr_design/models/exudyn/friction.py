"""Capstan friction in the Exudyn model, on Exudyn's own geometry (NOTES.md, "Friction and rigid discs").

The taut tendon is the stiff reeving rope of `cr_design.models.exudyn.build` (one tension,
T_rope, and the tendon-length constraint) plus, on every straight run of the tendon after the
first, an ``ObjectConnectorSpringDamper`` of zero stiffness with a constant force f_i between the
same two guide markers. A run i therefore pulls its two end points toward each other with
T_i = T_rope + f_i, and the guide between two runs takes the difference (the friction force).

The friction law T_{i+1} = T_i exp(c phi_i) (c = -mu winding, +mu releasing; phi_i the turn of the
tendon at guide i, from the node coordinates) is met by a fixed point on Exudyn's equilibria:
with the ratios r_i = exp(c (phi_1 + ... + phi_{i-1})) of the current geometry and an estimate
beta of T_1, set f_i = beta (r_i - 1), solve (Newton, warm from the last equilibrium, with
sub-steps of the force change when Newton fails); the next beta is a Newton step on
h(beta) = T_rope(beta) - beta (its slope is about minus the mean ratio), the next ratios those of
the new geometry, and Anderson mixing (memory 4) of (beta, log r) accelerates the fixed point
(about half the iterations of plain fixed point with a secant on beta). At the fixed point
T_rope = beta = T_1 and T_i = T_1 r_i on the geometry Exudyn solved. Nothing comes from the
reduced model's tensions.

A rigid disc adds a run inside its guide hole (between the disc's two faces); it is no tendon
piece of its own (``Design.n_tendon_pieces``), but friction acts at both faces: the tendon turns
by phi_entry at one and phi_exit at the other.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from cr_design.design import direction_sign

if TYPE_CHECKING:  # pragma: no cover - only for the type hints
    from cr_design.models.exudyn.build import RobotSystem

__all__ = ["FrictionResult", "PieceForces", "capstan_ratios", "slip_equilibrium", "turn_angles"]

#: Relative mismatch of every run's tension against the friction law at which the fixed point stops.
TENSION_TOLERANCE = 1e-9
#: Most outer (fixed-point) iterations.
MAX_OUTER = 60
#: Smallest fraction of a force change tried when Newton fails on the full change.
SMALLEST_SUBSTEP = 1.0 / 256


def turn_angles(path: NDArray[np.float64]) -> NDArray[np.float64]:
    """Turn of a polyline at each interior vertex, shape (V - 1,), rad (in [0, pi]).

    Args:
        path: the vertices, base to tip, shape (V + 1, 2), mm.
    """
    d = np.diff(np.asarray(path, dtype=float), axis=0)
    a, b = d[:-1], d[1:]
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    dot = np.sum(a * b, axis=1)
    return np.abs(np.arctan2(cross, dot))


def capstan_ratios(path: NDArray[np.float64], mu: float, sign: float) -> NDArray[np.float64]:
    """T_i / T_1 of every straight run of the tendon for the slip law, shape (V,).

    Args:
        path: the vertices, base to tip, shape (V + 1, 2), mm.
        mu: friction coefficient. sign: `cr_design.design.direction_sign`.
    """
    return np.exp(sign * mu * np.concatenate([[0.0], np.cumsum(turn_angles(path))]))


class PieceForces:
    """One zero-stiffness spring-damper with a constant force on each run of rope ``k`` after the first."""

    def __init__(self, system, k: int, mesh=None) -> None:
        """Add the connectors to ``system`` (a `RobotSystem`
        not yet solved) between the guide markers of its rope ``k``, and assemble it again."""
        from exudyn.itemInterface import ObjectConnectorSpringDamper

        self.system, self.k = system, k
        markers = system.rope_markers[k]
        mbs = system.mbs
        self.objects = [mbs.AddObject(ObjectConnectorSpringDamper(
            markerNumbers=[markers[i], markers[i + 1]], referenceLength=0.0, stiffness=0.0, damping=0.0, force=0.0,
            visualization={"show": False, "drawSize": -1.0, "color": [-1.0, -1.0, -1.0, -1.0]}))
            for i in range(1, len(markers) - 1)]
        mbs.Assemble()
        self.forces = np.zeros(len(markers) - 1)
        self.pieces: NDArray[np.float64] | None = None

    def set(self, forces_N: NDArray[np.float64]) -> None:
        """Set f_i of every run (f_1 must be 0: the first run carries the rope's force alone), N."""
        forces_N = np.asarray(forces_N, dtype=float)
        for obj, f in zip(self.objects, forces_N[1:]):
            self.system.mbs.SetObjectParameter(obj, "force", float(f))
        self.forces = forces_N.copy()

    def tensions(self) -> NDArray[np.float64]:
        """Tension of every run: rope force plus the run's own force, shape (V,), N."""
        return self.system.rope_force(self.k) + self.forces

    def solve(self, settings, homotopy, design, direction: str, path_mm: float, rope_stiffness_N: float, config,
              info: dict) -> tuple[bool, str]:
        """[`run_friction`][cr_design.models.exudyn.friction.run_friction] on this rope; the piece tensions are kept in `pieces`."""
        ok, msg, self.pieces = run_friction(self.system, self, settings, homotopy, design, direction, path_mm,
                                            rope_stiffness_N, config, info)
        return ok, msg


@dataclass(frozen=True)
class FrictionResult:
    """The outcome of [`slip_equilibrium`][cr_design.models.exudyn.friction.slip_equilibrium]."""

    ok: bool
    message: str
    tensions_N: NDArray[np.float64]
    """Tension of every run of the taut tendon, shape (V,), N."""
    ratio_error: float
    """Largest |T_i - T_1 r_i| / T_1 on the final geometry."""
    outer: int
    """Fixed-point iterations."""
    solves: int
    """Static solves (sub-steps included)."""
    iterations: int
    """Newton iterations of those solves."""


def slip_equilibrium(system: RobotSystem, forces: PieceForces, settings: Any, mu: float, sign: float, path_mm: float,
                     rope_stiffness_N: float) -> FrictionResult:
    """The slip equilibrium of the taut rope ``forces.k`` from the frictionless one the system holds.

    Args:
        system: the solved (frictionless) RobotSystem; left at the friction equilibrium.
        forces: its run forces (all zero on entry).
        settings: Exudyn static-solver settings (one Newton solve per call).
        mu: friction coefficient. sign: `cr_design.design.direction_sign`.
        path_mm: length of the taut tendon's path, l0 - |w|, mm.
        rope_stiffness_N: EA of the stiff rope, N (its stretch is taken out of its reference length).
    """
    k, route = forces.k, system.routes[forces.k]
    counts = [0, 0]  # solves, Newton iterations

    def solve_to(target: NDArray[np.float64], beta: float) -> tuple[bool, str]:
        start, done, step = forces.forces.copy(), 0.0, 1.0
        while done < 1.0:
            nxt = min(1.0, done + step)
            forces.set(start + nxt * (target - start))
            system.set_rope(k, path_mm / (1.0 + max(beta, 0.0) / rope_stiffness_N))
            ok, n, msg = system.solve_static(settings)
            counts[0] += 1
            counts[1] += n
            if ok:
                system.accept()
                done, step = nxt, min(1.0, 2.0 * step)
                continue
            system.restore()
            step *= 0.5
            if step < SMALLEST_SUBSTEP:
                forces.set(start + done * (target - start))
                return False, f"{msg} (friction forces at {done:.3g} of a fixed-point step)"
        return True, "ok"

    q = system.coordinates()
    ratios = capstan_ratios(route.path(q), mu, sign)
    scale = system.rope_force(k) / float(np.mean(ratios))
    x = np.concatenate([[1.0], np.log(ratios[1:])])  # (beta / scale, log r_2 .. log r_V)
    xs: list[NDArray[np.float64]] = []
    fs: list[NDArray[np.float64]] = []
    err = np.inf
    for outer in range(1, MAX_OUTER + 1):
        beta, ratios = scale * x[0], np.exp(np.concatenate([[0.0], x[1:]]))
        ok, msg = solve_to(beta * (ratios - 1.0), beta)
        if not ok:
            return FrictionResult(False, f"not converged: {msg}", forces.tensions(), err, outer, *counts)
        q = system.coordinates()
        t_rope = system.rope_force(k)
        new_ratios = capstan_ratios(route.path(q), mu, sign)
        tensions = forces.tensions()
        err = float(np.max(np.abs(tensions - t_rope * new_ratios)) / max(abs(t_rope), 1e-300))
        if err < TENSION_TOLERANCE and abs(route.length(q) - path_mm) < 1e-9 * path_mm:
            return FrictionResult(True, "ok", tensions, err, outer, *counts)
        # the map: beta by a Newton step on T_rope(beta) - beta (slope about -mean r), ratios from the geometry
        g = np.concatenate([[x[0] + (t_rope / scale - x[0]) / float(np.mean(new_ratios))], np.log(new_ratios[1:])])
        x = _anderson(xs, fs, x, g - x)
    return FrictionResult(False, f"not converged: friction fixed point, tension ratios off by {err:.2g} after "
                                 f"{MAX_OUTER} iterations", forces.tensions(), err, MAX_OUTER, *counts)


def _anderson(xs: list, fs: list, x: NDArray[np.float64], f: NDArray[np.float64], memory: int = 4
              ) -> NDArray[np.float64]:
    """One Anderson-accelerated fixed-point step x + f - (dX + dF) gamma (the histories are updated)."""
    xs.append(x.copy())
    fs.append(f.copy())
    del xs[:-memory - 1], fs[:-memory - 1]
    if len(xs) < 2:
        return x + f
    dx = np.diff(np.array(xs), axis=0).T
    df = np.diff(np.array(fs), axis=0).T
    gamma = np.linalg.lstsq(df, f, rcond=1e-10)[0]
    return x + f - (dx + df) @ gamma


def friction_reference(model, design, direction: str):
    """The reduced model's shape of ``design`` for the warm start and the check of a friction solve.

    Its slip equilibrium in ``direction`` where the reduced model has friction (a Shape with
    ``segment_tensions_N``); otherwise its frictionless shape, which the Exudyn model then uses
    only as a warm start.
    """
    try:
        return model.solve(design, direction=direction)
    except TypeError:  # a reduced model without friction: its frictionless shape
        return model.solve(design)


def run_friction(system, forces: PieceForces, settings, homotopy, design, direction: str, path_mm: float,
                 rope_stiffness_N: float, config, info: dict) -> tuple[bool, str, NDArray[np.float64]]:
    """Take the solved frictionless system to the slip equilibrium; record the figures in ``info``.

    Returns:
        (converged, message, tension of every tendon piece, base to tip, shape (P,), N).
    """
    import time

    if config.tendon != "inextensible":
        return False, "friction: needs tendon='inextensible' (the spring tendon's stretch is per piece)", forces.tensions()
    t0 = time.perf_counter()
    res = slip_equilibrium(system, forces, settings, design.tendon.friction_coefficient,
                           direction_sign(direction), path_mm, rope_stiffness_N)
    homotopy.steps += res.solves
    homotopy.iterations += res.iterations
    info.update(friction_ms=1e3 * (time.perf_counter() - t0), friction_outer=res.outer, friction_solves=res.solves,
                friction_ratio_error=res.ratio_error, direction=direction)
    hole = np.array(system.routes[forces.k].in_hole or [False] * len(res.tensions_N), dtype=bool)
    return res.ok, res.message, res.tensions_N[~hole]


def friction_pieces(design, system, forces: PieceForces | None, driven: int, reference, info: dict):
    """The Shape's ``segment_tensions_N`` (None without friction) and the reference to check
    against (None where it is not comparable: frictionless for a friction solve, or without the
    rigid discs' route); notes the antagonist's pieces in ``info`` when it is the wound tendon."""
    mu = design.tendon.friction_coefficient
    segs = None
    if mu > 0:
        pieces = forces.pieces if forces is not None and forces.pieces is not None else np.zeros(design.n_tendon_pieces)
        segs = pieces if driven == 0 else np.zeros_like(pieces)
        if driven == 1:
            info["antagonist_segment_tensions_N"] = [float(t) for t in pieces]
        if reference is not None and reference.segment_tensions_N is None:
            info["reference"], reference = "frictionless (warm start only)", None
    if design.discs.rigid and reference is not None and len(reference.tendon_xy_mm) != len(system.routes[0].nodes) + 1:
        info["reference"], reference = "without rigid discs (warm start only)", None
    return segs, reference
