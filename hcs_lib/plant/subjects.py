"""Six virtual subjects: stochastic driver models standing in for the thesis's humans.

The thesis's human driving data (Appendix A) is not available, so the book drives
six synthetic drivers — Larry, Curly, Moe, Groucho, Harpo and Zeppo — through the
simulator and treats their runs as "the human data".  They were calibrated against
the aggregate statistics of Table A-1 and the text's descriptions of each driver,
and against nothing else; later chapters never retune them.

Each driver couples three mechanisms from the driver-modelling literature:

* **Steering**: two-point visual control (Salvucci & Gray 2004) in position form,
  ``delta = k_far theta_far + k_near theta_near`` on body-frame visual angles to a
  near point and a far point of the driver's chosen line, seen ``tau`` seconds
  late, through a first-order neuromuscular lag and Ornstein-Uhlenbeck noise.
  A driver may cut corners: the aimed line lies up to ``corner_cut`` metres
  inside each curve.
* **Speed choice**: accepted lateral acceleration falls with speed (Good &
  Joubert 1977; Levison et al. 2002), ``a = a0 - a_slope v``; the target speed
  is the braking envelope ``sqrt(v_c^2 + 2 b_plan d)`` over the curvature visible
  in the 100 m horizon, an assumed curvature ``kappa_unseen`` just past it, and
  ``v_des``, with multiplicative OU noise ``sig_v``.
* **Pedal**: the driver never sets ``phi`` freely.  Each 1/50 s he picks one of
  the four admissible actions of eqs 2-20/2-21.  Switching pedal is a hazard
  that grows with the need to switch (a soft threshold on the force he wants);
  otherwise hold / press / ease is drawn from a softmax on the distance to the
  wanted force, with a bonus for holding.  The wanted force respects a traction
  budget while cornering.

Parameters are frozen here, in :data:`SUBJECTS`, and versioned by
:data:`SUBJECTS_VERSION`.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace

import numba as nb
import numpy as np

from .roads import HORIZON, Road, point_at, project_global, project_point, to_body
from .runs import Run
from .sim import DT, VP_INDEX, VehicleParams, rk4_step

# The packed vehicle constants (VehicleParams.as_array()) the kernels read, by name.
_M, _CD, _G, _MU = (VP_INDEX[n] for n in ("m", "c_D", "g", "mu"))
_DMAX, _PMIN, _PMAX = (VP_INDEX[n] for n in ("delta_max", "phi_min", "phi_max"))

__all__ = ["SubjectParams", "SUBJECTS", "CALIBRATION_TOLERANCE", "SUBJECT_NAMES", "SUBJECTS_VERSION", "drive_subject",
           "run_seed"]

#: Bump whenever any subject's parameters or the driver model change.
SUBJECTS_VERSION = "1.1"


@dataclass(frozen=True)
class SubjectParams:
    """Parameters of one virtual driver (SI units)."""

    # speed choice
    a0: float = 10.5            # accepted lateral acceleration at zero speed (m/s^2)
    a_slope: float = 0.13       # its fall with speed (1/s)
    v_des: float = 45.0         # desired speed on a straight (m/s)
    b_plan: float = 5.0         # planned braking deceleration (m/s^2)
    kappa_unseen: float = 1 / 150  # curvature assumed just past the horizon (1/m)
    sig_v: float = 0.03         # relative OU noise on the target speed
    T_v: float = 5.0            # its time constant (s)
    # pedal
    k_v: float = 0.8            # wanted force per speed error: m k_v (v_t - v) (1/s)
    dphi_g: float = 150.0       # gas increment per step, Delta phi_g (N), eq 2-20
    dphi_b: float = 300.0       # brake increment per step, Delta phi_b (N), eq 2-21
    switch_thr: float = 400.0   # wanted force beyond which a switch of pedal is wanted (N)
    switch_scale: float = 150.0  # softness of that threshold (N)
    switch_rate: float = 8.0    # switching hazard at full need (1/s)
    pedal_temp: float = 150.0   # softmax temperature on |phi - phi_want| (N)
    hold_bonus: float = 1.5     # softmax bonus for holding the pedal
    traction: float = 0.9       # fraction of mu g usable when combining cornering and gas
    # steering
    k_far: float = 0.40
    k_near: float = 0.15
    t_far: float = 2.0          # far point at v t_far ahead, clipped to [15, 100] m (s)
    d_near: float = 10.0        # near point (m)
    corner_cut: float = 0.0     # aimed line up to this far inside a curve (m)
    tau: float = 0.20           # perceptual-motor delay (s)
    T_nm: float = 0.10          # neuromuscular lag (s)
    sig_steer: float = 0.005    # OU steering noise (rad)
    T_steer: float = 0.5        # its time constant (s)
    # practice (section 7.1.6): a novice accepts less lateral acceleration and plans gentler braking
    practice_gap: float = 0.0   # fraction by which a0 and b_plan fall short at practice 0

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if not np.isfinite(v):
                raise ValueError(f"SubjectParams.{f.name} must be finite, got {v!r}")
            if v < 0:
                raise ValueError(f"SubjectParams.{f.name} must be non-negative, got {v!r}")
        for name in ("a0", "v_des", "b_plan", "T_v", "k_v", "dphi_g", "dphi_b", "switch_scale",
                     "pedal_temp", "traction", "t_far", "d_near", "T_nm", "T_steer"):
            if getattr(self, name) <= 0:
                raise ValueError(f"SubjectParams.{name} must be positive, got {getattr(self, name)!r}")
        if self.practice_gap >= 1:
            raise ValueError(f"SubjectParams.practice_gap must be below 1, got {self.practice_gap!r}")

    def as_array(self) -> np.ndarray:
        return np.array([getattr(self, f.name) for f in fields(self)], dtype=np.float64)

    def at_practice(self, practice: float) -> SubjectParams:
        """The driver at a level of practice in [0, 1] (1: fully practised, as in Appendix A)."""
        if not (np.isfinite(practice) and 0 <= practice <= 1):
            raise ValueError(f"practice must be in [0, 1], got {practice!r}")
        f = 1.0 - self.practice_gap * (1.0 - practice)
        return replace(self, a0=self.a0 * f, b_plan=self.b_plan * f)

    def to_dict(self) -> dict:
        return asdict(self)


_NAMES = [f.name for f in fields(SubjectParams)]
_IX = {n: i for i, n in enumerate(_NAMES)}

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

_BASE = SubjectParams()

#: The six subjects, frozen (version :data:`SUBJECTS_VERSION`). See Appendix A of the book.
SUBJECTS: dict[str, SubjectParams] = {
    # Style parameters (switching thresholds, hold bonus, delays, noise time constants) are set by
    # hand from the text; the rest were fitted to Table A-1 by scripts/calibrate_subjects.py.
    # fast and fairly smooth
    "Larry": replace(_BASE, tau=0.20, a0=11.85, a_slope=0.1609, v_des=40.55, b_plan=7.217, k_v=2.579,
                     dphi_g=200.5, dphi_b=669.1, sig_steer=0.003738, sig_v=0.01, corner_cut=1.791,
                     k_far=0.3167, traction=0.9467),
    # slower, inconsistent speed (slow, wide speed noise)
    "Curly": replace(_BASE, T_v=15.0, tau=0.22, a0=9.436, a_slope=0.1237, v_des=53.51, b_plan=7.924,
                     k_v=1.324, dphi_g=92.64, dphi_b=964.8, sig_steer=0.002541, sig_v=0.1286,
                     corner_cut=2.962, k_far=0.3148, traction=0.8949),
    # fast; in turns switches rapidly between brake and gas (low switching threshold, eager pedal)
    "Moe": replace(_BASE, tau=0.20, switch_thr=60.0, switch_scale=40.0, switch_rate=25.0, hold_bonus=0.3,
                   a0=11.48, a_slope=0.1425, v_des=40.46, b_plan=6.5, k_v=3.277, dphi_g=144.1,
                   dphi_b=685.4, sig_steer=0.002, sig_v=0.03, corner_cut=3.377, k_far=0.3859,
                   traction=0.833),
    # fastest, aggressive: late hard braking, little caution about the unseen road, cuts corners
    "Groucho": replace(_BASE, kappa_unseen=1 / 300, tau=0.20, a0=12.46, a_slope=0.1538, v_des=48.42,
                       b_plan=7.133, k_v=1.303, dphi_g=575.7, dphi_b=855.7, sig_steer=0.002373,
                       sig_v=0.01, corner_cut=2.719, k_far=0.3014, traction=0.9374,
                       # improves quickly with practice (section 7.1.6): fitted so that at practice 0
                       # his mean speed on road #1 is the thesis's first-run 65.9 mi/h
                       practice_gap=0.181),
    # erratic: noisy speed target and steering, longer delay, large, hesitant pedal steps
    "Harpo": replace(_BASE, tau=0.24, pedal_temp=400.0, hold_bonus=0.8, a0=9.783, a_slope=0.1202,
                     v_des=53.09, b_plan=7.429, k_v=3.934, dphi_g=541.8, dphi_b=967.8, sig_steer=0.002,
                     sig_v=0.1334, corner_cut=2.247, k_far=0.3, traction=0.9404),
    # slow and gentle on the pedals, but a lazy far-point steerer (low k_far) who runs wide in curves
    "Zeppo": replace(_BASE, tau=0.20, k_far=0.12, k_near=0.2, a0=8.619, a_slope=0.1556, v_des=28.12,
                     b_plan=3.506, k_v=0.2, dphi_g=154.8, dphi_b=242.4, sig_steer=0.007449,
                     sig_v=0.07988, corner_cut=0.0, traction=0.92),
}

#: How far each subject's Table A-1 statistics (mean of his runs on roads #1-#3) may lie from
#: the median of his three rows in the thesis, in the order of ``hcs_lib.plant.runs.STAT_NAMES``:
#: v mean (mi/h), v std (mi/h), omega std (rad/s), delta std (rad), phi mean (kN), phi std (kN),
#: off road (percentage points).  The test suite enforces it.
CALIBRATION_TOLERANCE = (4.0, 3.0, 0.05, 0.025, 0.4, 1.2, 2.5)

#: Subject names in the thesis's order (i = 1..6).
SUBJECT_NAMES = list(SUBJECTS)


def run_seed(subject: str, road: int, trial: int = 0) -> int:
    """The deterministic seed of subject ``subject``'s ``trial``-th run over road ``road``."""
    i = SUBJECT_NAMES.index(subject) + 1
    return int(np.random.SeedSequence([i, int(road), int(trial), 19980501]).generate_state(1)[0])


# ------------------------------------------------------------------ the kernel
@nb.njit(cache=True)
def _curve_speed(kap, a0, a_slope):
    """Speed v solving v^2 |kappa| = a0 - a_slope v (inf on a straight)."""
    k = abs(kap)
    if k < 1e-9:
        return 1e9
    return (-a_slope + np.sqrt(a_slope * a_slope + 4.0 * k * a0)) / (2.0 * k)


@nb.njit(cache=True)
def _aim_angle(tab, ds, s, x, y, th, cut):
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


@nb.njit(cache=True)
def _pedal_choice(phi, want, sp, u_switch, u_pick, dt, pmin, pmax, cand, w):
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


@nb.njit(cache=True)
def _percept(tab, ds, sp, st, s):
    """The steering percept k_far theta_far + k_near theta_near (two-point control) at state ``st``."""
    v = st[1]
    dfar = v * sp[_P_T_FAR]
    if dfar < 15.0:
        dfar = 15.0
    elif dfar > HORIZON:
        dfar = HORIZON
    cut = sp[_P_CORNER_CUT]
    th_far = _aim_angle(tab, ds, s + dfar, st[3], st[4], st[5], cut)
    th_near = _aim_angle(tab, ds, s + sp[_P_D_NEAR], st[3], st[4], st[5], cut)
    return sp[_P_K_FAR] * th_far + sp[_P_K_NEAR] * th_near


@nb.njit(cache=True)
def _wanted_force(tab, ds, sp, vp, st, s, ou_v):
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
        vc = _curve_speed(tab[i_s, 3], a0, asl)
        env = np.sqrt(vc * vc + 2.0 * bp * dd)
        if env < vt:
            vt = env
    vc = _curve_speed(sp[_P_KAPPA_UNSEEN], a0, asl)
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


@nb.njit(cache=True, inline="always")
def _steer(delta, target, ou_s, lag, dmax):
    """First-order neuromuscular lag toward the delayed percept plus noise, clipped to eq 2-18."""
    delta = delta + lag * (target + ou_s - delta)
    if delta > dmax:
        delta = dmax
    elif delta < -dmax:
        delta = -dmax
    return delta


@nb.njit(cache=True)
def _filters(sp, dt):
    """Per-step coefficients: OU decay and gain of the speed and steering noise, and the lag."""
    av = np.exp(-dt / sp[_P_T_V])
    ast = np.exp(-dt / sp[_P_T_STEER])
    return av, np.sqrt(1.0 - av * av), ast, np.sqrt(1.0 - ast * ast), dt / sp[_P_T_NM]


@nb.njit(cache=True)
def decide(tabs, lens, ds, ridx, states, s_arr, cars, k, sp, vp, dt, noise, unif, mem, buf, hold_phi, phi0, out):
    """One step of :func:`_drive`'s decisions for a batch of cars, in the controller convention.

    At step k each car c (row r of ``states``/``s_arr``, the cars' states and arc lengths at k)
    answers u(k+1): phi(k+1) from the pedal decision on state k, and delta(k+1) from the
    percept n_tau samples back (kept in ``buf[c]``).  ``mem[c]`` = (delta, phi, ou_v, ou_s).
    The arithmetic is :func:`_drive`'s, so the batch reproduces it exactly.
    """
    dmax = vp[_DMAX]
    pmin = vp[_PMIN]
    pmax = vp[_PMAX]
    n_tau = buf.shape[1] - 1
    av, bv, ast, bst, lag = _filters(sp, dt)
    cand = np.empty(3)
    w = np.empty(3)
    for r in range(cars.shape[0]):
        c = cars[r]
        q = ridx[r]
        tab = tabs[q, :lens[q]]
        st = states[r]
        s = s_arr[r]
        ou_v = av * mem[c, 2] + bv * sp[_P_SIG_V] * noise[c, k, 1]
        want = _wanted_force(tab, ds[q], sp, vp, st, s, ou_v)
        if hold_phi:
            phi_next = phi0
        else:
            phi_next = _pedal_choice(mem[c, 1], want, sp, unif[c, k, 0], unif[c, k, 1], dt, pmin, pmax, cand, w)
        for j in range(n_tau):
            buf[c, j] = buf[c, j + 1]
        buf[c, n_tau] = _percept(tab, ds[q], sp, st, s)
        kn = min(k + 1, noise.shape[1] - 1)
        ou_s = ast * mem[c, 3] + bst * sp[_P_SIG_STEER] * noise[c, kn, 0]
        delta = _steer(mem[c, 0], buf[c, 1], ou_s, lag, dmax)
        mem[c, 0] = delta
        mem[c, 1] = phi_next
        mem[c, 2] = ou_v
        mem[c, 3] = ou_s
        out[r, 0] = delta
        out[r, 1] = phi_next


@nb.njit(cache=True)
def decide_init(sp, vp, dt, noise, phi0, mem):
    """delta(0) and the noise states before the first step, as at t = 0 of :func:`_drive`."""
    av, bv, ast, bst, lag = _filters(sp, dt)
    for c in range(mem.shape[0]):
        ou_s = ast * 0.0 + bst * sp[_P_SIG_STEER] * noise[c, 0, 0]
        mem[c, 0] = _steer(0.0, 0.0, ou_s, lag, vp[_DMAX])
        mem[c, 1] = phi0
        mem[c, 2] = 0.0
        mem[c, 3] = ou_s


@nb.njit(cache=True)
def _drive(tab, ds, s_end, sp, vp, dt, state0, phi0, noise, unif, max_steps, hold_phi):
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
    av, bv, ast, bst, lag = _filters(sp, dt)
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
        buf[n_tau] = _percept(tab, ds, sp, st, s)
        ou_s = ast * ou_s + bst * sp[_P_SIG_STEER] * noise[t, 0]
        delta = _steer(delta, buf[0], ou_s, lag, dmax)
        # ---- speed choice and pedal action (eqs 2-20/2-21), unless the pedal is held fixed
        ou_v = av * ou_v + bv * sp[_P_SIG_V] * noise[t, 1]
        want = _wanted_force(tab, ds, sp, vp, st, s, ou_v)
        if hold_phi:
            phi_next = phi0
        else:
            phi_next = _pedal_choice(phi, want, sp, unif[t, 0], unif[t, 1], dt, pmin, pmax, cand, w)
        deltas[t] = delta
        phis[t] = phi
        rk4_step(st, delta, phi, vp, dt, k1, k2, k3, k4, tmp, states[t + 1])
        phi = phi_next
        s, d = project_point(tab, ds, states[t + 1, 3], states[t + 1, 4], s, 30.0)
        t += 1
        if s >= s_end:
            break
    ss[t] = s
    dxi[t] = d
    deltas[t] = delta
    phis[t] = phi
    return states[: t + 1], deltas[: t + 1], phis[: t + 1], ss[: t + 1], dxi[: t + 1], t


def noise_streams(seed: int, max_steps: int):
    """The subject's noise for a run of at most ``max_steps`` steps: Gaussian (steer, speed), uniform (pedal)."""
    rng = np.random.Generator(np.random.PCG64(int(seed)))
    return rng.standard_normal((max_steps, 2)), rng.random((max_steps, 2))


def resolve(subject, practice: float = 1.0) -> SubjectParams:
    """The parameters of ``subject`` (a name of :data:`SUBJECT_NAMES` or a SubjectParams) at ``practice``."""
    if isinstance(subject, str):
        if subject not in SUBJECTS:
            raise ValueError(f"unknown subject {subject!r}; choose one of {SUBJECT_NAMES}")
        sp = SUBJECTS[subject]
    elif isinstance(subject, SubjectParams):
        sp = subject
    else:
        raise TypeError(f"subject must be a name or SubjectParams, got {type(subject).__name__}")
    return sp.at_practice(practice)


def default_max_time(road: Road) -> float:
    """The time limit of a subject's run over ``road``: the whole road at 8 m/s, plus a minute."""
    return road.drive_length / 8.0 + 60.0


def drive_subject(subject, road: Road, seed: int, params: VehicleParams | None = None,
                  v0: float = 0.0, max_time: float | None = None, fixed_phi: float | None = None,
                  practice: float = 1.0) -> dict:
    """Drive one virtual subject over ``road`` from its start, at rest by default.

    Parameters
    ----------
    subject : str or SubjectParams
        A name from :data:`SUBJECT_NAMES` or a reader's own parameters.
    road : Road
    seed : int
        Seed of the subject's noise (same seed, same run).
    v0 : float
        Initial forward speed (m/s).
    max_time : float, optional
        Stop after this many seconds even if the road is not finished
        (default: long enough for the whole road at 8 m/s).
    fixed_phi : float, optional
        Hold the pedal force at this value throughout (steering-only driving,
        as in the Fig. 6-2 experiment); the subject's pedal model is then unused.
    practice : float
        Level of practice in [0, 1] (section 7.1.6); 1, the default, is the
        practised driver of Appendix A.

    Returns
    -------
    Run
        Columns ``t, v_xi, v_eta, omega, x, y, theta, delta, phi, d_xi`` and ``s`` (50 Hz,
        SI units); ``run.finished`` tells whether it reached the road's end, and
        ``run.meta["provenance"]`` names the subject, seed and settings.
    """
    sp = resolve(subject, practice)
    if not isinstance(road, Road):
        raise TypeError(f"road must be a hcs_lib.plant.roads.Road, got {type(road).__name__}")
    vp = params if params is not None else VehicleParams()
    if not (np.isfinite(v0) and 0 <= v0 <= vp.top_speed):
        raise ValueError(f"v0 must be in [0, {vp.top_speed:.1f}] m/s, got {v0!r}")
    if max_time is None:
        max_time = default_max_time(road)
    if not (np.isfinite(max_time) and max_time > 0):
        raise ValueError(f"max_time must be a positive number of seconds, got {max_time!r}")
    if fixed_phi is not None and not (np.isfinite(fixed_phi) and vp.phi_min <= fixed_phi <= vp.phi_max):
        raise ValueError(f"fixed_phi must lie in [{vp.phi_min}, {vp.phi_max}] N, got {fixed_phi!r}")
    max_steps = int(np.ceil(max_time / DT))
    noise, unif = noise_streams(seed, max_steps)
    state0 = np.array([0.0, v0, 0.0, road.x[0], road.y[0], road.psi[0]])
    states, deltas, phis, s, dxi, t = _drive(road.table, road.ds, road.drive_length, sp.as_array(),
                                             vp.as_array(), DT, state0,
                                             0.0 if fixed_phi is None else float(fixed_phi), noise, unif,
                                             max_steps, fixed_phi is not None)
    cols = {"t": np.arange(states.shape[0]) * DT}
    for i, name in enumerate(("v_xi", "v_eta", "omega", "x", "y", "theta")):
        cols[name] = states[:, i].copy()
    cols.update(delta=deltas.copy(), phi=phis.copy(), s=s.copy(), d_xi=dxi.copy())
    prov = {"source": "virtual subject (hcs_lib.plant.subjects.drive_subject)",
            "subject": subject if isinstance(subject, str) else "custom", "road": road.name, "seed": int(seed),
            "practice": float(practice), "v0": float(v0),
            "fixed_phi": None if fixed_phi is None else float(fixed_phi),
            "subjects_version": SUBJECTS_VERSION, "finished": bool(s[-1] >= road.drive_length)}
    return Run(cols, {"provenance": prov})
