"""Physics, integrator, pedal constraint and input validation of hcs_lib.plant.sim."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hcs_lib.plant import sim

P = sim.VehicleParams()


def hold(u, seconds):
    return np.tile(u, (int(round(seconds / sim.DT)), 1))


@pytest.mark.parametrize("v", [8.0, 15.0, 25.0])
def test_steady_yaw_rate_matches_linear_bicycle(v):
    delta = 0.003  # small: lateral acceleration below 0.3 m/s^2, tyres in their linear range
    s = sim.integrate(hold([delta, P.m * P.c_D * v * v], 30.0), [0, v, 0, 0, 0, 0])
    v_end = s[-1, 1]
    linear = v_end * delta / (P.wheelbase + P.understeer_gradient * v_end**2)
    assert s[-1, 2] == pytest.approx(linear, rel=0.01)
    # settled: yaw rate no longer changing
    assert abs(s[-1, 2] - s[-50, 2]) < 1e-4


def test_reference_figures():
    assert P.understeer_gradient == pytest.approx(0.00571, abs=1e-5)
    assert P.top_speed == pytest.approx(73.03, abs=0.01)


def test_top_speed_reached():
    s = sim.integrate(hold([0.0, P.phi_max], 400.0), [0, 20.0, 0, 0, 0, 0])
    assert s[-1, 1] == pytest.approx(np.sqrt(P.phi_max / (P.m * P.c_D)), rel=1e-4)
    assert np.all(np.diff(s[:, 1]) >= -1e-12)


def test_full_throttle_from_20():
    s = sim.integrate(hold([0.0, P.phi_max], 10.0), [0, 20.0, 0, 0, 0, 0])
    assert s[-1, 1] == pytest.approx(41.6, abs=0.2)
    assert s[-1, 4] == pytest.approx(313.0, abs=2.0)


def test_braking_distance_from_30():
    s = sim.integrate(hold([0.0, P.phi_min], 10.0), [0, 30.0, 0, 0, 0, 0])
    stop = int(np.argmax(s[:, 1] < 0.05))
    assert stop > 0
    # constant-deceleration part: about 7.6 m/s^2, about 61 m
    assert s[stop, 4] == pytest.approx(61.4, abs=1.0)
    assert 30.0 / (stop * sim.DT) == pytest.approx(7.6, rel=0.1)


def test_braked_car_stops_and_does_not_reverse():
    s = sim.integrate(hold([0.0, P.phi_min], 20.0), [0, 5.0, 0, 0, 0, 0])
    assert s[:, 1].min() >= 0.0
    assert s[-1, 1] < 1e-3
    assert np.all(np.diff(s[:, 4]) >= -1e-12)   # never rolls back


def test_rk4_50hz_against_1khz_reference():
    rng = np.random.default_rng(0)
    ctrl = np.column_stack([rng.uniform(-0.05, 0.05, 40), rng.uniform(-2000, 2000, 40)])
    u = np.repeat(ctrl, 25, axis=0)
    s50 = sim.integrate(u, [0, 25.0, 0, 0, 0, 0])
    s1k = sim.integrate(np.repeat(u, 20, axis=0), [0, 25.0, 0, 0, 0, 0], dt=sim.DT / 20)[::20]
    err = np.max(np.hypot(*(s50[:, 3:5] - s1k[:, 3:5]).T))
    assert err < 1e-3
    assert err > 0  # the comparison is not trivially between identical runs


def test_batch_equals_single():
    rng = np.random.default_rng(1)
    u = np.column_stack([rng.uniform(-0.2, 0.2, 300), rng.uniform(-8000, 4000, 300)])
    s0 = np.array([0.3, 22.0, 0.05, 10.0, -5.0, 0.7])
    single = sim.integrate(u, s0)
    batch = sim.integrate(np.stack([u, u[::-1]]), np.stack([s0, s0]))
    assert batch.shape == (2, 301, 6)
    np.testing.assert_array_equal(batch[0], single)
    assert not np.allclose(batch[1], single)


def test_world_frame_convention():
    # straight ahead at heading 0 moves along +y; a right steer turns clockwise (theta grows)
    s = sim.integrate(hold([0.0, 0.0], 1.0), [0, 10.0, 0, 0, 0, 0])
    assert s[-1, 4] > 9 and abs(s[-1, 3]) < 1e-9
    s = sim.integrate(hold([0.05, 500.0], 3.0), [0, 10.0, 0, 0, 0, 0])
    assert s[-1, 5] > 0 and s[-1, 3] > 0


@pytest.mark.parametrize("bad", [
    dict(controls=np.zeros((5, 3)), state0=np.zeros(6)),
    dict(controls=np.zeros((5, 2)), state0=np.zeros(5)),
    dict(controls=np.zeros((2, 5, 2)), state0=np.zeros((3, 6))),
    dict(controls=np.full((5, 2), np.nan), state0=np.zeros(6)),
    dict(controls=np.zeros((5, 2)), state0=[0, np.inf, 0, 0, 0, 0]),
    dict(controls=np.tile([0.3, 0.0], (5, 1)), state0=np.zeros(6)),
    dict(controls=np.tile([0.0, 5000.0], (5, 1)), state0=np.zeros(6)),
    dict(controls=np.tile([0.0, -9000.0], (5, 1)), state0=np.zeros(6)),
])
def test_bad_inputs_raise(bad):
    with pytest.raises(ValueError):
        sim.integrate(**bad)


def test_bad_params():
    with pytest.raises(ValueError, match="m must be positive"):
        sim.VehicleParams(m=0.0)
    with pytest.raises(TypeError):
        sim.integrate(np.zeros((2, 2)), np.zeros(6), params={"m": 1})


# ----------------------------------------------------------------- pedal
increments = st.tuples(st.floats(10, 2000), st.floats(10, 4000))


@settings(max_examples=60, deadline=None)
@given(increments, st.lists(st.integers(0, 3), min_size=1, max_size=300), st.integers(0, 2**31))
def test_random_actions_stay_admissible(inc, choices, seed):
    dg, db = inc
    phi = [0.0]
    for c in choices:
        a = (1 if phi[-1] >= 0 else 5) + c
        nxt = sim.pedal_step(phi[-1], a, dg, db)
        assert nxt in sim.admissible_phi(phi[-1], dg, db)
        assert P.phi_min <= nxt <= P.phi_max
        phi.append(nxt)
    # labelling inverts the constraint: replaying the labels gives back the sequence
    labels = sim.label_actions(phi, dg, db)
    replay = [phi[0]]
    for a in labels:
        replay.append(sim.pedal_step(replay[-1], int(a), dg, db))
    np.testing.assert_allclose(replay, phi, atol=1e-9)


def test_action_labels_specific():
    dg, db = 100.0, 300.0
    phi = [0, 100, 200, 200, 100, -300, -600, -600, -300, 0, 100, 100]
    assert list(sim.label_actions(phi, dg, db)) == [2, 2, 1, 3, 4, 6, 5, 7, 7, 2, 1]
    # at full gas, pressing harder equals holding: reported as hold
    assert list(sim.label_actions([4000, 4000], dg, db)) == [1]
    # brake -> gas switch
    assert list(sim.label_actions([-300, 100], dg, db)) == [8]


def test_unreachable_transition_raises():
    with pytest.raises(ValueError, match="not reachable"):
        sim.label_actions([0, 150], 100.0, 300.0)
    with pytest.raises(ValueError, match="inadmissible action"):
        sim.pedal_step(100.0, 6, 100.0, 300.0)
    with pytest.raises(ValueError, match="dphi_g"):
        sim.pedal_step(0.0, 1, -1.0, 300.0)
