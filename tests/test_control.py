"""Closed-loop driving of a static policy (hcs_lib.control)."""
import numpy as np
import pytest

from hcs_lib import control, features, roads, sim


def test_closed_loop_matches_open_loop_replay_and_follows_road():
    road = roads.make_road(2, 2000.0)
    space = features.InputSpace(n_rx=4)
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
    space = features.InputSpace(n_delta=3)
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
    space = features.InputSpace(n_rx=2)
    with pytest.raises(ValueError, match="non-finite"):
        control.drive_policy(lambda z: (np.nan, 0.0), road, space, 5)
    with pytest.raises(TypeError):
        control.drive_policy("not callable", road, space, 5)
    with pytest.raises(ValueError):
        control.drive_policy(lambda z: (0.0, 0.0), road, space, 0)
