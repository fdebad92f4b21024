"""The plant's compiled kernels: every ``@njit`` function of :mod:`hcs_lib.plant` lives here.

- the simulator (used by :mod:`.sim`): the tyre law, the right-hand side of eqs 2-1..2-4, the RK4 step
  and a batch of cars under given controls, and the pedal step of eqs 5-6..5-13;
- the road table's queries (used by :mod:`.roads`): exact median points, the nearest grid point,
  the projection of a point onto the road (local, with the global fall-back), trajectory tracking and
  the body-relative view of eq 2-24;
- the virtual subjects (used by :mod:`.subjects` and :class:`~hcs_lib.plant.control.SubjectController`):
  percept, speed choice, pedal choice and steering, one car's whole run, and one step of many cars;
- the closed-loop drive's per-car work (used by :mod:`.control`): the input vector zeta(k), the clipped
  controls and the RK4 step with the projection and the end-of-run test.

The modules named above import their kernels from here (and re-export those that were public there);
this module imports nothing from them.  The kernels read the packed :class:`~hcs_lib.plant.sim.VehicleParams`
and :class:`~hcs_lib.plant.subjects.SubjectParams` by the index constants below, whose field orders
those dataclasses are checked against when they are imported.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._jit import njit

#: The fields of :class:`~hcs_lib.plant.sim.VehicleParams` in the order of ``VehicleParams.as_array()``.
VEHICLE_FIELDS = ("c_f", "c_r", "c_D", "mu", "m", "I", "l_f", "l_r", "h", "g", "k_b", "v_eps", "v_fade",
                  "delta_max", "phi_min", "phi_max")
#: Position of each field of :class:`~hcs_lib.plant.sim.VehicleParams` in ``VehicleParams.as_array()``: the
#: compiled kernels read the packed constants by these names, never by a bare number.
VP_INDEX = {n: i for i, n in enumerate(VEHICLE_FIELDS)}
#: Number of packed vehicle constants the kernels read.
N_PARAMS = len(VEHICLE_FIELDS)
_CF, _CR, _CD, _MU, _M, _I = (VP_INDEX[n] for n in ("c_f", "c_r", "c_D", "mu", "m", "I"))
_LF, _LR, _H, _G, _KB = (VP_INDEX[n] for n in ("l_f", "l_r", "h", "g", "k_b"))
_VEPS, _VFADE = VP_INDEX["v_eps"], VP_INDEX["v_fade"]
_DMAX, _PMIN, _PMAX = (VP_INDEX[n] for n in ("delta_max", "phi_min", "phi_max"))

#: Visible horizon (m) (:data:`hcs_lib.plant.roads.HORIZON`).
HORIZON = 100.0
#: The arc-length window (m) around the previous projection in which a car's next projection onto the
#: road is searched (:func:`project_point`); a wider search runs only when the window cannot hold it.
PROJECTION_WINDOW = 30.0

#: The fields of :class:`~hcs_lib.plant.subjects.SubjectParams` in the order of ``SubjectParams.as_array()``.
SUBJECT_FIELDS = ("a0", "a_slope", "v_des", "b_plan", "kappa_unseen", "sig_v", "T_v", "k_v", "dphi_g", "dphi_b",
                  "switch_thr", "switch_scale", "switch_rate", "pedal_temp", "hold_bonus", "traction", "k_far",
                  "k_near", "t_far", "d_near", "corner_cut", "tau", "T_nm", "sig_steer", "T_steer", "practice_gap")
_IX = {n: i for i, n in enumerate(SUBJECT_FIELDS)}

# Positions of the parameters in SubjectParams.as_array(), frozen into the compiled kernels.
_P_A0 = _IX["a0"]
_P_A_SLOPE = _IX["a_slope"]
_P_V_DES = _IX["v_des"]
_P_B_PLAN = _IX["b_plan"]
_P_KAPPA_UNSEEN = _IX["kappa_unseen"]
_P_SIG_V = _IX["sig_v"]
_P_T_V = _IX["T_v"]
_P_K_V = _IX["k_v"]
_P_DPHI_G = _IX["dphi_g"]
_P_DPHI_B = _IX["dphi_b"]
_P_SWITCH_THR = _IX["switch_thr"]
_P_SWITCH_SCALE = _IX["switch_scale"]
_P_SWITCH_RATE = _IX["switch_rate"]
_P_PEDAL_TEMP = _IX["pedal_temp"]
_P_HOLD_BONUS = _IX["hold_bonus"]
_P_TRACTION = _IX["traction"]
_P_K_FAR = _IX["k_far"]
_P_K_NEAR = _IX["k_near"]
_P_T_FAR = _IX["t_far"]
_P_D_NEAR = _IX["d_near"]
_P_CORNER_CUT = _IX["corner_cut"]
_P_TAU = _IX["tau"]
_P_T_NM = _IX["T_nm"]
_P_SIG_STEER = _IX["sig_steer"]
_P_T_STEER = _IX["T_steer"]


# ------------------------------------------------------------------ the simulator (sim.py)
@njit(inline="always")
def tyre_force(alpha, c, fz, phi_k, mu):
    """Lateral tyre force: odd-symmetric Fiala brush law (eq 2-5, read as sgn(alpha))."""
    mfz = mu * fz
    if mfz <= 1e-9:
        return 0.0
    a = c * alpha / mfz
    if a > 3.0:
        a = 3.0
    elif a < -3.0:
        a = -3.0
    lat = mfz * (a - abs(a) * a / 3.0 + a * a * a / 27.0)
    r = phi_k / mfz
    e = 1.0 - r * r
    if e <= 0.0:
        return 0.0
    return lat * np.sqrt(e)


@njit()
def deriv(s, delta, phi, p, out):
    """Right-hand side of eqs 2-1..2-4 for one car, written into ``out``."""
    v_xi = s[0]
    v_eta = s[1]
    om = s[2]
    th = s[5]
    m = p[_M]
    lf = p[_LF]
    lr = p[_LR]
    # Brake fade near standstill (deviation 3): braking cannot reverse the car.
    phi_f = phi
    if phi_f < 0.0:
        if v_eta <= 0.0:
            phi_f = 0.0
        elif v_eta < p[_VFADE]:
            phi_f = phi_f * v_eta / p[_VFADE]
    phi_r = p[_KB] * phi_f if phi_f < 0.0 else 0.0   # eq 2-16
    L = lf + lr
    fz_f = (m * p[_G] * lr - (phi_f + phi_r) * p[_H]) / L   # eq 2-9
    fz_r = (m * p[_G] * lf + (phi_f + phi_r) * p[_H]) / L   # eq 2-10
    vb = abs(v_eta)
    if vb < p[_VEPS]:
        vb = p[_VEPS]
    alpha_f = delta - (lf * om + v_xi) / vb   # eq 2-7
    alpha_r = (lr * om - v_xi) / vb           # eq 2-8
    f_f = tyre_force(alpha_f, p[_CF], fz_f, phi_f, p[_MU])
    f_r = tyre_force(alpha_r, p[_CR], fz_r, phi_r, p[_MU])
    cd = p[_CD]
    out[2] = (lf * phi_f * delta + lf * f_f - lr * f_r) / p[_I]                                  # eq 2-1
    out[0] = (phi_f * delta + f_f + f_r) / m - v_eta * om - np.sign(v_xi) * cd * v_xi * v_xi    # eq 2-2
    out[1] = (phi_f + phi_r - f_f * delta) / m + v_xi * om - np.sign(v_eta) * cd * v_eta * v_eta  # eq 2-3
    c = np.cos(th)
    sn = np.sin(th)
    out[3] = c * v_xi + sn * v_eta      # eq 2-4
    out[4] = -sn * v_xi + c * v_eta
    out[5] = om


@njit()
def rk4_step(s, delta, phi, p, dt, k1, k2, k3, k4, tmp, out):
    """One classical RK4 step with the controls held over the step."""
    if (s.shape[0] < 6 or out.shape[0] < 6 or tmp.shape[0] < 6 or k1.shape[0] < 6 or k2.shape[0] < 6
            or k3.shape[0] < 6 or k4.shape[0] < 6 or p.shape[0] < N_PARAMS):
        raise ValueError("rk4_step: states and work arrays need 6 values, p the packed VehicleParams")
    deriv(s, delta, phi, p, k1)
    for i in range(6):
        tmp[i] = s[i] + 0.5 * dt * k1[i]
    deriv(tmp, delta, phi, p, k2)
    for i in range(6):
        tmp[i] = s[i] + 0.5 * dt * k2[i]
    deriv(tmp, delta, phi, p, k3)
    for i in range(6):
        tmp[i] = s[i] + dt * k3[i]
    deriv(tmp, delta, phi, p, k4)
    for i in range(6):
        out[i] = s[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit()
def integrate_batch(controls, state0, p, dt):
    n, T, m = controls.shape
    if m < 2 or state0.shape[0] != n or state0.shape[1] < 6 or p.shape[0] < N_PARAMS:
        raise ValueError("integrate_batch: controls (N, T, 2), state0 (N, 6) and the packed VehicleParams")
    out = np.empty((n, T + 1, 6))
    k1 = np.empty(6)
    k2 = np.empty(6)
    k3 = np.empty(6)
    k4 = np.empty(6)
    tmp = np.empty(6)
    for c in range(n):
        for i in range(6):
            out[c, 0, i] = state0[c, i]
        for t in range(T):
            rk4_step(out[c, t], controls[c, t, 0], controls[c, t, 1], p, dt,
                      k1, k2, k3, k4, tmp, out[c, t + 1])
    return out


@njit(inline="always")
def pedal_next(phi, action, dg, db, phi_min, phi_max):
    """phi(k+1) for action 1..8 from phi(k) (eqs 5-6..5-13); -inf if inadmissible."""
    if phi >= 0.0:
        if action == 1:
            return phi
        if action == 2:
            return min(phi + dg, phi_max)
        if action == 3:
            return max(phi - dg, 0.0)
        if action == 4:
            return -db
    else:
        if action == 5:
            return phi
        if action == 6:
            return max(phi - db, phi_min)
        if action == 7:
            return min(phi + db, 0.0)
        if action == 8:
            return dg
    return -np.inf


# ------------------------------------------------------------------ the road table (roads.py)
# Every kernel below reads the table only at indices it has clamped to [0, n - 1] (arc
# lengths are compared as floats before any conversion to int, so NaN, infinite or huge
# arguments cannot index out of bounds) and gives finite answers for finite inputs.
@njit()
def point_at(tab, ds, s):
    """Exact median point at arc length s (within the arc of the grid cell; straight beyond the ends)."""
    n = tab.shape[0]
    out = np.empty(2)
    if n == 0:
        out[0] = np.nan
        out[1] = np.nan
        return out
    q = s / ds
    if q > 0.0:   # False for NaN
        i = n - 1 if q >= n - 1 else int(q)
    else:
        i = 0
    u = s - i * ds
    x0 = tab[i, 0]
    y0 = tab[i, 1]
    p0 = tab[i, 2]
    k = tab[i, 3]
    if abs(k) < 1e-12 or i == n - 1 and u > 0 or s < 0.0:
        out[0] = x0 + u * np.sin(p0)
        out[1] = y0 + u * np.cos(p0)
    else:
        pp = p0 + k * u
        out[0] = x0 + (np.cos(p0) - np.cos(pp)) / k
        out[1] = y0 + (np.sin(pp) - np.sin(p0)) / k
    return out


@njit()
def positions(tab, ds, s):
    """:func:`point_at` for each arc length of the 1-D array ``s``: an (n, 2) array."""
    out = np.empty((s.shape[0], 2))
    for i in range(s.shape[0]):
        p = point_at(tab, ds, s[i])
        out[i, 0] = p[0]           # element by element: a row assignment compiles numba's shape-error message
        out[i, 1] = p[1]
    return out


@njit(inline="always")
def dist2(tab, i, x, y):
    dx = x - tab[i, 0]
    dy = y - tab[i, 1]
    return dx * dx + dy * dy


@njit()
def nearest_between(tab, ds, x, y, i0, i1):
    """Index of the grid point in ``i0 .. i1`` nearest ``(x, y)``, and its squared distance (-1, inf if none).

    Exact: the range is scanned in blocks of 32 points, and a block is read only if its
    middle point, less the half block's arc length, could still beat the best so far
    (consecutive grid points are ``ds`` of arc, so never more than ``ds`` apart).
    Among equally near points the first.
    """
    B = 32
    m = i1 - i0 + 1
    if m <= 0:
        return -1, np.inf
    nblk = (m + B - 1) // B
    rep = np.empty(nblk)
    ub = np.inf
    for b in range(nblk):
        c = i0 + b * B + B // 2
        if c > i1:
            c = i1
        rep[b] = dist2(tab, c, x, y)
        if rep[b] < ub:
            ub = rep[b]
    h = (B // 2 + 1) * ds
    ib = -1
    best = np.inf
    for b in range(nblk):
        lo = np.sqrt(rep[b]) - h
        if lo > 0.0 and lo * lo > ub:
            continue
        for i in range(i0 + b * B, min(i0 + (b + 1) * B, i1 + 1)):
            d2 = dist2(tab, i, x, y)
            if d2 < best:
                best = d2
                ib = i
                if d2 < ub:
                    ub = d2
    return ib, best


@njit()
def nearest_index(tab, ds, x, y):
    """Index of the grid point nearest ``(x, y)`` over the whole table (-1 if none: empty table or NaN point).

    Exact (:func:`nearest_between` over the whole table); among equally near points the first.
    """
    n = tab.shape[0]
    if n == 0 or not (np.isfinite(x) and np.isfinite(y)):
        return -1
    ib, best = nearest_between(tab, ds, x, y, np.int64(0), n - 1)
    if ib < 0:   # squared distances overflow (a point ~1e154 m away): compare unsquared ones
        for i in range(n):
            d = np.hypot(x - tab[i, 0], y - tab[i, 1])
            if d < best:
                best = d
                ib = i
    return ib


@njit()
def refine_exact(tab, ds, x, y, ib):
    """Nearest point of the two arc cells around grid point ``ib``: the exact foot on each, clamped to it."""
    n = tab.shape[0]
    best = np.inf
    s_best = ib * ds
    j_best = ib if ib < n - 1 else ib - 1
    if n == 1:
        j_best = 0
    for j in range(ib - 1, ib + 1):
        if j < 0 or j > n - 2:
            continue
        x0 = tab[j, 0]
        y0 = tab[j, 1]
        p0 = tab[j, 2]
        k = tab[j, 3]
        if abs(k) < 1e-12:
            u = (x - x0) * np.sin(p0) + (y - y0) * np.cos(p0)
        else:
            r = 1.0 / k
            ax = x - (x0 + r * np.cos(p0))   # from the centre of curvature
            ay = y - (y0 - r * np.sin(p0))
            sg = 1.0 if r > 0 else -1.0
            dpsi = np.arctan2(sg * ay, -sg * ax) - p0
            dpsi = dpsi - 2.0 * np.pi * np.floor((dpsi + np.pi) / (2.0 * np.pi))
            u = dpsi / k
        if not (u > 0.0):
            u = 0.0
        elif u > ds:
            u = ds
        pt = point_at(tab, ds, j * ds + u)
        d2 = (x - pt[0]) ** 2 + (y - pt[1]) ** 2
        if d2 < best:
            best = d2
            s_best = j * ds + u
            j_best = j
    if s_best > (n - 1) * ds:
        s_best = (n - 1) * ds
    pt = point_at(tab, ds, s_best)
    ps = tab[j_best, 2] + tab[j_best, 3] * (s_best - j_best * ds)
    return s_best, (x - pt[0]) * np.cos(ps) - (y - pt[1]) * np.sin(ps)


@njit()
def refine(tab, ds, x, y, ib):
    """Arc length and lateral offset of ``(x, y)`` near grid point ``ib`` (0 <= ib < n)."""
    n = tab.shape[0]
    s_max = (n - 1) * ds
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
    elif s > s_max:
        s = s_max
    k = tab[ib, 3]
    du1 = 0.0
    du = 0.0
    for _ in range(2):  # Newton refinement along the local tangent (exact on straights)
        pt = point_at(tab, ds, s)
        ps = p + k * (s - ib * ds)
        du1 = du
        du = (x - pt[0]) * np.sin(ps) + (y - pt[1]) * np.cos(ps)
        s = s + du
        if s < 0.0:
            s = 0.0
        elif s > s_max:
            s = s_max
    pt = point_at(tab, ds, s)
    ps = p + k * (s - ib * ds)
    d = (x - pt[0]) * np.cos(ps) - (y - pt[1]) * np.sin(ps)
    # The tangent iteration contracts by kappa * (distance from the road) per step: for a car
    # near the road it has converged.  Far from a curve (50 m and more) it converges slowly or
    # diverges, and at the road's ends it stalls: then project exactly onto the arcs of the two
    # cells around the grid point instead.
    if abs(s - ib * ds) <= 2.0 * ds and np.isfinite(d) and abs(du) <= max(1e-9, 0.5 * abs(du1)):
        return s, d
    return refine_exact(tab, ds, x, y, ib)


@njit()
def project_global(tab, ds, x, y):
    """Projection ``(s, d_xi)`` of ``(x, y)`` onto the nearest point of the whole road ((nan, nan) if NaN)."""
    ib = nearest_index(tab, ds, x, y)
    if ib < 0:
        return np.nan, np.nan
    return refine(tab, ds, x, y, ib)


@njit()
def project_point(tab, ds, x, y, s_hint, window):
    """Projection ``(s, d_xi)`` of ``(x, y)`` onto the road near ``s_hint`` (see :meth:`Road.project`).

    The grid points within ``s_hint +- window`` are searched; the whole road is
    (:func:`project_global`) when none of them is within ``window`` of the point, when the
    nearest is not a local minimum of the distance along the road (it lies on the
    window's edge, the road going on nearer beyond it), or when the window holds no grid
    point.  Any arguments are safe: non-finite ones give (nan, nan) or the global answer.
    """
    n = tab.shape[0]
    if n == 0 or not (np.isfinite(x) and np.isfinite(y)):
        return np.nan, np.nan
    a = (s_hint - window) / ds
    if a > 0.0:   # False for NaN
        i0 = n - 1 if a >= n - 1 else int(a)
    else:
        i0 = 0
    b = (s_hint + window) / ds
    if b >= n - 1:
        i1 = n - 1
    elif b > -1.0:
        i1 = int(b) + 1
    else:   # the window lies before the road's start (or is NaN)
        i1 = -1
    ib, best = nearest_between(tab, ds, x, y, i0, i1)
    ok = ib >= 0 and best <= window * window
    if ok and ib == i0 and ib > 0 and dist2(tab, ib - 1, x, y) < best:
        ok = False
    if ok and ib == i1 and ib < n - 1 and dist2(tab, ib + 1, x, y) < best:
        ok = False
    if not ok:
        ib = nearest_index(tab, ds, x, y)
        if ib < 0:
            return np.nan, np.nan
    return refine(tab, ds, x, y, ib)


@njit()
def track_trajectory(tab, ds, x, y, s0, window, global_start):
    n = x.shape[0]
    if y.shape[0] != n:
        raise ValueError("x and y must have the same length")
    s_out = np.empty(n)
    d_out = np.empty(n)
    s = s0
    for t in range(n):
        if t == 0 and global_start:
            s, d = project_global(tab, ds, x[t], y[t])
        else:
            s, d = project_point(tab, ds, x[t], y[t], s, window)
        s_out[t] = s
        d_out[t] = d
    return s_out, d_out


@njit()
def to_body(px, py, x, y, th):
    """World point -> body coordinates (r_x right, r_y forward) of a car at (x, y, th)."""
    dx = px - x
    dy = py - y
    c = np.cos(th)
    sn = np.sin(th)
    return dx * c - dy * sn, dx * sn + dy * c


@njit()
def view_into(tab, ds, s, x, y, th, n_r, horizon, out):
    if out.shape[0] < 2 * n_r:
        raise ValueError("view_into: out must hold 2 * n_r values")
    for i in range(n_r):
        pt = point_at(tab, ds, s + horizon * (i + 1) / n_r)
        rx, ry = to_body(pt[0], pt[1], x, y, th)
        out[i] = rx
        out[n_r + i] = ry


@njit()
def views(tab, ds, s, x, y, th, n_r, horizon):
    n = s.shape[0]
    if x.shape[0] != n or y.shape[0] != n or th.shape[0] != n:
        raise ValueError("x, y, theta and s must have the same length")
    out = np.empty((n, 2 * n_r))
    for t in range(n):
        view_into(tab, ds, s[t], x[t], y[t], th[t], n_r, horizon, out[t])
    return out


# ------------------------------------------------------------------ the virtual subjects (subjects.py)
@njit()
def curve_speed(kap, a0, a_slope):
    """Speed v solving v^2 |kappa| = a0 - a_slope v (inf on a straight)."""
    k = abs(kap)
    if k < 1e-9:
        return 1e9
    return (-a_slope + np.sqrt(a_slope * a_slope + 4.0 * k * a0)) / (2.0 * k)


@njit()
def aim_angle(tab, ds, s, x, y, th, cut):
    """Visual angle (rad, > 0 right) to the driver's line at arc length s."""
    pt = point_at(tab, ds, s)
    n = tab.shape[0]
    i = int(s / ds)
    if i > n - 1:
        i = n - 1
    if i < 0:
        i = 0
    k = tab[i, 3]
    if cut > 0.0:
        g = k * 100.0
        if g > 1.0:
            g = 1.0
        elif g < -1.0:
            g = -1.0
        ps = tab[i, 2] + k * (s - i * ds)
        pt[0] += cut * g * np.cos(ps)
        pt[1] -= cut * g * np.sin(ps)
    rx, ry = to_body(pt[0], pt[1], x, y, th)
    return np.arctan2(rx, ry)


@njit()
def pedal_choice(phi, want, sp, u_switch, u_pick, dt, pmin, pmax, cand, w):
    """One pedal decision: switch pedal (a hazard), else hold / press / ease by softmax (eqs 2-20/2-21)."""
    dg = sp[_P_DPHI_G]
    db = sp[_P_DPHI_B]
    gas = phi >= 0.0
    push = -want if gas else want
    need = (push - sp[_P_SWITCH_THR]) / sp[_P_SWITCH_SCALE]
    hz = sp[_P_SWITCH_RATE] / (1.0 + np.exp(-need))
    if u_switch < 1.0 - np.exp(-hz * dt):
        phi_next = -db if gas else dg
    else:
        if gas:
            cand[0] = phi
            cand[1] = min(phi + dg, pmax)
            cand[2] = max(phi - dg, 0.0)
        else:
            cand[0] = phi
            cand[1] = max(phi - db, pmin)
            cand[2] = min(phi + db, 0.0)
        tot = 0.0
        for j in range(3):
            w[j] = -abs(cand[j] - want) / sp[_P_PEDAL_TEMP]
        w[0] += sp[_P_HOLD_BONUS]
        mx = max(w[0], max(w[1], w[2]))
        for j in range(3):
            w[j] = np.exp(w[j] - mx)
            tot += w[j]
        r = u_pick * tot
        if r < w[0]:
            phi_next = cand[0]
        elif r < w[0] + w[1]:
            phi_next = cand[1]
        else:
            phi_next = cand[2]
    return phi_next


@njit()
def percept(tab, ds, sp, st, s):
    """The steering percept k_far theta_far + k_near theta_near (two-point control) at state ``st``."""
    v = st[1]
    dfar = v * sp[_P_T_FAR]
    if dfar < 15.0:
        dfar = 15.0
    elif dfar > HORIZON:
        dfar = HORIZON
    cut = sp[_P_CORNER_CUT]
    th_far = aim_angle(tab, ds, s + dfar, st[3], st[4], st[5], cut)
    th_near = aim_angle(tab, ds, s + sp[_P_D_NEAR], st[3], st[4], st[5], cut)
    return sp[_P_K_FAR] * th_far + sp[_P_K_NEAR] * th_near


@njit()
def wanted_force(tab, ds, sp, vp, st, s, ou_v):
    """The force the driver wants: braking envelope over the curvature ahead, traction budget."""
    m = vp[_M]
    cD = vp[_CD]
    g = vp[_G]
    mu = vp[_MU]
    pmin = vp[_PMIN]
    pmax = vp[_PMAX]
    v = st[1]
    a0 = sp[_P_A0]
    asl = sp[_P_A_SLOPE]
    bp = sp[_P_B_PLAN]
    vt = sp[_P_V_DES]
    for j in range(21):
        dd = 5.0 * j
        i_s = int((s + dd) / ds)
        if i_s > tab.shape[0] - 1:
            i_s = tab.shape[0] - 1
        vc = curve_speed(tab[i_s, 3], a0, asl)
        env = np.sqrt(vc * vc + 2.0 * bp * dd)
        if env < vt:
            vt = env
    vc = curve_speed(sp[_P_KAPPA_UNSEEN], a0, asl)
    env = np.sqrt(vc * vc + 2.0 * bp * HORIZON)
    if env < vt:
        vt = env
    vt = vt * (1.0 + ou_v)
    want = m * sp[_P_K_V] * (vt - v) + m * cD * v * v
    alat = v * st[2]
    lim = (sp[_P_TRACTION] * mu * g) ** 2 - alat * alat
    budget = m * np.sqrt(lim) if lim > 0.0 else 0.0
    if want > budget:
        want = budget
    if want > pmax:
        want = pmax
    elif want < pmin:
        want = pmin
    return want


@njit(inline="always")
def steer(delta, target, ou_s, lag, dmax):
    """First-order neuromuscular lag toward the delayed percept plus noise, clipped to eq 2-18."""
    delta = delta + lag * (target + ou_s - delta)
    if delta > dmax:
        delta = dmax
    elif delta < -dmax:
        delta = -dmax
    return delta


@njit()
def filters(sp, dt):
    """Per-step coefficients: OU decay and gain of the speed and steering noise, and the lag."""
    av = np.exp(-dt / sp[_P_T_V])
    ast = np.exp(-dt / sp[_P_T_STEER])
    return av, np.sqrt(1.0 - av * av), ast, np.sqrt(1.0 - ast * ast), dt / sp[_P_T_NM]


@njit()
def decide(tabs, lens, ds, ridx, states, s_arr, cars, k, sp, vp, dt, noise, unif, mem, buf, hold_phi, phi0, out):
    """One step of :func:`subject_run`'s decisions for a batch of cars, in the controller convention.

    At step k each car c (row r of ``states``/``s_arr``, the cars' states and arc lengths at k)
    answers u(k+1): phi(k+1) from the pedal decision on state k, and delta(k+1) from the
    percept n_tau samples back (kept in ``buf[c]``).  ``mem[c]`` = (delta, phi, ou_v, ou_s).
    The arithmetic is :func:`subject_run`'s, so the batch reproduces it exactly.
    """
    dmax = vp[_DMAX]
    pmin = vp[_PMIN]
    pmax = vp[_PMAX]
    n_tau = buf.shape[1] - 1
    av, bv, ast, bst, lag = filters(sp, dt)
    cand = np.empty(3)
    w = np.empty(3)
    for r in range(cars.shape[0]):
        c = cars[r]
        q = ridx[r]
        tab = tabs[q, :lens[q]]
        st = states[r]
        s = s_arr[r]
        ou_v = av * mem[c, 2] + bv * sp[_P_SIG_V] * noise[c, k, 1]
        want = wanted_force(tab, ds[q], sp, vp, st, s, ou_v)
        if hold_phi:
            phi_next = phi0
        else:
            phi_next = pedal_choice(mem[c, 1], want, sp, unif[c, k, 0], unif[c, k, 1], dt, pmin, pmax, cand, w)
        for j in range(n_tau):
            buf[c, j] = buf[c, j + 1]
        buf[c, n_tau] = percept(tab, ds[q], sp, st, s)
        kn = min(k + 1, noise.shape[1] - 1)
        ou_s = ast * mem[c, 3] + bst * sp[_P_SIG_STEER] * noise[c, kn, 0]
        delta = steer(mem[c, 0], buf[c, 1], ou_s, lag, dmax)
        mem[c, 0] = delta
        mem[c, 1] = phi_next
        mem[c, 2] = ou_v
        mem[c, 3] = ou_s
        out[r, 0] = delta
        out[r, 1] = phi_next


@njit()
def decide_init(sp, vp, dt, noise, phi0, mem):
    """delta(0) and the noise states before the first step, as at t = 0 of :func:`subject_run`."""
    av, bv, ast, bst, lag = filters(sp, dt)
    for c in range(mem.shape[0]):
        ou_s = ast * 0.0 + bst * sp[_P_SIG_STEER] * noise[c, 0, 0]
        mem[c, 0] = steer(0.0, 0.0, ou_s, lag, vp[_DMAX])
        mem[c, 1] = phi0
        mem[c, 2] = 0.0
        mem[c, 3] = ou_s


@njit()
def subject_run(tab, ds, s_end, sp, vp, dt, state0, phi0, noise, unif, max_steps, hold_phi):
    """Closed-loop run of one virtual subject; returns arrays up to the step it finished."""
    dmax = vp[_DMAX]
    pmin = vp[_PMIN]
    pmax = vp[_PMAX]
    n_tau = int(round(sp[_P_TAU] / dt))
    buf = np.zeros(n_tau + 1)
    states = np.empty((max_steps + 1, 6))
    deltas = np.empty(max_steps + 1)
    phis = np.empty(max_steps + 1)
    ss = np.empty(max_steps + 1)
    dxi = np.empty(max_steps + 1)
    k1 = np.empty(6)
    k2 = np.empty(6)
    k3 = np.empty(6)
    k4 = np.empty(6)
    tmp = np.empty(6)
    for i in range(6):
        states[0, i] = state0[i]
    s, d = project_global(tab, ds, state0[3], state0[4])   # where the car starts on the road
    delta = 0.0
    phi = phi0
    ou_v = 0.0
    ou_s = 0.0
    av, bv, ast, bst, lag = filters(sp, dt)
    cand = np.empty(3)
    w = np.empty(3)
    t = 0
    while t < max_steps:
        st = states[t]
        ss[t] = s
        dxi[t] = d
        # ---- steering: two-point control on the delayed percept
        for j in range(n_tau):
            buf[j] = buf[j + 1]
        buf[n_tau] = percept(tab, ds, sp, st, s)
        ou_s = ast * ou_s + bst * sp[_P_SIG_STEER] * noise[t, 0]
        delta = steer(delta, buf[0], ou_s, lag, dmax)
        # ---- speed choice and pedal action (eqs 2-20/2-21), unless the pedal is held fixed
        ou_v = av * ou_v + bv * sp[_P_SIG_V] * noise[t, 1]
        want = wanted_force(tab, ds, sp, vp, st, s, ou_v)
        if hold_phi:
            phi_next = phi0
        else:
            phi_next = pedal_choice(phi, want, sp, unif[t, 0], unif[t, 1], dt, pmin, pmax, cand, w)
        deltas[t] = delta
        phis[t] = phi
        rk4_step(st, delta, phi, vp, dt, k1, k2, k3, k4, tmp, states[t + 1])
        phi = phi_next
        s, d = project_point(tab, ds, states[t + 1, 3], states[t + 1, 4], s, PROJECTION_WINDOW)
        t += 1
        if s >= s_end:
            break
    ss[t] = s
    dxi[t] = d
    deltas[t] = delta
    phis[t] = phi
    return states[: t + 1], deltas[: t + 1], phis[: t + 1], ss[: t + 1], dxi[: t + 1], t


# ------------------------------------------------------------------ the closed-loop drive (control.py)
@njit()
def observe(tabs, lens, ds, ridx, states, u, s_arr, k, cars, counts, horizon, out):
    """zeta(k) (eq 2-26) of each car in ``cars`` into the rows of ``out``."""
    n_r = max(counts[5], counts[6])
    z = np.empty(2 * max(n_r, 1))
    for row in range(cars.shape[0]):
        c = cars[row]
        j = 0
        for v in range(5):
            for lag in range(counts[v] - 1, -1, -1):
                t = k - lag
                if t < 0:
                    t = 0   # before the start: the initial value
                out[row, j] = states[c, t, v] if v < 3 else u[c, t, v - 3]
                j += 1
        if n_r > 0:
            r = ridx[c]
            st = states[c, k]
            view_into(tabs[r, :lens[r]], ds[r], s_arr[c, k], st[3], st[4], st[5], n_r, horizon, z)
            if counts[5] > 0:
                for i in range(n_r):
                    out[row, j] = z[i]
                    j += 1
            if counts[6] > 0:
                for i in range(n_r):
                    out[row, j] = z[n_r + i]
                    j += 1


@njit()
def advance(tabs, lens, ds, ridx, s_end, states, u, s_arr, d_arr, k, p, dt, active, stop_off, k_end):
    """One RK4 step under u(k) for every active car, its projection, and the end-of-run test.

    Returns the number of cars still active, or ``-1 - c`` as soon as car ``c``'s new state
    is not finite (the simulator blew up).
    """
    k1 = np.empty(6)
    k2 = np.empty(6)
    k3 = np.empty(6)
    k4 = np.empty(6)
    tmp = np.empty(6)
    n_active = 0
    for c in range(states.shape[0]):
        if not active[c]:
            continue
        rk4_step(states[c, k], u[c, k, 0], u[c, k, 1], p, dt, k1, k2, k3, k4, tmp, states[c, k + 1])
        for i in range(6):
            if not np.isfinite(states[c, k + 1, i]):
                return -1 - c
        r = ridx[c]
        s, d = project_point(tabs[r, :lens[r]], ds[r], states[c, k + 1, 3], states[c, k + 1, 4], s_arr[c, k],
                             PROJECTION_WINDOW)
        s_arr[c, k + 1] = s
        d_arr[c, k + 1] = d
        if (stop_off > 0.0 and abs(d) > stop_off) or s >= s_end[r]:
            active[c] = False
            k_end[c] = k + 1
        else:
            n_active += 1
    return n_active


@njit()
def store_controls(u, cars, k, new, lo, hi):
    """u(k + 1) of ``cars`` = ``new`` (n, 2) clipped to [lo, hi] (eqs 2-18/2-19), as ``np.clip`` does it;
    False, with nothing stored, if a control is not finite."""
    for i in range(new.shape[0]):
        for j in range(2):
            if not np.isfinite(new[i, j]):
                return False
    for i in range(new.shape[0]):
        for j in range(2):
            u[cars[i], k + 1, j] = min(max(new[i, j], lo[j]), hi[j])
    return True


class DriveState(NamedTuple):
    """The arrays of a closed-loop drive (:func:`~hcs_lib.plant.control.drive`), one structure for the compiled
    kernels (numba takes a NamedTuple of arrays and numbers as it is), updated in place by the drive's loop or
    by a controller's compiled loop (:meth:`~hcs_lib.plant.control.Controller.compiled_steps`).

    N cars, R distinct roads, T + 1 steps of history (grown as the drive goes on: the drive then hands on
    a new DriveState holding the grown arrays)."""

    tabs: np.ndarray          #: (R, n_max, 4) the roads' tables, zero-padded to the longest
    lens: np.ndarray          #: (R,) int64, the rows of each table
    ds: np.ndarray            #: (R,) the tables' arc-length steps
    road_index: np.ndarray    #: (N,) int64, each car's road
    s_end: np.ndarray         #: (R,) each road's drive length: a car stops there
    states: np.ndarray        #: (N, T + 1, 6) the cars' states
    u: np.ndarray             #: (N, T + 1, 2) the controls u(k) acting from k to k + 1
    s: np.ndarray             #: (N, T + 1) each car's arc length on its road
    d_xi: np.ndarray          #: (N, T + 1) its lateral offset
    params: np.ndarray        #: the packed VehicleParams
    dt: float                 #: the step (s)
    active: np.ndarray        #: (N,) bool, the cars still driving
    stop_offroad: float       #: a car stops once |d_xi| exceeds this (-1: never)
    k_end: np.ndarray         #: (N,) int64, the step at which each car stopped (n_steps while it drives)
    lo: np.ndarray            #: (2,) the lower limits of (delta, phi) (eqs 2-18/2-19)
    hi: np.ndarray            #: (2,) their upper limits
    counts: np.ndarray        #: the input space's counts, of the controller when one drives every car
    horizon: float            #: the road view's horizon (m)
    n_in: int                 #: the input vector's length, of that controller


@njit()
def observe_drive(sim, k, cars, counts, out):
    """:func:`observe` on the arrays of the drive ``sim`` (a :class:`DriveState`): zeta(k) of ``cars``, an input
    space of ``counts``, into the rows of ``out``."""
    observe(sim.tabs, sim.lens, sim.ds, sim.road_index, sim.states, sim.u, sim.s, k, cars, counts, sim.horizon, out)


@njit()
def advance_drive(sim, k):
    """:func:`advance` on the arrays of the drive ``sim`` (a :class:`DriveState`): step ``k`` of every active car."""
    return advance(sim.tabs, sim.lens, sim.ds, sim.road_index, sim.s_end, sim.states, sim.u, sim.s, sim.d_xi, k,
                   sim.params, sim.dt, sim.active, sim.stop_offroad, sim.k_end)
