"""The compiled kernels of :mod:`hcs_lib.validation`'s HMMs and time warping.

- the discrete HMM's scaled forward and backward passes, the fused E-step, the whole Baum-Welch loop
  (with NumPy's pairwise summation, so that it adds as the NumPy code before it did) and the
  log-likelihoods (used by :mod:`.hmm`);
- dynamic time warping (used by :mod:`.dtw`).

The vector quantiser's kernels live in :mod:`._vq_kernels`, apart from these: the hybrid controller's
compiled step calls them, and a result's cache key holds every module its computation imports, so an
HMM kernel changed here re-keys only the results that use HMMs, not every drive of the hybrid model.
The modules named above import their kernels from here; this module imports nothing from them.
"""
from __future__ import annotations

import numpy as np

from .._jit import njit


# ------------------------------------------------------------------ discrete HMMs (hmm.py)
@njit(nogil=True)
def forward(pi, A, BT, obs, alpha, c):
    """Scaled forward pass (B-5..B-9); returns log P(O|lambda), or -inf if P = 0.

    ``BT`` is the emission matrix transposed, (L, n): one contiguous row per symbol.  Each
    alpha_t(j) is summed over i in order, as a plain dot product sums it; four states j are
    computed side by side (four independent sums), which keeps more of the core busy than
    one sum at a time, with the same result bit for bit.
    """
    T = obs.shape[0]
    n = pi.shape[0]
    n4 = n - n % 4
    s = 0.0
    o = obs[0]
    for i in range(n):
        alpha[0, i] = pi[i] * BT[o, i]
        s += alpha[0, i]
    if s <= 0.0:
        return -np.inf
    c[0] = 1.0 / s
    for i in range(n):
        alpha[0, i] *= c[0]
    for t in range(1, T):
        o = obs[t]
        for jb in range(0, n4, 4):
            a0 = 0.0
            a1 = 0.0
            a2 = 0.0
            a3 = 0.0
            for i in range(n):
                p = alpha[t - 1, i]
                a0 += p * A[i, jb]
                a1 += p * A[i, jb + 1]
                a2 += p * A[i, jb + 2]
                a3 += p * A[i, jb + 3]
            alpha[t, jb] = a0 * BT[o, jb]
            alpha[t, jb + 1] = a1 * BT[o, jb + 1]
            alpha[t, jb + 2] = a2 * BT[o, jb + 2]
            alpha[t, jb + 3] = a3 * BT[o, jb + 3]
        for j in range(n4, n):
            acc = 0.0
            for i in range(n):
                acc += alpha[t - 1, i] * A[i, j]
            alpha[t, j] = acc * BT[o, j]
        s = 0.0
        for j in range(n):
            s += alpha[t, j]
        if s <= 0.0:
            return -np.inf
        c[t] = 1.0 / s
        for j in range(n):
            alpha[t, j] *= c[t]
    ll = 0.0
    for t in range(T):
        ll -= np.log(c[t])       # B-10: P = 1 / prod c_t
    return ll


@njit(nogil=True)
def backward(A, BT, obs, c, beta, bb):
    """Scaled backward pass (B-11..B-14) with the forward pass's c_t.

    Also keeps bb[t] = b(o_t) * beta_t for t >= 1, the products the re-estimation sums reuse.
    Four states i side by side, each summed over j in order (as :func:`forward`).
    """
    T = obs.shape[0]
    n = A.shape[0]
    n4 = n - n % 4
    for i in range(n):
        beta[T - 1, i] = c[T - 1]
    for t in range(T - 2, -1, -1):
        o = obs[t + 1]
        for j in range(n):
            bb[t + 1, j] = BT[o, j] * beta[t + 1, j]
        for ib in range(0, n4, 4):
            a0 = 0.0
            a1 = 0.0
            a2 = 0.0
            a3 = 0.0
            for j in range(n):
                x = bb[t + 1, j]
                a0 += A[ib, j] * x
                a1 += A[ib + 1, j] * x
                a2 += A[ib + 2, j] * x
                a3 += A[ib + 3, j] * x
            beta[t, ib] = a0 * c[t]
            beta[t, ib + 1] = a1 * c[t]
            beta[t, ib + 2] = a2 * c[t]
            beta[t, ib + 3] = a3 * c[t]
        for i in range(n4, n):
            acc = 0.0
            for j in range(n):
                acc += A[i, j] * bb[t + 1, j]
            beta[t, i] = acc * c[t]


@njit(nogil=True)
def check_shapes(pi, A, B, obs, lengths):
    """Bounds checks of the kernels' inputs: every index they use lies inside its array."""
    n = pi.shape[0]
    if n == 0 or A.shape[0] != n or A.shape[1] != n or B.shape[0] != n or B.shape[1] == 0:
        raise ValueError("HMM kernel: pi (n,), A (n, n) and B (n, L) shapes disagree")
    if lengths.shape[0] == 0:
        raise ValueError("HMM kernel: no sequences")
    total = 0
    for k in range(lengths.shape[0]):
        if lengths[k] < 1:
            raise ValueError("HMM kernel: every sequence needs at least one symbol")
        total += lengths[k]
    if total != obs.shape[0]:
        raise ValueError("HMM kernel: the sequence lengths do not add up to the number of symbols")
    L = B.shape[1]
    for t in range(obs.shape[0]):
        if obs[t] < 0 or obs[t] >= L:
            raise ValueError("HMM kernel: a symbol lies outside 0..L-1")


@njit(nogil=True)
def loglik_all(pi, A, B, obs, lengths):
    check_shapes(pi, A, B, obs, lengths)
    n = pi.shape[0]
    out = np.empty(lengths.shape[0])
    BT = np.ascontiguousarray(B.T)
    tmax = lengths.max()
    alpha = np.empty((tmax, n))
    c = np.empty(tmax)
    start = 0
    for k in range(lengths.shape[0]):
        T = lengths[k]
        out[k] = forward(pi, A, BT, obs[start:start + T], alpha, c)
        start += T
    return out


@njit(nogil=True)
def estep(pi, A, B, obs, lengths, mode):
    """E-step over all sequences; returns per-sequence log-likelihoods and the re-estimation sums.

    corrected (B-16/B-17): xi_t(i,j) = ah_t(i) a_ij b_j(o_t+1) bh_t+1(j), gamma_t(i) = ah_t(i) bh_t(i) / c_t,
    A denominators over t < T_k, B sums over all t <= T_k, each sequence with weight 1.
    mode 1, printed (Rabiner eqs 110/111 as quoted in B-18/B-20): the same scaled numerators weighted by
    1/P_k, denominators ah_t(i) bh_t(i) without the 1/c_t, and the B sums stopping at T_k - 1.
    mode 2, the printed 1/P_k weighting alone, everything else corrected.
    The denominators are those :func:`denominators` makes of the numerators.
    """
    check_shapes(pi, A, B, obs, lengths)
    n = pi.shape[0]
    L = B.shape[1]
    K = lengths.shape[0]
    tmax = lengths.max()
    BT = np.ascontiguousarray(B.T)
    lls = np.empty(K)
    acc_pi = np.zeros(n)
    num_A = np.zeros((n, n))
    num_BT = np.zeros((L, n))      # accumulated transposed: one contiguous row per symbol
    den_A = np.empty(n)
    den_B = np.empty(n)
    _estep_into(pi, A, BT, obs, lengths, mode, np.empty((tmax, n)), np.empty((tmax, n)), np.empty((tmax, n)),
                np.empty(tmax), np.ones(K), lls, acc_pi, num_A, num_BT)
    denominators(mode == 1, num_A, num_BT, den_A, den_B)
    return lls, acc_pi, num_A, den_A, num_BT.T, den_B


@njit(nogil=True)
def _estep_into(pi, A, BT, obs, lengths, mode, alpha, beta, bb, c, weights, lls, acc_pi, num_A, num_BT):
    """:func:`estep`'s work on buffers the caller allocates (the sums must be zero, ``weights`` one).

    The xi sums of a sequence are one matrix product, sum_t ah_t(i) [b_j(o_t+1) bh_t+1(j)] for all (i, j) at
    once (BLAS's order of addition), then times w a_ij; the gamma sums go to the emission numerators by symbol.
    """
    weighted = mode >= 1
    printed = mode == 1
    n = pi.shape[0]
    K = lengths.shape[0]
    if weighted:
        # per-sequence log-likelihoods first, for the printed form's 1/P_k weights
        # (up to a common factor, which cancels between numerator and denominator)
        start = 0
        for k in range(K):
            T = lengths[k]
            lls[k] = forward(pi, A, BT, obs[start:start + T], alpha, c)
            start += T
        if not np.all(np.isfinite(lls)):
            return
        lmin = lls.min()
        for k in range(K):
            weights[k] = np.exp(lmin - lls[k])
    start = 0
    for k in range(K):
        T = lengths[k]
        o = obs[start:start + T]
        w = weights[k]
        lls[k] = forward(pi, A, BT, o, alpha, c)
        if not np.isfinite(lls[k]):
            return
        backward(A, BT, o, c, beta, bb)
        for i in range(n):
            acc_pi[i] += w * alpha[0, i] * beta[0, i] / c[0]
        if T > 1:
            S = np.dot(alpha[:T - 1].T, bb[1:T])
            for i in range(n):
                for j in range(n):
                    num_A[i, j] += w * A[i, j] * S[i, j]
        t_end = T - 1 if printed else T         # the printed B sums stop at T - 1
        for t in range(t_end):
            ot = o[t]
            r = w if printed else w / c[t]
            for i in range(n):
                num_BT[ot, i] += alpha[t, i] * beta[t, i] * r
        start += T


@njit(nogil=True)
def denominators(printed, num_A, num_BT, den_A, den_B):
    """The re-estimation denominators, from the numerators the E-step summed.

    den_B(i) = sum over symbols of the emission numerators (in symbol order); den_A(i) = the A row's sum
    (sum_j xi = gamma; NumPy's pairwise order), or in the printed form the B one (its sums share their range).
    """
    n = den_B.shape[0]
    for i in range(n):
        den_B[i] = 0.0
    for m in range(num_BT.shape[0]):
        for i in range(n):
            den_B[i] += num_BT[m, i]
    for i in range(n):
        den_A[i] = den_B[i] if printed else pairwise_sum(num_A[i])


@njit(nogil=True)
def pairwise_sum(a):
    """``a.sum()`` of a contiguous 1-D float64 array exactly as NumPy adds it (bit for bit).

    NumPy's ``add.reduce`` sums blocks of at most 128 numbers in eight interleaved partial sums
    (((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7)), then the rest in turn), and longer arrays
    by halves cut at a multiple of eight; fewer than eight numbers it adds in turn.
    """
    n = a.shape[0]
    if n < 8:
        res = 0.0
        for i in range(n):
            res += a[i]
        return res
    if n <= 128:
        r0, r1, r2, r3, r4, r5, r6, r7 = a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7]
        i = 8
        while i < n - n % 8:
            r0 += a[i]
            r1 += a[i + 1]
            r2 += a[i + 2]
            r3 += a[i + 3]
            r4 += a[i + 4]
            r5 += a[i + 5]
            r6 += a[i + 6]
            r7 += a[i + 7]
            i += 8
        res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
        while i < n:
            res += a[i]
            i += 1
        return res
    n2 = n // 2
    n2 -= n2 % 8
    return pairwise_sum(a[:n2]) + pairwise_sum(a[n2:])


@njit(nogil=True)
def relative_change(prev, total, probability):
    """Eq 6-89's quantity between two successive log-likelihoods, compared with delta_HMM:
    ``probability``: (P_k - P_k-1) / P_k = 1 - exp(L_k-1 - L_k); else (L_k - L_k-1) / |L_k| (0 if L_k = 0)."""
    if probability:
        return -np.expm1(prev - total)
    return (total - prev) / abs(total) if total != 0 else 0.0


@njit(nogil=True, error_model="numpy")
def baum_welch(pi, A, B, obs, lengths, mode, max_iter, tol, n_stall, probability):
    """Baum-Welch from (pi, A, B) until eq 6-89's rule holds ``n_stall`` times in a row or ``max_iter``.

    :meth:`DiscreteHMM.fit`'s loop, compiled: each iteration is :func:`estep`, the total log-likelihood
    (summed as NumPy does), the stopping rule (:func:`relative_change` < tol) and the re-estimation
    (B-16/B-17; mode 1 the printed denominators).
    A parameter whose denominator is not positive keeps its value.  Returns the last model used
    (pi, A, B), the history of total log-likelihoods, whether the rule stopped the run, and the first
    sequence of probability zero (-1 if none; the run stops there).
    """
    check_shapes(pi, A, B, obs, lengths)
    printed = mode == 1
    n = pi.shape[0]
    L = B.shape[1]
    K = lengths.shape[0]
    tmax = lengths.max()
    pi = pi.copy()
    A = A.copy()
    BT = np.ascontiguousarray(B.T)
    alpha = np.empty((tmax, n))
    beta = np.empty((tmax, n))
    c = np.empty(tmax)
    weights = np.empty(K)
    bb = np.empty((tmax, n))
    lls = np.empty(K)
    acc_pi = np.empty(n)
    num_A = np.empty((n, n))
    den_A = np.empty(n)
    num_BT = np.empty((L, n))
    den_B = np.empty(n)
    history = np.empty(max(1, min(max_iter, 1024)))
    n_hist = 0
    stall = 0
    converged = False
    zero = -1
    prev = 0.0
    for it in range(max_iter):
        weights[:] = 1.0
        acc_pi[:] = 0.0
        num_A[:] = 0.0
        num_BT[:] = 0.0
        _estep_into(pi, A, BT, obs, lengths, mode, alpha, beta, bb, c, weights, lls, acc_pi, num_A, num_BT)
        for k in range(K):
            if not np.isfinite(lls[k]):
                zero = k
                break
        if zero >= 0:
            break
        total = pairwise_sum(lls)
        if n_hist == history.shape[0]:
            grown = np.empty(2 * n_hist)
            for q in range(n_hist):     # element by element: a slice assignment compiles numba's shape-error text
                grown[q] = history[q]
            history = grown
        history[n_hist] = total
        n_hist += 1
        if it > 0:
            stall = stall + 1 if relative_change(prev, total, probability) < tol else 0
            if stall >= n_stall:
                converged = True
                break
        prev = total
        s = pairwise_sum(acc_pi)
        for i in range(n):
            pi[i] = acc_pi[i] / s
        denominators(printed, num_A, num_BT, den_A, den_B)
        for i in range(n):
            den = den_A[i]
            if den > 0:
                for j in range(n):
                    A[i, j] = num_A[i, j] / den
            if den_B[i] > 0:
                for m in range(L):
                    BT[m, i] = num_BT[m, i] / den_B[i]
    return pi, A, np.ascontiguousarray(BT.T), history[:n_hist].copy(), converged, zero


@njit(nogil=True)
def semicontinuous_loglik(pi, A, B, V, Q, sigma2):
    """Scaled forward pass with b~_j(v) = sum_l exp(-|q_l - v|^2 / sigma2) b_j(l) (eqs 6-80..6-83)."""
    T = V.shape[0]
    n = pi.shape[0]
    L = Q.shape[0]
    if (A.shape[0] != n or A.shape[1] != n or B.shape[0] != n or B.shape[1] != L
            or Q.shape[1] != V.shape[1] or T == 0):
        raise ValueError("HMM kernel: pi, A, B, the codebook and the vectors disagree in shape")
    bt = np.empty(n)
    p = np.empty(L)
    alpha = np.empty(n)
    new = np.empty(n)
    ll = 0.0
    for t in range(T):
        for l in range(L):
            d = 0.0
            for m in range(V.shape[1]):
                e = Q[l, m] - V[t, m]
                d += e * e
            p[l] = np.exp(-d / sigma2)
        for j in range(n):
            acc = 0.0
            for l in range(L):
                acc += p[l] * B[j, l]
            bt[j] = acc
        s = 0.0
        for j in range(n):
            if t == 0:
                new[j] = pi[j] * bt[j]
            else:
                acc = 0.0
                for i in range(n):
                    acc += alpha[i] * A[i, j]
                new[j] = acc * bt[j]
            s += new[j]
        if s <= 0.0:
            return -np.inf
        for j in range(n):
            alpha[j] = new[j] / s
        ll += np.log(s)
    return ll


# ------------------------------------------------------------------ dynamic time warping (dtw.py)
@njit(nogil=True)
def dtw_cost(a, b):
    """Dynamic-time-warping distance of (n, D) ``a`` and (m, D) ``b``: Euclidean local cost, unconstrained path."""
    n, m = a.shape[0], b.shape[0]
    prev = np.full(m + 1, np.inf)
    cur = np.empty(m + 1)
    prev[0] = 0.0
    for i in range(1, n + 1):
        cur[0] = np.inf
        for j in range(1, m + 1):
            d = 0.0
            for c in range(a.shape[1]):
                e = a[i - 1, c] - b[j - 1, c]
                d += e * e
            best = prev[j - 1]
            if prev[j] < best:
                best = prev[j]
            if cur[j - 1] < best:
                best = cur[j - 1]
            cur[j] = np.sqrt(d) + best
        for j in range(m + 1):
            prev[j] = cur[j]
    return prev[m]
