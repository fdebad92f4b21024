"""The compiled kernels of :mod:`hcs_lib.validation.vq`, the LBG vector quantiser's searches.

The plain nearest-codeword search, the search from a hint that stops by the triangle inequality, the
matrix-product search with exact refinement (:func:`assign_many`, Python around two kernels), the
codebook's distances and the cells' sums.  Used by :mod:`.vq` and by the hybrid controller's compiled
step (:mod:`hcs_lib.learning._kernels`); apart from the HMM kernels (:mod:`._kernels`), so that a change
to those does not re-key the hybrid model's results.  This module imports nothing from its users.
"""
from __future__ import annotations

import numpy as np

from .._jit import njit

#: Relative margin of the triangle-inequality test of :func:`assign_near`, far above the rounding of its sums.
_NEAR_SLACK = 1e-9
#: Below this many vector-codeword pairs :func:`assign` alone is as fast as :func:`assign_many`'s matrix product.
_BRUTE_PAIRS = 1 << 16
_BLOCK = 2048


@njit()
def assign(V, Q):
    """Nearest codeword (squared Euclidean distance) of every row of V, and that distance."""
    n, K = V.shape
    L = Q.shape[0]
    if Q.shape[1] != K:
        raise ValueError("assign: V and Q must have the same number of columns")
    if L == 0:
        raise ValueError("assign: the codebook Q is empty")
    idx = np.empty(n, dtype=np.int64)
    dist = np.empty(n)
    for t in range(n):
        best = np.inf
        bi = 0
        for l in range(L):
            d = 0.0
            for m in range(K):
                e = Q[l, m] - V[t, m]
                d += e * e
                if d >= best:
                    break
            if d < best:
                best = d
                bi = l
        idx[t] = bi
        dist[t] = best
    return idx, dist


@njit()
def code_distances(Q):
    """Euclidean distance between every two codewords, (L, L), each sum over the features in their order."""
    L, K = Q.shape
    D = np.zeros((L, L))
    for a in range(L):
        for b in range(a + 1, L):
            d = 0.0
            for m in range(K):
                e = Q[a, m] - Q[b, m]
                d += e * e
            D[a, b] = D[b, a] = np.sqrt(d)
    return D


@njit()
def assign_near(V, Q, hint, order, D):
    """What :func:`assign` returns (bit for bit), each row's search starting from a guess and stopping
    early by the triangle inequality (Orchard's search).

    Row t's distance r to codeword h = ``hint[t]`` (e.g. the row's code one step earlier, in a closed
    loop) starts the search; the other codewords are tried in order of their distance D[h, l] from
    codeword h (``order``, ``D``: :func:`code_neighbours`), and the search stops at the first with
    D[h, l] > (r + b) (1 + ``_NEAR_SLACK``), b the best distance so far: it and all after it are farther
    from the row than b (|v - q_l| >= D[h, l] - r), by far more than any rounding of the sums.  Every
    distance that decides is :func:`assign`'s own sum, and a tie goes to the lowest index, as there.
    A hint outside 0..L-1 counts as 0.
    """
    n, K = V.shape
    L = Q.shape[0]
    if Q.shape[1] != K:
        raise ValueError("assign_near: V and Q must have the same number of columns")
    if hint.shape[0] != n or order.shape != (L, L) or D.shape != (L, L):
        raise ValueError("assign_near: hint must have the shape (len(V),), order and D (L, L)")
    if L == 0:
        raise ValueError("assign_near: the codebook Q is empty")
    idx = np.empty(n, dtype=np.int64)
    dist = np.empty(n)
    for t in range(n):
        h = hint[t] if 0 <= hint[t] < L else 0
        best = 0.0
        for m in range(K):
            e = Q[h, m] - V[t, m]
            best += e * e
        bi = h
        r = np.sqrt(best)
        for j in range(L):
            l = order[h, j]
            if l == h:
                continue
            if D[h, l] > (r + np.sqrt(best)) * (1.0 + _NEAR_SLACK):
                break
            d = 0.0
            for m in range(K):
                e = Q[l, m] - V[t, m]
                d += e * e
                if d > best:
                    break
            if d < best or (d == best and l < bi):
                best = d
                bi = l
        idx[t] = bi
        dist[t] = best
    return idx, dist


@njit()
def refine(V, Q, G, qn, slack, idx, dist):
    """Row t's nearest codeword among those whose rounded distance ``qn - 2 G[t]`` lies within
    ``slack * (|v_t|^2 + max qn)`` of the row's smallest, by :func:`assign`'s own sum (bit-identical)."""
    n, K = V.shape
    L = Q.shape[0]
    qmax = 0.0
    for l in range(L):
        qmax = max(qmax, qn[l])
    for t in range(n):
        lo = np.inf
        for l in range(L):
            lo = min(lo, qn[l] - 2.0 * G[t, l])
        vn = 0.0
        for m in range(K):
            vn += V[t, m] * V[t, m]
        bound = lo + slack * (vn + qmax)
        best = np.inf
        for l in range(L):
            if qn[l] - 2.0 * G[t, l] <= bound:
                d = 0.0
                for m in range(K):
                    e = Q[l, m] - V[t, m]
                    d += e * e
                if d < best:
                    best = d
                    idx[t] = l
                    dist[t] = d


def assign_many(V, Q):
    """What :func:`assign` returns (the same indices and distances, bit for bit), fast for many vectors.

    A matrix product gives every squared distance up to rounding, ``|q|^2 - 2 v.q`` (plus the row's
    constant ``|v|^2``); each vector's candidates are the codewords within a bound of that rounding
    (``16 (K + 2) eps (|v|^2 + max |q|^2)``, well above the error of either sum) of its smallest, and
    among them the winner is chosen by :func:`assign`'s exact sum, lowest index first on a tie.  A
    codeword outside the bound is farther than the winner in exact arithmetic and in both roundings,
    so the choice is :func:`assign`'s.
    """
    n, K = V.shape
    if n * Q.shape[0] < _BRUTE_PAIRS:
        return assign(V, Q)
    qn = np.einsum("ij,ij->i", Q, Q)
    slack = 16.0 * (K + 2) * np.finfo(np.float64).eps
    idx = np.empty(n, dtype=np.int64)
    dist = np.empty(n)
    for a in range(0, n, _BLOCK):
        Vb = V[a:a + _BLOCK]
        refine(Vb, Q, Vb @ Q.T, qn, slack, idx[a:a + _BLOCK], dist[a:a + _BLOCK])
    return idx, dist


@njit()
def centroid_sums(V, idx, L):
    """Sum of the rows of V in each cell, added in row order (what ``np.add.at`` computes, faster)."""
    s = np.zeros((L, V.shape[1]))
    for t in range(V.shape[0]):
        for m in range(V.shape[1]):
            s[idx[t], m] += V[t, m]
    return s
