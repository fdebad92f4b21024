"""Reliability of the validation layer (issue 16): HMM, VQ, spectral preprocessing, similarity.

One regression test per fuzz finding (named after its id), then property tests with
hypothesis over the public array entry points, asserting the library's own invariants.
"""
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hcs_lib.validation import _vq_kernels, spectral, vq
from hcs_lib.validation.hmm import DiscreteHMM
from hcs_lib.validation.similarity import (
    cross_initialise,
    cross_log_probabilities,
    data_seed,
    fit_hmm,
    fit_hmms,
    sigma_from_log_p,
    sigma_from_p,
    sigma_table,
    similarity,
    spectral_similarity,
)

PROP = settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow])
CLEAR = (ValueError, TypeError)


def si1_data():
    rng = np.random.default_rng(675)
    O1 = [rng.integers(0, 4, size=int(rng.integers(5, 80))) for _ in range(int(rng.integers(1, 4)))]
    O2 = [np.where(rng.random(len(s)) < 0.1, rng.integers(0, 4, size=len(s)), s) for s in O1]
    return O1, O2


# ------------------------------------------------------------------ the findings
def test_H1_sample_length_must_be_an_integer():
    m = DiscreteHMM(2, 3, random_state=0).init_random()
    for bad in (np.inf, np.nan, 2.5, "10", None):
        with pytest.raises(TypeError, match="T must be an integer"):
            m.sample(bad)
    for bad in (0, -3):
        with pytest.raises(ValueError, match="T must be an integer >= 1"):
            m.sample(bad)
    syms, states = m.sample(np.int64(7), random_state=1)
    assert syms.shape == states.shape == (7,)


def test_H1_kernels_never_read_outside_the_model():
    m = DiscreteHMM(2, 3, random_state=0).init_random()
    m.emissionprob_ = m.emissionprob_[:, :2]           # hand-edited to a wrong shape
    with pytest.raises(ValueError, match="emissionprob_ has shape"):
        m.log_likelihood([np.array([0, 2, 1])])
    m = DiscreteHMM(2, 3, random_state=0).init_random().set_params(n_states=3)
    with pytest.raises(ValueError, match="n_states=3"):
        m.fit([np.array([0, 1, 2])], init=False)
    # the compiled kernel checks its own bounds too
    from hcs_lib.validation._kernels import loglik_all
    pi, A, B = np.full(2, 0.5), np.full((2, 2), 0.5), np.full((2, 3), 1 / 3)

    def ro(*v):          # read-only, as check_sequences hands them over: the signature the library compiles
        a = np.array(v, dtype=np.int64)
        a.setflags(write=False)
        return a
    with pytest.raises(ValueError, match="outside"):
        loglik_all(pi, A, B, ro(0, 3), ro(2))
    with pytest.raises(ValueError, match="add up"):
        loglik_all(pi, A, B, ro(0, 1), ro(5))
    with pytest.raises(TypeError, match="rho must be a real number"):
        DiscreteHMM(2, 3, random_state=0).init_random().floor("0.1")


def test_V1_lbg_with_fewer_vectors_than_codes():
    V = np.random.default_rng(5).normal(size=(5, 5))
    with pytest.raises(ValueError, match="n_codes=32 needs at least as many data vectors, got 5"):
        vq.LBGQuantizer(32).fit(V)
    q = vq.LBGQuantizer(4).fit(V[:4])                   # as many vectors as codewords: fine
    assert q.codebook_.shape == (4, 5) and np.all(np.isfinite(q.codebook_))
    with pytest.raises(ValueError, match="split_offset"):
        vq.LBGQuantizer(2, split_offset=2.0).fit(V)


def test_V2_distortion_checks_dimensions():
    with pytest.raises(ValueError, match="codebook must have 3 features"):
        vq.distortion(np.ones((5, 3)), np.zeros((2, 2)))
    with pytest.raises(ValueError, match="codebook must be a non-empty"):
        vq.distortion(np.ones((5, 2)), np.zeros((0, 2)))
    q = vq.LBGQuantizer(2).fit(np.arange(8.0).reshape(4, 2))
    with pytest.raises(ValueError, match="2 features"):
        q.predict(np.ones((3, 3)))
    with pytest.raises(ValueError, match="same number of columns"):
        _vq_kernels.assign(np.ones((5, 3)), np.zeros((2, 2)))     # the kernel itself
    with pytest.raises(ValueError, match="empty"):
        _vq_kernels.assign(np.ones((5, 2)), np.zeros((0, 2)))
    assert vq.distortion(np.ones((5, 2)), np.zeros((1, 2))) == 10.0


def test_V3_nearest_codeword_when_squared_distances_overflow():
    q = vq.LBGQuantizer(2).fit(np.array([[-1e160], [1e160]]))
    np.testing.assert_array_equal(q.codebook_.ravel(), [-1e160, 1e160])
    # both squared distances overflow a float: the nearest codeword must still win
    np.testing.assert_array_equal(q.predict(np.array([[5e159], [-5e159], [1e160]])), [1, 0, 1])
    assert all(np.isfinite(d) or d == np.inf for _, d in q.history_)
    # ... and when they underflow
    tiny = np.array([[0.0], [1e-200], [3e-200], [4e-200]])
    q = vq.LBGQuantizer(2).fit(tiny)
    assert np.all(np.isfinite(q.codebook_))
    np.testing.assert_array_equal(q.predict(np.array([[0.1e-200], [3.6e-200]])), q.predict(tiny[[0, 3]]))
    assert q.predict(np.array([[0.1e-200]]))[0] != q.predict(np.array([[3.6e-200]]))[0]
    # data near the largest float: the codebook stays finite
    big = np.array([[-1.7e308, 1.7e308], [1.7e308, -1.7e308], [1.7e308, 1.7e308], [1.6e308, 1.7e308]])
    q = vq.LBGQuantizer(4).fit(big)
    assert np.all(np.isfinite(q.codebook_))


def test_SP1_n_frames_checks_its_integers():
    with pytest.raises(ValueError, match="k2 must be an integer >= 1"):
        spectral.n_frames(100, 16, 0)
    with pytest.raises(TypeError, match="k1"):
        spectral.n_frames(100, 16.5, 8)
    with pytest.raises(ValueError, match="t must be"):
        spectral.n_frames(-1, 16, 8)
    assert spectral.n_frames(1000, 16, 8) == 124
    assert spectral.n_frames(10, 16, 8) == 0                 # shorter than one frame: no frames
    assert spectral.n_frames(np.int64(16), np.int32(16), 8) == 1


def test_SP2_hamming_needs_an_integer_of_at_least_two():
    with pytest.raises(ValueError, match="k must be an integer >= 2"):
        spectral.hamming(1)
    with pytest.raises(TypeError, match="k must be an integer"):
        spectral.hamming(2.5)
    with pytest.raises(ValueError, match="k must be an integer >= 2"):
        spectral.hamming(-1)
    p = np.arange(16)
    np.testing.assert_array_equal(spectral.hamming(16), 0.54 - 0.46 * np.cos(2 * np.pi * p / 15))
    np.testing.assert_allclose(spectral.hamming(np.int64(2)), [0.08, 0.08], rtol=1e-15)


def test_SP3_frames_with_float_sizes():
    with pytest.raises(TypeError, match="k1 must be an integer"):
        spectral.frames(np.ones(10), 2.0, 1.0)
    with pytest.raises(ValueError, match="kappa_1 >= kappa_2"):
        spectral.frames(np.ones(10), 2, 3)
    with pytest.raises(ValueError, match="frame length"):
        spectral.fourier_psd(np.ones((1, 12)))
    with pytest.raises(ValueError, match="power of two"):
        spectral.walsh_matrix(2.0)
    np.testing.assert_array_equal(spectral.frames(np.arange(6.0), 4, 2), [[0, 1, 2, 3], [2, 3, 4, 5]])


def test_SI1_sigma_never_exceeds_one():
    O1, O2 = si1_data()
    r = similarity(O1, O2, n_states=2, rho=1e-4, random_state=675, max_iter=20)
    assert 0 <= r.sigma <= 1 and r.distance >= 0
    assert r.log_P[0, 0] >= r.log_P[0, 1] and r.log_P[1, 1] >= r.log_P[1, 0]
    # the cause: one random start ends where lambda_2 fits O1 better than lambda_1 (the thesis's procedure)
    single = similarity(O1, O2, n_states=2, rho=1e-4, random_state=675, max_iter=20, cross_init=False)
    assert single.sigma > 1 and single.P[0, 1] > single.P[0, 0]
    # the repair kept lambda_2 and continued Baum-Welch on O1 from it
    np.testing.assert_array_equal(r.models[1].emissionprob_, single.models[1].emissionprob_)
    assert r.models[0].init_from_ == 1 and r.models[0].trained_on_ == 0
    # models that break the premise are refused, not turned into sigma > 1
    with pytest.raises(ValueError, match="lambda_2 fits O1 better"):
        similarity(O1, O2, models=single.models)
    # the batch form gives every set its best model as well
    models = fit_hmms([O1, O2], n_states=2, rho=1e-4, random_state=675, max_iter=20, n_jobs=1)
    LL = cross_log_probabilities([O1, O2], models)
    assert np.all(LL.diagonal()[:, None] >= LL)
    assert np.all(sigma_table(LL) <= 1)


def test_SI1_cross_initialise_changes_nothing_where_each_model_fits_best():
    gen = [DiscreteHMM(2, 4, random_state=s).init_random() for s in (0, 1, 2)]
    sets = [[g.sample(1500, random_state=k)[0]] for k, g in enumerate(gen)]
    models = [fit_hmm(S, 2, 4, random_state=k) for k, S in enumerate(sets)]
    LL = cross_log_probabilities(sets, models)
    assert np.all(LL.diagonal()[:, None] >= LL)
    out = cross_initialise(sets, models, n_jobs=1)
    assert all(a is b for a, b in zip(out, models))


def test_SI1_cross_initialise_without_flooring():
    sets = [[np.array([0, 1, 0, 1, 1, 0])], [np.array([2, 2, 1, 2, 1, 2])], [np.array([0, 1, 1, 0, 1, 0, 0])]]
    models = fit_hmms(sets, n_states=2, n_symbols=3, rho=None, random_state=0, n_jobs=1)
    LL = cross_log_probabilities(sets, models, zero_ok=True)
    assert np.all(np.isfinite(LL.diagonal())) and np.all(LL.diagonal()[:, None] >= LL)
    assert LL[0, 1] == -np.inf
    with pytest.raises(ValueError, match="floor"):
        cross_log_probabilities(sets, models)


def test_SI2_sigma_in_logs():
    assert sigma_from_p([[1e-300, 1e-300], [1e-300, 1e-300]]) == 1.0
    P = np.array([[1e-300, 1e-310], [1e-305, 1e-299]])
    expect = np.exp(0.5 * (np.log(P[1, 0]) + np.log(P[0, 1]) - np.log(P[0, 0]) - np.log(P[1, 1])))
    assert sigma_from_p(P) == pytest.approx(expect, rel=1e-12) and 0 < sigma_from_p(P) < 1
    assert sigma_from_log_p(np.log(P)) == pytest.approx(expect, rel=1e-12)
    assert sigma_from_p([[0.5, 0.25], [0.2, 0.4]]) == np.sqrt(0.2 * 0.25 / (0.5 * 0.4))   # direct, as before
    with pytest.raises(ValueError, match="-inf"):
        sigma_from_log_p([[0.0, -np.inf], [-1.0, 0.0]])
    with pytest.raises(ValueError, match="finite"):
        spectral_similarity([np.nan], [1.0])
    with pytest.raises(ValueError, match="length must be an integer >= 1"):
        spectral_similarity([1.0], [0.0], length=0)
    with pytest.raises(ValueError, match="non-empty"):
        spectral_similarity([], [])
    assert spectral_similarity([1e300, -1e300], [-1e300, 1e300]) == 0.0
    assert spectral_similarity([1e-200], [2e-200]) == 1.0
    assert spectral_similarity([1.0, 2.0], [1.0, 2.0]) == 1.0


def test_SI3_similarity_without_seed_is_a_function_of_the_data():
    rng = np.random.default_rng(1)
    O1 = [rng.integers(0, 4, size=60), rng.integers(0, 4, size=30)]
    O2 = [rng.integers(0, 3, size=70)]
    a = similarity(O1, O2, n_states=3, max_iter=30)
    b = similarity([o.copy() for o in O1], list(O2), n_states=3, max_iter=30)
    assert a.sigma == b.sigma
    np.testing.assert_array_equal(a.P, b.P)
    assert data_seed(O1) == data_seed([o.astype(np.int32) for o in O1]) != data_seed(O2)
    assert data_seed(O2[0]) == data_seed(O2)
    # fit_hmm and fit_hmms without a seed: the same model for the same data, wherever it stands
    m1 = fit_hmm(O1, 3, 4, max_iter=30)
    m2 = fit_hmms([O2, O1], 3, 4, max_iter=30, n_jobs=1, cross_init=False)[1]
    np.testing.assert_array_equal(m1.emissionprob_, m2.emissionprob_)


def test_SI4_similarity_is_exactly_symmetric():
    O1, O2 = si1_data()
    for kw in ({"n_states": 2, "max_iter": 20}, {"n_states": 3, "rho": 1e-3}):
        r12 = similarity(O1, O2, **kw)
        r21 = similarity(O2, O1, **kw)
        assert r12.sigma == r21.sigma and 0 <= r12.sigma <= 1
        np.testing.assert_array_equal(r12.P, r21.P[::-1, ::-1])
    o = np.random.default_rng(3).integers(0, 5, size=200)
    assert similarity(o, o, n_states=2).sigma == 1.0
    assert similarity(o, o.copy(), n_states=2, random_state=4).sigma == pytest.approx(1.0, abs=1e-15)


# ------------------------------------------------------------------ property tests
@st.composite
def symbol_sets(draw, n_symbols=4, max_seqs=3, max_len=60):
    n = draw(st.integers(1, max_seqs))
    return [np.array(draw(st.lists(st.integers(0, n_symbols - 1), min_size=1, max_size=max_len)), dtype=np.int64)
            for _ in range(n)]


def assert_stochastic(m, atol=1e-12):
    for name in ("startprob_", "transmat_", "emissionprob_"):
        x = getattr(m, name)
        assert np.all(np.isfinite(x)) and np.all(x >= 0), name
        np.testing.assert_allclose(x.sum(axis=-1), 1.0, rtol=0, atol=atol, err_msg=name)


@PROP
@given(sets=symbol_sets(n_symbols=5), n_states=st.integers(1, 4), seed=st.integers(0, 2**31),
       rho=st.sampled_from([1e-4, 1e-2, 0.3]), max_iter=st.integers(1, 25))
def test_property_hmm_probabilities_after_fit_and_floor(sets, n_states, seed, rho, max_iter):
    m = DiscreteHMM(n_states, 5, random_state=seed, max_iter=max_iter).fit(sets)
    assert_stochastic(m)
    assert np.all(np.diff(m.history_) >= -1e-9 * np.abs(np.asarray(m.history_[1:])) - 1e-12)
    m.floor(rho)
    assert_stochastic(m)
    for name in ("startprob_", "transmat_", "emissionprob_"):
        assert np.all(getattr(m, name) >= rho / (1 + rho * getattr(m, name).shape[-1]) * (1 - 1e-12))
    assert np.all(np.isfinite(m.log_likelihood(sets)))
    syms, states = m.sample(17, random_state=seed)
    assert syms.min() >= 0 and syms.max() < 5 and states.min() >= 0 and states.max() < n_states


@PROP
@given(O1=symbol_sets(), O2=symbol_sets(), n_states=st.integers(1, 3), rho=st.sampled_from([1e-4, 1e-2]),
       max_iter=st.integers(1, 20))
def test_property_sigma_in_unit_interval_symmetric_and_repeatable(O1, O2, n_states, rho, max_iter):
    kw = dict(n_states=n_states, n_symbols=4, rho=rho, max_iter=max_iter)
    r = similarity(O1, O2, **kw)
    assert 0.0 <= r.sigma <= 1.0 and r.distance >= 0.0
    assert similarity(O2, O1, **kw).sigma == r.sigma                     # exactly symmetric
    assert similarity(O1, O2, **kw).sigma == r.sigma                     # the same on every call
    assert r.log_P[0, 0] >= r.log_P[0, 1] and r.log_P[1, 1] >= r.log_P[1, 0]
    for m in r.models:
        assert_stochastic(m)


@PROP
@given(O1=symbol_sets(), O2=symbol_sets(), seed=st.integers(0, 2**31), n_states=st.integers(1, 3))
def test_property_sigma_with_a_seed_stays_in_unit_interval(O1, O2, seed, n_states):
    r = similarity(O1, O2, n_states=n_states, n_symbols=4, random_state=seed, max_iter=15)
    assert 0.0 <= r.sigma <= 1.0
    swapped = similarity(O2, O1, models=r.models[::-1])
    assert swapped.sigma == r.sigma


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(sets=st.lists(symbol_sets(max_seqs=2, max_len=40), min_size=2, max_size=4), seed=st.integers(0, 2**31))
def test_property_fit_hmms_own_model_fits_best(sets, seed):
    models = fit_hmms(sets, n_states=2, n_symbols=4, random_state=seed, max_iter=15, n_jobs=1)
    LL = cross_log_probabilities(sets, models)
    assert np.all(LL.diagonal()[:, None] >= LL)
    S = sigma_table(LL)
    assert np.all((S >= 0) & (S <= 1)) and np.array_equal(S, S.T)


@PROP
@given(logP=st.lists(st.floats(-800, 0), min_size=9, max_size=9))
def test_property_sigma_table_symmetric(logP):
    L = np.array(logP).reshape(3, 3)
    S = sigma_table(L)
    assert np.array_equal(S, S.T) and np.all(S >= 0) and np.all(S.diagonal() == 1)
    dominant = np.all(L.diagonal()[:, None] >= L)
    assert not dominant or np.all(S <= 1)
    sub = L[:2, :2]
    assert sigma_from_log_p(sub) == sigma_from_log_p(sub[::-1, ::-1])


def exact_sq(a, b):
    return sum((Fraction(float(x)) - Fraction(float(y))) ** 2 for x, y in zip(a, b))


@st.composite
def vq_data(draw):
    n = draw(st.integers(1, 24))
    K = draw(st.integers(1, 3))
    exp = draw(st.sampled_from([-300, -200, -100, 0, 0, 0, 100, 155, 200, 300, 307]))
    x = draw(st.lists(st.floats(-1, 1, allow_nan=False), min_size=n * K, max_size=n * K))
    V = np.array(x).reshape(n, K) * 10.0 ** exp
    L = 2 ** draw(st.integers(0, int(np.log2(n))))
    return V, L


@PROP
@given(data=vq_data(), probe=st.lists(st.floats(-1.5, 1.5), min_size=3, max_size=3))
def test_property_vq_nearest_codeword_is_truly_nearest(data, probe):
    V, L = data
    q = vq.LBGQuantizer(L).fit(V)
    Q = q.codebook_
    assert Q.shape == (L, V.shape[1]) and np.all(np.isfinite(Q))
    scale = float(np.max(np.abs(V))) or 1.0
    W = np.concatenate([V, np.array(probe[: V.shape[1]])[None, :] * scale])
    idx = q.predict(W)
    assert idx.shape == (W.shape[0],) and idx.min() >= 0 and idx.max() < L
    for w, k in zip(W, idx):
        d = [exact_sq(w, c) for c in Q]
        best = min(d)
        # the chosen codeword is nearest up to the rounding of a float distance
        assert d[k] <= best + abs(best) * Fraction(1, 10**9) + Fraction(scale) ** 2 * Fraction(1, 10**28)
    D = vq.distortion(V, Q)
    assert D >= 0 and (np.isfinite(D) or scale > 1e150)


@PROP
@given(n=st.integers(1, 4), m=st.integers(1, 6), exp=st.sampled_from([-200, -10, 0, 10, 100]), data=st.data())
def test_property_spectral_outputs_finite_and_shaped(n, m, exp, data):
    k = 2 ** m
    Y = np.array(data.draw(st.lists(st.floats(-1, 1), min_size=n * k, max_size=n * k))).reshape(n, k) * 10.0 ** exp
    for f in (spectral.fourier_psd, spectral.walsh_psd):
        out = f(Y)
        assert out.shape == (n, k // 2 + 1) and np.all(np.isfinite(out)) and np.all(out >= 0)
    assert spectral.walsh_transform(Y).shape == (n, k)
    assert spectral.fourier_psd(Y, window=False).shape == (n, k // 2 + 1)
    t = data.draw(st.integers(k, 4 * k + 3))
    k2 = data.draw(st.integers(1, k))
    U = np.array(data.draw(st.lists(st.floats(-1, 1), min_size=2 * t, max_size=2 * t))).reshape(t, 2)
    tr = data.draw(st.lists(st.sampled_from(spectral.TRANSFORMS), min_size=2, max_size=2))
    F = spectral.feature_matrix(U, tr, k, k2)
    width = sum(k if c == "G" else k // 2 + 1 for c in tr)
    assert F.shape == (spectral.n_frames(t, k, k2), width) and np.all(np.isfinite(F))
    assert spectral.frames(U[:, 0], k, k2).shape == (spectral.n_frames(t, k, k2), k)
    s = spectral.scale_vector([U + 2.0])
    assert np.all(np.abs(spectral.normalize(U + 2.0, s)) <= 1)


@PROP
@given(Y=st.lists(st.floats(-1.7e308, 1.7e308), min_size=8, max_size=8))
def test_property_spectral_huge_inputs_finite_or_clear_error(Y):
    for f in (spectral.fourier_psd, spectral.walsh_psd):
        try:
            out = f(np.array(Y))
        except ValueError as e:
            assert "overflows" in str(e)
        else:
            assert np.all(np.isfinite(out))


# invalid for every parameter below (counts, sizes, probabilities in (0, 1), positive lengths)
BAD = st.one_of(st.none(), st.text(max_size=3), st.sampled_from([np.nan, np.inf, -np.inf, 2.5, -1.0, 1e300]),
                st.integers(-5, 0), st.booleans(), st.just([1, 2]), st.just(np.float64(2.0)))


@PROP
@given(bad=BAD)
def test_property_one_clear_error_for_bad_arguments(bad):
    seq = [np.array([0, 1, 2, 1, 0])]
    calls = [
        lambda: spectral.hamming(bad),
        lambda: spectral.n_frames(100, bad, 8),
        lambda: spectral.n_frames(100, 16, bad),
        lambda: spectral.frames(np.ones(40), bad, 4),
        lambda: spectral.walsh_matrix(bad),
        lambda: vq.LBGQuantizer(bad).fit(np.ones((8, 2))),
        lambda: vq.LBGQuantizer(2, split_offset=bad).fit(np.arange(16.0).reshape(8, 2)),
        lambda: vq.LBGQuantizer(2, max_iter=bad).fit(np.arange(16.0).reshape(8, 2)),
        lambda: DiscreteHMM(bad, 3, random_state=0).fit(seq),
        lambda: DiscreteHMM(2, 3, random_state=0, max_iter=bad).fit(seq),
        lambda: DiscreteHMM(2, 3, random_state=0).init_random().sample(bad),
        lambda: DiscreteHMM(2, 3, random_state=0).init_random().floor(bad),
        lambda: similarity(seq, seq, n_states=bad),
        lambda: similarity(seq, seq, n_states=2, rho=bad if bad is not None else -1.0),
        lambda: similarity(seq, seq, n_states=2, n_symbols=bad if bad is not None else 2.0),
        lambda: spectral_similarity([1.0, 2.0], [0.0, 1.0], length=bad),
        lambda: sigma_from_p(bad),
    ]
    for call in calls:
        with pytest.raises(CLEAR):
            call()
