"""The hybrid controller of Chapter 5 (hcs_lib.learning.hybrid)."""
import copy

import numpy as np
import pytest
from sklearn.base import clone

from hcs_lib.base import NotFittedError
from hcs_lib.learning import _kernels
from hcs_lib.learning import hybrid as H
from hcs_lib.learning.hybrid import HybridModel
from hcs_lib.plant import control, roads, sim, subjects
from hcs_lib.plant.input_space import InputSpace
from hcs_lib.plant.runs import MPH_TO_MPS

SPACE = InputSpace.short(2, 2, 6)


@pytest.fixture(scope="module")
def data():
    road = roads.make_road(1, 5000.0)
    run = subjects.drive_subject("Moe", road, seed=3)
    return road, run


@pytest.fixture(scope="module")
def model(data):
    road, run = data
    return HybridModel(SPACE, n_codes=64, eps_s=0.0, random_state=5).fit([run], [road])


def _steps(model, data):
    road, run = data
    X, Y = model.steering_.training_data([run], [road])
    labels = SPACE.labels()
    return X, X[:, labels.index("phi(k)")], Y[:, 1]


def test_priors_are_the_action_frequencies_of_the_data(model, data):
    X, phi0, phi1 = _steps(model, data)
    p = subjects.SUBJECTS["Moe"]
    acts = sim.label_actions(np.ravel(np.column_stack([phi0, phi1])), p.dphi_g, p.dphi_b)[::2]   # independent labeller
    gas = phi0 >= 0
    want = np.zeros(8)
    for a in range(1, 9):
        pool = gas if a <= 4 else ~gas
        want[a - 1] = np.sum(acts[pool] == a) / pool.sum()
    np.testing.assert_allclose(model.priors_, want, rtol=0, atol=1e-12)
    np.testing.assert_allclose(model.priors_data_, want, atol=1e-12)
    assert abs(model.priors_[:4].sum() - 1) < 1e-12 and abs(model.priors_[4:].sum() - 1) < 1e-12
    # the increments were read off the run: they are the subject's own
    assert model.dphi_g_ == pytest.approx(p.dphi_g) and model.dphi_b_ == pytest.approx(p.dphi_b)
    assert model.counts_.sum() == len(X)


def test_emission_rows_sum_to_one_and_are_floored(model):
    assert model.emission_.shape == (8, 64)
    np.testing.assert_allclose(model.emission_.sum(axis=1), 1.0)
    assert model.emission_.min() > 0


def test_posterior_rows_sum_to_one_and_vanish_on_inadmissible_actions(model, data):
    X, phi0, _ = _steps(model, data)
    P = model.posterior(X[:500], phi0[:500])
    assert P.shape == (500, 8)
    np.testing.assert_allclose(P.sum(axis=1), 1.0)
    gas = phi0[:500] >= 0
    assert np.all(P[gas, 4:] == 0) and np.all(P[~gas, :4] == 0)
    # eq 5-19 by hand for one vector: b_i(l) P(A_i), normalised over the active pedal
    l = model.codes(X[:1])[0]
    part = slice(0, 4) if gas[0] else slice(4, 8)
    joint = model.emission_[part, l] * model.priors_[part]
    np.testing.assert_allclose(P[0, part], joint / joint.sum())


def test_action_statistics_recover_a_code_to_action_mapping():
    # a synthetic driver whose pedal action is a function of the code alone
    rng = np.random.default_rng(0)
    mapping = rng.integers(1, 9, size=32)
    codes = rng.integers(0, 32, size=20000)
    actions = mapping[codes]
    counts, priors, emis = H.action_statistics(codes, actions, 32, rho=1e-4)
    post = H.posterior_table(emis, priors)
    for l in range(32):
        a = mapping[l]
        part = slice(0, 4) if a <= 4 else slice(4, 8)
        assert np.argmax(post[l, part]) + part.start == a - 1
        assert post[l, a - 1] > 0.99
    with pytest.raises(ValueError, match="1..8"):
        H.action_statistics(codes, np.zeros_like(codes), 32)
    with pytest.raises(ValueError, match="codes"):
        H.action_statistics(codes, actions, 16)


def test_a_seeded_drive_repeats_exactly_and_another_seed_differs(model):
    road = roads.make_road(4, 1500.0)
    a = control.drive(model, road, 2000, v0=20.0)[0]
    b = control.drive(model, road, 2000, v0=20.0)[0]
    np.testing.assert_array_equal(a["phi"], b["phi"])
    np.testing.assert_array_equal(a["x"], b["x"])
    model.set_params(random_state=6)            # the same fitted model, another stream of draws
    try:
        c = control.drive(model, road, 2000, v0=20.0)[0]
    finally:
        model.set_params(random_state=5)
    n = min(len(a["phi"]), len(c["phi"]))
    assert not np.array_equal(a["phi"][:n], c["phi"][:n])


def test_drawn_actions_follow_the_posterior(model, data):
    # Monte Carlo: one input vector driven as 20,000 cars at once; action frequencies = eq 5-19
    X, phi0, _ = _steps(model, data)
    i = int(np.flatnonzero(phi0 > 0)[10])
    model.reset([None] * 20000)
    zeta = np.repeat(X[i:i + 1], 20000, axis=0)
    out = model.act(zeta, 0)[:, 1]
    acts = H.pedal_actions(np.full(20000, phi0[i]), out, model.dphi_g_, model.dphi_b_)
    freq = np.bincount(acts, minlength=9)[1:] / 20000
    P = model.posterior(X[i:i + 1], phi0[i:i + 1])[0]
    assert np.all(np.abs(freq - P) < 4 * np.sqrt(P * (1 - P) / 20000) + 1e-9)


def test_save_and_load_give_identical_actions(model, tmp_path):
    path = model.save(tmp_path / "hybrid.npz")
    back = HybridModel.load(path)
    road = roads.make_road(4, 1500.0)
    a = control.drive(model, road, 1500, v0=20.0)[0]
    b = control.drive(back, road, 1500, v0=20.0)[0]
    np.testing.assert_array_equal(a["phi"], b["phi"])
    np.testing.assert_array_equal(a["delta"], b["delta"])
    np.testing.assert_array_equal(back.priors_, model.priors_)


@pytest.mark.parametrize("eps", [0.002, 0.01])
def test_the_prior_modification_preserves_probability(data, eps):
    road, run = data
    m = HybridModel(SPACE, n_codes=64, eps_s=eps, random_state=0).fit([run], [road])
    d, p = m.priors_ - m.priors_data_, m.priors_
    up, down = (2, 1) if m.modification_ == "5-25" else (3, 0)
    assert m.modification_ == ("5-26" if m.priors_data_[2] == 0 else "5-25")
    np.testing.assert_allclose(d[up], eps, atol=1e-15)
    np.testing.assert_allclose(d[down], -eps, atol=1e-15)
    assert np.count_nonzero(d) == 2
    np.testing.assert_allclose([p[:4].sum(), p[4:].sum()], 1.0)
    assert np.all(p >= 0)
    with pytest.raises(ValueError, match="exceeds"):
        HybridModel(SPACE, n_codes=64, eps_s=0.99).fit([run], [road])


def test_rule_5_27_releases_the_brake_below_v_min(data):
    road, run = data
    m = HybridModel(SPACE, n_codes=64, eps_s=0.0, v_min_mph=200.0, random_state=0).fit([run], [road])
    assert m.v_min_ == pytest.approx(200.0 * MPH_TO_MPS)
    X, phi0, _ = _steps(m, data)
    brake, gas = np.flatnonzero(phi0 < 0)[:50], np.flatnonzero(phi0 > 0)[:200]
    m.reset([None] * len(brake))
    out = m.act(X[brake], 0)[:, 1]
    np.testing.assert_allclose(out, m.dphi_g_)                # A8 every time: the gas at dphi_g
    assert m.vmin_count_.tolist() == [1] * len(brake)
    m.reset([None] * len(gas))
    out = m.act(X[gas], 0)[:, 1]
    assert np.all(out >= 0)                                   # our rule for the gas: no switch to the brake
    assert m.vmin_count_.sum() == 0
    assert clone(m).get_params()["v_min_mph"] == 200.0


def test_eps_is_chosen_on_the_validation_road(data):
    road, run = data
    val = roads.make_road(4, 1500.0)
    m = HybridModel(SPACE, n_codes=64, random_state=0, n_check=2).fit([run], [road], validation_road=val)
    assert m.eps_s_ in H.EPS_GRID
    tried = m.eps_trials_["eps"]
    assert tried[-1] == m.eps_s_ or not m.stable_on_validation_
    assert np.all(m.eps_trials_["n_finished"][:-1] < 2)      # every smaller value failed
    with pytest.raises(ValueError, match="validation_road"):
        HybridModel(SPACE, n_codes=64).fit([run], [road])


def test_bad_parameters_and_unfitted_use_are_refused(data):
    road, run = data
    for kw, err in (({"n_codes": 100}, ValueError), ({"eps_s": -0.1}, ValueError), ({"rho": 0}, ValueError),
                    ({"eps_grid": (0.01, 0.0)}, ValueError), ({"steering": "Ck"}, TypeError),
                    ({"space": InputSpace(n_rx=4, n_ry=4)}, ValueError)):
        args = dict(space=SPACE, eps_s=0.0, n_codes=64) | kw
        with pytest.raises(err):
            HybridModel(**args).fit([run], [road])
    with pytest.raises(NotFittedError):
        HybridModel(SPACE).posterior(np.zeros((1, SPACE.n_in)), [0.0])
    with pytest.raises(ValueError, match="no pedal action"):
        H.pedal_actions([0.0], [123.0], 100.0, 200.0)


# ---- the modern baseline: behaviour cloning of the actions (pedal="mlp")

def test_mlp_classifier_learns_a_mapping_and_respects_the_allowed_classes():
    from hcs_lib.learning.mlp import MLPClassifier
    rng = np.random.default_rng(1)
    X = rng.uniform(-1, 1, size=(3000, 2))
    y = (X[:, 0] > 0).astype(int) + 2 * (X[:, 1] > 0)          # four quadrants, four classes
    allowed = np.ones((3000, 4), bool)
    c = MLPClassifier(hidden=(16,), lr=1e-2, max_epochs=40, patience=5, random_state=0).fit(
        X[:2000], y[:2000], X[2000:], y[2000:], n_classes=4)
    P = c.predict_proba(X[2000:])
    assert np.mean(P.argmax(1) == y[2000:]) > 0.95
    np.testing.assert_allclose(P.sum(1), 1.0)
    allowed[:, 3] = False
    P = c.predict_proba(X[2000:], allowed[2000:])
    assert np.all(P[:, 3] == 0) and np.allclose(P.sum(1), 1.0)
    assert clone(c).get_params() == c.get_params()
    with pytest.raises(ValueError, match="allowed"):
        c.fit(X, y, allowed=allowed, n_classes=4)              # label 3 not allowed


@pytest.fixture(scope="module")
def cloned(data):
    from hcs_lib.learning.mlp import MLPClassifier
    road, run = data
    clf = MLPClassifier(hidden=(16, 16), max_epochs=5, patience=2, random_state=0)   # two layers as Chapter 5's
    return HybridModel(SPACE, eps_s=0.0, pedal="mlp", classifier=clf, random_state=2).fit([run], [road])


def test_cloned_pedal_is_a_controller_like_the_hybrid(cloned, data, tmp_path):
    X, phi0, _ = _steps(cloned, data)
    P = cloned.posterior(X[:300], phi0[:300])
    np.testing.assert_allclose(P.sum(1), 1.0)
    gas = phi0[:300] >= 0
    assert np.all(P[gas, 4:] == 0) and np.all(P[~gas, :4] == 0)
    road = roads.make_road(4, 1200.0)
    a = control.drive(cloned, road, 1200, v0=20.0)[0]
    b = control.drive(HybridModel.load(cloned.save(tmp_path / "bc.npz")), road, 1200, v0=20.0)[0]
    np.testing.assert_array_equal(a["phi"], b["phi"])
    assert not hasattr(cloned, "codebook_")


def test_a_modified_prior_reweights_the_cloned_posterior(cloned, data):
    X, phi0, _ = _steps(cloned, data)
    gas = np.flatnonzero(phi0 > 0)[:200]
    before = cloned.posterior(X[gas], phi0[gas])
    try:
        cloned.set_eps(0.01)
        after = cloned.posterior(X[gas], phi0[gas])
        up = 2 if cloned.modification_ == "5-25" else 3
        assert np.all(after[:, up] > before[:, up])
        np.testing.assert_allclose(after.sum(1), 1.0)
    finally:
        cloned.set_eps(0.0)
    np.testing.assert_allclose(cloned.posterior(X[gas], phi0[gas]), before)


# ---- the alternative architecture of Fig. 5-13 (pedal="switched")

def test_switched_pedal_switches_by_codes_and_otherwise_follows_its_continuous_models(data, tmp_path):
    road, run = data
    m = HybridModel(SPACE, n_codes=64, eps_s=0.0, v_min_mph=200.0, pedal="switched", random_state=0).fit([run],
                                                                                                       [road])
    p = m.priors_data_
    assert np.all(p[[1, 2, 5, 6]] == 0) and p[0] + p[3] == pytest.approx(1) and p[4] + p[7] == pytest.approx(1)
    X, phi0, phi1 = _steps(m, data)
    # the gas model is least squares on the gas steps that did not switch
    keep = (phi0 >= 0) & (phi1 >= 0)
    A = np.column_stack([m.norm_.transform(X[keep]), np.ones(keep.sum())])
    np.testing.assert_allclose(m.pedal_models_[0], np.linalg.lstsq(A, phi1[keep], rcond=None)[0])
    gas, brake = np.flatnonzero(phi0 > 0)[:100], np.flatnonzero(phi0 < 0)[:50]
    m.reset([None] * len(gas))
    out = m.act(X[gas], 0)[:, 1]      # below v_min the gas may not switch: the continuous model sets phi
    Zg = np.column_stack([m.norm_.transform(X[gas]), np.ones(len(gas))])
    np.testing.assert_allclose(out, np.clip(Zg @ m.pedal_models_[0], 0, 4000))
    m.reset([None] * len(brake))
    np.testing.assert_allclose(m.act(X[brake], 0)[:, 1], m.dphi_g_)     # rule 5-27: the brake is released
    back = HybridModel.load(m.save(tmp_path / "switched.npz"))
    m.reset([None] * len(gas))
    back.reset([None] * len(gas))
    np.testing.assert_array_equal(back.act(X[gas], 0), m.act(X[gas], 0))


def _numpy_probs(model, zeta):
    """The pedal's probabilities in plain NumPy (matrix products, masks): the reference of the compiled pedal."""
    Z = model.norm_.transform(zeta)
    phi = zeta[:, model._i_phi]
    allowed = H._active_pedal(phi)
    if model.pedal == "mlp":
        P = model.classifier_.predict_proba(Z, allowed) * model._ratio[None, :]
    else:
        d2 = ((Z[:, None, :] - model.codebook_[None]) ** 2).sum(-1)
        P = model.posterior_table_[np.argmin(d2, axis=1)]
    P = np.where(allowed, P, 0.0)
    tot = P.sum(axis=1)
    none = tot <= 0
    P[none, np.where(phi[none] >= 0, 0, 4)] = 1.0
    return P / np.where(none, 1.0, tot)[:, None]


def _numpy_step(model, zeta, u):
    """The controller's step without the compiled kernels: the steering model's predict, the NumPy pedal."""
    delta = model.steering_.predict(zeta)[:, 0]
    phi_k = zeta[:, model._i_phi].copy()
    fired = np.zeros(len(zeta), dtype=np.int64)
    phi = _kernels.act_kernel(_numpy_probs(model, zeta), phi_k, zeta[:, model._i_v].copy(), model.v_min_, u,
                        model.dphi_g_, model.dphi_b_, H._PHI_MIN, H._PHI_MAX, fired)
    if model.pedal == "switched":
        Z1 = np.column_stack([model.norm_.transform(zeta), np.ones(len(zeta))])
        gas = phi_k >= 0
        cont = np.where(gas, np.clip(Z1 @ model.pedal_models_[0], 0.0, H._PHI_MAX),
                        np.clip(Z1 @ model.pedal_models_[1], H._PHI_MIN, -H._BRAKE_MIN))
        phi = np.where((phi >= 0) == gas, cont, phi)
    return delta, phi, fired


@pytest.fixture(scope="module", params=["vq", "mlp", "switched"])
def any_pedal(request, data, model, cloned):
    if request.param == "vq":
        return model
    if request.param == "mlp":
        return cloned
    road, run = data
    return HybridModel(SPACE, n_codes=64, eps_s=0.0, pedal="switched", random_state=0).fit([run], [road])


def test_the_compiled_step_is_the_steering_model_and_the_pedal(any_pedal, data):
    """act (compiled, row by row) against predict, the NumPy posterior and the NumPy switched models."""
    m = any_pedal
    X, _, _ = _steps(m, data)
    X = np.ascontiguousarray(X[::7])
    road, _ = data
    m.reset([road] * len(X))
    assert m._fast is not None
    fired = m.vmin_count_
    out = m.act(X, 0)
    u = np.random.default_rng(m.random_state).random(len(X))
    d_ref, phi_ref, fired_ref = _numpy_step(m, X, u)
    np.testing.assert_allclose(out[:, 0], d_ref, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(m.posterior(X, X[:, m._i_phi]), _numpy_probs(m, X), rtol=1e-12, atol=1e-15)
    if m.pedal == "switched":
        np.testing.assert_allclose(out[:, 1], phi_ref, rtol=1e-12, atol=1e-9)
    else:
        np.testing.assert_array_equal(out[:, 1], phi_ref)
    np.testing.assert_array_equal(fired, fired_ref)


def test_a_cars_controls_do_not_depend_on_the_batch(any_pedal, data):
    """Each row's delta and pedal probabilities are the same alone as among others (BLAS's products
    would round a row differently for different batch sizes), for every pedal."""
    m = any_pedal
    X, _, _ = _steps(m, data)
    rows = np.ascontiguousarray(X[:37])
    road, _ = data
    m.reset([road])
    delta, Z = _kernels.linear_steer(rows, *m._fast)
    phi = np.ascontiguousarray(rows[:, m._i_phi])
    P = m._probs(Z, phi, m._pedal)[0]
    for i in range(len(rows)):
        d1, Z1 = _kernels.linear_steer(rows[i:i + 1], *m._fast)
        assert d1[0] == delta[i]
        np.testing.assert_array_equal(m._probs(Z1, phi[i:i + 1], m._pedal)[0][0], P[i])
    if m.pedal == "switched":
        drawn = np.where(phi >= 0, 1.0, -1.0)             # no switch anywhere: every row takes its model's force
        together = drawn.copy()
        _kernels.switched_force(Z, phi, together, *m.pedal_models_, H._PHI_MIN, H._PHI_MAX, H._BRAKE_MIN)
        for i in range(len(rows)):
            one = drawn[i:i + 1].copy()
            _kernels.switched_force(Z[i:i + 1], phi[i:i + 1], one, *m.pedal_models_, H._PHI_MIN, H._PHI_MAX,
                                    H._BRAKE_MIN)
            assert one[0] == together[i]


def test_rule_5_27_is_counted_for_the_car_that_fired_after_others_stopped(model, data):
    """Cars that stop leave the batch: the rows of zeta are then the cars still driving, and a firing
    of rule 5-27 lands on the counter of the car named by world["cars"], not on the row's number."""
    X, phi0, _ = _steps(model, data)
    road, _ = data
    braking = np.ascontiguousarray(X[np.flatnonzero(phi0 < 0)[:2]])
    braking[:, model._i_v] = 0.0                       # below v_min: the brake is released
    model.reset([road] * 3)
    model.act(braking, 0, {"cars": np.array([0, 2])})   # car 1 has stopped
    np.testing.assert_array_equal(model.vmin_count_, [1, 0, 1])
    model.act(braking[1:], 1, {"cars": np.array([2])})
    np.testing.assert_array_equal(model.vmin_count_, [1, 0, 2])
    with pytest.raises(ValueError, match="names 1 cars for 2 rows"):
        model.act(braking, 2, {"cars": np.array([2])})


def _runs_equal(a, b):
    assert len(a) == len(b)
    for ra, rb in zip(a, b):
        assert ra.finished == rb.finished and len(ra) == len(rb)
        for col in ("t", "v_xi", "v_eta", "omega", "x", "y", "theta", "delta", "phi", "s", "d_xi"):
            np.testing.assert_array_equal(ra[col], rb[col], err_msg=col)


@pytest.mark.parametrize("stop", [None, 1.5])
def test_the_compiled_drive_is_the_step_by_step_drive_bit_for_bit(any_pedal, data, stop):
    """drive() with the controller's compiled loop (compiled_steps) against drive() calling act step by
    step: the same runs, codes and rule-5-27 counts, for every pedal, with cars that leave the road or
    reach its end at different steps (the cars still driving change) and histories that must grow."""
    m = any_pedal
    road, _ = data
    short = roads.make_road(2, 900.0)
    rds = [road, short, road, short, road]
    v0 = np.array([0.0, 12.0, 25.0, 5.0, 30.0])
    n = 5000                                   # beyond the first history block (4096 steps)
    assert m.reset(rds) is None and m.compiled_steps() is not None
    fast = control.drive(m, rds, n, v0=v0, stop_offroad=stop)
    fast_codes, fast_fired = m._codes.copy(), m.vmin_count_.copy()
    m.compiled_steps = lambda: None             # the drive's own loop, act at every step
    try:
        slow = control.drive(m, rds, n, v0=v0, stop_offroad=stop)
    finally:
        del m.compiled_steps
    _runs_equal(fast, slow)
    np.testing.assert_array_equal(m._codes, fast_codes)
    np.testing.assert_array_equal(m.vmin_count_, fast_fired)
    assert len({len(r) for r in fast}) > 1        # the cars stopped at different steps


def test_a_compiled_drive_reports_a_non_finite_control(model, data):
    road, _ = data
    m = copy.deepcopy(model)
    m.steering_.out_norm_.scale_ = np.full_like(m.steering_.out_norm_.scale_, np.inf)   # delta = +-inf or NaN
    m.reset([road])
    assert m.compiled_steps() is not None
    with pytest.raises(ValueError, match="non-finite control at step 0"):
        control.drive(m, road, 100)


def test_set_eps_after_reset_drives_with_the_new_posterior(data):
    """set_eps drops the compiled pedal's arrays; act and compiled_steps rebuild them (no stale
    posterior, no AttributeError): the same controls as a model given that eps_s before reset."""
    road, run = data
    a = HybridModel(SPACE, n_codes=64, eps_s=0.0, random_state=5).fit([run], [road])
    b = clone(a).fit([run], [road]).set_eps(0.02)
    X = np.ascontiguousarray(_steps(a, data)[0][::11])
    for m in (a, b):
        m.reset([road] * len(X))
    a.set_eps(0.02)
    assert "_pedal" not in a.__dict__
    assert a.compiled_steps() is not None and "_pedal" in a.__dict__
    np.testing.assert_array_equal(a.act(X, 0), b.act(X, 0))
    a.set_eps(0.0)
    out = a.act(X, 0)
    assert "_pedal" in a.__dict__ and out.shape == (len(X), 2)


def test_pedal_increments_read_rounding_noise_as_a_held_pedal():
    """A held pedal with rounding-level noise on phi (the robustness check's perturbation) is not a press:
    the increments read off the noisy data are those of the clean data (found by the robustness build)."""
    from hcs_lib.learning.hybrid import pedal_increments
    rng = np.random.default_rng(0)
    steps = rng.choice([0.0, 0.0, 0.0, 300.0, -300.0], size=4000)
    phi = np.clip(np.cumsum(steps), -3000.0, 1500.0)
    clean = pedal_increments(phi[:-1], phi[1:])
    noisy = phi * (1.0 + 1e-12 * rng.standard_normal(phi.size))
    assert clean == (300.0, 300.0)
    np.testing.assert_allclose(pedal_increments(noisy[:-1], noisy[1:]), clean, rtol=1e-9)
