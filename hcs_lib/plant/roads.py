"""Roads of thesis section 2.2.2: random segment roads (eq 2-22), the s-curve, geometry.

A road is a tangent-continuous chain of straights ``{l, 0}`` and arcs ``{r, beta}``
(``beta < 0`` a left curve, ``beta > 0`` a right curve), 10 m wide.  Its median is
tabulated exactly on a uniform arc-length grid (``ds``), and every query —
position, heading, curvature, projection of a car, lateral offset ``d_xi``, the
body-relative view ``z`` of eq 2-24 — reads that table, from Python and from the
compiled closed-loop kernels alike.

Heading ``psi`` follows the simulator's convention (clockwise from world +y), so
the median's tangent is ``(sin psi, cos psi)`` and its right normal
``(cos psi, -sin psi)``; ``d_xi > 0`` means the car is right of the median.

Roads cross themselves (sweeps reach 180 deg), so a car is projected onto the
road only within a local arc-length window around its previous projection.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numba as nb
import numpy as np

__all__ = [
    "Road",
    "Segment",
    "generate_segments",
    "make_road",
    "s_curve",
    "ROAD_SEEDS",
    "ROAD_LENGTH",
    "ROAD_WIDTH",
    "HORIZON",
    "OFFROAD_DXI",
]

#: Road width (m) and the car's half-width is 1 m (section 2.2.2).
ROAD_WIDTH = 10.0
#: Visible horizon (m).
HORIZON = 100.0
#: Off road when |d_xi| exceeds this (m): the car's centre past the road edge.
OFFROAD_DXI = 5.0
#: Length of roads #1..#5 (m) when none is given: the thesis's 20 km.  (The book's experiments
#: choose their own, shorter in quick mode: :data:`hcs_lib.experiments.ROAD_LENGTH`.)
ROAD_LENGTH = 20000.0
#: Fixed seeds of roads #1..#5.
ROAD_SEEDS = {1: 101, 2: 202, 3: 303, 4: 404, 5: 505}

# Bounds of eq 2-22.
L_MIN, L_MAX = 100.0, 200.0
R_MIN, R_MAX = 100.0, 200.0
B_MIN, B_MAX = np.deg2rad(20.0), np.deg2rad(180.0)
P_CURVE_TO_STRAIGHT = 0.4


@dataclass(frozen=True)
class Segment:
    """One road segment: ``kind`` 'S' (straight, ``length``) or 'C' (arc of ``radius``, signed ``sweep`` rad)."""

    kind: str
    length: float
    radius: float = np.inf
    sweep: float = 0.0

    @property
    def curvature(self) -> float:
        return 0.0 if self.kind == "S" else float(np.sign(self.sweep) / self.radius)


def _straight(length):
    return Segment("S", float(length))


def _arc(radius, sweep):
    return Segment("C", float(radius * abs(sweep)), float(radius), float(sweep))


def generate_segments(length: float, rng: np.random.Generator, start=()) -> list[Segment]:
    """Random segments of eq 2-22 until their total length reaches ``length`` (m).

    The road opens with a straight unless ``start`` gives the opening segments.
    After a curve: a straight with probability 0.4, else a curve of the opposite
    direction; after a straight: a left or right curve with equal probability.
    """
    if not (np.isfinite(length) and length > 0):
        raise ValueError(f"length must be a positive number of metres, got {length!r}")
    segs = list(start) if start else [_straight(rng.uniform(L_MIN, L_MAX))]
    total = sum(s.length for s in segs)
    while total < length:
        prev = segs[-1]
        if prev.kind == "S":
            direction = 1.0 if rng.random() < 0.5 else -1.0
            nxt = _arc(rng.uniform(R_MIN, R_MAX), direction * rng.uniform(B_MIN, B_MAX))
        elif rng.random() < P_CURVE_TO_STRAIGHT:
            nxt = _straight(rng.uniform(L_MIN, L_MAX))
        else:
            nxt = _arc(rng.uniform(R_MIN, R_MAX), -np.sign(prev.sweep) * rng.uniform(B_MIN, B_MAX))
        segs.append(nxt)
        total += nxt.length
    return segs


@dataclass
class Road:
    """A road built from segments, tabulated on an arc-length grid of step ``ds`` (m).

    Attributes
    ----------
    segments : list of Segment
    s, x, y, psi, kappa : ndarray
        Arc length, median position, heading (rad, clockwise from +y) and signed
        curvature (1/m, > 0 to the right) on the grid.
    length : float
        Total length of the tabulated median (m); runs end ``HORIZON`` before it.
    """

    segments: list
    ds: float = 0.25
    name: str = ""
    width: float = ROAD_WIDTH
    s: np.ndarray = field(init=False, repr=False)
    x: np.ndarray = field(init=False, repr=False)
    y: np.ndarray = field(init=False, repr=False)
    psi: np.ndarray = field(init=False, repr=False)
    kappa: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        if not self.segments:
            raise ValueError("a road needs at least one segment")
        if not (np.isfinite(self.ds) and 0 < self.ds <= 5):
            raise ValueError(f"ds must be in (0, 5] m, got {self.ds!r}")
        ends = np.cumsum([seg.length for seg in self.segments])
        n = int(np.floor(ends[-1] / self.ds)) + 1
        s = np.arange(n) * self.ds
        x = np.empty(n)
        y = np.empty(n)
        psi = np.empty(n)
        kap = np.empty(n)
        x0 = y0 = p0 = 0.0
        start = 0.0
        for seg, end in zip(self.segments, ends):
            sel = (s >= start) & (s <= end) if end == ends[-1] else (s >= start) & (s < end)
            u = s[sel] - start
            k = seg.curvature
            if k == 0.0:
                x[sel] = x0 + u * np.sin(p0)
                y[sel] = y0 + u * np.cos(p0)
                psi[sel] = p0
            else:
                pp = p0 + k * u
                x[sel] = x0 + (np.cos(p0) - np.cos(pp)) / k
                y[sel] = y0 + (np.sin(pp) - np.sin(p0)) / k
                psi[sel] = pp
            kap[sel] = k
            u = seg.length
            if k == 0.0:
                x0, y0 = x0 + u * np.sin(p0), y0 + u * np.cos(p0)
            else:
                p1 = p0 + k * u
                x0, y0 = x0 + (np.cos(p0) - np.cos(p1)) / k, y0 + (np.sin(p1) - np.sin(p0)) / k
                p0 = p1
            start = end
        self._table = np.ascontiguousarray(np.stack([x, y, psi, kap], axis=1))
        self._table.setflags(write=False)
        self.s = s
        self.x, self.y, self.psi, self.kappa = (self._table[:, i] for i in range(4))
        self.length = float(s[-1])

    # ------------------------------------------------------------------ tables
    @property
    def table(self) -> np.ndarray:
        """The (n, 4) table ``[x, y, psi, kappa]`` the compiled kernels read (built once, read-only)."""
        return self._table

    @property
    def drive_length(self) -> float:
        """Arc length at which a run ends: the view of ``HORIZON`` metres must still fit."""
        return max(self.length - HORIZON, 0.0)

    def _check_s(self, s):
        s = np.asarray(s, dtype=np.float64)
        if not np.all(np.isfinite(s)):
            raise ValueError("arc length s contains NaN or infinite values")
        return s

    def position(self, s):
        """Median point(s) ``(x, y)`` at arc length(s) ``s`` (clipped to the road)."""
        s = self._check_s(s)
        out = np.empty(s.shape + (2,))
        tab = self.table
        flat = out.reshape(-1, 2)
        for i, si in enumerate(s.ravel()):
            flat[i] = point_at(tab, self.ds, si)
        return out

    def heading(self, s):
        """Median heading (rad, clockwise from +y) at arc length(s) ``s``."""
        s = self._check_s(s)
        idx = np.clip(np.floor(s / self.ds).astype(np.int64), 0, self.s.size - 1)
        return self.psi[idx] + self.kappa[idx] * (s - self.s[idx])

    def curvature(self, s):
        """Signed curvature (1/m, > 0 to the right) at arc length(s) ``s``."""
        s = self._check_s(s)
        idx = np.clip(np.floor(s / self.ds + 1e-9).astype(np.int64), 0, self.s.size - 1)
        return self.kappa[idx]

    # ------------------------------------------------------------ projection
    def project(self, x, y, s_hint=0.0, window=30.0):
        """Project a car at ``(x, y)`` onto the median near ``s_hint``.

        Only arc lengths within ``s_hint +- window`` metres are searched, so a
        self-crossing road projects onto the stretch the car is driving.

        Returns
        -------
        s, d_xi : float
            Arc length of the projection and signed lateral offset (m, > 0 right).
        """
        vals = np.array([x, y, s_hint, window], dtype=np.float64)
        if not np.all(np.isfinite(vals)):
            raise ValueError("x, y, s_hint and window must be finite")
        if window <= 0:
            raise ValueError(f"window must be positive, got {window!r}")
        s, d = project_point(self.table, self.ds, float(x), float(y), float(s_hint), float(window))
        return float(s), float(d)

    def track(self, x, y, s0=0.0, window=30.0):
        """Project a whole trajectory, each sample near the previous one's projection.

        Returns arrays ``s`` and ``d_xi`` of the same length as ``x``.
        """
        x = np.asarray(x, dtype=np.float64)
        y = np.asarray(y, dtype=np.float64)
        if x.shape != y.shape or x.ndim != 1:
            raise ValueError(f"x and y must be 1-D arrays of equal length, got {x.shape}, {y.shape}")
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
            raise ValueError("x and y contain NaN or infinite values")
        return _track(self.table, self.ds, x, y, float(s0), float(window))

    def view(self, state, n_r, s_hint=0.0, horizon=HORIZON):
        """Body-relative view ``z = (r_x(1..n_r), r_y(1..n_r))`` of eq 2-24.

        The ``n_r`` median points lie ``horizon * i / n_r`` metres (i = 1..n_r)
        ahead of the car's projection, in body coordinates: ``r_x`` to the right,
        ``r_y`` forward.
        """
        st = np.asarray(state, dtype=np.float64)
        if st.shape != (6,):
            raise ValueError(f"state must be (v_xi, v_eta, omega, x, y, theta), shape (6,), got {st.shape}")
        if int(n_r) != n_r or n_r < 1:
            raise ValueError(f"n_r must be a positive integer, got {n_r!r}")
        s, _ = self.project(st[3], st[4], s_hint)
        out = np.empty(2 * int(n_r))
        view_into(self.table, self.ds, s, st[3], st[4], st[5], int(n_r), float(horizon), out)
        return out


# ------------------------------------------------------------------ kernels
@nb.njit(cache=True)
def point_at(tab, ds, s):
    """Exact median point at arc length s (within the arc of the grid cell)."""
    n = tab.shape[0]
    if s <= 0.0:
        i = 0
    else:
        i = int(s / ds)
        if i > n - 1:
            i = n - 1
    u = s - i * ds
    x0 = tab[i, 0]
    y0 = tab[i, 1]
    p0 = tab[i, 2]
    k = tab[i, 3]
    out = np.empty(2)
    if abs(k) < 1e-12 or i == n - 1 and u > 0:
        out[0] = x0 + u * np.sin(p0)
        out[1] = y0 + u * np.cos(p0)
    else:
        pp = p0 + k * u
        out[0] = x0 + (np.cos(p0) - np.cos(pp)) / k
        out[1] = y0 + (np.sin(pp) - np.sin(p0)) / k
    return out


@nb.njit(cache=True)
def project_point(tab, ds, x, y, s_hint, window):
    n = tab.shape[0]
    i0 = int((s_hint - window) / ds)
    i1 = int((s_hint + window) / ds) + 1
    if i0 < 0:
        i0 = 0
    if i1 > n - 1:
        i1 = n - 1
    best = 1e300
    ib = i0
    for i in range(i0, i1 + 1):
        dx = x - tab[i, 0]
        dy = y - tab[i, 1]
        d2 = dx * dx + dy * dy
        if d2 < best:
            best = d2
            ib = i
    # Refine: along the tangent at the nearest grid point, within one cell each way.
    p = tab[ib, 2]
    dx = x - tab[ib, 0]
    dy = y - tab[ib, 1]
    u = dx * np.sin(p) + dy * np.cos(p)
    if u > ds:
        u = ds
    elif u < -ds:
        u = -ds
    s = ib * ds + u
    if s < 0.0:
        s = 0.0
    k = tab[ib, 3]
    for _ in range(2):  # Newton refinement along the local tangent (exact on straights)
        pt = point_at(tab, ds, s)
        ps = p + k * (s - ib * ds)
        du = (x - pt[0]) * np.sin(ps) + (y - pt[1]) * np.cos(ps)
        s = s + du
        if s < 0.0:
            s = 0.0
    pt = point_at(tab, ds, s)
    ps = p + k * (s - ib * ds)
    d = (x - pt[0]) * np.cos(ps) - (y - pt[1]) * np.sin(ps)
    return s, d


@nb.njit(cache=True)
def _track(tab, ds, x, y, s0, window):
    n = x.shape[0]
    s_out = np.empty(n)
    d_out = np.empty(n)
    s = s0
    for t in range(n):
        s, d = project_point(tab, ds, x[t], y[t], s, window)
        s_out[t] = s
        d_out[t] = d
    return s_out, d_out


@nb.njit(cache=True)
def to_body(px, py, x, y, th):
    """World point -> body coordinates (r_x right, r_y forward) of a car at (x, y, th)."""
    dx = px - x
    dy = py - y
    c = np.cos(th)
    sn = np.sin(th)
    return dx * c - dy * sn, dx * sn + dy * c


@nb.njit(cache=True)
def view_into(tab, ds, s, x, y, th, n_r, horizon, out):
    for i in range(n_r):
        pt = point_at(tab, ds, s + horizon * (i + 1) / n_r)
        rx, ry = to_body(pt[0], pt[1], x, y, th)
        out[i] = rx
        out[n_r + i] = ry


# ------------------------------------------------------------------ the roads
_ROAD_CACHE: dict = {}


def make_road(k: int, length: float | None = None) -> Road:
    """Road #k of the thesis (k = 1..5): #1-#3 data collection, #4 cross-validation, #5 test.

    Each is generated from a fixed seed (``ROAD_SEEDS``) and is ``length`` metres
    of drivable road (``ROAD_LENGTH`` by default: 20 km) plus
    the horizon.  Road #5 begins, by construction, with the s-curve of radii 117 m
    and 123 m noted under Fig. 4-15.
    """
    if k not in ROAD_SEEDS:
        raise ValueError(f"road number must be one of {sorted(ROAD_SEEDS)}, got {k!r}")
    length = ROAD_LENGTH if length is None else float(length)
    key = (k, length)
    if key not in _ROAD_CACHE:
        rng = np.random.default_rng(ROAD_SEEDS[k])
        start = ()
        if k == 5:
            start = (
                _straight(rng.uniform(L_MIN, L_MAX)),
                _arc(117.0, rng.uniform(np.deg2rad(60), B_MAX)),
                _arc(123.0, -rng.uniform(np.deg2rad(60), B_MAX)),
            )
        segs = generate_segments(length + HORIZON + 1.0, rng, start)
        _ROAD_CACHE[key] = Road(segs, name=f"road #{k}")
    return _ROAD_CACHE[key]


def s_curve(radius: float, sweep_deg: float = 90.0, lead_in: float = 100.0, lead_out: float = 150.0) -> Road:
    """The s-curve test road of Fig. 4-11: a straight, a right arc, a left arc, a straight.

    Both arcs have radius ``radius`` (m) and sweep ``sweep_deg``; the thesis's
    stability profiles vary ``radius`` over 90..250 m.
    """
    vals = (radius, sweep_deg, lead_in, lead_out)
    if not all(np.isfinite(v) and v > 0 for v in vals):
        raise ValueError(f"radius, sweep_deg, lead_in and lead_out must be positive, got {vals}")
    if sweep_deg > 180:
        raise ValueError(f"sweep_deg must be at most 180, got {sweep_deg!r}")
    b = np.deg2rad(sweep_deg)
    segs = [_straight(lead_in), _arc(radius, b), _arc(radius, -b), _straight(lead_out + HORIZON)]
    return Road(segs, name=f"s-curve r={radius:g} m")


@nb.njit(cache=True)
def _views(tab, ds, s, x, y, th, n_r, horizon):
    n = s.shape[0]
    out = np.empty((n, 2 * n_r))
    for t in range(n):
        view_into(tab, ds, s[t], x[t], y[t], th[t], n_r, horizon, out[t])
    return out


def road_views(road: Road, x, y, theta, s, n_r: int, horizon: float = HORIZON) -> np.ndarray:
    """The view ``z`` of eq 2-24 for every sample of a trajectory.

    ``s`` is each sample's projection (from :meth:`Road.track`).  Returns an
    array of shape (T, 2 n_r): columns ``r_x(1..n_r)`` then ``r_y(1..n_r)``.
    """
    arrs = [np.ascontiguousarray(a, dtype=np.float64) for a in (x, y, theta, s)]
    if len({a.shape for a in arrs}) != 1 or arrs[0].ndim != 1:
        raise ValueError("x, y, theta and s must be 1-D arrays of equal length")
    if not all(np.all(np.isfinite(a)) for a in arrs):
        raise ValueError("x, y, theta and s must be finite")
    if int(n_r) != n_r or n_r < 1:
        raise ValueError(f"n_r must be a positive integer, got {n_r!r}")
    return _views(road.table, road.ds, arrs[3], arrs[0], arrs[1], arrs[2], int(n_r), float(horizon))
