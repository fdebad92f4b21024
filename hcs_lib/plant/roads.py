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
road within a local arc-length window around its previous projection.  Where that
window cannot hold the answer (the car is farther from the road than the window, or
the nearest point of the window lies on its edge, or the hint lies off the road) the
projection falls back to an exact global search of the whole table, and a trajectory
(:meth:`Road.track`) starts from the global nearest point of its own first sample, so
runs that start mid-road are tracked as well as those that start at the road's start.
Every index the compiled kernels read is bounds-checked; beyond its ends the median
continues straight along its end tangents.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..base import check_int, check_real, check_size
from ._kernels import (
    HORIZON,
    PROJECTION_WINDOW,
    positions,
    project_global,
    project_point,
    track_trajectory,
    view_into,
    views,
)
from ._kernels import nearest_index as nearest_index
from ._kernels import point_at as point_at
from ._kernels import to_body as to_body

__all__ = [
    "Road",
    "Segment",
    "generate_segments",
    "make_road",
    "s_curve",
    "road_views",
    "ROAD_SEEDS",
    "ROAD_LENGTH",
    "ROAD_WIDTH",
    "HORIZON",
    "MAX_HORIZON",
    "PROJECTION_WINDOW",
    "OFFROAD_DXI",
    "MAX_LENGTH",
]

#: Road width (m) and the car's half-width is 1 m (section 2.2.2).
ROAD_WIDTH = 10.0
# HORIZON, the visible horizon (m), is the compiled kernels' own (``_kernels.HORIZON``), re-exported here.
#: The farthest a road view may look (m): 10 km, half the book's roads (a horizon of 1e19 m is a mistake).
MAX_HORIZON = 10_000.0
#: Off road when |d_xi| exceeds this (m): the car's centre past the road edge.
OFFROAD_DXI = 5.0
#: Length of roads #1..#5 (m) when none is given: the thesis's 20 km.  (The book's experiments
#: choose their own, shorter in quick mode: :data:`hcs_lib.experiments.ROAD_LENGTH`.)
ROAD_LENGTH = 20000.0
#: Fixed seeds of roads #1..#5.
ROAD_SEEDS = {1: 101, 2: 202, 3: 303, 4: 404, 5: 505}
#: Longest road :func:`make_road` and :func:`generate_segments` build (m): 1000 km, fifty
#: times the thesis's roads (its table is 4 million rows of 32 bytes).
MAX_LENGTH = 1e6
#: Most rows a road's table may have (a longer road needs a coarser ``ds``).
MAX_TABLE_ROWS = 40_000_000

# Bounds of eq 2-22.
L_MIN, L_MAX = 100.0, 200.0
R_MIN, R_MAX = 100.0, 200.0
B_MIN, B_MAX = np.deg2rad(20.0), np.deg2rad(180.0)
P_CURVE_TO_STRAIGHT = 0.4


def _scalar(name, v):
    """A finite real number (Python or NumPy, or a 0-d array) as a float; TypeError/ValueError naming ``name``."""
    if isinstance(v, np.ndarray) and v.ndim == 0:
        v = v.item()
    return check_real(name, v)


@dataclass(frozen=True)
class Segment:
    """One road segment: ``kind`` 'S' (straight, ``length``) or 'C' (arc of ``radius``, signed ``sweep`` rad).

    ``length`` (m, > 0) is the segment's extent along the median; an arc's ``radius``
    (m, > 0) and the sign of its ``sweep`` (< 0 left, > 0 right, never 0) give its
    curvature.  Invalid segments raise ``ValueError``/``TypeError`` here, so a road's
    table is always finite.
    """

    kind: str
    length: float
    radius: float = np.inf
    sweep: float = 0.0

    def __post_init__(self):
        if not isinstance(self.kind, str) or self.kind not in ("S", "C"):
            raise ValueError(f"Segment.kind must be 'S' (a straight) or 'C' (an arc), got {self.kind!r}")
        check_real("Segment.length", self.length, low=0.0, low_open=True)
        if self.kind == "C":
            check_real("Segment.radius", self.radius, low=0.0, low_open=True)
            if check_real("Segment.sweep", self.sweep) == 0.0:
                raise ValueError("Segment.sweep of an arc must be non-zero (rad, < 0 left, > 0 right); "
                                 "a segment without a turn is kind 'S'")

    @property
    def curvature(self) -> float:
        return 0.0 if self.kind == "S" else float(np.sign(self.sweep) / self.radius)


def _straight(length):
    return Segment("S", float(length))


def _arc(radius, sweep):
    return Segment("C", float(radius * abs(sweep)), float(radius), float(sweep))


def _p_straight(p):
    """The curve-to-straight probability: ``p``, or :data:`P_CURVE_TO_STRAIGHT` as it is now."""
    return P_CURVE_TO_STRAIGHT if p is None else check_real("p_curve_to_straight", p, low=0.0, high=1.0)


def generate_segments(length: float, rng: np.random.Generator, start=(), p_curve_to_straight: float | None = None
                      ) -> list[Segment]:
    """Random segments of eq 2-22 until their total length reaches ``length`` (m, at most :data:`MAX_LENGTH`).

    The road opens with a straight unless ``start`` gives the opening segments.
    After a curve: a straight with probability ``p_curve_to_straight`` (default
    :data:`P_CURVE_TO_STRAIGHT`, 0.4, read at call time), else a curve of the opposite
    direction; after a straight: a left or right curve with equal probability.
    """
    length = check_real("length", length, low=0.0, high=MAX_LENGTH + HORIZON + 1.0, low_open=True)
    p_straight = _p_straight(p_curve_to_straight)
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy.random.Generator (np.random.default_rng(seed)), got {type(rng).__name__}")
    segs = list(start) if start else [_straight(rng.uniform(L_MIN, L_MAX))]
    for i, seg in enumerate(segs):
        if not isinstance(seg, Segment):
            raise TypeError(f"start[{i}] must be a Segment, got {type(seg).__name__}")
    total = sum(s.length for s in segs)
    while total < length:
        prev = segs[-1]
        if prev.kind == "S":
            direction = 1.0 if rng.random() < 0.5 else -1.0
            nxt = _arc(rng.uniform(R_MIN, R_MAX), direction * rng.uniform(B_MIN, B_MAX))
        elif rng.random() < p_straight:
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
        if isinstance(self.segments, (str, bytes, Segment)) or not hasattr(self.segments, "__iter__"):
            raise TypeError(f"segments must be a list of Segment, got {type(self.segments).__name__}")
        self.segments = list(self.segments)
        if not self.segments:
            raise ValueError("a road needs at least one segment")
        for i, seg in enumerate(self.segments):
            if not isinstance(seg, Segment):
                raise TypeError(f"segments[{i}] must be a Segment, got {type(seg).__name__}")
        check_real("ds", self.ds, low=0.0, high=5.0, low_open=True)
        ends = np.cumsum([seg.length for seg in self.segments])
        if not np.isfinite(ends[-1]) or ends[-1] / self.ds >= MAX_TABLE_ROWS:
            raise ValueError(f"a road of {ends[-1]:.6g} m at ds={self.ds} m needs more than {MAX_TABLE_ROWS} table "
                             "rows: use a shorter road or a larger ds")
        n = int(np.floor(ends[-1] / self.ds)) + 1
        s = np.arange(n) * self.ds
        x = np.empty(n)
        y = np.empty(n)
        psi = np.empty(n)
        kap = np.empty(n)
        x0 = y0 = p0 = 0.0
        start = 0.0
        last = len(self.segments) - 1
        for j, (seg, end) in enumerate(zip(self.segments, ends)):
            # the grid points of this segment: s in [start, end), the last segment's end included
            # (s is sorted, so a binary search finds them: building the table is linear in its length)
            sel = slice(int(np.searchsorted(s, start, "left")),
                        int(np.searchsorted(s, end, "right" if j == last else "left")))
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

    def _check_s(self, s, name="s"):
        try:
            s = np.asarray(s, dtype=np.float64)
        except (TypeError, ValueError):
            raise TypeError(f"arc length {name} must be a number or an array of numbers, got {s!r}") from None
        if not np.all(np.isfinite(s)):
            raise ValueError(f"arc length {name} contains NaN or infinite values")
        return s

    def _cell(self, s):
        """Grid index of each arc length (clamped to the table before any conversion to int)."""
        return np.floor(np.clip(s / self.ds, 0, self.s.size - 1)).astype(np.int64)

    def position(self, s):
        """Median point(s) ``(x, y)`` at arc length(s) ``s``; beyond its ends the median continues straight."""
        s = self._check_s(s)
        flat = positions(self.table, self.ds, np.ascontiguousarray(s.reshape(-1)))
        return flat.reshape(s.shape + (2,))

    def heading(self, s):
        """Median heading (rad, clockwise from +y) at arc length(s) ``s`` (constant beyond the ends)."""
        s = self._check_s(s)
        idx = self._cell(s)
        k = np.where((s < 0) | (s > self.length), 0.0, self.kappa[idx])
        return self.psi[idx] + k * (s - self.s[idx])

    def curvature(self, s):
        """Signed curvature (1/m, > 0 to the right) at arc length(s) ``s`` (the end cells' beyond the ends)."""
        s = self._check_s(s)
        idx = np.floor(np.clip(s / self.ds + 1e-9, 0, self.s.size - 1)).astype(np.int64)
        return self.kappa[idx]

    # ------------------------------------------------------------ projection
    def project(self, x, y, s_hint=None, window=PROJECTION_WINDOW):
        """Project a car at ``(x, y)`` onto the median: its arc length ``s`` and lateral offset ``d_xi``.

        With ``s_hint`` only arc lengths within ``s_hint +- window`` metres are searched,
        so a self-crossing road projects onto the stretch the car is driving; where that
        window cannot hold the answer (the point is farther than ``window`` from every
        point of it, or its nearest point lies on the window's edge, or the window lies
        off the road) the whole road is searched.  Without ``s_hint`` (the default) the
        answer is the nearest point of the whole road.

        Returns
        -------
        s, d_xi : float
            Arc length of the projection (in [0, length]) and signed lateral offset
            (m, > 0 right of the median's tangent there).
        """
        x = _scalar("x", x)
        y = _scalar("y", y)
        window = check_real("window", window, low=0.0, low_open=True)
        if s_hint is None:
            s, d = project_global(self.table, self.ds, x, y)
        else:
            s, d = project_point(self.table, self.ds, x, y, _scalar("s_hint", s_hint), window)
        return float(s), float(d)

    def track(self, x, y, s0=None, window=PROJECTION_WINDOW):
        """Project a whole trajectory, each sample near the previous one's projection.

        The first sample is projected near ``s0`` or, by default, onto the nearest point
        of the whole road, so a run may start anywhere on it.  Returns arrays ``s`` and
        ``d_xi`` of the same length as ``x``.
        """
        x = np.ascontiguousarray(x, dtype=np.float64)
        y = np.ascontiguousarray(y, dtype=np.float64)
        if x.shape != y.shape or x.ndim != 1:
            raise ValueError(f"x and y must be 1-D arrays of equal length, got {x.shape}, {y.shape}")
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
            raise ValueError("x and y contain NaN or infinite values")
        window = check_real("window", window, low=0.0, low_open=True)
        start = 0.0 if s0 is None else _scalar("s0", s0)
        return track_trajectory(self.table, self.ds, x, y, start, window, s0 is None)

    def view(self, state, n_r, s_hint=None, horizon=HORIZON):
        """Body-relative view ``z = (r_x(1..n_r), r_y(1..n_r))`` of eq 2-24.

        The ``n_r`` median points lie ``horizon * i / n_r`` metres (i = 1..n_r)
        ahead of the car's projection (see :meth:`project` for ``s_hint``), in body
        coordinates: ``r_x`` to the right, ``r_y`` forward.
        """
        st = np.asarray(state, dtype=np.float64)
        if st.shape != (6,):
            raise ValueError(f"state must be (v_xi, v_eta, omega, x, y, theta), shape (6,), got {st.shape}")
        if not np.all(np.isfinite(st)):
            raise ValueError("state contains NaN or infinite values")
        n_r = check_int("n_r", n_r, low=1)
        check_size("the road view (2 n_r numbers)", (2, n_r))
        horizon = check_real("horizon", horizon, low=0.0, low_open=True, high=MAX_HORIZON)
        s, _ = self.project(st[3], st[4], s_hint)
        out = np.empty(2 * n_r)
        view_into(self.table, self.ds, s, st[3], st[4], st[5], n_r, horizon, out)
        return out


# ------------------------------------------------------------------ the roads
_ROAD_CACHE: dict = {}


def make_road(k: int, length: float | None = None, p_curve_to_straight: float | None = None) -> Road:
    """Road #k of the thesis (k = 1..5): #1-#3 data collection, #4 cross-validation, #5 test.

    Each is generated from a fixed seed (``ROAD_SEEDS``) and is ``length`` metres
    (> 0, at most :data:`MAX_LENGTH`) of drivable road (``ROAD_LENGTH`` by default: 20 km) plus
    the horizon.  Road #5 begins, by construction, with the s-curve of radii 117 m
    and 123 m noted under Fig. 4-15.  ``p_curve_to_straight`` is the rule of
    :func:`generate_segments` (default :data:`P_CURVE_TO_STRAIGHT`, read at call time).
    Building a road takes time linear in its length.
    """
    try:
        known = not isinstance(k, bool) and k in ROAD_SEEDS
    except TypeError:   # unhashable
        known = False
    if not known:
        raise ValueError(f"road number must be one of {sorted(ROAD_SEEDS)}, got {k!r}")
    k = int(k)
    length = ROAD_LENGTH if length is None else check_real("length", length, low=0.0, high=MAX_LENGTH, low_open=True)
    p_straight = _p_straight(p_curve_to_straight)
    key = (k, length, p_straight)
    if key not in _ROAD_CACHE:
        rng = np.random.default_rng(ROAD_SEEDS[k])
        start = ()
        if k == 5:
            start = (
                _straight(rng.uniform(L_MIN, L_MAX)),
                _arc(117.0, rng.uniform(np.deg2rad(60), B_MAX)),
                _arc(123.0, -rng.uniform(np.deg2rad(60), B_MAX)),
            )
        segs = generate_segments(length + HORIZON + 1.0, rng, start, p_straight)
        _ROAD_CACHE[key] = Road(segs, name=f"road #{k}")
    return _ROAD_CACHE[key]


def s_curve(radius: float, sweep_deg: float = 90.0, lead_in: float = 100.0, lead_out: float = 150.0) -> Road:
    """The s-curve test road of Fig. 4-11: a straight, a right arc, a left arc, a straight.

    Both arcs have radius ``radius`` (m) and sweep ``sweep_deg``; the thesis's
    stability profiles vary ``radius`` over 90..250 m.
    """
    radius = check_real("radius", radius, low=0.0, high=MAX_LENGTH, low_open=True)
    sweep_deg = check_real("sweep_deg", sweep_deg, low=0.0, high=180.0, low_open=True)
    lead_in = check_real("lead_in", lead_in, low=0.0, high=MAX_LENGTH, low_open=True)
    lead_out = check_real("lead_out", lead_out, low=0.0, high=MAX_LENGTH, low_open=True)
    b = np.deg2rad(sweep_deg)
    segs = [_straight(lead_in), _arc(radius, b), _arc(radius, -b), _straight(lead_out + HORIZON)]
    return Road(segs, name=f"s-curve r={radius:g} m")


def road_views(road: Road, x, y, theta, s, n_r: int, horizon: float = HORIZON) -> np.ndarray:
    """The view ``z`` of eq 2-24 for every sample of a trajectory.

    ``s`` is each sample's projection (from :meth:`Road.track`).  Returns an
    array of shape (T, 2 n_r): columns ``r_x(1..n_r)`` then ``r_y(1..n_r)``.
    """
    if not isinstance(road, Road):
        raise TypeError(f"road must be a hcs_lib.plant.roads.Road, got {type(road).__name__}")
    arrs = [np.ascontiguousarray(a, dtype=np.float64) for a in (x, y, theta, s)]
    if len({a.shape for a in arrs}) != 1 or arrs[0].ndim != 1:
        raise ValueError("x, y, theta and s must be 1-D arrays of equal length")
    if not all(np.all(np.isfinite(a)) for a in arrs):
        raise ValueError("x, y, theta and s must be finite")
    n_r = check_int("n_r", n_r, low=1)
    horizon = check_real("horizon", horizon, low=0.0, low_open=True)
    return views(road.table, road.ds, arrs[3], arrs[0], arrs[1], arrs[2], n_r, horizon)
