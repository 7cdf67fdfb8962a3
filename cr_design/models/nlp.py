"""Former home of the reduced model's NLP; its parts now live in
:mod:`cr_design.models.topology` (structure, parameters), :mod:`cr_design.models.symbols`
(expressions) and :mod:`cr_design.models.compiled` (CasADi functions). Names re-exported for
existing imports; nothing in the package imports this module.
"""

from __future__ import annotations

from cr_design.models.compiled import Compiled, compiled
from cr_design.models.topology import N_WINDING_PARAMS, Topology, parameter_vector, scale_alpha, sides, unpack

__all__ = ["N_WINDING_PARAMS", "Compiled", "Topology", "compiled", "parameter_vector", "scale_alpha", "sides",
           "unpack"]
