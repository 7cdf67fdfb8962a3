"""Why a solve did not converge: every failed Shape's message, of any model, begins with its kind.

Kinds (`FAILURE_KINDS`):

* ``"beyond reach"``: the winding asks for a tendon path shorter than the design allows (two
  guide holes of the taut tendon meet; `cr_design.models.reduced.reach`). Not a solver problem: no
  equilibrium exists at that winding. Message: ``beyond the reach of this design: ...``.
* ``"slack"``: the only equilibrium found needs a pushing tendon (negative tension) or a tendon
  longer than its length: the tendon cannot hold the shape. Message: ``slack tendon: ...``.
* ``"solver failure"``: everything else (no convergence, a singular system, non-finite values);
  a valid equilibrium may exist but the solver did not find it. Message: ``solver failure: ...``.
"""

from __future__ import annotations

#: The kinds, in the order of the module docstring.
FAILURE_KINDS = ("beyond reach", "slack", "solver failure")
#: The beginning of a failed Shape's message for each kind.
PREFIX = {"beyond reach": "beyond the reach of this design", "slack": "slack tendon", "solver failure": "solver failure"}
_SLACK_WORDS = ("negative tension", "longer than l0", "pushing tendon")


def solver_reason(solver: str, why: str) -> str:
    """A solver's reason for rejecting its answer, naming the solver: ``"solver: why"``, or
    ``"why (solver)"`` when ``why`` already begins with a kind (so that the kind stays first)."""
    if any(why.startswith(p) for p in PREFIX.values()):
        return f"{why} ({solver})"
    return f"{solver}: {why}"


def classify(message: str, reach_hint: bool = False) -> str:
    """The kind of a failure from the solver's reason (``reach_hint``: the tendon piece vanished)."""
    if message.startswith(PREFIX["beyond reach"]) or reach_hint:
        return "beyond reach"
    if any(w in message for w in _SLACK_WORDS):
        return "slack"
    return "solver failure"


def failure_message(message: str, reach_hint: bool = False) -> str:
    """``message`` prefixed with its kind (unchanged when it already starts with one)."""
    kind = classify(message, reach_hint)
    prefix = PREFIX[kind]
    if message.startswith(prefix):
        return message
    return f"{prefix}: {message}"


def failure_kind(shape) -> str | None:
    """The kind of a failed Shape (None when it converged); reads the prefix of its message."""
    if shape.converged:
        return None
    for kind, prefix in PREFIX.items():
        if shape.message.startswith(prefix):
            return kind
    return classify(shape.message)
