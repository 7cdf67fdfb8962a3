"""How the reduced model tells a winding past the reach from a lost solver, after a failed solve.

The kinds of failure and their messages are the package's ([`cr_design.failures`][cr_design.failures]); this module
follows the branch from the straight rod (`follow_branch`), starts a loaded solve from the
weightless one (`from_weightless`), and joins them in `solve_explained`.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from cr_design.design import Design
from cr_design.failures import PREFIX
from cr_design.models.reduced.memory import SolverHost
from cr_design.models.reduced.problem import Prepared, SolverState
from cr_design.shape import Shape

#: Steps of the branch followed from the straight rod after a failed solve.
BRANCH_STEPS = 24


def solve_explained(model: SolverHost, prob: Prepared, start: SolverState | None) -> Shape:
    """``model``'s solve of ``prob`` that tells a winding past the reach from a lost solver.

    Newton's fast path first (from a given start: the usual Newton, then IPOPT); when it fails, the
    branch from the straight rod (a warm-started Newton sweep in `BRANCH_STEPS` steps, then,
    if that neither converges nor finds the reach, in four times as many with IPOPT after
    Newton's first failure, `follow_branch`)
    either converges at w, or finds the reach (two guide holes meet: "beyond the reach of this
    design"). Under gravity a branch can also end at a fold (the rod snaps through): then the
    weightless equilibrium at w is the start of the solve with the weight
    (`from_weightless`). Only when all that fails does IPOPT solve the NLP (after a cold
    start). Every try's time and iterations are summed.
    """
    first = model.solve_prepared(prob, start, fallback=start is not None)  # from a start: as ever, IPOPT included
    if first.converged:
        return first
    cfg = model.config
    newton = model.with_config(replace(cfg, solver="newton", warm_start=False))
    branch = follow_branch(newton, prob.design, first)
    if not _decided(branch):  # finer, and with IPOPT where Newton's active set is wrong (a slack tendon taut by the weight)
        branch = follow_branch(model.with_config(replace(cfg, warm_start=False)), prob.design, branch, 4 * BRANCH_STEPS)
    if not _decided(branch) and prob.has_loads:
        branch = from_weightless(model, prob, branch)
    if _decided(branch):
        if branch.converged:
            state = model.state_from_shape(prob, branch)
            if state is not None:
                model.remember(prob, state)
        return branch
    if start is not None:
        return branch
    full = model.with_config(replace(cfg, solver="ipopt", warm_start=False)).solve_prepared(prob, start)
    return replace(full, solve_ms=full.solve_ms + branch.solve_ms, iterations=full.iterations + branch.iterations)


def _decided(shape: Shape) -> bool:
    return shape.converged or shape.message.startswith(PREFIX["beyond reach"])


def from_weightless(model: SolverHost, prob: Prepared, failed: Shape) -> Shape:
    """After a failed solve under gravity: the weightless equilibrium at w, then ``model``'s solve
    (Newton, then IPOPT) with the weight from it. Returns the converged Shape
    (``info["start"] = "weightless"``) or ``failed`` (with the time spent added)."""
    free = model.with_config(replace(model.config, gravity=False, warm_start=False)).solve(prob.design)
    ms, iters = failed.solve_ms + free.solve_ms, failed.iterations + free.iterations
    state = model.state_from_shape(prob, free) if free.converged else None
    if state is None:
        return replace(failed, solve_ms=ms, iterations=iters)
    shape = model.solve_prepared(prob, state, fallback=True, retry_cold=False)
    ms, iters = ms + shape.solve_ms, iters + shape.iterations
    if not shape.converged:
        return replace(failed, solve_ms=ms, iterations=iters)
    return replace(shape, solve_ms=ms, iterations=iters,
                   info={**shape.info, "start": "weightless", "first_try": failed.message})


def follow_branch(model: SolverHost, design: Design, failed: Shape, steps: int = BRANCH_STEPS) -> Shape:
    """After a failed solve: the branch from the straight rod to w, in ``steps`` steps.

    A solve can fail because no equilibrium exists at w (past the reach: the sweep's pinch test,
    [`cr_design.models.ReducedModel.sweep`][cr_design.models.ReducedModel.sweep], finds where two guide holes meet) or because the
    solver lost its way; following the branch tells the two apart. Returns the branch's
    converged end (``info["branch_steps"]`` says how it was found), a "beyond the reach" Shape,
    or ``failed`` unchanged. The time of every step is added to ``solve_ms``.
    """
    w = design.winding_mm
    family = model.sweep(design, np.linspace(0.0, w, steps + 1)[1:])
    end = family[-1]
    ms = failed.solve_ms + sum(s.solve_ms for s in family)
    iters = failed.iterations + sum(s.iterations for s in family)
    if end.converged:
        return replace(end, solve_ms=ms, iterations=iters,
                       info={**end.info, "branch_steps": steps, "first_try": failed.message})
    if end.message.startswith(PREFIX["beyond reach"]):
        return replace(end, solve_ms=ms, iterations=iters)
    return replace(failed, solve_ms=ms, iterations=iters)
