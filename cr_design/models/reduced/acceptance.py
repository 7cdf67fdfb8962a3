"""When a solver's answer is an equilibrium: the tolerance and the reasons for rejecting it.

One place for the single-design solvers (`cr_design.models.reduced.solvers.accept`) and for the
batched solver's compiled copy of the same checks (`cr_design.models.batch.newton.check`), so that
both accept the same states. No heavy imports here.
"""

from __future__ import annotations

#: Tolerance of the acceptance checks on the scaled multipliers and path lengths.
ACCEPT_TOL = 1e-7
#: A tendon would have to push.
NEGATIVE_TENSION = "negative tension"
#: The wound tendon's path is longer than its length l0 - w.
MAIN_LONG = "main tendon longer than l0 - w"
#: The antagonist's path is longer than its length l0 + w.
ANTAGONIST_LONG = "antagonist longer than l0 + w"
