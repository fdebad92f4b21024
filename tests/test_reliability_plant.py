"""Reliability of the plant (issue 16): roads, simulator, input space, closed loop.

One regression test per fuzzer finding (``test_<id>_...``, reproducers in
shared/reliability/fuzz-findings.md), then property tests over the public array entry
points asserting the library's own invariants: tracking agrees with a brute-force nearest
point of the road, the compiled road kernels never read out of bounds and answer finitely,
the simulator gives finite states or a clear error, a run cut from a longer one has that
run's input vectors, a drive starts where its car is, first-step controls obey eqs 2-18/2-19.
"""
import functools
import time

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from hcs_lib.plant import _kernels, control, roads, sim, subjects
from hcs_lib.plant.input_space import InputSpace, Normalizer, input_vectors
from hcs_lib.plant.roads import Road, Segment
from hcs_lib.plant.runs import COLUMNS

ROAD1 = roads.make_road(1, 3000.0)          # the book's quick-mode road #1 (3222 m of table)
SIGNALS = ("v_xi", "v_eta", "omega", "x", "y", "theta")
VP = sim.VehicleParams()


@functools.cache
def test_road(seed: int, length: float = 900.0) -> Road:
    """A random road of eq 2-22 (about a kilometre: its brute-force table stays small)."""
    return Road(roads.generate_segments(length, np.random.default_rng(seed)), name=f"test road {seed}")


test_road.__test__ = False   # a helper, not a test


_DENSE: dict = {}
STEP = 0.05


def dense(road: Road, step: float = STEP):
    """The median sampled densely (every 5 cm): the brute-force reference (s, points)."""
    if id(road) not in _DENSE:
        s = np.append(np.arange(0.0, road.length, step), road.length)
        _DENSE[id(road)] = (road, s, road.position(s))   # (the road kept alive: its id stays its own)
    return _DENSE[id(road)][1:]


def brute_force(road: Road, px, py):
    """Nearest densely sampled median point of each point: (s, distance)."""
    s, pts = dense(road)
    px, py = np.atleast_1d(px), np.atleast_1d(py)
    out_s, out_d = np.empty(px.size), np.empty(px.size)
    for i in range(px.size):
        dist = np.hypot(pts[:, 0] - px[i], pts[:, 1] - py[i])
        j = int(np.argmin(dist))
        out_s[i], out_d[i] = s[j], dist[j]
    return out_s, out_d


def other_branch_distance(road: Road, px, py, s_own, exclude=25.0):
    """Distance of each point to the median outside ``s_own +- exclude`` (inf if none)."""
    s, pts = dense(road)
    out = np.empty(np.size(px))
    for i, (x, y, so) in enumerate(zip(np.atleast_1d(px), np.atleast_1d(py), np.atleast_1d(s_own))):
        far = np.abs(s - so) > exclude
        out[i] = np.hypot(pts[far, 0] - x, pts[far, 1] - y).min() if far.any() else np.inf
    return out


def offset_points(road: Road, s, d):
    """Points ``d`` metres right of the median at arc lengths ``s``."""
    s, d = np.asarray(s, float), np.asarray(d, float)
    p = road.position(s)
    psi = road.heading(s)
    return p[..., 0] + d * np.cos(psi), p[..., 1] - d * np.sin(psi)


class Hold(control.Controller):
    """Steer straight, hold the pedal."""

    def __init__(self, phi=0.0, init=None):
        self.space = InputSpace(n_delta=1)
        self.phi, self.init = phi, init

    def initial_controls(self):
        return self.init

    def act(self, zeta, k):
        return np.column_stack([np.zeros(len(zeta)), np.full(len(zeta), self.phi)])


# ============================================================== regression tests, one per finding
def test_R1_project_hint_past_end():
    # was: SIGSEGV (the window past the table's end was read)
    for hint in (1e6, 3500.0, 1e300, -1e300, -50.0, ROAD1.length + 31.0):
        s, d = ROAD1.project(0.0, 0.0, s_hint=hint)
        assert (s, d) == pytest.approx((0.0, 0.0), abs=1e-9)
    # the compiled kernel itself, with arguments no Python check would let through
    for hint in (np.nan, np.inf, -np.inf, 1e308):
        for window in (30.0, np.nan, -1.0, 0.0, np.inf):
            s, d = roads.project_point(ROAD1.table, ROAD1.ds, 0.0, 0.0, hint, window)
            assert (s, d) == pytest.approx((0.0, 0.0), abs=1e-9)


def test_R1b_track_from_past_the_end():
    s, d = ROAD1.track(np.array([0.0, 1.0]), np.array([0.0, 1.0]), s0=1e6)
    np.testing.assert_allclose(s, [0.0, 1.0], atol=1e-9)     # road #1 opens with a straight along +y
    np.testing.assert_allclose(d, [0.0, 1.0], atol=1e-9)
    s2, d2 = _kernels.track_trajectory(ROAD1.table, ROAD1.ds, np.array([0.0, 1.0]), np.array([0.0, 1.0]), np.nan,
                                       np.nan, False)
    np.testing.assert_allclose(s2, s, atol=1e-9)


def test_R2_hint_just_past_end_gives_the_true_answer_every_time():
    # was: garbage read past the table, different from process to process
    for _ in range(3):
        assert ROAD1.project(0.0, 0.0, s_hint=3500.0) == pytest.approx((0.0, 0.0), abs=1e-9)
        s, d = ROAD1.track(np.array([0.0, 1.0]), np.array([0.0, 1.0]), s0=5000.0)
        np.testing.assert_allclose(np.stack([s, d]), [[0.0, 1.0], [0.0, 1.0]], atol=1e-9)


def test_R3_point_farther_than_window_gets_the_global_answer():
    s, d = ROAD1.project(0.0, 0.0, s_hint=3100.0)
    assert (s, d) == pytest.approx((0.0, 0.0), abs=1e-9)
    # points 40..400 m off the road, hinted anywhere: the global nearest point, d consistent with it
    rng = np.random.default_rng(0)
    for _ in range(30):
        px, py = rng.uniform(-600, 600), rng.uniform(-200, 1500)
        s, d = ROAD1.project(px, py, s_hint=rng.uniform(0, ROAD1.length))
        sb, db = brute_force(ROAD1, px, py)
        dist = np.hypot(*(ROAD1.position(s) - [px, py]))
        if db[0] > 30.0:
            assert -1e-6 <= db[0] - dist <= STEP / 2 + 1e-6
        assert abs(d) <= dist + 1e-9
        if 0.0 < s < ROAD1.length:
            assert abs(d) == pytest.approx(dist, rel=1e-6, abs=1e-6)


def test_R4_non_positive_length_rejected():
    for bad in (-50, 0, np.nan, np.inf, -np.inf, 2 * roads.MAX_LENGTH):
        with pytest.raises(ValueError, match="length"):
            roads.make_road(1, length=bad)
        with pytest.raises(ValueError, match="length"):
            roads.generate_segments(bad, np.random.default_rng(0))
    with pytest.raises(TypeError, match="length"):
        roads.make_road(1, length="3000")
    with pytest.raises(TypeError, match="rng"):
        roads.generate_segments(100.0, 0)
    for bad in (-5, 0, np.nan):
        with pytest.raises(ValueError, match="radius"):
            roads.s_curve(bad)
    with pytest.raises(ValueError, match="sweep_deg"):
        roads.s_curve(100.0, sweep_deg=200.0)
    with pytest.raises(ValueError, match="road number"):
        roads.make_road(np.int64(6))
    assert roads.make_road(np.int64(1), 3000) is ROAD1            # NumPy integers and ints are one road
    assert ROAD1.length > 3000 + roads.HORIZON and ROAD1.drive_length >= 3000


def test_R5_make_road_is_linear_in_length():
    def build(length):
        segs = roads.generate_segments(length, np.random.default_rng(2))
        t = time.process_time()
        Road(segs)
        return time.process_time() - t
    build(2000.0)
    t1 = min(build(2e4) for _ in range(3))
    t2 = min(build(2e5) for _ in range(3))
    # linear: ~10x for 10x the length (it was ~100x: a boolean mask over the table per segment)
    assert t2 < 30 * t1 + 0.05, (t1, t2)
    with pytest.raises(ValueError, match="table rows"):
        Road([Segment("S", 1e9)])


def test_R6_view_horizon_checked():
    for bad in (np.nan, np.inf, 0.0, -10.0):
        with pytest.raises(ValueError, match="horizon"):
            ROAD1.view([0, 10, 0, 0, 0, 0], 3, horizon=bad)
        with pytest.raises(ValueError, match="horizon"):
            roads.road_views(ROAD1, [0.0], [0.0], [0.0], [0.0], 3, horizon=bad)
    z = ROAD1.view([0, 10, 0, 0, 0, 0], 3, horizon=60.0)
    np.testing.assert_allclose(z, [0, 0, 0, 20, 40, 60], atol=1e-9)


def test_R7_view_n_r_must_be_a_positive_integer():
    for bad in (np.inf, np.nan, 2.5, 3.0, "3", True):
        with pytest.raises(TypeError, match="n_r"):
            ROAD1.view([0, 10, 0, 0, 0, 0], bad)
    for bad in (0, -2):
        with pytest.raises(ValueError, match="n_r"):
            ROAD1.view([0, 10, 0, 0, 0, 0], bad)
    np.testing.assert_array_equal(ROAD1.view([0, 10, 0, 0, 0, 0], np.int64(3)), ROAD1.view([0, 10, 0, 0, 0, 0], 3))
    with pytest.raises(ValueError, match="out must hold"):
        roads.view_into(ROAD1.table, ROAD1.ds, 0.0, 0.0, 0.0, 0.0, 4, 100.0, np.empty(3))


def test_R8_track_window_and_s0_checked():
    x = np.array([0.0, 1.0])
    for window in (0.0, -1.0, np.nan, np.inf):
        with pytest.raises(ValueError, match="window"):
            ROAD1.track(x, x, 0.0, window)
        with pytest.raises(ValueError, match="window"):
            ROAD1.project(0.0, 0.0, 0.0, window)
    for s0 in (np.nan, np.inf):
        with pytest.raises(ValueError, match="s0"):
            ROAD1.track(x, x, s0)
    with pytest.raises(ValueError, match="s_hint"):
        ROAD1.project(0.0, 0.0, np.nan)
    with pytest.raises(TypeError, match="x must be a real number"):
        ROAD1.project("0", 0.0)


def test_R9_invalid_segments_rejected():
    with pytest.raises(ValueError, match="radius"):
        Road([Segment("C", 100.0, 0.0, 1.0)])
    for args in (("C", 100.0, -5.0, 1.0), ("C", 100.0, np.inf, 1.0), ("C", 100.0, np.nan, 1.0)):
        with pytest.raises(ValueError, match="radius"):
            Segment(*args)
    with pytest.raises(ValueError, match="sweep"):
        Segment("C", 100.0, 100.0, 0.0)
    with pytest.raises(ValueError, match="sweep"):
        Segment("C", 100.0, 100.0, np.nan)
    for length in (0.0, -1.0, np.nan, np.inf):
        with pytest.raises(ValueError, match="length"):
            Segment("S", length)
    with pytest.raises(ValueError, match="kind"):
        Segment("X", 100.0)
    with pytest.raises(TypeError, match=r"segments\[1\]"):
        Road([Segment("S", 100.0), ("C", 100.0, 100.0, 1.0)])
    with pytest.raises(TypeError, match="segments"):
        Road(Segment("S", 100.0))
    with pytest.raises(ValueError, match="ds"):
        Road([Segment("S", 100.0)], ds=0.0)
    r = Road([Segment("S", 50.0), Segment("C", 100.0, 100.0, 1.0), Segment("C", 50.0, 100.0, -0.5)])
    assert np.isfinite(r.table).all()


def test_S1_simulator_blow_up_raises():
    u = np.tile([0.05, 1000.0], (50, 1))
    with pytest.raises(ValueError, match="blew up: car 0's state is not finite"):
        sim.integrate(u, [0, 20, 200, 0, 0, 0])
    with pytest.raises(ValueError, match=r"dt = 2.0 s"):
        sim.integrate(u, [0, 20, 0, 0, 0, 0], dt=2.0)
    # the car is named in a batch
    with pytest.raises(ValueError, match="car 1's"):
        sim.integrate(np.stack([u, u]), [[0, 20, 0, 0, 0, 0], [0, 20, 200, 0, 0, 0]])
    # the compiled kernels check their arrays' sizes
    with pytest.raises(ValueError, match="integrate_batch"):
        sim.integrate_batch(np.zeros((2, 5, 2)), np.zeros((1, 6)), VP.as_array(), 0.02)
    with pytest.raises(ValueError, match="rk4_step"):
        w = np.empty(6)
        sim.rk4_step(np.zeros(6), 0.0, 0.0, VP.as_array()[:5], 0.02, w, w, w, w, w, np.empty(6))
    with pytest.raises(ValueError, match="finite"):
        sim.derivatives([0, np.nan, 0, 0, 0, 0], [0, 0])


def test_S2_vehicle_params_must_be_numbers():
    with pytest.raises(TypeError, match="VehicleParams.m must be a real number"):
        sim.VehicleParams(m="1500")
    with pytest.raises(TypeError, match="VehicleParams.c_f"):
        sim.VehicleParams(c_f=None)
    with pytest.raises(ValueError, match="VehicleParams.I must be a finite"):
        sim.VehicleParams(I=np.nan)
    assert sim.VehicleParams(m=np.float64(1400.0), c_r=np.int64(60000)).as_array()[sim.VP_INDEX["m"]] == 1400.0


@functools.cache
def larry_run():
    return subjects.drive_subject("Larry", ROAD1, subjects.run_seed("Larry", 1))


def test_F1_run_cut_mid_road_has_the_full_runs_input_vectors():
    run = larry_run()
    sp = InputSpace(n_rx=3, n_ry=3)
    X_full = input_vectors(run, ROAD1, sp)[0]
    curve = np.flatnonzero(np.abs(ROAD1.curvature(run.s)) > 0)
    for a in (2000, int(curve[len(curve) // 2]), 1):
        X_cut = input_vectors({c: run[c][a:] for c in COLUMNS}, ROAD1, sp)[0]
        # row j of the cut run is sample a + j: row a + j of the full run (the reproducer
        # compares rows 1999:2099, one sample off, which leaves the ~0.3 m of one step)
        np.testing.assert_array_equal(X_cut, X_full[a:])
    # the track of the cut run starts where the car is
    a = 2000
    s, d = ROAD1.track(run.x[a:], run.y[a:])
    np.testing.assert_array_equal(s, ROAD1.track(run.x, run.y)[0][a:])
    np.testing.assert_array_equal(s, run.s[a:])
    # a run that starts at the road's start is tracked exactly as before (from s0 = 0)
    np.testing.assert_array_equal(np.stack(ROAD1.track(run.x, run.y)), np.stack(ROAD1.track(run.x, run.y, 0.0)))


def test_F2_run_columns_checked():
    cols = {c: larry_run()[c][:100] for c in COLUMNS}
    cols["delta"] = cols["delta"][:50]
    with pytest.raises(ValueError, match="one length"):
        input_vectors(cols, ROAD1, InputSpace(n_delta=2))
    cols["delta"] = np.full(100, np.nan)
    with pytest.raises(ValueError, match="'delta' contains NaN"):
        input_vectors(cols, ROAD1, InputSpace(n_delta=2))
    del cols["delta"]
    with pytest.raises(ValueError, match="missing"):
        input_vectors(cols, ROAD1, InputSpace(n_delta=2))
    cols["delta"] = np.zeros((100, 1))
    with pytest.raises(ValueError, match="1-D"):
        input_vectors(cols, ROAD1, InputSpace(n_delta=2))
    with pytest.raises(TypeError, match="mapping"):
        input_vectors([1, 2, 3], ROAD1, InputSpace(n_delta=2))


def test_F3_input_space_counts_are_integers():
    with pytest.raises(TypeError, match="InputSpace.n_vxi must be an integer"):
        InputSpace(n_vxi=2.0)
    with pytest.raises(TypeError, match="n_rx"):
        InputSpace(n_rx=True)
    with pytest.raises(ValueError, match="n_phi"):
        InputSpace(n_phi=-1)
    sp = InputSpace(n_vxi=np.int64(2), n_rx=np.int32(3))
    assert type(sp.n_vxi) is int and sp == InputSpace(n_vxi=2, n_rx=3)
    assert len(sp.labels()) == sp.n_in == 5


def test_F4_normalizer_on_huge_finite_data():
    n = Normalizer().fit(np.array([[1e308], [1.5e308]]))
    np.testing.assert_array_equal(n.transform(np.array([[1e308], [1.5e308]])), [[-1.0], [1.0]])
    X = np.array([[-1.7e308, 5.0], [1.7e308, 5.0], [0.0, 5.0]])
    Z = Normalizer().fit_transform(X)
    np.testing.assert_array_equal(Z, [[-1.0, 0.0], [1.0, 0.0], [0.0, 0.0]])
    np.testing.assert_allclose(Normalizer().fit(X).inverse_transform(Z), X, rtol=1e-15)


def test_CO1_drive_from_mid_road_starts_there():
    (x, y), = ROAD1.position([1000.0])
    pol = control.PolicyController(lambda z: (0.0, 500.0), InputSpace(n_delta=1))
    (out,) = control.drive(pol, ROAD1, 50, state0=[0, 15, 0, x, y, float(ROAD1.heading(1000.0))], stop_offroad=5.0)
    assert out.s[0] == pytest.approx(1000.0, abs=1e-9) and out.d_xi[0] == pytest.approx(0.0, abs=1e-9)
    assert len(out) == 51 and np.all(np.abs(out.d_xi) < 5.0)    # was: 2 samples, stopped as off-road
    np.testing.assert_allclose(out.s[1:], ROAD1.track(out.x, out.y)[0][1:], atol=0)


def test_CO2_drive_far_from_the_road_is_deterministic_and_global():
    pol = control.PolicyController(lambda z: (0.0, 0.0), InputSpace(n_delta=1))
    road = roads.s_curve(100.0)
    a, b = (control.drive(pol, road, 20, state0=[0, 10, 0, 5000.0, 5000.0, 0])[0] for _ in range(2))
    np.testing.assert_array_equal(a.s, b.s)
    sb, db = brute_force(road, a.x[0], a.y[0])
    assert a.s[0] == pytest.approx(sb[0], abs=0.05) and a.s[0] == road.length   # the nearest point: the end
    assert np.all((a.s >= 0) & (a.s <= road.length)) and np.all(np.isfinite(a.d_xi))


def test_CO3_first_step_controls_obey_eqs_2_18_and_2_19():
    pol = control.PolicyController(lambda z: 0.0, InputSpace(n_delta=1))
    road = roads.s_curve(100.0)
    for bad in (1e9, -1e9, VP.phi_max + 1.0, np.nan):
        with pytest.raises(ValueError, match="fixed_phi"):
            control.drive(pol, road, 5, v0=10.0, fixed_phi=bad)
    for u0 in ([0.3, 0.0], [0.0, 5000.0], [0.0, -9000.0], [[0.0, 0.0], [0.0, 1e9]]):
        with pytest.raises(ValueError, match="u0 must obey eqs 2-18/2-19"):
            control.drive(pol, [road, road], 5, u0=u0, fixed_phi=0.0)
    with pytest.raises(ValueError, match="u0 must have shape"):
        control.drive(pol, road, 5, u0=[0.0, 0.0, 0.0])
    (out,) = control.drive(pol, road, 5, v0=10.0, fixed_phi=VP.phi_max)
    assert out.phi[0] == VP.phi_max
    # a controller's own initial controls are clipped like all its controls
    (out,) = control.drive(Hold(0.0, init=[[5.0, 1e9]]), road, 3)
    assert (out.delta[0], out.phi[0]) == (VP.delta_max, VP.phi_max)
    with pytest.raises(ValueError, match="initial_controls"):
        control.drive(Hold(0.0, init=[[np.nan, 0.0]]), road, 3)


def test_CO4_controller_output_checked():
    road = roads.s_curve(100.0)
    pol = control.PolicyController(lambda z: np.zeros(0), InputSpace(n_delta=1))
    with pytest.raises(ValueError, match=r"got 0 value\(s\) for 1 car"):
        control.drive(pol, road, 5, fixed_phi=1000.0)
    with pytest.raises(ValueError, match=r"\(delta, phi\)"):
        control.drive(pol, road, 5)
    three = control.PolicyController(lambda Z: np.zeros(3), InputSpace(n_delta=1), vectorised=True)
    with pytest.raises(ValueError, match="for 2 car"):
        control.drive(three, [road, road], 5, fixed_phi=0.0)
    with pytest.raises(TypeError, match="numbers"):
        control.drive(control.PolicyController(lambda z: "left", InputSpace(n_delta=1)), road, 5, fixed_phi=0.0)
    (out,) = control.drive(control.PolicyController(lambda z: [0.01], InputSpace(n_delta=1)), road, 5, fixed_phi=0.0)
    assert np.all(out.delta[1:] == 0.01)


def test_CO5_simulator_blow_up_in_the_loop_raises():
    pol = control.PolicyController(lambda z: (0.0, 100.0 if z[1] > 0 else 0.0), InputSpace(1, 1, 1, 1, 1))
    with pytest.raises(ValueError, match="closed-loop drive blew up: car 0's"):
        control.drive(pol, roads.s_curve(100.0), 60, v0=1e6)
    with pytest.raises(ValueError, match="car 1's"):
        control.drive(pol, roads.s_curve(100.0), 60, v0=[10.0, 1e6])
    for bad in (np.nan, [np.inf]):
        with pytest.raises(ValueError, match="v0"):
            control.drive(pol, roads.s_curve(100.0), 5, v0=bad)
    with pytest.raises(TypeError, match="n_steps"):
        control.drive(pol, roads.s_curve(100.0), np.inf)
    for bad in (np.nan, -1.0, 0.0):
        with pytest.raises(ValueError, match="stop_offroad"):
            control.drive(pol, roads.s_curve(100.0), 5, stop_offroad=bad)
    with pytest.raises(ValueError, match="state0 must have shape"):
        control.drive(pol, roads.s_curve(100.0), 5, state0=[0.0, 10.0])
    with pytest.raises(ValueError, match="state0 must be finite"):
        control.drive(pol, roads.s_curve(100.0), 5, state0=[0.0, 10.0, 0.0, np.nan, 0.0, 0.0])
    with pytest.raises(TypeError, match="params"):
        control.drive(pol, roads.s_curve(100.0), 5, params={"m": 1500.0})


# ============================================================== property tests
finite = st.floats(allow_nan=False, allow_infinity=False)
hostile = st.floats(allow_nan=True, allow_infinity=True)
seeds = st.integers(0, 11)


#: How far the road's median can jump at a grid point just past a segment joint (m): within the
#: cell that holds the joint the median follows the cell's first curvature (``Road.position``), and
#: the next grid point is exact, so the two differ by at most the sagitta of one cell, ds^2 / (2 R_MIN).
JOINT_JUMP = Road.ds ** 2 / (2 * roads.R_MIN)


@settings(max_examples=50, deadline=None)
@given(seed=seeds, start=st.floats(0.0, 1.0), steps=st.lists(st.floats(0.0, 0.7), min_size=5, max_size=120),
       d0=st.floats(-6.0, 6.0), drift=st.floats(-0.05, 0.05))
# found by CI: a point beside the cell of a straight-to-curve joint, whose next grid point is 0.08 mm nearer
@example(seed=9, start=0.1820545467103756, steps=[0.625, 0.5703125, 0.453125, 0.1875, 0.078125], d0=0.0,
         drift=0.03125)
def test_prop_track_agrees_with_brute_force_nearest_point(seed, start, steps, d0, drift):
    road = test_road(seed)
    s_true = start * (road.length - 100.0) + np.cumsum(steps)
    d_true = np.clip(d0 + drift * np.arange(s_true.size), -6.0, 6.0)
    px, py = offset_points(road, s_true, d_true)
    # the run's first sample must be unambiguous (not where the road passes within reach of itself)
    assume(other_branch_distance(road, px[:1], py[:1], s_true[:1])[0] > abs(d_true[0]) + 1.0)
    s, d = road.track(px, py)
    # the projection's precision (unchanged from the book's): its tangent refinement uses the grid
    # point's curvature, which across a segment joint is off by up to 1/R_MIN over one cell: |ds| <=
    # ds |d| / R_MIN there, under 1.5 cm at 6 m off the median
    tol = 1e-6 + road.ds * np.abs(d_true) / roads.R_MIN
    assert np.all(np.abs(s - s_true) <= tol), np.max(np.abs(s - s_true) - tol)
    np.testing.assert_allclose(d, d_true, atol=1e-4)
    # the brute-force nearest point of the road, wherever the answer is unambiguous, is the track's
    sb, db = brute_force(road, px, py)
    clear = other_branch_distance(road, px, py, s_true) > np.abs(d_true) + 1.0
    assert np.all(np.abs(s - sb)[clear] <= STEP / 2 + tol[clear] + 1e-9)
    gap = db[clear] - np.abs(d[clear])      # >= 0: no sample nearer; <= STEP / 2: the samples' resolution
    assert np.all(gap >= -1e-6 - JOINT_JUMP) and np.all(gap <= STEP / 2 + 1e-6)


@settings(max_examples=50, deadline=None)
@given(seed=seeds, px=st.floats(-3000, 3000), py=st.floats(-3000, 3000),
       hint=st.one_of(finite, st.floats(-100.0, 1100.0)), window=st.floats(0.5, 200.0))
def test_prop_project_is_a_local_nearest_point_and_global_when_far(seed, px, py, hint, window):
    road = test_road(seed)
    s, d = road.project(px, py, s_hint=hint, window=window)
    assert np.isfinite(s) and np.isfinite(d) and 0.0 <= s <= road.length
    dist = float(np.hypot(*(road.position(s) - [px, py])))
    assert abs(d) <= dist + 1e-6
    if 0.0 < s < road.length:
        assert abs(d) == pytest.approx(dist, rel=1e-5, abs=1e-5)       # the foot of a perpendicular
    ds_, pts = dense(road)
    near = np.abs(ds_ - s) <= 2.0
    assert dist <= np.hypot(pts[near, 0] - px, pts[near, 1] - py).min() + 1e-6   # a local minimum
    sb, db = brute_force(road, px, py)
    if db[0] > window:                                                   # farther than the window: global
        assert -1e-6 - JOINT_JUMP <= db[0] - dist <= STEP / 2 + 1e-6
    s_g, d_g = road.project(px, py)                                      # no hint: global
    assert -1e-6 - JOINT_JUMP <= db[0] - np.hypot(*(road.position(s_g) - [px, py])) <= STEP / 2 + 1e-6


@settings(max_examples=50, deadline=None)
@given(seed=seeds, x=hostile, y=hostile, hint=hostile, window=hostile, s=hostile, th=hostile)
def test_prop_road_kernels_never_read_out_of_bounds(seed, x, y, hint, window, s, th):
    road = test_road(seed)
    tab, ds = road.table, road.ds
    usable = np.isfinite(x) and np.isfinite(y) and abs(x) < 1e300 and abs(y) < 1e300
    for sd in (roads.project_point(tab, ds, x, y, hint, window), roads.project_global(tab, ds, x, y)):
        if usable:
            assert np.isfinite(sd[0]) and np.isfinite(sd[1]) and 0.0 <= sd[0] <= road.length
        elif not (np.isfinite(x) and np.isfinite(y)):
            assert np.isnan(sd[0]) and np.isnan(sd[1])
    pt = roads.point_at(tab, ds, s)
    assert np.all(np.isfinite(pt)) == bool(np.isfinite(s))
    out = np.empty(8)
    roads.view_into(tab, ds, s, 0.0, 0.0, th, 4, 100.0, out)
    assert np.all(np.isfinite(out)) == bool(np.isfinite(s) and np.isfinite(th))
    if usable:
        ss, dd = _kernels.track_trajectory(tab, ds, np.array([x, 0.0, x]), np.array([y, 0.0, y]), hint, window,
                              not np.isfinite(hint))
        assert np.all(np.isfinite(ss)) and np.all(np.isfinite(dd))
        assert np.all((ss >= 0) & (ss <= road.length))


@settings(max_examples=50, deadline=None)
@given(seed=seeds, s=st.lists(st.floats(-1e12, 1e12), min_size=1, max_size=20),
       state=st.lists(st.floats(-1e6, 1e6), min_size=6, max_size=6), n_r=st.integers(1, 12),
       hint=st.one_of(st.none(), st.floats(-1e9, 1e9)))
def test_prop_position_heading_view_are_finite(seed, s, state, n_r, hint):
    road = test_road(seed)
    assert np.isfinite(road.position(s)).all() and np.isfinite(road.heading(s)).all()
    assert np.isfinite(road.curvature(s)).all()
    z = road.view(state, n_r, s_hint=hint)
    assert z.shape == (2 * n_r,) and np.isfinite(z).all()
    inside = np.clip(np.asarray(s), 0.0, road.length)
    # beyond its ends the median continues straight along the end tangents
    beyond = np.asarray(s) - inside
    end = road.position(inside) + beyond[:, None] * np.column_stack([np.sin(road.heading(inside)),
                                                                     np.cos(road.heading(inside))])
    np.testing.assert_allclose(road.position(s), end, rtol=1e-9, atol=1e-6)


@settings(max_examples=50, deadline=None)
@given(v_xi=st.floats(-3, 3), v_eta=st.floats(0, 60), omega=st.floats(-1.5, 1.5), xy=st.floats(-1e4, 1e4),
       theta=st.floats(-7, 7), seed=st.integers(0, 2**31), T=st.integers(1, 150))
def test_prop_simulator_finite_from_physical_inputs(v_xi, v_eta, omega, xy, theta, seed, T):
    rng = np.random.default_rng(seed)
    u = np.column_stack([rng.uniform(-VP.delta_max, VP.delta_max, T), rng.uniform(VP.phi_min, VP.phi_max, T)])
    out = sim.integrate(u, [v_xi, v_eta, omega, xy, -xy, theta])
    assert out.shape == (T + 1, 6) and np.isfinite(out).all()


@settings(max_examples=50, deadline=None)
@given(state=st.lists(st.floats(-1e7, 1e7), min_size=6, max_size=6), dt=st.floats(1e-4, 5.0),
       delta=st.floats(-0.2, 0.2), phi=st.floats(-8000, 4000), T=st.integers(1, 60))
def test_prop_simulator_finite_or_names_the_blow_up(state, dt, delta, phi, T):
    try:
        out = sim.integrate(np.tile([delta, phi], (T, 1)), state, dt=dt)
    except ValueError as e:
        assert "blew up" in str(e) and "not finite" in str(e)
    else:
        assert np.isfinite(out).all()


@settings(max_examples=50, deadline=None)
@given(pick=st.floats(0.0, 1.0), mid_curve=st.booleans(),
       counts=st.tuples(*[st.integers(0, 4)] * 5), n_r=st.integers(0, 6), both=st.booleans())
def test_prop_input_vectors_of_a_run_cut_mid_road(pick, mid_curve, counts, n_r, both):
    assume(sum(counts) + n_r > 0)
    space = InputSpace(*counts, n_r, n_r if both else 0)
    run = larry_run()
    h = space.history
    T = len(run)
    pool = np.arange(1, T - h - 2)
    if mid_curve:
        pool = pool[np.abs(ROAD1.curvature(run.s[pool])) > 0]
    a = int(pool[int(pick * (pool.size - 1))])
    ob = other_branch_distance(ROAD1, run.x[a:a + 1], run.y[a:a + 1], run.s[a:a + 1])[0]
    assume(ob > abs(run.d_xi[a]) + 1.0)
    X_full, Y_full, _ = input_vectors(run, ROAD1, space)
    X_cut, Y_cut, k = input_vectors({c: run[c][a:] for c in COLUMNS}, ROAD1, space)
    np.testing.assert_array_equal(X_cut, X_full[a:])
    np.testing.assert_array_equal(Y_cut, Y_full[a:])
    assert k[0] == h - 1


@settings(max_examples=50, deadline=None)
@given(seed=seeds, where=st.lists(st.tuples(st.floats(0.0, 1.0), st.floats(-4.5, 4.5), st.floats(-0.3, 0.3),
                                            st.floats(0.0, 40.0)), min_size=1, max_size=4))
def test_prop_drive_starts_at_the_cars_own_place(seed, where):
    road = test_road(seed)
    s0 = np.array([w[0] for w in where]) * road.drive_length * 0.999
    d0 = np.array([w[1] for w in where])
    px, py = offset_points(road, s0, d0)
    assume(np.all(other_branch_distance(road, px, py, s0) > np.abs(d0) + 1.0))
    state0 = np.column_stack([np.zeros(len(where)), [w[3] for w in where], np.zeros(len(where)), px, py,
                              road.heading(s0) + [w[2] for w in where]])
    runs_ = control.drive(Hold(100.0), road, 3, state0=state0 if len(where) > 1 else state0[0])
    for c, run in enumerate(runs_):
        assert run.s[0] == pytest.approx(s0[c], abs=1e-6 + road.ds * abs(d0[c]) / roads.R_MIN)
        assert run.d_xi[0] == pytest.approx(d0[c], abs=1e-4)
        np.testing.assert_allclose(run.s, road.track(run.x, run.y)[0], atol=1e-9)


@settings(max_examples=50, deadline=None)
@given(delta=st.floats(-1.0, 1.0), phi=st.floats(-2e4, 2e4), fixed=st.one_of(st.none(), st.floats(-2e4, 2e4)),
       answer=st.tuples(st.floats(-1e3, 1e3), st.floats(-1e6, 1e6)))
def test_prop_first_step_controls_obey_the_limits(delta, phi, fixed, answer):
    road = roads.s_curve(120.0)
    pol = control.PolicyController(lambda z: answer, InputSpace(n_delta=1))
    u0_ok = abs(delta) <= VP.delta_max and VP.phi_min <= phi <= VP.phi_max
    fixed_ok = fixed is None or VP.phi_min <= fixed <= VP.phi_max
    try:
        (run,) = control.drive(pol, road, 4, v0=15.0, u0=[delta, phi], fixed_phi=fixed)
    except ValueError as e:
        assert not (u0_ok and fixed_ok)
        assert ("u0" in str(e)) if fixed_ok else ("fixed_phi" in str(e))
        return
    assert u0_ok and fixed_ok
    assert (run.delta[0], run.phi[0]) == (delta, phi)
    assert np.all(np.abs(run.delta) <= VP.delta_max)
    assert np.all((run.phi >= VP.phi_min) & (run.phi <= VP.phi_max))
    if fixed is not None:
        assert np.all(run.phi[1:] == fixed)


@settings(max_examples=50, deadline=None)
@given(X=st.lists(st.lists(finite, min_size=3, max_size=3), min_size=1, max_size=30))
def test_prop_normalizer_maps_finite_data_onto_the_unit_box(X):
    X = np.array(X)
    n = Normalizer().fit(X)
    Z = n.transform(X)
    # onto [-1, 1] up to the rounding of the centre (the book's formula, kept to the bit)
    tol = 1e-12 + 2 * np.finfo(float).eps * np.abs(n.center_) / n.scale_
    assert np.isfinite(Z).all() and np.all(np.abs(Z) <= 1.0 + tol)
    wide = np.flatnonzero(X.max(axis=0) / 2 - X.min(axis=0) / 2 > 1e-300)
    assert np.all(np.abs(Z[X.argmax(axis=0)[wide], wide] - 1.0) <= tol[wide])


@settings(max_examples=50, deadline=None)
@given(counts=st.tuples(*[st.integers(0, 30)] * 5), n_r=st.integers(0, 12), both=st.booleans())
def test_prop_input_space_labels_match_counts(counts, n_r, both):
    if sum(counts) + n_r * (2 if both else 1) == 0:
        with pytest.raises(ValueError):
            InputSpace(*counts, n_r, n_r if both else 0)
        return
    sp = InputSpace(*counts, n_r, n_r if both else 0)
    assert len(sp.labels()) == sp.n_in == sum(sp.counts)
