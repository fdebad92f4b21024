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

import numpy as np

from ._kernels import SUBJECT_FIELDS, subject_run
from ._kernels import decide as decide
from ._kernels import decide_init as decide_init
from .roads import Road
from .runs import Run
from .sim import DT, VehicleParams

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


# The compiled kernels (``_kernels``) read the packed parameters by position (``SUBJECT_FIELDS``).
if tuple(f.name for f in fields(SubjectParams)) != SUBJECT_FIELDS:
    raise ImportError("SubjectParams' fields are not _kernels.SUBJECT_FIELDS: the compiled kernels would read "
                      "the packed parameters at the wrong positions")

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
    states, deltas, phis, s, dxi, t = subject_run(road.table, road.ds, road.drive_length, sp.as_array(),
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
