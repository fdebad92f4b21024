"""Chapter 9's library code: SPSA (hcs_lib.learning.spsa), the sigma monitor (hcs_lib.validation.monitor),
the optimised steering controller and the switched subject (hcs_lib.experiments.ch09)."""
import numpy as np
import pytest

from hcs_lib.experiments import ch09 as C9
from hcs_lib.learning.hcs_model import HCSModel
from hcs_lib.learning.networks import CascadeNetwork
from hcs_lib.learning.spsa import spsa_minimize
from hcs_lib.plant import roads, subjects
from hcs_lib.plant.control import SubjectController, drive
from hcs_lib.plant.input_space import InputSpace
from hcs_lib.validation.monitor import SimilarityMonitor

# ------------------------------------------------------------------ SPSA

_OPT = np.random.default_rng(0).normal(size=8)
_W = np.linspace(1.0, 3.0, 8)


def _quadratic(X):
    return np.sum(_W * (X - _OPT) ** 2, axis=1)


def test_spsa_finds_the_minimum_of_a_quadratic():
    res = spsa_minimize(_quadratic, np.zeros(8), 1500, a=0.1, c=0.05, random_state=[1, 2, 3])
    assert res.theta.shape == (3, 8)
    np.testing.assert_allclose(res.theta, np.tile(_OPT, (3, 1)), atol=0.02)
    assert np.all(res.loss[:, -1] < 1e-3 * res.loss[:, 0])
    # the best evaluated iterate is never worse than any evaluated one
    assert np.all(res.best_loss <= res.loss.min(axis=1) + 1e-15)


def test_spsa_with_noisy_evaluations_still_converges():
    rng = np.random.default_rng(7)
    res = spsa_minimize(lambda X: _quadratic(X) + 0.01 * rng.normal(size=len(X)), np.zeros(8), 3000,
                        a=0.1, c=0.1, random_state=4)
    assert np.abs(res.theta[0] - _OPT).max() < 0.05


def test_spsa_replicates_in_one_batch_equal_separate_runs():
    both = spsa_minimize(_quadratic, np.zeros(8), 50, a=0.1, c=0.05, random_state=[5, 9])
    alone = spsa_minimize(_quadratic, np.zeros(8), 50, a=0.1, c=0.05, random_state=[9])
    np.testing.assert_array_equal(both.theta[1], alone.theta[0])
    assert both.n_points == 2 * alone.n_points


def test_spsa_rejects_bad_input():
    with pytest.raises(TypeError, match="callable"):
        spsa_minimize("f", np.zeros(2), 5, a=0.1, c=0.1)
    with pytest.raises(ValueError, match="one value per row"):
        spsa_minimize(lambda X: X, np.zeros(2), 5, a=0.1, c=0.1)
    with pytest.raises(ValueError, match="non-finite"):
        spsa_minimize(lambda X: np.full(len(X), np.nan), np.zeros(2), 5, a=0.1, c=0.1)
    with pytest.raises(ValueError, match="one seed per replicate"):
        spsa_minimize(_quadratic, np.zeros((2, 8)), 5, a=0.1, c=0.1, random_state=[1, 2, 3])
    with pytest.raises(ValueError, match="a "):
        spsa_minimize(_quadratic, np.zeros(8), 5, a=0.0, c=0.1)


# ------------------------------------------------------------------ the monitor

def _ar(rng, coef, T, scale=1.0):
    x = np.zeros((T, 2))
    e = rng.normal(size=(T, 2))
    for t in range(1, T):
        x[t] = coef * x[t - 1] + e[t]
    return scale * x


def _monitor(**kw):
    return SimilarityMonitor(["W", "W"], 16, 8, 16, 2, window_s=40.0, hop_s=5.0, dt=0.02, **kw)


def test_monitor_raises_an_alarm_after_a_change_and_none_without_one():
    rng = np.random.default_rng(3)
    ref = _ar(rng, 0.9, 6000)
    calib = [_ar(rng, 0.9, 4000) for _ in range(6)]
    mon = _monitor(quantile=0.0, n_consecutive=3, random_state=0).fit(ref, calib)
    same = mon.watch(_ar(rng, 0.9, 4000))
    changed = mon.watch(np.vstack([_ar(rng, 0.9, 2000), _ar(rng, 0.2, 2000, 3.0)]))   # switch at 40 s
    assert np.isnan(same["alarm_time"])
    assert 40.0 < changed["alarm_time"] <= 40.0 + 40.0 + 15.0      # within a window and three hops
    assert changed["sigma"][-1] < mon.threshold_ <= same["sigma"].min()
    assert np.all(changed["times"] == same["times"])


def test_monitor_sigma_of_the_reference_against_itself_is_one():
    rng = np.random.default_rng(4)
    ref = _ar(rng, 0.9, 3000)
    mon = _monitor(threshold=0.5, random_state=0).fit(ref)
    assert mon.sigma(ref) == pytest.approx(1.0, abs=0.05)


def test_monitor_rejects_bad_input():
    rng = np.random.default_rng(5)
    ref = _ar(rng, 0.9, 3000)
    with pytest.raises(ValueError, match="calibration drives"):
        _monitor().fit(ref)
    with pytest.raises(ValueError, match=r"\(T, 2\)"):
        _monitor(threshold=0.5).fit(ref[:, :1])
    with pytest.raises(ValueError, match="fewer than one window"):
        _monitor(threshold=0.5).fit(ref[:1500])
    with pytest.raises(ValueError, match="transforms"):
        SimilarityMonitor("WW").fit(ref, [ref])
    mon = _monitor(threshold=0.5).fit(ref)
    with pytest.raises(ValueError, match="NaN"):
        mon.watch(np.full((2000, 2), np.nan))


# ------------------------------------------------------------------ the optimised controller

@pytest.fixture(scope="module")
def linear_model():
    road = roads.make_road(1, 3000.0)
    run = subjects.drive_subject("Groucho", road, seed=2)
    net = CascadeNetwork(max_hidden=0, random_state=0, trainer="ndekf", n_candidates=1, epochs_per_unit=4)
    return HCSModel(InputSpace.short(2, 2, 6), net, random_state=0).fit([run], [road])


def test_linear_steering_with_the_models_own_row_is_the_model(linear_model):
    road = roads.make_road(4, 2000.0)
    ctrl = C9.LinearSteering(linear_model, C9.LinearSteering.steering_row(linear_model))
    a = drive(linear_model, road, 1500, v0=10.0)[0]
    b = drive(ctrl, road, 1500, v0=10.0)[0]
    # both drive by the same compiled controls: the same run, bit for bit
    for c in ("delta", "phi", "x", "y"):
        np.testing.assert_array_equal(b[c], a[c])


def test_linear_steering_drives_compiled_as_its_act(linear_model, monkeypatch):
    """Rows per car: the compiled drive is the Python loop calling act with each car's row, bit for bit."""
    th0 = C9.LinearSteering.steering_row(linear_model)
    th = th0 + 0.02 * np.random.default_rng(0).normal(size=(3, th0.size))
    road = roads.make_road(4, 2000.0)
    fast = drive(C9.LinearSteering(linear_model, th), [road] * 3, 1200, v0=12.0, stop_offroad=C9.ch04.LOST)
    monkeypatch.setattr(C9.LinearSteering, "compiled_steps", lambda self: None)
    slow = drive(C9.LinearSteering(linear_model, th), [road] * 3, 1200, v0=12.0, stop_offroad=C9.ch04.LOST)
    for a, b in zip(fast, slow):
        for c in ("delta", "phi", "x", "y", "d_xi"):
            np.testing.assert_array_equal(a[c], b[c])
    assert not np.array_equal(fast[0]["delta"], fast[1]["delta"])       # each car its own row


def test_tight_turning_gives_each_row_its_own_drive(linear_model):
    th0 = C9.LinearSteering.steering_row(linear_model)
    off = th0.copy()
    off[0] += 0.5                                            # a steering bias: the car drifts off
    J = C9.tight_turning(linear_model, np.vstack([th0, off, th0]), radii=(60.0,), speeds_mph=(30.0,))
    assert J[0] == J[2]
    assert J[1] != J[0]
    assert np.all((J >= 0) & (J <= C9.ch04.LOST))


def test_linear_steering_refuses_what_it_cannot_drive(linear_model):
    with pytest.raises(TypeError):
        C9.LinearSteering("model", [0.0])
    with pytest.raises(ValueError, match="steering weights"):
        C9.LinearSteering(linear_model, np.zeros(3))


def test_switched_subject_changes_strategy_only_after_the_switch():
    road = roads.make_road(4, 3000.0)
    n = 4000
    plain = drive(SubjectController("Larry", 5, max_time=n * 0.02 + 1), road, n, v0=0.0)[0]
    never = drive(C9.SwitchedSubject("Larry", "Moe", n + 1, 5, max_time=n * 0.02 + 1), road, n, v0=0.0)[0]
    np.testing.assert_array_equal(never["phi"], plain["phi"])
    sw = drive(C9.SwitchedSubject("Larry", "Moe", 2000, 5, max_time=n * 0.02 + 1), road, n, v0=0.0)[0]
    np.testing.assert_array_equal(sw["phi"][:2001], plain["phi"][:2001])
    assert np.abs(sw["v_xi"][2500:] - plain["v_xi"][2500:len(sw)]).max() > 0.5
    with pytest.raises(ValueError, match="delays differ"):
        C9.SwitchedSubject("Larry", "Harpo", 10, 1)


# ------------------------------------------------------------------ two runs in one call

def test_run_similarity_of_a_run_with_itself_is_one_and_with_another_driver_less():
    from hcs_lib.experiments.compare import run_similarity

    road = roads.make_road(1, 3000.0)
    larry = subjects.drive_subject("Larry", road, seed=1)
    larry2 = subjects.drive_subject("Larry", road, seed=2)
    zeppo = subjects.drive_subject("Zeppo", road, seed=1)
    assert run_similarity(larry, larry) == pytest.approx(1.0)
    assert run_similarity(larry, zeppo) < run_similarity(larry, larry2)
    with pytest.raises(TypeError, match="Run"):
        run_similarity(larry, np.zeros((10, 5)))
    with pytest.raises(ValueError, match="names among"):
        run_similarity(larry, zeppo, columns=("delta", "speed"))
