"""The table of the halving solves of `cr_design.models.batch.path_kernel` from one last state.

A halving of a failed sweep step solves from the last state (or from a state that earlier halvings
of a step reached from it) with a fresh Jacobian: its outputs are a function of that start, its
winding and the guide modes. An entry is keyed by (the entry of its start, -1 for the last state;
its winding) and holds every output that later steps read: status code, state, guide modes, the
inverse Jacobian and its validity, the geometry. The table is cleared whenever the last state or
its modes change.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def memo_tables(n, ng, K, rows):
    """The tables of the halving solves from one last state: (keys (parent entry, winding), codes and
    counts, states, modes (signs, stuck), inverse Jacobians, their validity, geometries)."""
    return (np.zeros((rows, 2)), np.zeros(rows + 1, dtype=np.int64), np.zeros((rows, n)),
            np.zeros((rows, 2, ng)), np.zeros((rows, n, n)), np.zeros(rows, dtype=np.bool_),
            np.zeros((rows, 6, K + 1)))


@njit(cache=True)
def memo_clear(memo):
    """Forget every entry (the last state or its modes changed)."""
    memo[1][-1] = 0


@njit(cache=True)
def memo_find(memo, parent, wi):
    """The entry of the solve at wi from the state of entry ``parent`` (-1: the last state), else -1."""
    keys, count = memo[0], memo[1][-1]
    for e in range(count):
        if keys[e, 0] == parent and keys[e, 1] == wi:
            return e
    return -1


@njit(cache=True)
def memo_take(memo, e, z, sg, st, H, jok, W):
    """Entry e's outputs into (z, sg, st, H, jok, W); its status code."""
    z[:] = memo[2][e]
    sg[:] = memo[3][e, 0]
    st[:] = memo[3][e, 1]
    H[:] = memo[4][e]
    jok[0] = memo[5][e]
    W[:] = memo[6][e]
    return memo[1][e]


@njit(cache=True)
def memo_put(memo, parent, wi, code, z, sg, st, H, jok, W):
    """Remember a solve (if there is room): its entry, else -2 (a state that no entry names)."""
    e = memo[1][-1]
    if e == memo[0].shape[0]:
        return -2
    memo[0][e, 0], memo[0][e, 1] = parent, wi
    memo[1][e] = code
    memo[2][e] = z
    memo[3][e, 0] = sg
    memo[3][e, 1] = st
    memo[4][e] = H
    memo[5][e] = jok[0]
    memo[6][e] = W
    memo[1][-1] = e + 1
    return e
