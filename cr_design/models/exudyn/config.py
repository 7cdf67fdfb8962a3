"""Settings of the Exudyn model (no heavy imports here)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from cr_design.design import TENDON_KINDS
from cr_design.errors import InputError
from cr_design.models.exudyn.build import GRAVITY_MM_S2
from cr_design.validate import choice, flag, integer, number, positive

#: Where an Exudyn solve starts ([`ExudynConfig.start`][cr_design.models.exudyn.config.ExudynConfig.start]).
STARTS = ("reduced", "straight")


@dataclass(frozen=True)
class ExudynConfig:
    """How the Exudyn model meshes, loads and solves the robot (every field has a safe default)."""

    element_length_mm: float = 5.0
    """Largest ANCF element length, mm (each segment gets ceil(d/h) >= 2 equal elements; even in
    a crossing segment). 5 mm changes the centreline by < 1e-3 % of L against 2.5 mm."""
    elements_per_segment: int | None = None
    """Fixed number of elements per segment instead of ``element_length_mm``."""
    gravity: bool = False
    """Whether the weight of the rod and the discs acts."""
    gravity_direction_deg: float = -90.0
    """Direction of gravity in the bending plane, degrees from +x (-90 = -y)."""
    axial: bool = True
    """Axial strain of the rod (EA); False multiplies EA by 1e3 (axial strain about 1e-6)."""
    antagonist: bool = True
    """Model the mirrored antagonistic tendon (fed by w when the main one is wound)."""
    tendon: str = "inextensible"
    """``"inextensible"``: path = l0 - w exactly when taut; ``"spring"``: the paper's spring k."""
    tendon_stiffness_N_mm: float = 20.0
    """k of the whole tendon for ``tendon="spring"``, N/mm (the paper's k_L,t = 2e4 N/m)."""
    rope_stiffness_N: float = 1e6
    """EA of the stiff rope that stands for the inextensible tendon, N."""
    load_steps: int = 400
    """Most static solves of the load-step homotopy (adaptive: the step grows after a success and
    shrinks after a failure)."""
    first_load_step: float = 1.0 / 32.0
    """First step of the homotopy from the straight rod (a warm start takes one full step)."""
    min_load_step: float = 1e-5
    """Smallest load step before the solve is reported as failed."""
    tol: float = 1e-10
    """Relative tolerance of Exudyn's Newton iteration."""
    abs_tol: float = 1e-8
    """Absolute tolerance of Exudyn's Newton iteration on the residual forces, N (round-off in the
    stiff rope's force is about 1e-8 N)."""
    jacobian_epsilon: float = 1e-9
    """Relative step of Exudyn's finite-difference Jacobian of the ropes."""
    max_iter: int = 25
    """Newton iterations per load step."""
    start: str = "reduced"
    """``"reduced"``: warm start from the reduced model's (or the given) shape, falling back to
    the load steps from the straight rod; ``"straight"``: load steps from the straight rod, and
    nothing taken from the reduced model (an independent solve)."""
    length_tolerance_mm: float = 1e-3
    """Largest mismatch of a taut tendon's path against its length, mm."""
    output_per_element: int = 4
    """Centreline samples per element in the Shape (cubic Hermite interpolation)."""
    reduced_integration: int = 0
    """Exudyn's ``useReducedOrderIntegration`` of the cable elements (0, 1 or 2)."""
    reduced_resolution_mm: float | None = None
    """Resolution of the reduced model run for the warm start (None: its default)."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "element_length_mm", positive("element_length_mm", self.element_length_mm))
        if self.elements_per_segment is not None:
            object.__setattr__(self, "elements_per_segment",
                               integer("elements_per_segment", self.elements_per_segment, 1))
        for name in ("gravity", "axial", "antagonist"):
            flag(name, getattr(self, name))
        object.__setattr__(self, "gravity_direction_deg", number("gravity_direction_deg", self.gravity_direction_deg))
        choice("tendon", self.tendon, TENDON_KINDS)
        choice("start", self.start, STARTS)
        for name in ("abs_tol", "jacobian_epsilon", "tendon_stiffness_N_mm", "rope_stiffness_N", "length_tolerance_mm",
                     "min_load_step"):
            object.__setattr__(self, name, positive(name, getattr(self, name)))
        step = positive("first_load_step", self.first_load_step)
        if step > 1.0:
            raise InputError(f"first_load_step: must be in (0, 1], got {step:g}")
        object.__setattr__(self, "first_load_step", step)
        tol = positive("tol", self.tol)
        if tol >= 1e-2:
            raise InputError(f"tol: must be in (0, 1e-2), got {tol:g}")
        object.__setattr__(self, "tol", tol)
        object.__setattr__(self, "load_steps", integer("load_steps", self.load_steps, 1))
        object.__setattr__(self, "max_iter", integer("max_iter", self.max_iter, 1))
        object.__setattr__(self, "output_per_element", integer("output_per_element", self.output_per_element, 1))
        if self.reduced_integration not in (0, 1, 2) or isinstance(self.reduced_integration, bool):
            raise InputError(f"reduced_integration: expected 0, 1 or 2, got {self.reduced_integration!r}")
        if self.reduced_resolution_mm is not None:
            object.__setattr__(self, "reduced_resolution_mm",
                               positive("reduced_resolution_mm", self.reduced_resolution_mm))

    @property
    def gravity_mm_s2(self) -> tuple[float, float] | None:
        """Gravity vector in the clamp frame, mm/s^2, or None when gravity is off."""
        if not self.gravity:
            return None
        a = math.radians(self.gravity_direction_deg)
        return GRAVITY_MM_S2 * math.cos(a), GRAVITY_MM_S2 * math.sin(a)
