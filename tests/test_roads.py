"""Road generation (eq 2-22), geometry queries, projection and the road view."""
import numpy as np
import pytest

from hcs_lib.plant import _kernels, roads
from hcs_lib.plant.roads import Road, Segment


def test_tangent_and_position_continuity():
    r = roads.make_road(1, 5000.0)
    step = np.hypot(np.diff(r.x), np.diff(r.y))
    # consecutive grid points are one chord of ds apart (never a jump at a segment joint)
    np.testing.assert_allclose(step, r.ds, atol=1e-6)
    dpsi = np.diff(r.psi)
    assert np.max(np.abs(dpsi)) <= r.ds / roads.R_MIN + 1e-9
    # the heading is the direction of travel
    mid_dir = np.arctan2(np.diff(r.x), np.diff(r.y))
    mid_psi = r.psi[:-1] + 0.5 * dpsi
    assert np.max(np.abs(np.angle(np.exp(1j * (mid_dir - mid_psi))))) < 1e-3


def test_segment_bounds_and_alternation():
    for seed in range(30):
        segs = roads.generate_segments(20000.0, np.random.default_rng(seed))
        assert sum(s.length for s in segs) >= 20000.0
        for a, b in zip(segs[:-1], segs[1:]):
            assert not (a.kind == "S" and b.kind == "S")
            if a.kind == "C" and b.kind == "C":
                assert np.sign(a.sweep) == -np.sign(b.sweep)
        for s in segs:
            if s.kind == "S":
                assert 100 <= s.length <= 200
            else:
                assert 100 <= s.radius <= 200
                assert np.deg2rad(20) <= abs(s.sweep) <= np.deg2rad(180)


def test_transition_frequencies():
    c2s = c = s2r = s = 0
    for seed in range(300):
        segs = roads.generate_segments(20000.0, np.random.default_rng(seed))
        for a, b in zip(segs[:-1], segs[1:]):
            if a.kind == "C":
                c += 1
                c2s += b.kind == "S"
            else:
                s += 1
                s2r += b.sweep > 0
    # binomial standard errors are about 0.004 and 0.006 for these counts
    assert c2s / c == pytest.approx(0.4, abs=0.02)
    assert s2r / s == pytest.approx(0.5, abs=0.03)


def test_roads_fixed_and_distinct():
    a = roads.make_road(2, 3000.0)
    b = Road(roads.generate_segments(3000.0 + roads.HORIZON + 1.0, np.random.default_rng(roads.ROAD_SEEDS[2])))
    np.testing.assert_array_equal(a.x, b.x)
    assert not np.allclose(roads.make_road(1, 3000.0).x[:1000], a.x[:1000])


def test_road5_starts_with_s_curve():
    r = roads.make_road(5)
    s1, s2 = r.segments[1], r.segments[2]
    assert r.segments[0].kind == "S"
    assert (s1.radius, s2.radius) == (117.0, 123.0)
    assert np.sign(s1.sweep) == -np.sign(s2.sweep)


def test_curvature_and_heading_queries():
    r = Road([Segment("S", 100.0), Segment("C", 100 * np.pi / 2, 100.0, np.pi / 2), Segment("S", 300.0)])
    assert r.curvature(50.0) == 0.0
    assert r.curvature(150.0) == pytest.approx(0.01)
    assert r.heading(100 + 100 * np.pi / 2 + 10) == pytest.approx(np.pi / 2)
    # quarter circle to the right: ends 100 m right of and 100 m above its start
    end = r.position(100 + 100 * np.pi / 2)
    assert end[0] == pytest.approx(100.0, abs=1e-6) and end[1] == pytest.approx(200.0, abs=1e-6)


def test_projection_on_self_crossing_road():
    # a loop that crosses itself: straight up, a 270 deg right loop, ... passes x=0 again
    segs = [Segment("S", 300.0), Segment("C", 100 * 1.5 * np.pi, 100.0, 1.5 * np.pi), Segment("S", 400.0)]
    r = Road(segs)
    # find a crossing: a point of the last straight close to the first straight
    s_late = r.s[r.s > 300 + 100 * 1.5 * np.pi + 50]
    pts = r.position(s_late)
    j = np.argmin(np.abs(pts[:, 0]))   # where the last straight crosses x = 0
    cross = pts[j]
    s_cross_late = s_late[j]
    s_cross_early = cross[1]           # the first straight runs along x = 0 from y = 0
    assert abs(s_cross_late - s_cross_early) > 200
    # a car 1.5 m right of the crossing point, driving the late branch
    psi = r.heading(s_cross_late)
    car = cross + 1.5 * np.array([np.cos(psi), -np.sin(psi)])
    s_l, d_l = r.project(*car, s_hint=s_cross_late - 5)
    assert s_l == pytest.approx(s_cross_late, abs=0.01)
    assert d_l == pytest.approx(1.5, abs=1e-6)
    # the same point, driving the early branch, projects onto the early branch
    s_e, d_e = r.project(*car, s_hint=s_cross_early - 5)
    assert s_e == pytest.approx(s_cross_early + np.dot(car - cross, [0, 1]), abs=0.01)
    assert abs(s_e - s_l) > 200


def test_track_follows_a_drive_through_a_crossing():
    segs = [Segment("S", 300.0), Segment("C", 100 * 1.5 * np.pi, 100.0, 1.5 * np.pi), Segment("S", 400.0)]
    r = Road(segs)
    s_true = np.linspace(0, r.length - 1, 4000)
    p = r.position(s_true)
    s, d = r.track(p[:, 0], p[:, 1])
    np.testing.assert_allclose(s, s_true, atol=1e-3)
    np.testing.assert_allclose(d, 0.0, atol=1e-6)


def test_view_body_frame():
    r = Road([Segment("S", 400.0)])
    # car at the start, on the median, heading straight along the road
    z = r.view([0, 20, 0, 0.0, 0.0, 0.0], 4)
    np.testing.assert_allclose(z[:4], 0.0, atol=1e-9)
    np.testing.assert_allclose(z[4:], [25, 50, 75, 100], atol=1e-9)
    # car 2 m right of the median: the median appears 2 m to the left
    z = r.view([0, 20, 0, 2.0, 0.0, 0.0], 4)
    np.testing.assert_allclose(z[:4], -2.0, atol=1e-9)
    # car yawed 0.1 rad right: median points drift left with distance
    z = r.view([0, 20, 0, 0.0, 0.0, 0.1], 2)
    np.testing.assert_allclose(z[:2], -np.array([50, 100]) * np.sin(0.1), atol=1e-9)


def test_bad_inputs():
    with pytest.raises(ValueError):
        roads.make_road(6)
    with pytest.raises(ValueError):
        roads.s_curve(-5)
    r = roads.s_curve(150)
    with pytest.raises(ValueError):
        r.project(np.nan, 0.0)
    with pytest.raises(ValueError):
        r.view(np.zeros(5), 3)
    with pytest.raises(ValueError):
        r.view(np.zeros(6), 0)
    with pytest.raises(ValueError):
        Road([])


def _window_oracle(tab, ds, x, y, s_hint, window):
    """project_point as a plain scan of every grid point of the window (NumPy), then the same checks."""
    n = tab.shape[0]
    a, b = (s_hint - window) / ds, (s_hint + window) / ds
    i0 = (n - 1 if a >= n - 1 else int(a)) if a > 0.0 else 0
    i1 = n - 1 if b >= n - 1 else (int(b) + 1 if b > -1.0 else -1)
    d2 = (x - tab[:, 0]) ** 2 + (y - tab[:, 1]) ** 2          # the kernel's own sum: dx*dx + dy*dy
    ok = i1 >= i0
    if ok:
        ib = i0 + int(np.argmin(d2[i0:i1 + 1]))                # the first of equals
        best = d2[ib]
        ok = best <= window * window and not (ib == i0 and ib > 0 and d2[ib - 1] < best) \
            and not (ib == i1 and ib < n - 1 and d2[ib + 1] < best)
    if not ok:
        ib = int(np.argmin(d2))
    return _kernels.refine(tab, ds, x, y, ib)


def test_the_windowed_projection_is_the_plain_scan_bit_for_bit():
    """project_point reads only the blocks of its window that could hold the nearest grid point: the
    same (s, d_xi) as scanning every point, for points on, near and far from the road, with windows
    cut by the road's ends, and for grid points equally near (a point on the normal of a straight)."""
    rng = np.random.default_rng(7)
    for road in (roads.make_road(4, 3000.0), roads.s_curve(50.0), roads.s_curve(200.0)):
        tab, ds = road.table, road.ds
        L = (len(tab) - 1) * ds
        for _ in range(400):
            s0 = rng.uniform(-50.0, L + 50.0)
            i = int(np.clip(s0 / ds, 0, len(tab) - 1))
            off = rng.choice([0.0, 0.5, 3.0, 25.0, 40.0, 400.0])
            x = tab[i, 0] + off * rng.normal()
            y = tab[i, 1] + off * rng.normal()
            s_hint = s0 + rng.choice([0.0, 5.0, -29.0, 31.0, 200.0])
            got = roads.project_point(tab, ds, x, y, s_hint, 30.0)
            want = _window_oracle(tab, ds, x, y, s_hint, 30.0)
            assert got == want, (road.name, x, y, s_hint)
    # ties: halfway between two grid points of a straight, the first of the two is the one refined
    st = roads.make_road(1, 2000.0)
    tab, ds = st.table, st.ds
    k = next(j for j in range(1, len(tab) - 1) if tab[j, 3] == 0.0 and tab[j + 1, 3] == 0.0)
    x, y = (tab[k, 0] + tab[k + 1, 0]) / 2, (tab[k, 1] + tab[k + 1, 1]) / 2
    assert roads.project_point(tab, ds, x, y, k * ds, 30.0) == _window_oracle(tab, ds, x, y, k * ds, 30.0)
