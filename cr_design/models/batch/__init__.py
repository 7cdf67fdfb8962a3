"""The batched equilibrium solver: many designs of one topology class, many windings, one call.

[`cr_design.models.batch.solver.sweep`][cr_design.models.batch.solver.sweep] (see [`cr_design.models.batch.solver`][cr_design.models.batch.solver]);
`chain` holds the batch arrays (the NumPy reference of the march is `cr_design.models.reference.batch_march`),
`kernel` and `sweep_kernel` the
compiled (Numba) march and continuation, thin or rigid discs. Capstan friction (inextensible
tendon, either tendon taut): `cr_design.models.batch.friction.sweep_slip` on a slip branch
(`friction_kernel`, `friction_lanes`),
`cr_design.models.batch.hysteresis.sweep_path` along a path with reversals. Gravity (the weight of rod
and discs, any in-plane direction; ``ReducedConfig.gravity``) in all of them: the kernels add the known
weight beyond each interval to the tendon's force, and `gravity` lets each design settle under its
weight at w = 0 before it is wound. Several tendons
(``Design.tendons``, frictionless, thin discs): `cr_design.models.batch.several_solver.sweep` on a path of
windings of one body (`several_kernel`, `several_newton`).
"""
