"""The batched equilibrium solver: many designs of one topology class, many windings, one call.

:func:`cr_design.models.batch.solver.sweep` (see :mod:`cr_design.models.batch.solver`);
:mod:`~cr_design.models.batch.chain` holds the batch arrays and a NumPy reference of the march,
:mod:`~cr_design.models.batch.kernel` and :mod:`~cr_design.models.batch.sweep_kernel` the
compiled (Numba) march and continuation. Capstan friction (thin discs, no gravity, inextensible
tendon, either tendon taut): :func:`cr_design.models.batch.friction.sweep_slip` on a slip branch
(:mod:`~cr_design.models.batch.friction_kernel`, :mod:`~cr_design.models.batch.friction_lanes`),
:func:`cr_design.models.batch.hysteresis.sweep_path` along a path with reversals.
"""
