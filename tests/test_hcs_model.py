"""HCS models (Chapter 4 groundwork): fitting, normalisation, closed loop."""
import numpy as np
import pytest

from hcs_lib.base import NotFittedError
from hcs_lib.learning import networks
from hcs_lib.learning.hcs_model import HCSModel
from hcs_lib.plant import control, input_space, roads, sim, subjects
from hcs_lib.plant.runs import Run


def test_replaying_recorded_controls_reproduces_the_run():
    road = roads.make_road(1, 2000.0)
    run = subjects.drive_subject("Moe", road, seed=4)
    n = 1500
    replay = control.ReplayController(run["delta"], run["phi"])
    s0 = [run[c][0] for c in ("v_xi", "v_eta", "omega", "x", "y", "theta")]
    out = control.drive_policy(replay, road, replay.space, n, state0=s0, u0=(run["delta"][0], run["phi"][0]))
    for c in ("x", "y", "v_eta", "omega", "d_xi"):
        np.testing.assert_allclose(out[c], run[c][:n + 1], atol=1e-9)
    np.testing.assert_array_equal(out["phi"], run["phi"][:n + 1])


def _linear_driver_run(road, n=6000, seed=0):
    """A known, stable linear controller of {delta^1, r_x^4} (steering) with a held pedal, plus noise."""
    space = input_space.InputSpace(n_delta=1, n_rx=4)
    w = np.array([0.5, 0.01, 0.002, 0.0, 0.0])
    rng = np.random.default_rng(seed)
    out = control.drive_policy(lambda z: z @ w + 1e-3 * rng.normal(), road, space, n, v0=15.0, fixed_phi=300.0)
    return space, w, out


def test_linear_ck_recovers_a_known_linear_controller():
    road = roads.make_road(3, 3000.0)
    space, w, run = _linear_driver_run(road)
    model = HCSModel(space, networks.CascadeNetwork(trainer="ndekf", max_hidden=0, epochs_per_unit=10, random_state=0),
                     random_state=0).fit([run], [road])
    X, Y, _ = input_space.input_vectors(run, road, space)
    assert np.abs(run["d_xi"]).max() < 5          # the generating controller keeps the road
    pred = model.predict(X[:2000])[:, 0]
    np.testing.assert_allclose(pred, X[:2000] @ w, atol=5e-4)
    assert model.test_rms_ < 0.05


def test_normalisation_is_shared_and_invertible():
    road = roads.make_road(3, 3000.0)
    space, w, run = _linear_driver_run(road, n=2000)
    model = HCSModel(space, networks.CascadeNetwork(max_hidden=1), random_state=1).fit([run], [road])
    X, Y = model.training_data([run], [road])
    Z = model.in_norm_.transform(X)
    np.testing.assert_allclose(np.abs(Z).max(axis=0), 1.0)
    np.testing.assert_allclose(model.in_norm_.inverse_transform(Z), X, atol=1e-12)
    direct = model.out_norm_.inverse_transform(model.network_.predict(Z).reshape(len(Z), -1))
    np.testing.assert_allclose(model.predict(X), direct)
    # the controller used in the loop is the same map
    np.testing.assert_allclose(model.act(X[5:7], 0), direct[5:7])
    # and in the loop it sees what training saw: re-deriving the input vectors of its own
    # closed-loop run (as training does from a recorded run) gives back its answers
    out = model.drive(road, 300, v0=15.0)
    Xd, Yd, _ = input_space.input_vectors(out, road, space)
    pred = model.predict(Xd)
    vp = sim.VehicleParams()
    ok = (np.abs(pred[:, 0]) < vp.delta_max) & (pred[:, 1] > vp.phi_min) & (pred[:, 1] < vp.phi_max)
    assert ok.sum() > 100
    np.testing.assert_allclose(pred[ok], Yd[ok], rtol=1e-9, atol=1e-9)


def test_model_refuses_inputs_of_another_space():
    road = roads.make_road(3, 3000.0)
    space, w, run = _linear_driver_run(road, n=1500)
    model = HCSModel(space, networks.CascadeNetwork(max_hidden=0), random_state=1).fit([run], [road])
    with pytest.raises(ValueError, match="input space"):
        model.predict(np.zeros((3, space.n_in + 1)))
    with pytest.raises(NotFittedError):
        HCSModel(space, networks.CascadeNetwork()).predict(np.zeros((1, space.n_in)))
    with pytest.raises(TypeError):
        HCSModel("x^3", networks.CascadeNetwork()).fit([], [])


def test_excision_of_offroad_patterns():
    road = roads.make_road(3, 3000.0)
    space, w, run = _linear_driver_run(road, n=1500)
    d = run["d_xi"].copy()
    d[700:760] = 8.0                      # pretend the car left the road for 1.2 s
    run = Run(run.columns | {"d_xi": d}, run.meta)
    model = HCSModel(space, networks.CascadeNetwork(max_hidden=0))
    X, _ = model.training_data([run], [road])
    full, _, k = input_space.input_vectors(run, road, space)
    keep = input_space.offroad_keep_mask(d)
    assert len(X) == int(np.sum(keep[k] & keep[k + 1]))
    # samples 650..759 are cut (the second before, then 1.2 s off road); a pattern needs k and k+1
    assert len(full) - len(X) == 111


def _cascade_model(trainer, hidden, scale, n=2000):
    road = roads.make_road(3, 3000.0)
    space, w, run = _linear_driver_run(road, n=n)
    net = networks.CascadeNetwork(trainer=trainer, max_hidden=hidden, n_candidates=4, epochs_per_unit=10,
                                  patience=hidden + 1, scale_inputs=scale, random_state=3)
    model = HCSModel(space, net, random_state=1).fit([run], [road])
    if hidden:
        assert model.network_.best_stage_ > 0 and len(model.network_.hidden_) > 0
    return model, road, run


@pytest.mark.parametrize("trainer, hidden, scale", [("ndekf", 0, False), ("quickprop", 4, False), ("ndekf", 3, True)])
def test_act_is_predict_row_by_row(trainer, hidden, scale):
    """act (the drive's path: the compiled controls, without predict's checks) gives predict's controls to
    rounding, whatever hidden units the cascade installed, and each row's controls do not depend on the
    batch (a row alone gives the same bits as in a batch of 300)."""
    model, road, run = _cascade_model(trainer, hidden, scale)
    X, _ = model.training_data([run], [road])
    zeta = np.ascontiguousarray(X[:300])
    got = model.act(zeta, 0)
    assert got.shape == (300, 2)
    ref = model.predict(zeta)
    assert np.all(np.abs(got - ref) <= 1e-12 * np.max(np.abs(ref), axis=0))
    for i in (0, 7, 299):
        np.testing.assert_array_equal(model.act(zeta[i:i + 1].copy(), 0), got[i:i + 1])
    assert "_compiled" not in str(model.to_arrays()["__estimator__"])      # the compiled arrays are not stored


@pytest.mark.parametrize("trainer, hidden, scale", [("ndekf", 0, True), ("quickprop", 4, False)])
def test_compiled_drive_is_the_python_loop(trainer, hidden, scale, monkeypatch):
    """A cascade model drives in compiled code (compiled_steps): the same runs, bit for bit, as drive's Python
    loop calling act step by step, for a batch of cars of which some stop early."""
    from hcs_lib.plant.control import drive

    model, road, run = _cascade_model(trainer, hidden, scale)
    assert model.compiled_steps() is not None
    v0 = np.array([8.0, 15.0, 30.0, 45.0])
    fast = drive(model, road, 1500, v0=v0, stop_offroad=3.0)
    monkeypatch.setattr(HCSModel, "compiled_steps", lambda self: None)
    slow = drive(model, road, 1500, v0=v0, stop_offroad=3.0)
    assert len({len(r["t"]) for r in slow}) > 1          # cars stopped at different steps
    for a, b in zip(fast, slow):
        assert len(a["t"]) == len(b["t"])
        for c in ("x", "y", "theta", "v_xi", "delta", "phi", "d_xi", "s"):
            np.testing.assert_array_equal(a[c], b[c])


def test_compiled_controls_refuse_what_they_cannot_read():
    """The kernel reads its arrays unchecked inside: the shapes and car indices are checked first."""
    from hcs_lib.learning.hcs_model import cascade_act, cascade_arrays

    model, road, run = _cascade_model("ndekf", 0, False, n=800)
    X, _ = model.training_data([run], [road])
    arrays = cascade_arrays(model)
    with pytest.raises(ValueError, match="inputs"):
        cascade_act(arrays, np.ascontiguousarray(X[:3, :-1]))          # a column short
    with pytest.raises(ValueError, match="inputs"):
        cascade_act(arrays, np.hstack([X[:3], X[:3, :2]]))             # two too many
    W = np.repeat(model.network_.stages_[0][None], 2, axis=0)
    per_car = cascade_arrays(model, W)
    np.testing.assert_array_equal(cascade_act(per_car, X[:2], [0, 1]), cascade_act(arrays, X[:2]))
    with pytest.raises(ValueError, match="car index"):
        cascade_act(per_car, X[:2], [0, 2])
    with pytest.raises(ValueError, match="output_weights"):
        cascade_arrays(model, W[:, :, :-1])


def test_a_non_finite_control_stops_the_compiled_drive():
    from hcs_lib.learning.hcs_model import cascade_arrays, cascade_steps
    from hcs_lib.plant.control import Controller, drive

    model, road, run = _cascade_model("ndekf", 0, False, n=800)
    W = model.network_.stages_[0][None].copy()
    W[0, 0] = 1e308                             # finite weights whose sum overflows to inf (or inf - inf)

    class Overflowing(Controller):
        space = model.space

        def act(self, zeta, k):
            raise AssertionError("the compiled loop drives")

        def compiled_steps(self):
            return cascade_steps(cascade_arrays(model, W))

    with pytest.raises(ValueError, match="non-finite control at step 0"):
        drive(Overflowing(), road, 50, v0=10.0)


def test_compiled_controls_follow_a_new_stage():
    """The arrays are a snapshot of the fit; selecting another stage (as Fig. 4-10's Ck+1 does) rebuilds them."""
    model, road, run = _cascade_model("quickprop", 4, False)
    X, _ = model.training_data([run], [road])
    assert model.network_.best_stage_ > 0
    with_units = model.act(X[:5], 0)
    model.network_.best_stage_ = 0
    np.testing.assert_allclose(model.act(X[:5], 0), model.predict(X[:5]), rtol=1e-12, atol=1e-12)
    assert not np.array_equal(model.act(X[:5], 0), with_units)


def test_refit_rebuilds_the_compiled_controls():
    model, road, run = _cascade_model("ndekf", 0, False)
    X, _ = model.training_data([run], [road])
    before = model.act(X[:5], 0)
    model.network = networks.CascadeNetwork(trainer="quickprop", max_hidden=2, n_candidates=4, patience=3,
                                            random_state=5)
    model.fit([run], [road])
    np.testing.assert_allclose(model.act(X[:5], 0), model.predict(X[:5]), rtol=1e-12, atol=1e-12)
    assert not np.array_equal(model.act(X[:5], 0), before)


def test_act_of_another_regressor_is_its_predict():
    road = roads.make_road(3, 3000.0)
    space, w, run = _linear_driver_run(road, n=1500)
    net = networks.FixedNetwork(trainer="quickprop", n_hidden=3, epochs=20, random_state=0)
    model = HCSModel(space, net, random_state=1).fit([run], [road])
    X, _ = model.training_data([run], [road])
    np.testing.assert_array_equal(model.act(X[:50], 0), model.predict(X[:50]))
