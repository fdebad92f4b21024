"""Preprocessing, LBG, the similarity measure and its rivals."""
import numpy as np
import pytest

from hcs_lib.validation import spectral, vq
from hcs_lib.validation.hmm import DiscreteHMM
from hcs_lib.validation.similarity import (
    GaussianBayes,
    sigma_from_p,
    similarity,
    spectral_features,
    spectral_similarity,
)


def bits(x, i):
    return (x >> i) & 1


@pytest.mark.parametrize("k", [2, 4, 8, 16, 64])
def test_walsh_matrix_is_eq_6_50(k):
    m = int(np.log2(k))
    W = np.array([[(-1) ** (bits(q, m - 1) * bits(p, 0) + sum((bits(q, m - i) + bits(q, m - i - 1)) * bits(p, i)
                                                          for i in range(1, m)))
                   for q in range(k)] for p in range(k)])
    np.testing.assert_array_equal(spectral.walsh_matrix(k), W)
    # sequency order: row p changes sign p times
    changes = np.sum(np.diff(W, axis=1) != 0, axis=1)
    np.testing.assert_array_equal(changes, np.arange(k))


def test_walsh_psd_of_square_wave_is_one_line():
    y = np.where((np.arange(32) // 4) % 2 == 0, 1.0, -1.0)
    psd = spectral.walsh_psd(y)[0]
    assert np.count_nonzero(psd > 1e-9) == 1
    assert psd.sum() == pytest.approx(32 * np.sum(y ** 2))     # Parseval for the unnormalised transform
    f = spectral.fourier_psd(y)[0]
    assert np.count_nonzero(f > 1e-3 * f.max()) > 3


def test_fourier_psd_parseval_and_bins():
    rng = np.random.default_rng(0)
    y = rng.normal(size=(5, 16))
    p = spectral.fourier_psd(y, window=False)
    assert p.shape == (5, 9)
    # unwindowed: H_ss = k^2, so the bins sum to mean(y^2)
    np.testing.assert_allclose(p.sum(axis=1), np.mean(y ** 2, axis=1))
    with pytest.raises(ValueError, match="power of two"):
        spectral.fourier_psd(np.zeros((1, 12)))


def test_feature_matrix_shape_eq_6_66():
    rng = np.random.default_rng(1)
    U = rng.uniform(-1, 1, size=(1000, 4))
    V = spectral.feature_matrix(U, ["HF", "HF", "W", "G"], 16, 8)
    assert V.shape == (spectral.n_frames(1000, 16, 8), 3 * 9 + 16)
    assert spectral.n_frames(1000, 16, 8) == 124
    np.testing.assert_allclose(V[3, 27:], U[24:40, 3])      # the unity transform keeps the frame


def test_scale_vector_and_normalisation():
    a = np.array([[1.0, -4.0], [2.0, 1.0]])
    b = np.array([[-3.0, 2.0]])
    s = spectral.scale_vector([a, b])
    np.testing.assert_array_equal(s, [3.0, 4.0])
    assert np.abs(spectral.normalize(a, s)).max() <= 1
    with pytest.raises(ValueError, match="NaN"):
        spectral.scale_vector([np.array([[np.nan, 1.0]])])


def test_lbg_distortion_falls_and_codebook_sizes():
    rng = np.random.default_rng(0)
    V = np.concatenate([rng.normal(c, 0.1, size=(300, 2)) for c in ([0, 0], [1, 1], [0, 1], [1, 0])])
    q = vq.LBGQuantizer(4).fit(V)
    assert q.codebook_.shape == (4, 2)
    # the four cluster centres are found
    found = np.sort(np.round(q.codebook_, 1), axis=0)
    np.testing.assert_allclose(found, [[0, 0], [0, 0], [1, 1], [1, 1]], atol=0.1)
    Ds = [d for L, d in q.history_]
    assert Ds[-1] < Ds[0] / 10
    sizes = [L for L, d in q.history_]
    assert sizes == sorted(sizes)
    sym = q.predict(V)
    assert len(np.unique(sym)) == 4
    with pytest.raises(ValueError, match="power of two"):
        vq.LBGQuantizer(6).fit(np.zeros((8, 2)))


def test_similarity_properties():
    gen1 = DiscreteHMM(2, 4, random_state=0).init_random()
    gen2 = DiscreteHMM(2, 4, random_state=1).init_random()
    o1 = gen1.sample(3000, random_state=0)[0]
    o1b = gen1.sample(3000, random_state=1)[0]
    o2 = gen2.sample(3000, random_state=2)[0]
    same = similarity(o1, o1, n_states=2, random_state=0)
    assert same.sigma == pytest.approx(1.0, abs=1e-12)
    r12 = similarity(o1, o2, n_states=2, random_state=0)
    r21 = similarity(o2, o1, n_states=2, random_state=0)
    assert 0 <= r12.sigma <= 1
    # symmetric by definition (eq 6-20) given the two models ...
    swapped = similarity(o2, o1, models=r12.models[::-1])
    assert swapped.sigma == r12.sigma
    # ... and nearly so when each side's model is retrained from another random start
    assert r12.sigma == pytest.approx(r21.sigma, rel=1e-2)
    # data from the same process is more similar than data from another
    assert similarity(o1, o1b, n_states=2, random_state=0).sigma > r12.sigma
    assert r12.distance == pytest.approx(-np.log(r12.sigma))


def test_single_state_closed_form_eq_6_24():
    rng = np.random.default_rng(3)
    o1 = rng.choice(3, size=5000, p=[0.2, 0.5, 0.3])
    o2 = rng.choice(3, size=4000, p=[0.4, 0.4, 0.2])
    r = similarity(o1, o2, n_states=1, rho=None, random_state=0)
    b1 = np.bincount(o1, minlength=3) / o1.size
    b2 = np.bincount(o2, minlength=3) / o2.size
    closed = np.prod((b1 / b2) ** ((b2 - b1) / 2))
    assert r.sigma == pytest.approx(closed, rel=1e-9)


def test_one_sided_worked_example_eqs_7_25_to_7_33():
    O1 = np.array([0, 0, 0, 1, 1, 1, 1, 1, 1, 1])
    O2 = np.array([0, 1, 1, 1, 1, 1, 1, 1, 1, 1])
    r = similarity(O1, O2, n_states=1, rho=None, random_state=0)
    np.testing.assert_allclose(r.P, [[0.543, 0.466], [0.643, 0.722]], atol=5e-4)
    s1, s2 = r.one_sided
    assert s1 == pytest.approx(1.185, abs=1e-3)
    assert s2 == pytest.approx(0.644, abs=1e-3)


def test_unseen_symbol_without_flooring_names_the_remedy():
    with pytest.raises(ValueError, match="floor"):
        similarity(np.array([0, 1, 0, 1, 2]), np.array([0, 1, 1, 0, 1]), n_states=1, rho=None)
    r = similarity(np.array([0, 1, 0, 1, 2]), np.array([0, 1, 1, 0, 1]), n_states=1)
    assert 0 < r.sigma < 1
    with pytest.raises(ValueError):
        sigma_from_p([[1.0, 0.0], [0.5, 1.0]])


def test_bayes_classifier_separates_gaussians():
    rng = np.random.default_rng(0)
    classes = [rng.normal(m, 1.0, size=(500, 2)) for m in ([0, 0], [3, 0], [0, 3])]
    bayes = GaussianBayes().fit(classes)
    test = rng.normal([3, 0], 1.0, size=(400, 2))
    z = bayes.zeta(test)
    assert z.sum() == pytest.approx(1.0)
    assert np.argmax(z) == 1 and z[1] > 0.8
    assert np.argmax(bayes.fraction(test)) == 1


def test_spectral_similarity():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(500, 2))
    s = np.abs(X).max(axis=0)
    v = spectral_features(X, s, length=1024)
    assert v.shape == (2 * 513,)
    assert spectral_similarity(v, v, 1024) == 1.0
    w = spectral_features(X * 0.5, s, length=1024)
    assert 0 < spectral_similarity(v, w, 1024) < 1


def test_a_data_set_is_checked_once_on_its_way_to_sigma(monkeypatch):
    """Check once at the boundary: encoding.compare validates each encoded set once; fit_hmms,
    cross_initialise, cross_log_probabilities and DiscreteHMM trust the checked Sequences below it."""
    from hcs_lib.experiments import encoding
    from hcs_lib.validation import hmm
    from hcs_lib.validation import similarity as sim

    full = []
    original = hmm.check_sequences

    def counting(sequences, *a, **kw):
        if not isinstance(sequences, hmm.Sequences):
            full.append(kw.get("name", "sequences"))
        return original(sequences, *a, **kw)

    monkeypatch.setattr(hmm, "check_sequences", counting)
    monkeypatch.setattr(sim, "check_sequences", counting)
    monkeypatch.setattr(encoding, "check_sequences", counting)
    rng = np.random.default_rng(0)
    sets = [np.cumsum(rng.normal(size=(600, 2)), axis=0) * (1 + a) for a in range(3)]
    out = encoding.compare(sets, columns=("v_xi", "delta"), n_jobs=1)
    assert out.shape == (3, 3) and np.allclose(np.diag(out), 1)
    assert len(full) == 3, full                      # one full check per data set, none below


def test_checked_sequences_are_trusted_but_cannot_be_altered():
    from hcs_lib.validation.hmm import Sequences, check_sequences

    S = check_sequences([np.array([0, 1, 2]), np.array([3, 1])])
    assert isinstance(S, Sequences) and len(S) == 2 and S.max_symbol == 3
    assert check_sequences(S) is S and list(S.lengths) == [3, 2]
    assert [list(x) for x in S] == [[0, 1, 2], [3, 1]]
    with pytest.raises(ValueError, match="read-only"):
        S[0][0] = 7                                   # a checked set cannot become an unchecked one
    with pytest.raises(ValueError, match=r"outside \[0, 3\): its largest is 3"):
        check_sequences(S, n_symbols=3)
    with pytest.raises(ValueError, match="symbols outside"):
        DiscreteHMM(2, 3, random_state=0).fit(S)


def test_cross_tables_are_the_pairwise_scores_bit_for_bit():
    """cross_probabilities and cross_log_probabilities check each model once; each entry is still the pair's
    normalized_probability, and a set of probability zero still raises (or gives -inf with zero_ok)."""
    from hcs_lib.validation.hmm import ZeroProbabilityError
    from hcs_lib.validation.similarity import (
        cross_log_probabilities,
        cross_probabilities,
        fit_hmms,
        normalized_probability,
    )
    gens = [DiscreteHMM(3, 10, random_state=s).init_random() for s in range(3)]
    sets = [[g.sample(T, random_state=k)[0] for k, T in enumerate((90, 200))] for g in gens]
    models = fit_hmms(sets, n_states=3, n_symbols=10, n_jobs=1)
    P = cross_probabilities(sets, models)
    logP = cross_log_probabilities(sets, models)
    for i, S in enumerate(sets):
        for j, m in enumerate(models):
            assert P[i, j] == normalized_probability(m, S)
            assert logP[i, j] == m.log_likelihood(S).sum() / sum(len(x) for x in S)
    silent = DiscreteHMM(3, 10).set_probabilities(np.full(3, 1 / 3), np.full((3, 3), 1 / 3),
                                                  np.r_[np.zeros(1), np.full(9, 1 / 9)][None].repeat(3, 0))
    sets[1][0][0] = 0                            # symbol 0, which the silent model never emits
    with pytest.raises(ZeroProbabilityError, match="sequence 0 has probability zero"):
        cross_probabilities(sets, [models[0], silent])
    assert np.isneginf(cross_log_probabilities(sets, [models[0], silent], zero_ok=True)[1, 1])
