"""Settings of the reduced model (no heavy imports here)."""

from __future__ import annotations

from dataclasses import dataclass

from cr_design.design import TENDON_KINDS
from cr_design.errors import InputError
from cr_design.validate import choice, flag, integer, non_negative, number, positive

SOLVERS = ("auto", "newton", "ipopt")


@dataclass(frozen=True)
class ReducedConfig:
    """How the reduced spring model discretizes and solves (every field has a safe default).

    The NLP is built once per topology (number of segments, crossings, number of stations and the
    structural options ``axial``, ``tendon``, ``antagonist``, ``solver`` options) and cached.
    """

    resolution_mm: float = 1.25
    """Largest station spacing, mm. Every disc and crossing midpoint is a station for any value;
    1.25 mm divides 2.5 mm, so a design on a 5 mm grid gets uniform stations (K = L / 1.25). The
    discretization error is second order: at most 0.03 % of L for the published designs (2.5 mm:
    up to 0.12 %)."""
    gravity: bool = False
    """Whether the weight of the rod and the discs acts (then the shape depends on E)."""
    gravity_direction_deg: float = -90.0
    """Direction of gravity in the bending plane, degrees from +x (-90 = -y)."""
    tendon: str = "inextensible"
    """``"inextensible"``: path length <= l0 - w; ``"spring"``: tension k * (path - (l0 - w)) >= 0."""
    tendon_stiffness_N_mm: float = 20.0
    """k of the whole tendon for ``tendon="spring"``, N/mm (the paper's k_L,t = 2e4 N/m)."""
    antagonist: bool = True
    """Model the mirrored antagonistic tendon (fed by w when the main one is wound)."""
    axial: bool = True
    """Axial strain of the rod (EA); False makes the rod inextensible."""
    solver: str = "auto"
    """``"auto"``: Newton on the optimality conditions from a warm start, IPOPT when that fails or
    there is none; ``"newton"``: Newton only (from the warm start or a continuation from the
    straight rod); ``"ipopt"``: IPOPT only."""
    tol: float = 1e-10
    """Convergence tolerance on the scaled optimality conditions."""
    max_iter: int = 60
    """Iteration limit of one IPOPT solve (converging solves take 5-30)."""
    warm_start: bool = True
    """Start from the model's previous solution of the same topology."""
    codegen: bool = False
    """Compile the fast path to C with the system compiler (`cr_design.models.reduced.codegen`): about
    three times faster solves; the first use of a topology on a machine compiles for ~10-30 s,
    later ones (any process) load the cached library."""

    guide_friction_factors: tuple[float, ...] = ()
    """Capstan friction per guide point (beyond the paper): the friction coefficient at the taut
    tendon's guide point g is mu f_g, mu the design's ``tendon.friction_coefficient``. One factor
    per guide point, base to tip (each inner disc's hole, with rigid discs its base-side and its
    tip-side face, and each crossing hole, in path order:
    `cr_design.models.reduced.topology.guide_holes`); the antagonist, when taut,
    takes the same factors at the same positions. Empty: mu at every guide point."""

    reach_check: bool = True
    """When a solve fails, follow the branch from the straight rod to w in a few steps
    (`cr_design.models.reduced.outcome.follow_branch`): a winding past the design's reach then says
    so, and a converged end of the branch is returned instead of the failure."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "resolution_mm", positive("resolution_mm", self.resolution_mm))
        for name in ("gravity", "antagonist", "axial", "warm_start", "codegen", "reach_check"):
            flag(name, getattr(self, name))
        object.__setattr__(self, "gravity_direction_deg", number("gravity_direction_deg", self.gravity_direction_deg))
        choice("tendon", self.tendon, TENDON_KINDS)
        object.__setattr__(self, "tendon_stiffness_N_mm", positive("tendon_stiffness_N_mm", self.tendon_stiffness_N_mm))
        choice("solver", self.solver, SOLVERS)
        tol = positive("tol", self.tol)
        if tol >= 1e-2:
            raise InputError(f"tol: must be in (0, 1e-2), got {tol:g}")
        object.__setattr__(self, "tol", tol)
        integer("max_iter", self.max_iter, 1)
        factors = tuple(non_negative(f"guide_friction_factors[{k}]", v)
                        for k, v in enumerate(self.guide_friction_factors))
        object.__setattr__(self, "guide_friction_factors", factors)
