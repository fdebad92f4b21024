"""Closed-loop driving of a static policy (hcs_lib.plant.control)."""
import numpy as np
import pytest

from hcs_lib.plant import control, input_space, roads, sim
from hcs_lib.plant.runs import Run


def test_closed_loop_matches_open_loop_replay_and_follows_road():
    road = roads.make_road(2, 2000.0)
    space = input_space.InputSpace(n_rx=4)
    # steer toward the first two view points (a crude pure-pursuit policy)
    policy = lambda z: 0.05 * z[0] + 0.02 * z[1]  # noqa: E731
    out = control.drive_policy(policy, road, space, 1500, v0=15.0, fixed_phi=250.0)
    assert np.abs(out["d_xi"]).max() < 5.0
    # the recorded controls reproduce the trajectory open loop: u(k) acts from k to k+1
    u = np.column_stack([out["delta"][:-1], out["phi"][:-1]])
    s0 = [out[c][0] for c in ("v_xi", "v_eta", "omega", "x", "y", "theta")]
    replay = sim.integrate(u, s0)
    np.testing.assert_allclose(replay[:, 3], out["x"], atol=1e-9)
    np.testing.assert_allclose(replay[:, 5], out["theta"], atol=1e-9)


def test_history_inputs_are_the_policys_own_past_controls():
    road = roads.make_road(1, 2000.0)
    space = input_space.InputSpace(n_delta=3)
    seen = []

    def policy(z):
        seen.append(z.copy())
        return 0.001 * (len(seen) % 5)

    out = control.drive_policy(policy, road, space, 20, fixed_phi=0.0)
    # at step k the input holds delta(k-2), delta(k-1), delta(k) of the run
    k = 10
    np.testing.assert_allclose(seen[k], out["delta"][k - 2:k + 1])


def test_bad_policy_and_inputs():
    road = roads.make_road(1, 2000.0)
    space = input_space.InputSpace(n_rx=2)
    with pytest.raises(ValueError, match="non-finite"):
        control.drive_policy(lambda z: (np.nan, 0.0), road, space, 5)
    with pytest.raises(TypeError):
        control.drive_policy("not callable", road, space, 5)
    with pytest.raises(ValueError):
        control.drive_policy(lambda z: (0.0, 0.0), road, space, 0)
    ctrl = control.PolicyController(lambda z: (0.0, 0.0), space)
    with pytest.raises(ValueError, match="space=None"):
        control.drive_policy(ctrl, road, input_space.InputSpace(n_rx=3), 5)
    assert control.drive_policy(ctrl, road, space, 5)["t"].size == 6


def _pursuit(gain):
    space = input_space.InputSpace(n_rx=4)
    return control.PolicyController(lambda Z: np.column_stack([gain * Z[:, 0], np.full(len(Z), 200.0)]),
                                    space, vectorised=True)


def test_batch_of_cars_equals_each_car_driven_alone():
    rds = [roads.s_curve(100.0), roads.s_curve(180.0), roads.make_road(1, 1500.0)]
    v0 = np.array([12.0, 25.0, 18.0])
    gains = (0.04, 0.06, 0.05)
    batch = control.drive([_pursuit(g) for g in gains], rds, 4000, v0=v0, stop_offroad=8.0)
    for c in range(3):
        alone = control.drive_policy(_pursuit(gains[c]), rds[c], None, 4000, v0=v0[c], stop_offroad=8.0)
        assert isinstance(batch[c], Run) and isinstance(alone, Run)
        assert len(batch[c]) == len(alone)
        for name in ("t", "x", "y", "theta", "delta", "phi", "d_xi", "s"):
            np.testing.assert_array_equal(batch[c][name], alone[name])
    # one vectorised controller for all cars gives the same runs as one controller per car
    same = control.drive(_pursuit(0.05), rds, 4000, v0=v0, stop_offroad=8.0)
    each = control.drive([_pursuit(0.05)] * 3, rds, 4000, v0=v0, stop_offroad=8.0)
    for a, b in zip(same, each):
        np.testing.assert_array_equal(a.x, b.x)
    assert batch[0].finished == (batch[0].s[-1] >= rds[0].drive_length)
    assert batch[0].meta["provenance"]["controller"] == "PolicyController"


def test_stability_profile_grid_and_limits():
    prof = control.stability_profile(_pursuit(0.05), [90.0, 250.0], [20.0, 60.0, 100.0])
    assert prof["max_dxi"].shape == (2, 3)
    assert np.all(prof["max_dxi"] > 0)
    # a gentle pursuit at 20 mi/h keeps the wide curve; the same gain at 100 mi/h in the tight one does not
    assert prof["max_dxi"][1, 0] < 2.0 and prof["finished"][1, 0]
    assert prof["max_dxi"][0, 2] > prof["max_dxi"][1, 0]
    with pytest.raises(ValueError):
        control.stability_profile(_pursuit(0.05), [], [20.0])


def test_controller_interface_is_checked():
    road = roads.make_road(1, 2000.0)
    with pytest.raises(TypeError, match="PolicyController"):
        control.drive(lambda z: (0.0, 0.0), road, 10)
    with pytest.raises(ValueError, match="different numbers of cars"):
        control.drive([_pursuit(0.05)] * 2, [road] * 3, 10)
    bad = control.PolicyController(lambda Z: np.zeros((len(Z), 3)), input_space.InputSpace(n_rx=2), vectorised=True)
    with pytest.raises(ValueError, match=r"\(delta, phi\)"):
        control.drive(bad, road, 10)


def test_virtual_subject_as_controller_reproduces_drive_subject():
    from hcs_lib.plant import subjects
    rds = [roads.make_road(1, 2000.0), roads.make_road(4, 2000.0)]
    n = int(np.ceil(subjects.default_max_time(rds[0]) / sim.DT))
    # one car
    ref = subjects.drive_subject("Groucho", rds[0], seed=7)
    out = control.drive_policy(control.SubjectController("Groucho", 7), rds[0], None, n, v0=0.0)
    for c in ("x", "y", "theta", "v_eta", "phi", "s", "d_xi"):
        np.testing.assert_array_equal(out[c], ref[c])
    # the last sample's delta is the next decision (drive_subject repeats the previous one)
    np.testing.assert_array_equal(out["delta"][:-1], ref["delta"][:-1])
    # a batch: two seeds on two roads, steering only with a held pedal, at half practice
    ctrl = control.SubjectController("Zeppo", [3, 4], practice=0.5, fixed_phi=250.0)
    batch = control.drive(ctrl, rds, n, v0=0.0)
    for i, seed in enumerate((3, 4)):
        ref = subjects.drive_subject("Zeppo", rds[i], seed=seed, practice=0.5, fixed_phi=250.0)
        assert len(batch[i]) == len(ref)
        np.testing.assert_array_equal(batch[i].x, ref.x)
        np.testing.assert_array_equal(batch[i].phi, ref.phi)
    with pytest.raises(ValueError, match="one seed per car"):
        control.drive(control.SubjectController("Zeppo", [1, 2]), rds * 2, 10, v0=0.0)
    with pytest.raises(ValueError, match="unknown subject"):
        control.SubjectController("Chico", 1)
