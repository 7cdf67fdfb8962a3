"""The tendon's constants of a batch: the spring tendon's compliance and the guide points' friction laws.

The batched kernels take the reduced model's spring tendon (``ReducedConfig.tendon == "spring"``:
tension k (path - (l0 - w)) >= 0) as one number per design, ``ik`` = EI / (k L^3), which is how the
reduced model scales it (`cr_design.models.reduced.problem`): the length row of the shooting system
becomes path / L - (l0 - w) / L - (T L^2 / EI) ik (with friction T is the pieces' length-weighted
mean tension). An inextensible tendon is ik = 0, exactly the kernels' inextensible equations.

The capstan law of guide point g (between the taut tendon's pieces g and g + 1) slides with
c_g = sign mu f_g, f_g the per-guide factor of ``ReducedConfig.guide_friction_factors``
(`cr_design.models.reduced.friction.guide_coefficients`; 1 at every guide when empty). Each
design may carry its own k and its own factors (a robot as built: `cr_design.robustness`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from cr_design.design import Design
from cr_design.errors import InputError
from cr_design.models.reduced.config import ReducedConfig


def compliance(designs: Sequence[Design], config: ReducedConfig,
               stiffness_N_mm: NDArray[np.float64] | Sequence[float] | None = None) -> NDArray[np.float64]:
    """EI / (k L^3) of each design's tendon, shape (B,); zeros for an inextensible one (the kernels
    then take exactly their inextensible equations, and are compiled once for both).

    Args:
        designs: the B designs (EI and L of each).
        config: ``tendon`` and ``tendon_stiffness_N_mm`` (k of every design).
        stiffness_N_mm: each design's own k instead, shape (B,), N/mm (only with a spring tendon).
    Raises:
        InputError: a k that is not finite and > 0, or not one per design.
    """
    if config.tendon != "spring":
        if stiffness_N_mm is not None:
            raise InputError("tendon_stiffness_N_mm: per-design stiffnesses need config.tendon = 'spring'")
        return np.zeros(len(designs))
    nb = len(designs)
    k = np.full(nb, config.tendon_stiffness_N_mm) if stiffness_N_mm is None else np.asarray(stiffness_N_mm, float)
    if k.shape != (nb,) or not np.all(np.isfinite(k)) or np.any(k <= 0):
        raise InputError(f"tendon_stiffness_N_mm: expected {nb} finite stiffnesses > 0 (one per design), N/mm")
    ei = np.array([d.rod.bending_stiffness_Nmm2 for d in designs])
    length = np.array([d.length_mm for d in designs])
    return ei / (k * length**3)


def guide_laws(designs: Sequence[Design], n_guides: int, sign: float, config: ReducedConfig,
               factors: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """The slip law's c_g = sign mu f_g of every design and guide point, shape (B, V - 1).

    Args:
        designs: the B designs (mu of each: ``tendon.friction_coefficient``).
        n_guides: V - 1, the taut tendon's guide points (base to tip, as
            `cr_design.models.reduced.topology.guide_holes`).
        sign: -1 (``wind``) or +1 (``release``).
        config: ``guide_friction_factors`` (the same for every design; empty: 1).
        factors: each design's own factors instead, shape (B, V - 1), each >= 0.
    Raises:
        InputError: factors of another count than the guide points, or negative.
    """
    mu = np.array([d.tendon.friction_coefficient for d in designs])
    if factors is None and not config.guide_friction_factors:
        return np.repeat((sign * mu)[:, None], max(n_guides, 0), axis=1)  # the kernels' historic c_g, bit for bit
    f = np.asarray(config.guide_friction_factors if factors is None else factors, dtype=float)
    f = np.broadcast_to(f, (len(designs), f.shape[-1])) if f.ndim == 1 else f
    if f.shape != (len(designs), n_guides):
        raise InputError(f"guide_friction_factors: this topology's tendon has {n_guides} guide points (base to "
                         f"tip), got factors of shape {f.shape[1:] if f.ndim == 2 else f.shape}")
    if not np.all(np.isfinite(f)) or np.any(f < 0):
        raise InputError("guide_friction_factors: every factor must be finite and >= 0")
    return sign * (mu[:, None] * f)
