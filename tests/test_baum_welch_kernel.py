"""The compiled Baum-Welch loop against the NumPy loop it replaced, bit for bit.

``numpy_fit`` is ``DiscreteHMM.fit``'s loop as it stood before the loop was compiled: the compiled E-step,
then the total, the stopping rule and the M-step in NumPy.  The compiled loop must give the same models
and histories to the last bit, in every re-estimation form, under both stopping criteria, with several
sequences of unequal length, states that are never visited, and sequences of probability zero.
"""
import numpy as np
import pytest

from hcs_lib.validation._kernels import estep, pairwise_sum
from hcs_lib.validation.hmm import _MODES, DiscreteHMM, ZeroProbabilityError


def relative_change(prev, total, criterion):
    """Eq 6-89's quantity as the NumPy loop computed it (independent of the kernel's own)."""
    if criterion == "probability":
        return float(-np.expm1(prev - total))
    return (total - prev) / abs(total) if total != 0 else 0.0


def packed(seqs):
    """(obs, lengths) read-only, as check_sequences hands them to the kernels (so that the E-step's callees
    are the library's compiled ones, from the cache, not a second specialisation for writable arrays)."""
    obs = np.concatenate(seqs).astype(np.int64)
    lengths = np.array([len(s) for s in seqs], dtype=np.int64)
    obs.setflags(write=False)
    lengths.setflags(write=False)
    return obs, lengths


def numpy_fit(m, seqs):
    """(pi, A, B, history, converged) of the NumPy loop, from m's current parameters."""
    pi, A, B = m.startprob_.copy(), m.transmat_.copy(), m.emissionprob_.copy()
    obs, lengths = packed(seqs)
    mode = _MODES[m.reestimation]
    history, stall, prev, converged = [], 0, None, False

    def safe_div(num, den, old):
        den = den[:, None] if num.ndim == 2 else den
        with np.errstate(invalid="ignore", divide="ignore"):
            out = num / den
        return np.where(den > 0, out, old)

    for _ in range(m.max_iter):
        lls, acc_pi, num_A, den_A, num_B, den_B = estep(pi, A, B, obs, lengths, mode)
        if not np.all(np.isfinite(lls)):
            return pi, A, B, history, converged, int(np.flatnonzero(~np.isfinite(lls))[0])
        total = float(lls.sum())
        history.append(total)
        if prev is not None:
            stall = stall + 1 if relative_change(prev, total, m.criterion) < m.tol else 0
            if stall >= m.n_stall:
                converged = True
                break
        prev = total
        pi = acc_pi / acc_pi.sum()
        A = safe_div(num_A, den_A if mode == 1 else num_A.sum(axis=1), A)
        B = safe_div(num_B, den_B, B)
    return pi, A, B, history, converged, -1


def sequences(seed, n_seq, L, n_states=4):
    rng = np.random.default_rng(seed)
    gen = DiscreteHMM(n_states, L, random_state=seed + 1).init_random()
    return [gen.sample(int(T), random_state=seed * 100 + i)[0] for i, T in enumerate(rng.integers(1, 700, n_seq))]


def assert_same(m, ref):
    pi, A, B, history, converged, _ = ref
    for got, want in ((m.startprob_, pi), (m.transmat_, A), (m.emissionprob_, B)):
        assert got.shape == want.shape and np.array_equal(got, want, equal_nan=True)
    assert m.history_ == history
    assert m.converged_ == converged


@pytest.mark.parametrize("form", ["corrected", "printed", "printed-weights"])
@pytest.mark.parametrize("criterion", ["loglik", "probability"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_compiled_loop_is_the_numpy_loop_bit_for_bit(form, criterion, seed):
    L = (5, 12, 40)[seed]
    seqs = sequences(seed, (1, 3, 9)[seed], L)
    n_states = (2, 5, 8)[seed]
    m = DiscreteHMM(n_states, L, random_state=seed, max_iter=(7, 60, 300)[seed], tol=1e-6, criterion=criterion,
                    reestimation=form).init_random()
    ref = numpy_fit(m, seqs)
    assert_same(m.fit(seqs, init=False), ref)
    assert m.n_iter_ == len(ref[3])


def test_states_never_visited_keep_their_rows_as_numpy_did():
    # state 2 can be neither entered nor started in, so its A row and B row have zero denominators
    seqs = sequences(3, 4, 6)
    m = DiscreteHMM(3, 6, max_iter=40, tol=-np.inf)
    A = np.array([[0.5, 0.5, 0.0], [0.3, 0.7, 0.0], [0.2, 0.2, 0.6]])
    m.set_probabilities([0.6, 0.4, 0.0], A, np.full((3, 6), 1 / 6))
    ref = numpy_fit(m, seqs)
    assert_same(m.fit(seqs, init=False), ref)
    np.testing.assert_array_equal(m.transmat_[2], A[2])


@pytest.mark.parametrize("form", ["corrected", "printed", "printed-weights"])
def test_zero_probability_stops_where_the_numpy_loop_did(form):
    m = DiscreteHMM(2, 4, max_iter=50, tol=-np.inf, reestimation=form)
    m.set_probabilities([0.5, 0.5], [[0.9, 0.1], [0.1, 0.9]], [[0.5, 0.5, 0.0, 0.0], [0.0, 0.5, 0.5, 0.0]])
    seqs = [np.array([0, 1, 2, 1]), np.array([3, 0])]
    ref = numpy_fit(m, seqs)
    assert ref[-1] == 1
    with pytest.raises(ZeroProbabilityError, match="sequence 1 has probability zero"):
        m.fit(seqs, init=False)
    assert_same(m, ref)


def test_one_iteration_and_a_stall_of_one():
    seqs = sequences(4, 2, 7)
    for max_iter, n_stall in ((1, 5), (2, 1), (30, 1), (2000, 1)):
        m = DiscreteHMM(3, 7, random_state=1, max_iter=max_iter, n_stall=n_stall).init_random()
        ref = numpy_fit(m, seqs)
        assert_same(m.fit(seqs, init=False), ref)


def test_history_longer_than_its_first_buffer():
    m = DiscreteHMM(2, 5, random_state=2, max_iter=2500, tol=-np.inf).init_random()
    seqs = sequences(5, 1, 5, n_states=2)
    ref = numpy_fit(m, seqs)
    assert_same(m.fit(seqs, init=False), ref)
    assert len(m.history_) == 2500


@pytest.mark.parametrize("n", list(range(0, 140)) + [255, 256, 257, 1000, 3750, 10001])
def test_pairwise_sum_is_numpys_sum(n):
    rng = np.random.default_rng(n)
    a = rng.standard_normal(n) * 10.0 ** rng.integers(-8, 8, n)
    assert pairwise_sum(a) == a.sum()
    M = np.ascontiguousarray(rng.random((3, n)) * 10.0 ** rng.integers(-8, 8, (3, n)))
    assert [pairwise_sum(r) for r in M] == M.sum(axis=1).tolist()


def python_estep(pi, A, B, obs, lengths, mode):
    """The E-step in plain Python floats, one operation after another as :func:`estep` orders them: one dot
    product at a time, then a sequence's xi sums (sum_t alpha_t(i) b_j beta_t+1(j), times w a_ij) and its
    emission numerators by symbol; the B denominators are those numerators summed in symbol order.
    Returns (lls, acc_pi, num_A, num_B, den_B)."""
    import math
    n, L, K = len(pi), B.shape[1], len(lengths)
    pi, A, BT, obs = pi.tolist(), A.tolist(), B.T.tolist(), obs.tolist()
    printed = mode == 1

    def forward(o):
        T = len(o)
        alpha = [[0.0] * n for _ in range(T)]
        c = [0.0] * T
        s = 0.0
        for i in range(n):
            alpha[0][i] = pi[i] * BT[o[0]][i]
            s += alpha[0][i]
        if s <= 0.0:
            return -math.inf, alpha, c
        c[0] = 1.0 / s
        alpha[0] = [a * c[0] for a in alpha[0]]
        for t in range(1, T):
            s = 0.0
            for j in range(n):
                acc = 0.0
                for i in range(n):
                    acc += alpha[t - 1][i] * A[i][j]
                acc *= BT[o[t]][j]
                alpha[t][j] = acc
                s += acc
            if s <= 0.0:
                return -math.inf, alpha, c
            c[t] = 1.0 / s
            alpha[t] = [a * c[t] for a in alpha[t]]
        ll = 0.0
        for t in range(T):
            ll -= math.log(c[t])
        return ll, alpha, c

    seqs, start = [], 0
    for T in lengths.tolist():
        seqs.append(obs[start:start + T])
        start += T
    lls = [0.0] * K
    weights = [1.0] * K
    acc_pi = [0.0] * n
    num_A = [[0.0] * n for _ in range(n)]
    num_BT = [[0.0] * n for _ in range(L)]
    if mode >= 1:
        lls = [forward(o)[0] for o in seqs]
        lmin = min(lls)
        weights = [math.exp(lmin - x) for x in lls]
    for k, o in enumerate(seqs):
        T, w = len(o), weights[k]
        lls[k], alpha, c = forward(o)
        beta = [[0.0] * n for _ in range(T)]
        beta[T - 1] = [c[T - 1]] * n
        for t in range(T - 2, -1, -1):
            tmp = [BT[o[t + 1]][j] * beta[t + 1][j] for j in range(n)]
            for i in range(n):
                acc = 0.0
                for j in range(n):
                    acc += A[i][j] * tmp[j]
                beta[t][i] = acc * c[t]
        for i in range(n):
            acc_pi[i] += w * alpha[0][i] * beta[0][i] / c[0]
        S = [[0.0] * n for _ in range(n)]
        for t in range(T - 1):
            tmp = [BT[o[t + 1]][j] * beta[t + 1][j] for j in range(n)]
            for i in range(n):
                for j in range(n):
                    S[i][j] += alpha[t][i] * tmp[j]
        for i in range(n):
            for j in range(n):
                num_A[i][j] += w * A[i][j] * S[i][j]
        for t in range(T - 1 if printed else T):
            r = w if printed else w / c[t]
            for i in range(n):
                num_BT[o[t]][i] += alpha[t][i] * beta[t][i] * r
    den_B = [0.0] * n
    for m in range(L):
        for i in range(n):
            den_B[i] += num_BT[m][i]
    return np.array(lls), np.array(acc_pi), np.array(num_A), np.array(num_BT).T, np.array(den_B)


@pytest.mark.parametrize("mode", [0, 1, 2])
@pytest.mark.parametrize("n_states", [1, 3, 4, 7, 8, 9])
def test_estep_is_the_plain_python_estep(mode, n_states):
    """The compiled E-step computes four states side by side and fuses its loops; every number must still be
    the one the plain, one-sum-at-a-time recursion gives, bit for bit, except the xi sums: BLAS adds those
    (one matrix product a sequence) in an order of its own, so they agree to the rounding of sums of positive
    terms (well inside 1e-12 for sequences of under 700 symbols).  The denominators are the numerators' sums."""
    L = 11
    seqs = sequences(n_states, 3, L, n_states=min(n_states, 4))
    m = DiscreteHMM(n_states, L, random_state=n_states).init_random()
    obs, lengths = packed(seqs)
    lls, acc_pi, num_A, den_A, num_B, den_B = estep(m.startprob_, m.transmat_, m.emissionprob_, obs, lengths, mode)
    w_lls, w_acc_pi, w_num_A, w_num_B, w_den_B = python_estep(m.startprob_, m.transmat_, m.emissionprob_, obs,
                                                              lengths, mode)
    for g, w_ in ((lls, w_lls), (acc_pi, w_acc_pi), (num_B, w_num_B), (den_B, w_den_B)):
        assert g.shape == w_.shape and np.array_equal(g, w_)
    assert num_A.shape == w_num_A.shape
    np.testing.assert_allclose(num_A, w_num_A, rtol=1e-12, atol=0)
    np.testing.assert_array_equal(den_A, den_B if mode == 1 else num_A.sum(axis=1))


def test_integer_parameters_of_any_type_and_sequences_of_one_symbol():
    """max_iter and n_stall of NumPy integer types, a huge max_iter, and sequences of length one."""
    seqs = [np.array([3]), sequences(6, 1, 5)[0], np.array([0])]
    for max_iter, n_stall in ((np.uint64(25), np.int32(2)), (np.int16(7), np.uint8(1)), (10**30, 5)):
        m = DiscreteHMM(3, 5, random_state=3, max_iter=max_iter, n_stall=n_stall, tol=1e-4).init_random()
        ref = numpy_fit(m, seqs)
        assert_same(m.fit(seqs, init=False), ref)
        assert m.n_iter_ == len(ref[3])


def test_the_public_stopping_quantity_is_the_kernels_and_the_numpy_loops():
    from hcs_lib.validation import hmm

    rng = np.random.default_rng(3)
    pairs = [(-100.0 * a, -100.0 * b) for a, b in rng.random((50, 2))] + [(-5.0, 0.0), (0.0, 0.0), (-3.0, -3.0)]
    for criterion in ("loglik", "probability"):
        for prev, total in pairs:
            assert hmm.relative_change(prev, total, criterion) == relative_change(prev, total, criterion)
    with pytest.raises(ValueError, match="criterion"):
        hmm.relative_change(-2.0, -1.0, "likelihood")
