"""Why a solve did not converge: every failed Shape's message begins with its kind.

Kinds (:data:`FAILURE_KINDS`):

* ``"beyond reach"``: the winding asks for a tendon path shorter than the design allows (two
  guide holes of the taut tendon meet; :mod:`cr_design.models.reduced.reach`). Not a solver problem: no
  equilibrium exists at that winding. Message: ``beyond the reach of this design: ...``.
* ``"slack"``: the only equilibrium found needs a pushing tendon (negative tension) or a tendon
  longer than its length: the tendon cannot hold the shape. Message: ``slack tendon: ...``.
* ``"solver failure"``: everything else (no convergence, a singular system, non-finite values);
  a valid equilibrium may exist but the solver did not find it. Message: ``solver failure: ...``.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

#: Steps of the branch followed from the straight rod after a failed solve.
BRANCH_STEPS = 24
FAILURE_KINDS = ("beyond reach", "slack", "solver failure")
_PREFIX = {"beyond reach": "beyond the reach of this design", "slack": "slack tendon", "solver failure": "solver failure"}
_SLACK_WORDS = ("negative tension", "longer than l0", "pushing tendon")


def solver_reason(solver: str, why: str) -> str:
    """A solver's reason for rejecting its answer, naming the solver: ``"solver: why"``, or
    ``"why (solver)"`` when ``why`` already begins with a kind (so that the kind stays first)."""
    if any(why.startswith(p) for p in _PREFIX.values()):
        return f"{why} ({solver})"
    return f"{solver}: {why}"


def classify(message: str, reach_hint: bool = False) -> str:
    """The kind of a failure from the solver's reason (``reach_hint``: the tendon piece vanished)."""
    if message.startswith(_PREFIX["beyond reach"]) or reach_hint:
        return "beyond reach"
    if any(w in message for w in _SLACK_WORDS):
        return "slack"
    return "solver failure"


def failure_message(message: str, reach_hint: bool = False) -> str:
    """``message`` prefixed with its kind (unchanged when it already starts with one)."""
    kind = classify(message, reach_hint)
    prefix = _PREFIX[kind]
    if message.startswith(prefix):
        return message
    return f"{prefix}: {message}"


def failure_kind(shape) -> str | None:
    """The kind of a failed Shape (None when it converged); reads the prefix of its message."""
    if shape.converged:
        return None
    for kind, prefix in _PREFIX.items():
        if shape.message.startswith(prefix):
            return kind
    return classify(shape.message)


def solve_explained(model, prob, start):
    """``model``'s solve of ``prob`` that tells a winding past the reach from a lost solver.

    Newton's fast path first (from a given start: the usual Newton, then IPOPT); when it fails, the
    branch from the straight rod (a warm-started Newton sweep in :data:`BRANCH_STEPS` steps, then,
    if that neither converges nor finds the reach, in four times as many with IPOPT after
    Newton's first failure, :func:`follow_branch`)
    either converges at w, or finds the reach (two guide holes meet: "beyond the reach of this
    design"). Under gravity a branch can also end at a fold (the rod snaps through): then the
    weightless equilibrium at w is the start of the solve with the weight
    (:func:`from_weightless`). Only when all that fails does IPOPT solve the NLP (after a cold
    start). Every try's time and iterations are summed.
    """
    variant = type(model)  # a model of the same class with other settings (no import of reduced: it imports this)
    first = model._solve(prob, start, fallback=start is not None)  # from a start: as ever, IPOPT included
    if first.converged:
        return first
    cfg = model.config
    newton = variant(replace(cfg, solver="newton", warm_start=False))
    branch = follow_branch(newton, prob.design, first)
    if not _decided(branch):  # finer, and with IPOPT where Newton's active set is wrong (a slack tendon taut by the weight)
        branch = follow_branch(variant(replace(cfg, warm_start=False)), prob.design, branch, 4 * BRANCH_STEPS)
    if not _decided(branch) and prob.has_loads:
        branch = from_weightless(model, prob, branch)
    if _decided(branch):
        if branch.converged:
            model._last[prob.topology] = model._state_from_shape(prob, branch) or model._last.get(prob.topology)
        return branch
    if start is not None:
        return branch
    full = variant(replace(cfg, solver="ipopt", warm_start=False))._solve(prob, start)
    return replace(full, solve_ms=full.solve_ms + branch.solve_ms, iterations=full.iterations + branch.iterations)


def _decided(shape) -> bool:
    return shape.converged or shape.message.startswith(_PREFIX["beyond reach"])


def from_weightless(model, prob, failed):
    """After a failed solve under gravity: the weightless equilibrium at w, then ``model``'s solve
    (Newton, then IPOPT) with the weight from it. Returns the converged Shape
    (``info["start"] = "weightless"``) or ``failed`` (with the time spent added)."""
    variant = type(model)
    free = variant(replace(model.config, gravity=False, warm_start=False)).solve(prob.design)
    ms, iters = failed.solve_ms + free.solve_ms, failed.iterations + free.iterations
    state = model._state_from_shape(prob, free) if free.converged else None
    if state is None:
        return replace(failed, solve_ms=ms, iterations=iters)
    shape = model._solve(prob, state, fallback=True, retry_cold=False)
    ms, iters = ms + shape.solve_ms, iters + shape.iterations
    if not shape.converged:
        return replace(failed, solve_ms=ms, iterations=iters)
    return replace(shape, solve_ms=ms, iterations=iters,
                   info={**shape.info, "start": "weightless", "first_try": failed.message})


def follow_branch(model, design, failed, steps: int = BRANCH_STEPS):
    """After a failed solve: the branch from the straight rod to w, in ``steps`` steps.

    A solve can fail because no equilibrium exists at w (past the reach: the sweep's pinch test,
    :meth:`cr_design.models.ReducedModel.sweep`, finds where two guide holes meet) or because the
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
    if end.message.startswith(_PREFIX["beyond reach"]):
        return replace(end, solve_ms=ms, iterations=iters)
    return replace(failed, solve_ms=ms, iterations=iters)
