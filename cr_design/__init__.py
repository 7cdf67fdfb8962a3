"""cr_design: design single-motor tendon-driven continuum robots that bend into a target curve.

The package is organised around four nouns -- a [`Design`][cr_design.design.Design] (what is
built), a model (how it bends: the reduced CasADi model or the Exudyn model), a problem (what is
optimized) and a result ([`Shape`][cr_design.shape.Shape], an optimization result) -- joined by
free functions. The public API ([`cr_design.api`][cr_design.api])::

    import cr_design as cr

    design = cr.load_design(cr.data_path("designs", "table2_circle.json"))
    shape = cr.simulate(design)                             # the reduced model
    check = cr.verify_design(design)                        # reduced vs Exudyn
    result = cr.optimize_design("clothoid", study="plain")  # the genetic algorithm
    sheet = cr.build_sheet(result.design, out="build")      # 1:1 drawing and build sheet

Heavy modules (CasADi, Exudyn, matplotlib, Pillow) are imported lazily by the calls that need
them, never at package import.
"""

from __future__ import annotations

__version__ = "0.1.0"

from cr_design.api import (  # noqa: E402
    build_sheet,
    data_path,
    load_design,
    make_target,
    measure_shape,
    optimize_design,
    optimize_robust_design,
    robustness_report,
    save_design,
    simulate,
    target_error,
    verify_design,
)
from cr_design.design import Design, Discs, Pose, Rod  # noqa: E402
from cr_design.errors import InputError  # noqa: E402

__all__ = [
    "Design", "Discs", "InputError", "Pose", "Rod", "__version__",
    "build_sheet", "data_path", "load_design", "make_target", "measure_shape", "optimize_design",
    "optimize_robust_design", "robustness_report", "save_design", "simulate", "target_error", "verify_design",
]
