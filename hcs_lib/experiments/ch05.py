"""Chapter 5's experiments: the hybrid continuous/discontinuous controller on the four runs of Chapter 4.

Each run X^(1,2), X^(3,1), X^(4,1), X^(5,2) (:data:`~hcs_lib.experiments.RUNS`) gets a
:class:`~hcs_lib.learning.hybrid.HybridModel` on the input space Chapter 4 selected for it
(eqs 4-1..4-3, Table 4-1 as this book chose it), with Chapter 4's linear Ck model as its
steering, L = 512 codes (section 5.2.1), eps_s chosen on validation road #4 and the
model then tested on road #5.  The controller is stochastic: every figure of merit is
taken over :data:`N_DRIVES` drives (one batch, each car its own draws).

Fitted models are cached as plain arrays (never a pickle); drives are cached as their
statistics and one example run.
"""
from __future__ import annotations

import numpy as np

from .._cache import cached
from .._config import QUICK, quick_or_full
from .._executor import run_jobs
from ..base import from_arrays
from ..learning.hybrid import EPS_GRID, HybridModel, linear_ck, pedal_actions
from ..learning.mlp import MLPClassifier
from ..plant.control import drive, steps_to_drive
from ..plant.input_space import Normalizer, input_vectors
from ..plant.roads import HORIZON, OFFROAD_DXI, Road, Segment
from ..plant.runs import COLUMNS, MPS_TO_MPH, Run
from ..plant.sim import DT
from ..plant.subjects import SUBJECTS, drive_subject, run_seed
from ..validation.hmm import DiscreteHMM
from ..validation.vq import LBGQuantizer
from . import ch04
from .data import book_road, load_run
from .protocol import LOST, RADII, RUNS, SPEEDS_MPH, column, kept_share, profile, space_k

__all__ = ["RUNS", "N_CODES", "N_DRIVES", "N_CHECK", "fit_hybrid", "fit_hybrids", "road5_drives", "drive_stats",
           "STAT_NAMES", "curve_road", "curve_drives", "switch_near_edge", "posterior_stretch", "switch_waits",
           "profiles", "example_run", "vmin_per_20km", "subject_increments", "chapter_work", "BC", "PEDALS",
           "OBS_CONFIGS", "observable_comparison", "PROFILE_SEEDS", "hybrid_shares", "OBS_SEEDS", "stat"]

#: L of eq 5-17 (section 5.2.1: 512 levels).
N_CODES = quick_or_full(64, 512)
#: Stochastic drives of each hybrid model over road #5 (one batch).
N_DRIVES = quick_or_full(3, 10)
#: Drives per eps_s value on road #4 when eps_s is chosen.
N_CHECK = quick_or_full(2, 4)
#: Statistics of a drive (:func:`drive_stats`).
STAT_NAMES = ("finished", "km", "max_dxi", "offroad_share", "excursions", "brake_share", "switches_per_km",
              "mean_mph", "vmin_fired")


def stat(drives: dict, name: str) -> np.ndarray:
    """One statistic (a name of :data:`STAT_NAMES`) of every drive of a :func:`road5_drives` result."""
    return column(drives["stats"], STAT_NAMES, name)


def _check(subject):
    if subject not in RUNS:
        raise ValueError(f"subject must be one of {sorted(RUNS)} (the runs of Chapters 4 and 5), got {subject!r}")


#: The pedal models compared: the thesis's, the alternative architecture of Fig. 5-13, behaviour cloning.
PEDALS = {"vq": "hybrid (thesis)", "switched": "Fig. 5-13: switched continuous", "mlp": "behaviour cloning"}
#: The behaviour-cloning baseline's classifier (pedal="mlp"): two tanh layers of 64, Adam.
BC = dict(hidden=(64, 64), lr=1e-3, batch_size=256, max_epochs=quick_or_full(5, 100), patience=quick_or_full(2, 10))


def fit_hybrid(subject: str, eps_s: float | None = None, n_codes: int = N_CODES, pedal: str = "vq",
               k: int | None = None) -> HybridModel:
    """The hybrid model of ``subject``'s run (cached): Chapter 4's space and linear Ck steering.

    ``k``: the input space {x^k, u^k, z^10} of eq 5-14 (and of the Ck steering model); None for the
    k Chapter 4 selected for the run (Table 4-1); Chapter 8 varies it (Fig. 8-3).

    ``eps_s=None`` chooses eps_s on road #4 (deviation 45); 0 switches the modification off.
    ``pedal="mlp"``: the behaviour-cloning baseline (a softmax classifier over the actions, :data:`BC`)
    in place of the thesis's code-based pedal model, all else the same; ``pedal="switched"``: the
    alternative architecture of Fig. 5-13 (see :class:`~hcs_lib.learning.hybrid.HybridModel`).
    """
    _check(subject)
    if pedal not in PEDALS:
        raise ValueError(f"pedal must be one of {list(PEDALS)}, got {pedal!r}")
    k = ch04.resolve_k(subject, k)
    road = RUNS[subject]
    params = {"subject": subject, "road": road, "k": k, "eps_s": None if eps_s is None else float(eps_s),
              "n_codes": int(n_codes), "n_check": N_CHECK, "grid": list(EPS_GRID), "lost": LOST,
              "pedal": pedal, "bc": {a: list(b) if isinstance(b, tuple) else b for a, b in BC.items()}}

    def compute():
        steering = ch04.fit_model(subject, "Ck", k)
        m = HybridModel(space_k(k), n_codes=int(n_codes), eps_s=eps_s, steering=steering, n_check=N_CHECK,
                        lost=LOST, pedal=pedal, classifier=MLPClassifier(random_state=0, **BC),
                        random_state=0)
        m.fit([load_run(subject, road)], [book_road(road)], validation_road=book_road(4))
        return m.to_arrays()

    return from_arrays(cached("ch05_model", params, compute, deps=__name__))


def fit_hybrids(specs, n_jobs: int = 2) -> list:
    """:func:`fit_hybrid` for each (subject[, eps_s, n_codes, pedal, k]) of ``specs``, the missing ones in parallel."""
    return run_jobs(fit_hybrid, [tuple(s) for s in specs], n_jobs=n_jobs, desc="Chapter 5 models")


def drive_stats(run, vmin_fired: int = 0) -> np.ndarray:
    """The figures of merit of one drive (:data:`STAT_NAMES`): whether it finished, km driven,
    max |d_xi|, share of time off the road (|d_xi| > 5 m), excursions off it, share of time
    braking, gas/brake switches per km (the sign of phi changing: actions A4 and A8 for a
    hybrid model or a human, any crossing for a continuous model), mean speed (mi/h), and
    firings of rule 5-27."""
    d = np.abs(np.asarray(run["d_xi"]))
    off = d > OFFROAD_DXI
    km = float(np.sum(np.hypot(np.diff(run["x"]), np.diff(run["y"])))) / 1000.0
    brake = np.asarray(run["phi"]) < 0
    switches = int(np.count_nonzero(brake[1:] != brake[:-1]))
    return np.array([float(run.finished), km, float(d.max()), float(off.mean()),
                     float(np.count_nonzero(off[1:] & ~off[:-1]) + off[0]), float(brake.mean()),
                     switches / max(km, 1e-9), float(np.mean(np.hypot(run["v_xi"], run["v_eta"])) * MPS_TO_MPH),
                     float(vmin_fired)])


def road5_drives(subject: str, eps_s: float | None = None, n: int = N_DRIVES, seed: int = 0,
                 pedal: str = "vq") -> dict:
    """``n`` stochastic drives of the hybrid model over test road #5 from rest (cached).

    ``eps_s``: None for the model as fitted (eps_s chosen on road #4), a number to drive the same
    model with that modification instead (0: none; :meth:`HybridModel.set_eps`); ``pedal`` as in
    :func:`fit_hybrid`.

    Returns ``stats`` (n, len(STAT_NAMES)) and the first drive's columns as ``run__<column>``.
    """
    _check(subject)
    params = {"subject": subject, "eps_s": None if eps_s is None else float(eps_s), "n": int(n), "seed": int(seed),
              "n_codes": N_CODES, "lost": LOST, "pedal": pedal}

    def compute():
        m = fit_hybrid(subject, pedal=pedal).set_params(random_state=int(seed))
        if eps_s is not None:
            m.set_eps(eps_s)             # the same statistics, other priors (eps_s = 0: unmodified)
        road = book_road(5)
        runs = drive(m, [road] * int(n), steps_to_drive(road), v0=0.0, stop_offroad=LOST)
        stats = np.array([drive_stats(r, int(f)) for r, f in zip(runs, m.vmin_count_)])
        return {"stats": stats} | {f"run__{c}": runs[0][c] for c in (*COLUMNS, "s")} | {
            "finished": np.array(runs[0].finished)}

    return cached("ch05_drives", params, compute, deps=__name__)


def example_run(drives: dict) -> Run:
    """The first drive stored by :func:`road5_drives` as a :class:`~hcs_lib.plant.runs.Run`."""
    cols = {c: drives[f"run__{c}"] for c in (*COLUMNS, "s")}
    return Run(cols, {"finished": bool(drives["finished"])})


# ------------------------------------------------------------------ section 5.3.1: the sample curve
#: The curve of section 5.3.1: a 75 m straight, then a 150 m radius, 120 degree turn.
CURVE_STRAIGHT, CURVE_RADIUS, CURVE_SWEEP_DEG = 75.0, 150.0, 120.0
#: Straight before the 75 m (the car settles at its own speed there) and after the turn (m).
CURVE_LEAD, CURVE_OUT = 400.0, 200.0


def curve_road() -> Road:
    """The road of section 5.3.1, built (our random roads need not hold it): a lead-in, the 75 m
    straight, the 150 m / 120 degree right turn, a straight out."""
    b = np.deg2rad(CURVE_SWEEP_DEG)
    return Road([Segment("S", CURVE_LEAD + CURVE_STRAIGHT), Segment("C", CURVE_RADIUS * b, CURVE_RADIUS, b),
                 Segment("S", CURVE_OUT + HORIZON)], name="section 5.3.1 curve")


def _curve_times(run):
    """(time the 75 m straight starts, time the turn ends, first brake onset after the straight starts)."""
    s0 = CURVE_LEAD
    s1 = CURVE_LEAD + CURVE_STRAIGHT + CURVE_RADIUS * np.deg2rad(CURVE_SWEEP_DEG)
    s, t, phi = np.asarray(run["s"]), np.asarray(run["t"]), np.asarray(run["phi"])
    i0, i1 = np.searchsorted(s, s0), np.searchsorted(s, s1)
    if i1 >= len(s):
        return np.nan, np.nan, np.nan
    brake = np.flatnonzero(phi[i0:i1] < 0)
    return t[i0], t[i1], (t[i0 + brake[0]] if brake.size else np.nan)


def curve_drives(subject: str, n: int = N_DRIVES, seed: int = 0) -> dict:
    """The virtual human and ``n`` drives of the hybrid model through :func:`curve_road` (cached).

    Both start at the human's mean speed on his training run.  Returns ``human`` and
    ``model`` (n, 3) (times at which the straight starts and the turn ends, brake onset),
    and the human's and the first model drive's columns (``human__<c>``, ``model__<c>``).
    """
    _check(subject)
    params = {"subject": subject, "n": int(n), "seed": int(seed), "n_codes": N_CODES, "lead": CURVE_LEAD}

    def compute():
        road = curve_road()
        X = load_run(subject, RUNS[subject])
        v0 = float(np.mean(X["v_eta"]))
        human = drive_subject(subject, road, seed=run_seed(subject, 1, 0), v0=v0)
        m = fit_hybrid(subject).set_params(random_state=int(seed))
        model = drive(m, [road] * int(n), steps_to_drive(road), v0=v0, stop_offroad=LOST)
        hs = drive(ch04.fit_model(subject, "Ck", ch04.selected_k(subject)), road, steps_to_drive(road), v0=v0,
                   stop_offroad=LOST)[0]
        out = {"human": np.array(_curve_times(human)), "model": np.array([_curve_times(r) for r in model]),
               "ck": np.array(_curve_times(hs)), "v0": np.array(v0)}
        for name, r in (("human", human), ("model", model[0])):
            for c in ("t", "v_xi", "v_eta", "delta", "phi", "d_xi", "s"):
                out[f"{name}__{c}"] = np.asarray(r[c])
        return out

    return cached("ch05_curve", params, compute, deps=__name__)


# ------------------------------------------------------------------ Figs 5-2, 5-11, 5-12
def switch_near_edge(run, dphi_g: float, dphi_b: float, window: float = 3.0) -> float:
    """Fig. 5-2: the time t_s of the gas-to-brake switch (A4) followed, within ``window`` s, by the
    largest |d_xi| of the run: where braking at t_s kept the car on the road."""
    phi = np.asarray(run["phi"])
    acts = pedal_actions(phi[:-1], phi[1:], dphi_g, dphi_b)
    sw = np.flatnonzero(acts == 4) + 1
    if sw.size == 0:
        raise ValueError("the run never switches from the gas to the brake")
    n = int(round(window / DT))
    d = np.abs(np.asarray(run["d_xi"]))
    peak = np.array([d[i:i + n].max() for i in sw])
    return float(run["t"][sw[int(np.argmax(peak))]])


def posterior_stretch(model: HybridModel, run, road: Road, t0: float, t1: float) -> dict:
    """Fig. 5-11: the posterior P(A_i | O) of eq 5-19 along a stretch [t0, t1] of ``model``'s own drive."""
    X, _, k = input_vectors(run, road, model.space)
    t = np.asarray(run["t"])[k]
    sel = (t >= t0) & (t <= t1)
    i_phi = model.space.labels().index("phi(k)")
    return {"t": t[sel], "P": model.posterior(X[sel], X[sel, i_phi]), "phi": X[sel, i_phi]}


def switch_waits(model: HybridModel, zeta, n: int = quick_or_full(1000, 5000), max_steps: int = 100) -> dict:
    """Fig. 5-12's Monte-Carlo check: ``n`` cars all seeing the input vector ``zeta`` draw actions
    step after step from the controller's own stream; returns the share of them that switched
    pedal within m steps (m = 1..max_steps) and the posterior p of the switch."""
    zeta = np.atleast_2d(np.asarray(zeta, dtype=np.float64))
    i_phi = model.space.labels().index("phi(k)")
    phi = float(zeta[0, i_phi])
    p = float(model.posterior(zeta, [phi])[0, 3 if phi >= 0 else 7])
    model.reset([None] * int(n))
    first = np.full(int(n), max_steps + 1)
    Z = np.repeat(zeta, int(n), axis=0)
    for m in range(1, max_steps + 1):
        nxt = model.act(Z, m)[:, 1]
        switched = (nxt < 0) if phi >= 0 else (nxt >= 0)
        first = np.where(switched & (first > max_steps), m, first)
    share = np.array([np.mean(first <= m) for m in range(1, max_steps + 1)])
    return {"m": np.arange(1, max_steps + 1), "share": share, "p": p}


def profiles(subject: str) -> dict:
    """Stability profiles (the s-curve grid of Fig. 4-11) of the hybrid model, the behaviour-cloning
    baseline and the linear Ck model (cached)."""
    _check(subject)
    params = {"subject": subject, "radii": RADII.tolist(), "speeds": SPEEDS_MPH.tolist(),
              "lost": LOST, "n_codes": N_CODES, "quick": QUICK}

    def compute():
        out = {}
        for name, model in (("hybrid", fit_hybrid(subject)), ("bc", fit_hybrid(subject, pedal="mlp")),
                            ("switched", fit_hybrid(subject, pedal="switched")),
                            ("ck", ch04.fit_model(subject, "Ck", ch04.selected_k(subject)))):
            prof = profile(model)
            out[name], out[f"{name}_finished"] = prof["max_dxi"], prof["finished"]
        return out

    return cached("ch05_profiles", params, compute, deps=__name__)


#: Replicates of the hybrid model's stability profile (its random draws seeded 0..9; the linear Ck
#: model is deterministic and needs one).
PROFILE_SEEDS = quick_or_full((0, 1), tuple(range(10)))


def hybrid_shares(subject: str, seeds=PROFILE_SEEDS) -> dict:
    """The share of the s-curve grid's cells (Fig. 4-11) kept within 5 m by the hybrid model, one
    stability profile per seed of its random draws (cached); ``ck``: the linear Ck model's share."""
    _check(subject)
    seeds = [int(x) for x in seeds]
    params = {"subject": subject, "seeds": seeds, "radii": RADII.tolist(), "speeds": SPEEDS_MPH.tolist(),
              "lost": LOST, "n_codes": N_CODES, "quick": QUICK}

    def compute():
        m = fit_hybrid(subject)
        shares = [kept_share(profile(m.set_params(random_state=seed))) for seed in seeds]
        ck = kept_share(profile(ch04.fit_model(subject, "Ck", ch04.selected_k(subject))))
        return {"seeds": np.array(seeds), "hybrid": np.array(shares), "ck": np.array(ck)}

    return cached("ch05_shares", params, compute, deps=__name__)


#: Replicates of section 5.1.3's comparison (each draws its LBG codebook and its HMMs).
OBS_SEEDS = quick_or_full((0, 1), tuple(range(6)))


def chapter_work(n_jobs: int = 2) -> None:
    """Everything this chapter computes, the independent parts side by side: the four models,
    then their road-#5 drives (with and without the prior modification), curve drives and profiles."""
    fit_hybrids([(s, None, N_CODES, p) for p in PEDALS for s in RUNS], n_jobs=n_jobs)
    jobs = [(s, None, N_DRIVES, 0, p) for p in PEDALS for s in RUNS] + [(s, 0.0) for s in RUNS]
    run_jobs(road5_drives, jobs, n_jobs=n_jobs, desc="Chapter 5 drives")
    run_jobs(curve_drives, [(s,) for s in RUNS], n_jobs=n_jobs, desc="Chapter 5 curves")
    run_jobs(profiles, [(s,) for s in RUNS], n_jobs=n_jobs, desc="Chapter 5 profiles")
    run_jobs(observable_comparison, [(s, N_CODES, 1e-4, seed) for s in RUNS for seed in OBS_SEEDS], n_jobs=n_jobs,
             desc="Chapter 5 n_O, n_s")
    run_jobs(hybrid_shares, [(s,) for s in RUNS], n_jobs=n_jobs, desc="Chapter 5 profile replicates")


#: Section 5.1.3's comparison: (n_O, n_s) of the sequence models set beside the thesis's n_O = n_s = 1.
OBS_CONFIGS = ((1, 1), (0, 1), (0, 2), (0, 4))     # n_O = 0 stands for n_O = m (the run's k)


def observable_comparison(subject: str, n_codes: int = N_CODES, rho: float = 1e-4, seed: int = 0) -> dict:
    """Section 5.1.3, tested: the pedal model of the thesis (n_x = n_u = m, one observable, one state)
    against models of n_x = n_u = 1 inputs seen as sequences of n_O = m codes by n_s-state HMMs (cached).

    Every model is trained on the first half of the run's steps and scored on the second half:
    the mean log-probability (nats per step) it gives the action the subject actually took, over
    all test steps and over the switches (A4, A8) alone.  The priors here get one added count per
    action, so that an action the first half never took keeps a chance.  Returns, per configuration of
    :data:`OBS_CONFIGS`, ``ll_all`` and ``ll_switch``, and the n_O, n_s used; ``prior_all`` and
    ``prior_switch`` score the priors alone, the reference of no input at all.
    """
    _check(subject)
    k = ch04.selected_k(subject)
    params = {"subject": subject, "k": k, "n_codes": int(n_codes), "rho": float(rho), "seed": int(seed),
              "configs": [list(c) for c in OBS_CONFIGS]}

    def compute():
        run, road = load_run(subject, RUNS[subject]), book_road(RUNS[subject])
        out = {"n_O": [], "n_s": [], "ll_all": [], "ll_switch": []}
        for n_obs, n_states in OBS_CONFIGS:
            m = k if n_obs == 0 else 1
            space = space_k(k if n_obs == 1 else 1)
            X, Y = linear_ck(space).training_data([run], [road])
            i_phi = space.labels().index("phi(k)")
            acts = pedal_actions(X[:, i_phi], Y[:, 1], *subject_increments(subject))
            half = len(X) // 2
            norm = Normalizer().fit(X[:half])
            Z = norm.transform(X)
            vq = LBGQuantizer(n_codes=int(n_codes), random_state=[seed, 5]).fit(Z[:half])
            codes = vq.predict(Z)
            # O(k) = codes k-m+1..k (eq 5-16); steps without m codes of history are left out
            idx = np.arange(m - 1, len(X))
            seqs = np.stack([codes[idx - (m - 1) + j] for j in range(m)], axis=1)
            tr, te = idx < half, idx >= half
            a_tr, a_te = acts[idx][tr], acts[idx][te]
            # priors with one added count per action (an action the first half never took keeps a chance)
            n_a = np.bincount(a_tr, minlength=9)[1:] + 1.0
            priors = np.concatenate([n_a[:4] / n_a[:4].sum(), n_a[4:] / n_a[4:].sum()])
            ll = np.empty((int(te.sum()), 8))
            for a in range(1, 9):
                train = list(seqs[tr][a_tr == a])
                if train:
                    hmm = DiscreteHMM(n_states, int(n_codes), random_state=[seed, a]).fit(train)
                    ll[:, a - 1] = hmm.floor(rho).log_likelihood(list(seqs[te]))
                else:                 # never taken in the first half: every sequence equally likely
                    ll[:, a - 1] = -m * np.log(n_codes)
                ll[:, a - 1] += np.log(priors[a - 1])
            gas = X[idx][te, i_phi] >= 0
            ll[gas, 4:] = -np.inf
            ll[~gas, :4] = -np.inf
            top = ll.max(axis=1, keepdims=True)
            logpost = ll - top - np.log(np.exp(ll - top).sum(axis=1, keepdims=True))
            got = logpost[np.arange(len(a_te)), a_te - 1]
            sw = (a_te == 4) | (a_te == 8)

            if n_obs == 1:            # the reference: the priors alone (no input at all)
                lp = np.log(priors[a_te - 1])
                out["prior_all"] = float(np.mean(lp))
                out["prior_switch"] = float(np.mean(lp[sw])) if sw.any() else np.nan
            out["n_O"].append(m)
            out["n_s"].append(n_states)
            out["ll_all"].append(float(np.mean(got)))
            out["ll_switch"].append(float(np.mean(got[sw])) if sw.any() else np.nan)
        return {key: np.array(v) for key, v in out.items()}

    return cached("ch05_nobs", params, compute, deps=__name__)


def vmin_per_20km(stats: np.ndarray) -> float:
    """Mean firings of rule 5-27 per 20 km over the drives of :func:`road5_drives`."""
    i, j = STAT_NAMES.index("vmin_fired"), STAT_NAMES.index("km")
    return float(np.sum(stats[:, i]) / np.sum(stats[:, j]) * 20.0)


def subject_increments(subject: str) -> tuple:
    """The virtual subject's own (dphi_g, dphi_b) (its design parameters, Table 5-1's counterpart)."""
    p = SUBJECTS[subject]
    return float(p.dphi_g), float(p.dphi_b)
