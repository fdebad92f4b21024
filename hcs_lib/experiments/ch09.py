"""Chapter 9: two of the thesis's proposals for future work (section 9.2), made into experiments.

**Model optimisation by SPSA.**  A learned linear Ck model of Chapter 4 already drives; the
thesis proposes to refine its weights against a task criterion J by a stochastic
optimiser such as SPSA (:mod:`hcs_lib.learning.spsa`).  Our criterion is *tight turning*:
the mean, over a grid of s-curves (Fig. 4-11) tighter than any of the stability profile's
and of several entry speeds, of the largest distance from the median (capped at
``LOST``).  SPSA perturbs the model's steering row (its weights in the network's own
normalised coordinates) and leaves its pedal row as learned.  Every replicate's pair of
trials, for all seeds, is one batch of closed-loop drives.  Besides J on the grid it was
optimised on, the result reports J on held-out curves and the price in fidelity: sigma of
Chapter 8 between the human's training run and the model's drive of road #5, before and after.

**sigma as an online monitor.**  A :class:`~hcs_lib.validation.monitor.SimilarityMonitor`
is fitted on a driver's training run; a drive of road #4 in which the virtual subject's
parameters are swapped for another subject's at ``T_SWITCH`` s is watched window by window,
and an alarm is raised where sigma falls below a threshold calibrated on that driver's own
unchanged drives.  Reported: the detection delay and the false alarms on unchanged drives
(held out from the calibration).
"""
from __future__ import annotations

import numpy as np

from .._cache import cached
from .._config import QUICK, quick_or_full
from .._executor import run_jobs
from ..learning.hcs_model import HCSModel, cascade_act, cascade_arrays, cascade_steps
from ..learning.networks import CascadeNetwork
from ..learning.spsa import spsa_minimize
from ..plant import subjects as _subjects
from ..plant.control import Controller, SubjectController, drive, steps_to_drive
from ..plant.roads import s_curve
from ..plant.runs import MPH_TO_MPS
from ..plant.sim import DT
from ..validation.monitor import SimilarityMonitor, first_alarm
from . import ch04
from .data import ROAD_LENGTH, book_road, load_run
from .encoding import KAPPA1, KAPPA2, N_STATES, N_SYMBOLS, compare
from .protocol import LOST, NAMES, RUNS, SIGNALS, TRANSFORMS, check_subject, run_signals

__all__ = ["NAMES", "TIGHT_RADII", "TIGHT_SPEEDS_MPH", "HELD_RADII", "HELD_SPEEDS_MPH", "SPSA", "SPSA_SEEDS",
           "SIGMA_SEEDS", "LinearSteering", "tight_turning", "optimise", "SWITCHES", "T_SWITCH", "MONITOR",
           "N_CALIBRATION", "N_TRIALS", "T_DRIVE", "SwitchedSubject", "switch_drives", "monitor_trials",
           "fidelity_cost", "chapter_work"]

#: The four runs of Chapters 4, 5 and 8.
#: The tight-turning grid SPSA optimises on: s-curve radii (m) and entry speeds (mi/h).
TIGHT_RADII = (50.0, 60.0, 75.0)
TIGHT_SPEEDS_MPH = (30.0, 45.0, 60.0)
#: Held-out curves: radii and speeds between and beside the optimised ones.
HELD_RADII = (55.0, 67.5, 90.0)
HELD_SPEEDS_MPH = (37.5, 52.5)
#: SPSA's settings (gains in the network's normalised coordinates; ``c`` and ``a`` are divided
#: by sqrt(p), so that a perturbation moves the steering output by about the same amount
#: whatever the number p of weights).
SPSA = dict(n_iter=quick_or_full(10, 150), a=0.01, c=0.02, alpha=0.602, gamma=0.101, max_step=0.003,
            eval_every=quick_or_full(5, 10))
#: Seeds of SPSA's perturbations: independent replicates.
SPSA_SEEDS = quick_or_full((0, 1), (0, 1, 2, 3, 4, 5))
#: Replicates of sigma before and after SPSA (each draws its HMMs and its LBG codebook): at least 6 for the
#: sign test of the verdicts to decide at all (2/64 < 0.05), 10 where a replicate is as cheap as here.
SIGMA_SEEDS = quick_or_full((0, 1), tuple(range(10)))


class LinearSteering(Controller):
    """A linear Ck model of Chapter 4 whose steering weights are given per car.

    The model maps zeta to u = (delta, phi) through its normalisers and one affine layer
    (``CascadeNetwork`` with no hidden unit).  ``thetas`` (n_cars, p) replace the layer's steering
    row, [bias, weights] in the network's normalised coordinates (p = n_in + 1); the pedal
    row is the model's own.  With ``thetas`` equal to :meth:`steering_row` the controller is the
    model.  Car c of a drive uses ``thetas[c]`` (a single row is shared by every car).
    """

    sees_world = True     # for the car indices: the rows of zeta are the cars still driving

    def __init__(self, model: HCSModel, thetas):
        if not isinstance(model, HCSModel) or not isinstance(getattr(model, "network_", None), CascadeNetwork):
            raise TypeError("model must be a fitted HCSModel with a CascadeNetwork (a Ck model of Chapter 4)")
        if model.network_.n_hidden_ != 0:
            raise ValueError(f"the model has {model.network_.n_hidden_} hidden units: only a linear Ck model "
                             "(no hidden unit) has one steering row to optimise")
        self.model = model
        self.space = model.space
        W = np.asarray(model.network_.stages_[0], dtype=np.float64)
        self.pedal_row = W[1].copy()
        th = np.array(thetas, dtype=np.float64)
        if th.ndim == 1:
            th = th[None]
        if th.ndim != 2 or th.shape[1] != W.shape[1] or not np.all(np.isfinite(th)):
            raise ValueError(f"thetas must be finite rows of {W.shape[1]} steering weights, "
                             f"got shape {np.shape(thetas)}")
        self.thetas = th

    @staticmethod
    def steering_row(model: HCSModel) -> np.ndarray:
        """The model's own steering row [bias, weights] (the start of the optimisation)."""
        return np.asarray(model.network_.stages_[0], dtype=np.float64)[0].copy()

    def reset(self, roads):
        if len(self.thetas) not in (1, len(roads)):
            raise ValueError(f"{len(self.thetas)} rows of steering weights for {len(roads)} cars")
        # the network's output layer per car: that car's steering row over the model's pedal row
        W = np.empty((len(self.thetas), 2, self.thetas.shape[1]))
        W[:, 0] = self.thetas
        W[:, 1] = self.pedal_row
        self._arrays = cascade_arrays(self.model, W)

    def act(self, zeta, k, world):
        return cascade_act(self._arrays, zeta, world["cars"] if len(self.thetas) > 1 else None)

    def compiled_steps(self):
        """The drive in compiled code (:func:`~hcs_lib.learning.hcs_model.cascade_steps`): :meth:`act`'s controls."""
        return cascade_steps(self._arrays)


def _curves(radii, speeds):
    roads = [s_curve(float(r)) for r in radii]
    cells = [(roads[i], float(v) * MPH_TO_MPS) for i in range(len(radii)) for v in speeds]
    n_steps = max(steps_to_drive(r, min_speed=2.0) for r in roads)     # as ch04.profile: 2 m/s at least
    return cells, n_steps


def tight_turning(model: HCSModel, thetas, radii=TIGHT_RADII, speeds_mph=TIGHT_SPEEDS_MPH) -> np.ndarray:
    """J for each row of ``thetas``: the mean over the grid of min(max |d_xi|, ``LOST``) (m).

    One batch of ``len(thetas) * len(radii) * len(speeds_mph)`` closed-loop drives through the
    s-curves of Fig. 4-11 (90-degree arcs), each from the straight before the curve at its entry speed.
    """
    th = np.atleast_2d(np.asarray(thetas, dtype=np.float64))
    cells, n_steps = _curves(radii, speeds_mph)
    roads = [r for _ in range(len(th)) for r, _ in cells]
    v0 = np.array([v for _ in range(len(th)) for _, v in cells])
    ctrl = LinearSteering(model, np.repeat(th, len(cells), axis=0))
    runs = drive(ctrl, roads, n_steps, v0=v0, stop_offroad=LOST)
    worst = np.array([min(float(np.max(np.abs(r.d_xi))), LOST) for r in runs])
    return worst.reshape(len(th), len(cells)).mean(axis=1)


def _model(subject):
    return ch04.fit_model(subject, "Ck", ch04.selected_k(subject))


def optimise(subject: str, seeds=SPSA_SEEDS, n_iter: int = SPSA["n_iter"], a: float = SPSA["a"],
             c: float = SPSA["c"], max_step: float = SPSA["max_step"]) -> dict:
    """SPSA on the steering row of ``subject``'s linear Ck model against :func:`tight_turning` (cached).

    One replicate per seed, all from the model's own weights; each replicate's answer is its
    evaluated iterate of lowest J (:class:`~hcs_lib.learning.spsa.SPSAResult`).  Returns ``theta0`` (p,),
    ``theta`` (r, p) the answers, ``loss`` (r, n_evals) J at the iterates with ``evaluated_at``, ``J0``/``J``
    on the optimised grid and ``H0``/``H`` on the held-out one (before: scalars; after: (r,)),
    ``n_points`` (closed-loop trials per replicate's criterion evaluations, in all), and the road-#5
    drives (signals of :data:`~hcs_lib.experiments.ch07.SIGNALS`, float32) of the model before
    (``x_before``) and after (``x_after<i>``) with ``finished`` ((1 + r,), before first).
    """
    check_subject(subject)
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ValueError("give at least one SPSA seed")
    n_iter = int(n_iter)
    params = {"subject": subject, "seeds": seeds, "n_iter": n_iter, "a": float(a), "c": float(c),
              "max_step": float(max_step), "alpha": SPSA["alpha"], "gamma": SPSA["gamma"],
              "eval_every": SPSA["eval_every"], "radii": list(TIGHT_RADII), "speeds": list(TIGHT_SPEEDS_MPH),
              "held": [list(HELD_RADII), list(HELD_SPEEDS_MPH)], "lost": LOST, "length": ROAD_LENGTH,
              "quick": QUICK}

    def compute():
        model = _model(subject)
        theta0 = LinearSteering.steering_row(model)
        scale = 1.0 / np.sqrt(theta0.size)
        res = spsa_minimize(lambda th: tight_turning(model, th), theta0, n_iter, a=a * scale, c=c * scale,
                            alpha=SPSA["alpha"], gamma=SPSA["gamma"], random_state=seeds,
                            eval_every=SPSA["eval_every"], max_step=max_step * scale)
        both = np.vstack([theta0, res.best_theta])
        held = tight_turning(model, both, HELD_RADII, HELD_SPEEDS_MPH)
        rd = book_road(5)
        runs = drive(LinearSteering(model, both), [rd] * len(both), steps_to_drive(rd), v0=0.0, stop_offroad=LOST)
        out = {"theta0": theta0, "theta": res.best_theta, "loss": res.loss, "evaluated_at": res.evaluated_at,
               "J0": float(res.loss[0, 0]), "J": res.best_loss, "H0": float(held[0]), "H": held[1:],
               "n_points": np.array(res.n_points // len(seeds)),
               "finished": np.array([bool(r.finished) for r in runs])}
        out["x_before"] = run_signals(runs[0]).astype(np.float32)
        for i, r in enumerate(runs[1:]):
            out[f"x_after{i}"] = run_signals(r).astype(np.float32)
        return out

    return cached("ch09_spsa", params, compute, deps=__name__)


def fidelity_cost(subject: str, hmm_seed: int = 0, **kw) -> dict:
    """sigma (Chapter 8's encoding, {x, u}) between ``subject``'s training run and his linear Ck
    model's drive of road #5, before and after each SPSA replicate of :func:`optimise` (cached).

    One comparison holds the training run, the human's own drive of road #5, the model's drive
    before and every replicate's after, so all share one encoding.  A drive that lost the road
    scores 0.  Returns ``before`` (scalar), ``after`` (r,), ``self`` (the human's road-#5 drive).
    """
    opt = optimise(subject, **kw)
    params = {"subject": subject, "hmm_seed": int(hmm_seed), "spsa": {k: v for k, v in kw.items()},
              "kappa": [KAPPA1, KAPPA2], "L": N_SYMBOLS, "n_s": N_STATES, "length": ROAD_LENGTH, "quick": QUICK}

    def compute():
        r = len(opt["J"])
        sets = [run_signals(load_run(subject, RUNS[subject])), run_signals(load_run(subject, 5))]
        sets.append(opt["x_before"] if opt["finished"][0] else None)
        sets += [opt[f"x_after{i}"] if opt["finished"][1 + i] else None for i in range(r)]
        seeds = [int(hmm_seed), 9]
        S = compare(sets, SIGNALS, seeds, vq_seed=seeds)      # each replicate draws its HMMs and its codebook
        return {"self": float(S[1, 0]), "before": float(S[2, 0]), "after": S[3:, 0].copy()}

    return cached("ch09_sigma_cost", params, compute, deps=__name__)


# ---------------------------------------------------------------- the monitor

#: Strategy switches watched: (driver before, driver after).  Pairs of subjects with the same
#: perceptual-motor delay, so that only the strategy changes (the delay line is the first driver's).
SWITCHES = (("Larry", "Moe"), ("Moe", "Groucho"), ("Groucho", "Larry"))
#: Length of every monitored drive of road #4 (s), and when the parameters are swapped in a changed one.
T_DRIVE = quick_or_full(200.0, 720.0)
T_SWITCH = T_DRIVE / 2
#: The monitor: window and hop (s), the calibration quantile of the threshold, and the number of
#: consecutive low windows that raise an alarm.
MONITOR = dict(window_s=quick_or_full(40.0, 60.0), hop_s=5.0, quantile=0.01, n_consecutive=3)
#: Unchanged drives of each driver that set his threshold, and drives of each kind evaluated.
N_CALIBRATION = quick_or_full(2, 6)
N_TRIALS = quick_or_full(2, 6)
_MONITOR_ROAD = 4


class SwitchedSubject(SubjectController):
    """A virtual subject whose parameters become ``after``'s at step ``k_switch`` (one car per seed).

    Its noise streams, pedal state and delay line run on unbroken: only the strategy (every
    parameter of :class:`~hcs_lib.plant.subjects.SubjectParams`) changes.  The delay line keeps the
    first subject's length, so give two subjects with the same ``tau``.
    """

    def __init__(self, before, after, k_switch: int, seeds, max_time: float | None = None):
        super().__init__(before, seeds, max_time=max_time)
        self.sp_before, self.sp_after = self.sp, _subjects.resolve(after)
        if isinstance(k_switch, bool) or int(k_switch) != k_switch or k_switch < 0:
            raise ValueError(f"k_switch must be a non-negative step number, got {k_switch!r}")
        self.k_switch = int(k_switch)
        if round(self.sp.tau / DT) != round(self.sp_after.tau / DT):
            raise ValueError(f"the two subjects' delays differ ({self.sp.tau} s and {self.sp_after.tau} s): "
                             "pick a pair with the same tau")

    def act(self, zeta, k, world):
        self.sp = self.sp_after if k >= self.k_switch else self.sp_before
        return super().act(zeta, k, world)


def switch_drives(before: str, after: str | None, seeds) -> list:
    """``before``'s drives of road #4, one per noise seed, :data:`T_DRIVE` s long, his parameters swapped
    for ``after``'s at :data:`T_SWITCH` (``after=None``: unchanged); one batch, cached.  Each drive is
    its (T, 5) signals of :data:`~hcs_lib.experiments.ch07.SIGNALS` (float32)."""
    for name in (before, after):
        if name is not None and name not in _subjects.SUBJECTS:
            raise ValueError(f"unknown subject {name!r}; choose one of {_subjects.SUBJECT_NAMES}")
    seeds = [int(x) for x in seeds]
    params = {"before": before, "after": after, "seeds": seeds, "t_drive": T_DRIVE, "t_switch": T_SWITCH,
              "road": _MONITOR_ROAD, "length": ROAD_LENGTH, "version": _subjects.SUBJECTS_VERSION}

    def compute():
        rd = book_road(_MONITOR_ROAD)
        n_steps = int(round(T_DRIVE / DT))
        k_switch = int(round(T_SWITCH / DT)) if after is not None else n_steps + 1
        ctrl = SwitchedSubject(before, after or before, k_switch, seeds, max_time=T_DRIVE + 1.0)
        runs = drive(ctrl, [rd] * len(seeds), n_steps, v0=0.0)
        return {f"x{i}": run_signals(r).astype(np.float32) for i, r in enumerate(runs)}

    out = cached("ch09_switch_drives", params, compute, deps=__name__)
    return [out[f"x{i}"] for i in range(len(seeds))]


def _seeds(before, kind, n):
    return [9000 + 100 * NAMES.index(before) + 10 * kind + i for i in range(n)]


def monitor_trials(before: str, after: str) -> dict:
    """The monitor of ``before`` watching for the switch to ``after`` (cached).

    Fitted on ``before``'s training run, calibrated on :data:`N_CALIBRATION` of his unchanged drives;
    evaluated on :data:`N_TRIALS` changed and as many held-out unchanged drives.  Returns
    ``threshold`` and ``calibration_sigma``, and for each kind (``changed_``, ``unchanged_``) per drive:
    ``alarm`` the time of its first alarm (s, NaN for none), ``detected`` the first alarm among windows
    ending after :data:`T_SWITCH`, ``low`` the share of its windows below the threshold, ``minutes``
    its length; ``times`` (the longest drive's window ends) and ``sigma`` (n, n_windows; NaN past a
    drive's end) every window's score.
    """
    params = {"before": before, "after": after, "monitor": MONITOR, "t_drive": T_DRIVE, "t_switch": T_SWITCH,
              "n_cal": N_CALIBRATION, "n": N_TRIALS, "kappa": [KAPPA1, KAPPA2], "L": N_SYMBOLS, "n_s": N_STATES,
              "length": ROAD_LENGTH, "quick": QUICK}

    def compute():
        ref = run_signals(load_run(before, RUNS[before]))
        calib = switch_drives(before, None, _seeds(before, 0, N_CALIBRATION))
        mon = SimilarityMonitor([TRANSFORMS[c] for c in SIGNALS], KAPPA1, KAPPA2, N_SYMBOLS, N_STATES, dt=DT,
                                random_state=NAMES.index(before), **MONITOR).fit(ref, calib)
        out = {"threshold": np.array(mon.threshold_), "calibration_sigma": mon.calibration_sigma_}
        for kind, other, code in (("changed", after, 1), ("unchanged", None, 2)):
            res = [mon.watch(x) for x in switch_drives(before, other, _seeds(before, code, N_TRIALS))]
            longest = max(res, key=lambda r: len(r["times"]))
            sig = np.full((len(res), len(longest["times"])), np.nan)
            for i, r in enumerate(res):
                sig[i, :len(r["sigma"])] = r["sigma"]
            out[f"{kind}_times"] = longest["times"]
            out[f"{kind}_sigma"] = sig
            out[f"{kind}_alarm"] = np.array([r["alarm_time"] for r in res])
            out[f"{kind}_detected"] = np.array([first_alarm(r["times"], r["low"], mon.n_consecutive, T_SWITCH)
                                                for r in res])
            out[f"{kind}_low"] = np.array([r["low"].mean() for r in res])
            out[f"{kind}_minutes"] = np.array([r["times"][-1] / 60.0 for r in res])
        return out

    return cached("ch09_monitor", params, compute, deps=__name__)


def _work(what, *args):
    if what == "spsa":
        return [fidelity_cost(args[0], h) for h in SIGMA_SEEDS]
    return monitor_trials(*args)


#: Relative cost of a job of :func:`chapter_work`, so that the longest start first; only the order of the work
#: depends on it, never a result.  Worker-seconds of each job in a cold full-size build (2026-12-25, 2 cores):
#: SPSA and its sigma costs Moe 154, Harpo 136, Larry 95, Groucho 78; each monitor job about 19; divided by 10.
_COST = {"Moe": 15, "Harpo": 14, "Larry": 10, "Groucho": 8}


def _cost(job):
    return _COST.get(job[1], 15) if job[0] == "spsa" else 2


def chapter_work(n_jobs: int = 2) -> None:
    """Everything Chapter 9 computes, on ``n_jobs`` worker processes (results land in the cache)."""
    jobs = [("spsa", s) for s in NAMES] + [("monitor", b, a) for b, a in SWITCHES]
    run_jobs(_work, jobs, n_jobs=n_jobs, cost=_cost)
