"""Chapter 8's library code (hcs_lib.experiments.ch08): the priors-only controller and the comparison."""
import numpy as np
import pytest

from hcs_lib.experiments import ch08 as C8
from hcs_lib.learning.hybrid import HybridModel
from hcs_lib.plant import roads, subjects
from hcs_lib.plant.input_space import InputSpace


@pytest.fixture(scope="module")
def model():
    road = roads.make_road(1, 5000.0)
    run = subjects.drive_subject("Moe", road, seed=3)
    return HybridModel(InputSpace.short(2, 2, 6), n_codes=64, eps_s=0.0, random_state=5).fit([run], [road]), run, road


def _signals(rng, a, T=4000, offset=0.0):
    """Five AR(1) signals of coefficient ``a`` (a stand-in for v_xi, v_eta, omega, delta, phi)."""
    x = np.zeros((T, 5))
    e = rng.normal(size=(T, 5))
    for t in range(1, T):
        x[t] = a * x[t - 1] + e[t]
    return x + offset


def test_priors_only_draws_each_action_with_its_prior_alone(model):
    m, run, road = model
    p = C8.priors_only(m)
    X, _ = m.steering_.training_data([run], [road])
    i_phi = m.space.labels().index("phi(k)")
    phi = X[:, i_phi]
    P = p.posterior(X, phi)
    gas = phi >= 0
    prior = m.priors_
    expect = np.where(gas[:, None], np.r_[prior[:4] / prior[:4].sum(), np.zeros(4)],
                      np.r_[np.zeros(4), prior[4:] / prior[4:].sum()])
    np.testing.assert_allclose(P, expect, atol=1e-12)
    # the full model's posterior depends on the code, so it is not the priors (the test can fail)
    assert np.abs(m.posterior(X, phi) - expect).max() > 0.05
    # the original is untouched, and everything else is shared: steering, rule 5-27, increments
    assert not np.allclose(m.emission_, p.emission_)
    assert p.v_min_ == m.v_min_ and p.dphi_g_ == m.dphi_g_
    np.testing.assert_array_equal(p.steering_.predict(X[:50]), m.steering_.predict(X[:50]))


def test_priors_only_refuses_what_is_not_a_fitted_thesis_pedal(model):
    m, _, _ = model
    with pytest.raises(TypeError, match="fitted HybridModel"):
        C8.priors_only(HybridModel(m.space))
    with pytest.raises(TypeError, match="fitted HybridModel"):
        C8.priors_only(m.steering_)


def test_compare_scores_identical_data_one_and_a_lost_drive_zero():
    rng = np.random.default_rng(0)
    a, b = _signals(rng, 0.95), _signals(rng, 0.95)
    c = _signals(rng, 0.3, offset=2.0)
    S = C8.compare([a, a.copy(), b, c, None], seed=0, n_jobs=1)
    assert S.shape == (5, 5)
    np.testing.assert_allclose(S, S.T)
    np.testing.assert_allclose(np.diag(S)[:4], 1.0)
    assert S[0, 1] == pytest.approx(1.0)                 # a drive that replays the run exactly
    assert np.all(S[4] == 0) and np.all(S[:, 4] == 0)    # a drive that lost the road scores 0
    # two realisations of one process resemble each other more than either resembles another process
    assert 0 < S[0, 3] < S[0, 2] < 1 and S[2, 3] < S[0, 2]


def test_compare_on_two_columns_and_bad_input():
    rng = np.random.default_rng(1)
    a, b = _signals(rng, 0.9)[:, 3:], _signals(rng, 0.2)[:, 3:]
    S = C8.compare([a, b, a], columns=("delta", "phi"), seed=1, n_jobs=1)
    assert S[0, 2] == pytest.approx(1.0) and S[0, 1] < 1
    with pytest.raises(ValueError, match="columns"):
        C8.compare([a, b], columns=("speed",))
    with pytest.raises(ValueError, match="at least two"):
        C8.compare([a], columns=("delta", "phi"))
    # every drive lost the road: nothing to encode, the run is itself and the lost drives score 0
    np.testing.assert_array_equal(C8.compare([a, None, None], columns=("delta", "phi")), np.diag([1.0, 0.0, 0.0]))
    np.testing.assert_array_equal(C8.compare([None, None], columns=("delta", "phi")), np.zeros((2, 2)))
    with pytest.raises(ValueError, match=r"\(T, 2\)"):
        C8.compare([a, np.ones((100, 3))], columns=("delta", "phi"))


def test_drivers_refuse_bad_arguments_before_computing():
    with pytest.raises(ValueError, match="subject"):
        C8.drives("Curly", "hybrid")
    with pytest.raises(ValueError, match="kind"):
        C8.drives("Moe", "lstm")
    with pytest.raises(ValueError, match="road"):
        C8.drives("Moe", "Ck", road=6)
    with pytest.raises(ValueError, match="training seeds"):
        C8.drives("Moe", "Cq", n=len(C8.ch04.SEEDS) + 1)
    with pytest.raises(ValueError, match="must be a positive integer"):
        C8.model_for("Moe", "Ck", k=0)
    with pytest.raises(ValueError, match="rep"):
        C8.similarity_tables(rep=C8.N_REPS)
    with pytest.raises(ValueError, match="dims"):
        C8.similarity_tables(dims="x")
