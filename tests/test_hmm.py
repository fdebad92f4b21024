"""Discrete HMMs against hmmlearn (the oracle), stopping rule, flooring, errors."""
import warnings

import numpy as np
import pytest
from hmmlearn.hmm import CategoricalHMM

from hcs_lib.base import NotFittedError
from hcs_lib.validation.hmm import DiscreteHMM, ZeroProbabilityError


def data(seed=0, n_seq=6, L=12):
    rng = np.random.default_rng(seed)
    gen = DiscreteHMM(4, L, random_state=seed + 1).init_random()
    return [gen.sample(int(T), random_state=seed * 100 + i)[0] for i, T in enumerate(rng.integers(150, 800, n_seq))]


def oracle_pair(seqs, n=3, L=12, n_iter=100, seed=5):
    m = DiscreteHMM(n, L, random_state=seed, max_iter=n_iter, tol=-np.inf).init_random()
    h = CategoricalHMM(n_components=n, n_features=L, init_params="", params="ste", n_iter=n_iter,
                       tol=-np.inf, implementation="scaling")
    h.startprob_, h.transmat_, h.emissionprob_ = m.startprob_.copy(), m.transmat_.copy(), m.emissionprob_.copy()
    m.fit(seqs, init=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        h.fit(np.concatenate(seqs)[:, None], lengths=[len(s) for s in seqs])
    return m, h


@pytest.mark.parametrize("seed", [0, 1])
def test_baum_welch_matches_hmmlearn(seed):
    seqs = data(seed)
    m, h = oracle_pair(seqs)
    ours = np.array(m.history_)
    theirs = np.array(h.monitor_.history)
    assert ours.size == theirs.size == 100
    np.testing.assert_allclose(ours, theirs, rtol=1e-9, atol=0)
    for a, b in ((m.startprob_, h.startprob_), (m.transmat_, h.transmat_), (m.emissionprob_, h.emissionprob_)):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-8)
    per_seq = [h.score(s[:, None]) for s in seqs]
    np.testing.assert_allclose(m.log_likelihood(seqs), per_seq, rtol=1e-12)


def test_corrected_reestimation_is_monotone():
    seqs = data(3)
    m = DiscreteHMM(5, 12, random_state=1, max_iter=150, tol=-np.inf).fit(seqs)
    assert np.all(np.diff(m.history_) >= -1e-9 * np.abs(m.history_[1:]))


def test_printed_reestimation_differs_and_is_not_stochastic():
    seqs = data(4)
    a = DiscreteHMM(4, 12, random_state=2, max_iter=30, tol=-np.inf, reestimation="printed").fit(seqs)
    b = DiscreteHMM(4, 12, random_state=2, max_iter=30, tol=-np.inf).fit(seqs)
    assert not np.allclose(a.history_, b.history_)
    # the extra c_t in the printed A denominator leaves rows that do not sum to one
    assert np.max(np.abs(a.transmat_.sum(axis=1) - 1)) > 1e-3


def test_stopping_rule_needs_five_consecutive_small_changes():
    seqs = data(5)
    m = DiscreteHMM(3, 12, random_state=0, tol=1e-6, max_iter=2000).fit(seqs)
    assert m.converged_
    h = np.array(m.history_)
    rel = np.diff(h) / np.abs(h[1:])
    assert np.all(rel[-5:] < 1e-6)
    assert not np.all(rel[-6:] < 1e-6)   # it stopped at the first run of five
    assert m.n_iter_ == len(h) < 2000


def test_sampling_and_recovery_of_structure():
    gen = DiscreteHMM(2, 2).set_probabilities([0.5, 0.5], [[0.95, 0.05], [0.05, 0.95]], [[1.0, 0.0], [0.0, 1.0]])
    syms, states = gen.sample(20000, random_state=0)
    np.testing.assert_array_equal(syms, states)
    stay = np.mean(syms[1:] == syms[:-1])
    assert stay == pytest.approx(0.95, abs=0.01)


def test_floor_redistributes_mass_as_stated():
    m = DiscreteHMM(1, 5).set_probabilities([1.0], [[1.0]], [[0.0, 0.5, 0.3, 0.2, 0.0]])
    with pytest.raises(ZeroProbabilityError, match="floor"):
        m.log_likelihood([np.array([0, 1, 2])])
    rho = 0.01
    m.floor(rho)
    # two zero entries: rho m / (1 + rho m) of the mass moves onto them
    assert m.emissionprob_[0, [0, 4]].sum() == pytest.approx(2 * rho / (1 + 2 * rho))
    assert np.isfinite(m.log_likelihood([np.array([0, 1, 2])])[0])


def test_semicontinuous_tends_to_discrete():
    m = DiscreteHMM(2, 3, random_state=0).init_random()
    Q = np.array([[0.0], [1.0], [2.0]])
    sym = np.array([0, 2, 1, 1, 0, 2])
    V = Q[sym]                       # vectors on their codewords: the sigma -> 0 limit is discrete
    discrete = m.log_likelihood([sym])[0]
    np.testing.assert_allclose(m.log_likelihood_semicontinuous(V, Q, 1e-3)[0], discrete, atol=1e-3)
    assert abs(m.log_likelihood_semicontinuous(V, Q, 1.0)[0] - discrete) > 0.1


def test_million_symbols_do_not_underflow():
    m = DiscreteHMM(3, 8, random_state=0).init_random()
    s = np.tile(m.sample(20_000, random_state=1)[0], 50)      # a million symbols, drawn fast
    assert s.size == 1_000_000
    ll = m.log_likelihood([s])[0]
    assert np.isfinite(ll) and ll < -1e5


@pytest.mark.parametrize("bad, msg", [
    ([np.array([0, 1, 12])], "outside"),
    ([np.array([0, -1])], "outside"),
    ([np.array([0.5, 1.0])], "non-integer"),
    ([np.array([], dtype=int)], "empty"),
    ([], "empty"),
    ([np.array([0.0, np.nan])], "NaN"),
    ([np.zeros((2, 2), dtype=int)], "1-D"),
])
def test_bad_sequences(bad, msg):
    m = DiscreteHMM(2, 12, random_state=0).init_random()
    with pytest.raises(ValueError, match=msg):
        m.log_likelihood(bad)
    with pytest.raises(ValueError, match=msg):
        DiscreteHMM(2, 12, random_state=0).fit(bad)


def test_bad_parameters():
    with pytest.raises(ValueError):
        DiscreteHMM(0, 3).init_random()
    with pytest.raises(ValueError, match="sum to one"):
        DiscreteHMM(2, 2).set_probabilities([0.5, 0.6], np.eye(2), np.eye(2))
    with pytest.raises(NotFittedError):
        DiscreteHMM(2, 2).log_likelihood([np.array([0])])
    with pytest.raises(ValueError):
        DiscreteHMM(2, 2, random_state=0).init_random().floor(0.0)


def test_same_seed_same_model():
    seqs = data(6)
    a = DiscreteHMM(3, 12, random_state=9, max_iter=20).fit(seqs)
    b = DiscreteHMM(3, 12, random_state=9, max_iter=20).fit(seqs)
    np.testing.assert_array_equal(a.emissionprob_, b.emissionprob_)


def test_stop_iteration_agrees_with_fit():
    from hcs_lib.validation.hmm import stop_iteration
    seqs = data(7)
    m = DiscreteHMM(3, 12, random_state=4, tol=1e-6, max_iter=3000).fit(seqs)
    full = DiscreteHMM(3, 12, random_state=4, tol=-np.inf, max_iter=m.n_iter_ + 50).fit(seqs)
    np.testing.assert_array_equal(full.history_[:m.n_iter_], m.history_)
    assert stop_iteration(full.history_, 1e-6, 5) == m.n_iter_
    assert stop_iteration(full.history_, 1e-6, 1) < m.n_iter_


def test_printed_weighting_alone_breaks_monotonicity():
    src = DiscreteHMM(6, 16, random_state=11).init_random()
    src.transmat_ = 0.7 * np.eye(6) + 0.3 * src.transmat_
    seqs = [src.sample(T, random_state=i)[0] for i, T in enumerate([150, 300, 600, 1200, 2400])]
    start = DiscreteHMM(4, 16, random_state=5).init_random()
    h = {}
    for form in ("corrected", "printed-weights"):
        m = DiscreteHMM(4, 16, max_iter=120, tol=-np.inf, reestimation=form)
        m.set_probabilities(start.startprob_, start.transmat_, start.emissionprob_).fit(seqs, init=False)
        h[form] = np.array(m.history_)
        np.testing.assert_allclose(m.transmat_.sum(axis=1), 1.0)
    assert np.all(np.diff(h["corrected"]) >= -1e-9 * np.abs(h["corrected"][1:]))
    assert np.sum(np.diff(h["printed-weights"]) < 0) >= 3


def test_centroid_sums_equal_add_at_exactly():
    from hcs_lib.validation import _vq_kernels
    rng = np.random.default_rng(3)
    V = rng.normal(size=(5000, 12)) * 37.0
    idx = rng.integers(0, 64, size=5000)
    want = np.zeros((64, 12))
    np.add.at(want, idx, V)
    np.testing.assert_array_equal(_vq_kernels.centroid_sums(V, idx, 64), want)


def _vq_cases():
    rng = np.random.default_rng(11)
    grid = rng.integers(-3, 4, size=(5000, 3)).astype(float)            # many exact ties
    codes = rng.integers(-3, 4, size=(64, 3)).astype(float)
    codes[10] = codes[3]                                                # a duplicated codeword
    yield grid, codes
    yield grid[:, :2] + 0.5, codes[:, :2]                               # points midway between codewords
    V = rng.normal(size=(9000, 30))
    yield V, V[rng.choice(9000, 512, replace=False)]                   # vectors that are codewords
    yield 1e6 + rng.normal(size=(4000, 8)), 1e6 + rng.normal(size=(128, 8))   # far from the origin
    yield rng.normal(size=(3, 5)), rng.normal(size=(7, 5))              # small: the plain kernel


@pytest.mark.parametrize("case", range(5))
def test_fast_nearest_codeword_is_the_plain_kernel_bit_for_bit(case):
    from hcs_lib.validation import _vq_kernels
    V, Q = list(_vq_cases())[case]
    V, Q = np.ascontiguousarray(V), np.ascontiguousarray(Q)
    i0, d0 = _vq_kernels.assign(V, Q)
    i1, d1 = _vq_kernels.assign_many(V, Q)
    np.testing.assert_array_equal(i1, i0)
    np.testing.assert_array_equal(d1, d0)
    # and the plain kernel's answer is the true nearest codeword (brute force in NumPy)
    full = ((V[:300, None, :] - Q[None]) ** 2).sum(-1)
    np.testing.assert_allclose(d0[:300], full.min(axis=1), rtol=1e-12, atol=1e-9)
    # bit for bit the plain search in pure Python (each sum in feature order, the first of equals)
    for t in range(min(len(V), 40)):
        sums = []
        for q in Q:
            d = 0.0
            for a, b in zip(q.tolist(), V[t].tolist()):
                d += (a - b) * (a - b)
            sums.append(d)
        assert i0[t] == sums.index(min(sums)) and d0[t] == min(sums)


@pytest.mark.parametrize("case", range(5))
def test_nearest_codeword_from_a_hint_is_the_plain_kernel_bit_for_bit(case):
    """assign_near (the closed loop's search, starting from the last code) returns assign's codes and
    distances for any hints: the true codes, the previous row's, random ones, out of range."""
    from hcs_lib.validation import _vq_kernels, vq
    V, Q = list(_vq_cases())[case]
    V, Q = np.ascontiguousarray(V), np.ascontiguousarray(Q)
    i0, d0 = _vq_kernels.assign(V, Q)
    rng = np.random.default_rng(case)
    order, D = vq.code_neighbours(Q)
    for hint in (i0, np.concatenate([[0], i0[:-1]]), rng.integers(0, len(Q), len(V)),
                 np.full(len(V), len(Q) - 1), rng.integers(-5, len(Q) + 5, len(V))):
        i1, d1 = _vq_kernels.assign_near(V, Q, np.ascontiguousarray(hint, dtype=np.int64), order, D)
        np.testing.assert_array_equal(i1, i0)
        np.testing.assert_array_equal(d1, d0)
    # the neighbour lists: every codeword's others by distance, the distances exact sums
    assert np.all(np.diff(np.take_along_axis(D, order, axis=1), axis=1) >= 0)
    np.testing.assert_allclose(D, np.sqrt(((Q[:, None] - Q[None]) ** 2).sum(-1)), rtol=1e-12, atol=1e-12)
    with pytest.raises(ValueError, match="shape"):
        _vq_kernels.assign_near(V, Q, np.zeros(len(V) + 1, dtype=np.int64), order, D)
    with pytest.raises(ValueError, match="shape"):
        _vq_kernels.assign_near(V, Q, np.zeros(len(V), dtype=np.int64), order[:1], D)


def test_the_triangle_inequality_search_stops_early_on_a_good_hint():
    """With a good hint, Orchard's search never tries the codewords its neighbour lists call far: planted
    there, codewords nearer to the rows than any it tries do not change its answer (they would, were
    they tried), while the plain search finds them."""
    from hcs_lib.validation import _vq_kernels, vq
    rng = np.random.default_rng(3)
    centres = rng.normal(size=(4, 6)) * 50.0
    Q = np.concatenate([centres + rng.normal(size=(4, 6)) * 0.01 for _ in range(8)])     # 4 tight clusters
    V = centres[0] + rng.normal(size=(20, 6)) * 0.001                                  # rows of cluster 0
    i0, d0 = _vq_kernels.assign(V, Q)
    order, D = vq.code_neighbours(Q)
    i1, d1 = _vq_kernels.assign_near(V, Q, i0, order, D)
    np.testing.assert_array_equal(i1, i0)
    np.testing.assert_array_equal(d1, d0)
    planted = Q.copy()
    far = np.arange(len(Q)) % 4 != 0                 # the codewords of clusters 1..3
    planted[far] = V.mean(axis=0)                   # nearer to every row than cluster 0's codewords
    assert np.all(far[_vq_kernels.assign(V, planted)[0]])   # the plain search finds them
    i2, d2 = _vq_kernels.assign_near(V, planted, i0, order, D)
    np.testing.assert_array_equal(i2, i0)            # the triangle test never reached them
    np.testing.assert_array_equal(d2, d0)
    with pytest.raises(ValueError, match="finite"):
        vq.code_neighbours(np.full((3, 2), np.nan))


def test_lbg_seed_draws_other_codebooks_and_none_keeps_the_thesis_split():
    from hcs_lib.validation.vq import LBGQuantizer
    rng = np.random.default_rng(3)
    V = rng.normal(size=(600, 3))
    plain = LBGQuantizer(8).fit(V).codebook_
    again = LBGQuantizer(8, random_state=None).fit(V).codebook_
    np.testing.assert_array_equal(plain, again)
    a = LBGQuantizer(8, random_state=[1, 2]).fit(V).codebook_
    b = LBGQuantizer(8, random_state=[1, 2]).fit(V).codebook_
    c = LBGQuantizer(8, random_state=[2, 2]).fit(V).codebook_
    np.testing.assert_array_equal(a, b)            # deterministic by seed
    assert a.shape == c.shape == plain.shape
    assert not np.array_equal(np.sort(a, axis=0), np.sort(c, axis=0))   # another seed, another local optimum
    with pytest.raises(TypeError, match="random_state"):
        LBGQuantizer(8, random_state="x").fit(V)
