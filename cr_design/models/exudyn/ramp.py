"""The load steps of the Exudyn model: the homotopy to the winding and the tendons' active set.

`ramp` takes the system from its start to the winding: from a start shape (another model's
centreline, [`warm_coordinates`][cr_design.models.exudyn.model.warm_coordinates]) in one full step, else (or when that fails) by adaptive load
steps from the straight rod, the rope lengths from l0 to l0 -/+ w and gravity from 0 to full
(`Homotopy`). `tension_only` then drops a rope that pushes and picks up a slack one
that would be stretched; `correct_lengths` takes the stiff rope's stretch out of its
reference length (``tendon="inextensible"``). The model prefixes a failure with its kind
(`cr_design.models.reduced.outcome`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from cr_design.design import Design
from cr_design.models.exudyn.build import RobotSystem
from cr_design.models.exudyn.config import ExudynConfig
from cr_design.shape import Shape

__all__ = ["Homotopy", "correct_lengths", "ramp", "tension_only", "warm_coordinates"]

#: A warm-start tension above this counts as a taut tendon, N.
_TAUT_N = 1e-6


def warm_coordinates(s_nodes: NDArray[np.float64], shape: Shape) -> NDArray[np.float64]:
    """ANCF node coordinates [x, y, x', y'] that follow another model's centreline, shape (E + 1, 4).

    Positions are interpolated along the shape's stations; the slope is the chord direction times
    the chord stretch, interpolated at the nodes. The clamp is imposed exactly.
    """
    s = np.asarray(shape.s_mm, dtype=float)
    xy = shape.xy_mm
    d = np.diff(xy, axis=0)
    ds = np.diff(s)
    keep = ds > 1e-12
    s_mid = (s[:-1] + 0.5 * ds)[keep]
    theta = np.unwrap(np.arctan2(d[keep, 1], d[keep, 0]))
    stretch = (np.linalg.norm(d, axis=1) / np.where(keep, ds, 1.0))[keep]
    th = np.interp(s_nodes, np.concatenate([[0.0], s_mid]), np.concatenate([[0.0], theta]))
    st = np.interp(s_nodes, s_mid, stretch)
    q = np.column_stack([np.interp(s_nodes, s, xy[:, 0]), np.interp(s_nodes, s, xy[:, 1]),
                         st * np.cos(th), st * np.sin(th)])
    q[0, [0, 1, 3]] = 0.0
    return q


def ramp(design: Design, system: RobotSystem, state: Homotopy, start_shape: Shape | None,
          avail: tuple[float, float], rope_ea: tuple[float, float], c: ExudynConfig, info: dict
          ) -> tuple[bool, str, list[bool]]:
    """The homotopy to the winding: one full step from ``start_shape`` (warm), else (or when that
    fails) load steps from the straight rod; returns (ok, message, which ropes are active)."""
    w, l0 = design.winding_mm, 0.5 * (avail[0] + avail[1])
    warm = start_shape is not None
    info["start"] = "reduced" if warm else "straight"
    if warm:
        q0 = warm_coordinates(system.mesh.s_mm, start_shape)
        system.set_initial(q0)
        tensions = (start_shape.tension_N, start_shape.antagonist_tension_N)
        taut = [t > _TAUT_N for t in tensions]
        active = [taut[0] or (w > 0 and not taut[1]), c.antagonist and taut[1]]
        start = [system.routes[k].length(q0) / (1.0 + max(tensions[k], 0.0) / rope_ea[k]) for k in (0, 1)]
        start_g, first = 1.0, 1.0
    else:
        active = [w > 0.0, c.antagonist and w < 0.0]
        start, start_g, first = [l0, l0], 0.0, c.first_load_step
    for k in (0, 1):
        system.set_rope(k, start[k] if active[k] else None)
    system.set_gravity_scale(start_g)
    target = list(avail)
    ok, msg = state.run(start, target, start_g, 1.0, active, first)
    if not ok and warm:  # fall back to the ramp from the straight rod
        info["warm_start_failed"] = msg
        system.set_initial(system.reference)
        active = [w > 0.0, c.antagonist and w < 0.0]
        for k in (0, 1):
            system.set_rope(k, l0 if active[k] else None)
        system.set_gravity_scale(0.0)
        info["start"] = "straight"
        ok, msg = state.run([l0, l0], target, 0.0, 1.0, active, c.first_load_step)
    return ok, msg, active


def tension_only(design: Design, system: RobotSystem, state: Homotopy, active: list[bool],
                  avail: tuple[float, ...], c: ExudynConfig) -> tuple[bool, str, int]:
    """Tension only: drop a rope that pushes, pick up a slack one that would be stretched (changes
    ``active``); returns (ok, message, active-set changes)."""
    ok, msg, swaps = True, "ok", 0
    target = list(avail)
    while ok and swaps < 4:
        q = system.coordinates()
        changed = False
        now = [system.reference_lengths[k] or system.routes[k].length(q) for k in range(len(active))]
        for k in range(len(active)):
            if system.ropes[k] is None:
                continue
            if active[k] and system.rope_force(k) < 0.0:
                active[k], changed = False, True
                system.set_rope(k, None)
            elif not active[k] and system.routes[k].length(q) > avail[k] + 1e-9 * design.length_mm:
                active[k], changed = True, True
                now[k] = system.routes[k].length(q)
        if not changed:
            break
        swaps += 1
        ok, msg = state.run(now, target, 1.0, 1.0, active, c.first_load_step)
    return ok, msg, swaps


def correct_lengths(design: Design, system: RobotSystem, state: Homotopy, settings: object, active: list[bool],
                     avail: tuple[float, ...], rope_ea: tuple[float, ...]) -> tuple[bool, str]:
    """Inextensible tendon: shorten each stiff rope by its stretch so that its path is l0 -/+ w."""
    ok, msg = True, "ok"
    for _ in range(3):
        q = system.coordinates()
        err = max((abs(system.routes[k].length(q) - avail[k]) for k in range(len(active)) if active[k]), default=0.0)
        if err < 1e-9 * design.length_mm:
            break
        for k in range(len(active)):
            if active[k]:
                system.set_rope(k, avail[k] / (1.0 + system.rope_force(k) / rope_ea[k]))
        ok, n, msg = system.solve_static(settings)
        state.iterations += n
        state.steps += 1
        if not ok:
            return False, f"not converged: {msg} in the tendon-length correction"
        system.accept()
    return ok, msg


class Homotopy:
    """Adaptive load steps from (rope lengths, gravity) = start to target (counts solves and Newton steps)."""

    def __init__(self, system: RobotSystem, settings, config: ExudynConfig) -> None:
        self.system, self.settings, self.config = system, settings, config
        self.steps = 0
        self.iterations = 0

    def run(self, start: list[float], target: list[float], g0: float, g1: float, active: list[bool],
            first: float) -> tuple[bool, str]:
        lam, step = 0.0, first
        while lam < 1.0:
            if self.steps >= self.config.load_steps:
                return False, f"not converged: {self.steps} load steps used, reached {lam:.4g} of the load"
            nxt = min(1.0, lam + step)
            for k in range(len(active)):
                if active[k]:
                    self.system.set_rope(k, start[k] + nxt * (target[k] - start[k]))
                else:
                    self.system.set_rope(k, None)
            self.system.set_gravity_scale(g0 + nxt * (g1 - g0))
            ok, n, msg = self.system.solve_static(self.settings)
            self.steps += 1
            self.iterations += n
            if ok:
                self.system.accept()
                lam, step = nxt, min(1.0, 2.0 * step)
            else:
                step *= 0.25
                if step < self.config.min_load_step:
                    return False, (f"not converged: {msg} at {nxt:.4g} of the load (load step below "
                                   f"{self.config.min_load_step:g})")
        return True, "ok"
