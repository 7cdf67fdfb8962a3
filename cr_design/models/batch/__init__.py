"""The batched equilibrium solver: many designs of one topology class, many windings, one call.

[`cr_design.models.batch.solver.sweep`][cr_design.models.batch.solver.sweep] (see [`cr_design.models.batch.solver`][cr_design.models.batch.solver]);
`chain` holds the batch arrays and a NumPy reference of the march,
`kernel` and `sweep_kernel` the
compiled (Numba) march and continuation.
"""
