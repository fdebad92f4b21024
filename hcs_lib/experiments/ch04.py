"""Chapter 4's experiments: continuous HCS models (Cq, Ck, and a modern MLP) learned from driving data.

The four runs of the text are X^(1,2) (Larry, road #2), X^(3,1) (Moe, #1),
X^(4,1) (Groucho, #1) and X^(5,2) (Harpo, #2), here driven by the virtual subjects.
Every model is an :class:`~hcs_lib.learning.hcs_model.HCSModel`: training data prepared as in
section 4.1.3, outputs delta(k+1) and phi(k+1).

* Input selection (section 4.2.1, eqs 4-1..4-3): linear Ck models with input space
  {x^k, u^k, z^10}, k = 1..20, each driven over validation road #4; the k with the
  smallest max |d_xi| is selected.  As in the thesis, the selected space (its Table
  4-1) is then used for both the Cq and the Ck model of the run.
* Cq (section 4.1.3): eight candidate units, at most 500 epochs per candidate and
  per output phase; units are added while the test RMS falls.
* Ck (section 4.2.2): one candidate, at most 5 epochs per phase, eta_Q = 0,
  eta_P = 1e-6 (eq 4-4).  The Ck models of Figs 4-6..4-9 are linear (no hidden unit).
* Beyond the thesis: an MLP trained by Adam on the same data and input space.

Fitted models are cached as plain arrays (``Estimator.to_arrays``; never a pickle); driving them is
cheap and done afresh.  Independent fits, sweeps and repeated trainings run in parallel
(:func:`fit_models`, :func:`selection_sweeps`; :mod:`hcs_lib._executor`).
"""
from __future__ import annotations

import time

import numpy as np

from .._cache import cached
from .._config import quick_or_full
from .._executor import run_jobs
from ..base import check_real, from_arrays
from ..learning.hcs_model import HCSModel
from ..learning.mlp import MLPRegressor
from ..learning.ndekf import output_epochs
from ..learning.networks import CascadeNetwork, rms
from ..plant.control import drive, steps_to_drive
from ..plant.input_space import Normalizer
from ..plant.runs import MPS_TO_MPH, Run
from .data import book_road, check_road, load_run
from .protocol import (
    KS,
    LOST,
    N_R,
    PHI_STAT_NAMES,
    RADII,
    RUNS,
    SPEEDS_MPH,
    TRAINING_SEEDS,
    check_subject,
    kept_share,
    model_key,
    phi_statistics,
    profile,
    space_k,
)

__all__ = ["RUNS", "N_R", "KS", "RADII", "SPEEDS_MPH", "CQ", "CK", "MLP", "LOST", "space_k", "fit_model",
           "fit_models", "chapter_fits", "selection_sweep", "selection_sweeps", "selected_k", "resolve_k",
           "model_key", "drive_test_road", "lost_at",
           "profile", "kept_share",
           "ck_first_epoch", "cq_curve", "SEEDS", "repeated_trainings", "sweep_replicates", "switching_pca",
           "curve_speeds",
           "worst_point", "phi_statistics", "PHI_STAT_NAMES", "switch_neighbours", "plot_controls",
           "plot_profiles"]

#: Cq (section 4.1.3).  ``patience`` (our choice: the thesis gives only the 500-epoch cap)
#: ends a phase after that many epochs without 1 % (outputs) / 3 % (candidates) gain.
CQ = dict(trainer="quickprop", n_candidates=8, qp_max_epochs=quick_or_full(60, 500),
          patience=quick_or_full(10, 100), max_hidden=quick_or_full(3, 25))
#: Ck (section 4.2.2, eq 4-4): one candidate, 5 + 5 epochs per unit, eta_Q = 0, eta_P = 1e-6.
CK = dict(trainer="ndekf", n_candidates=1, epochs_per_unit=10, eta_q=0.0, eta_p=1e-6)
#: The modern baseline: two tanh layers of 64, Adam, early stopping on the test half.
MLP = dict(hidden=(64, 64), lr=1e-3, batch_size=64, max_epochs=quick_or_full(8, 200),
           patience=quick_or_full(3, 20))
_SEED = 0


def _network(kind: str, seed: int):
    if kind == "Cq":
        return CascadeNetwork(random_state=seed, **CQ)
    if kind == "Ck":
        return CascadeNetwork(max_hidden=0, random_state=seed, **CK)
    if kind == "Ck+1":      # keeps its unit, whatever the test error says (Fig. 4-10)
        return CascadeNetwork(max_hidden=1, min_hidden=1, random_state=seed, **CK)
    if kind == "MLP":
        return MLPRegressor(random_state=seed, **MLP)
    raise ValueError(f"kind must be 'Cq', 'Ck', 'Ck+1' or 'MLP', got {kind!r}")


def _check_k(k) -> int:
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 1:
        raise ValueError(f"k (the input history of eq 4-1) must be a positive integer, got {k!r}")
    return int(k)


def resolve_k(subject: str, k: int | None) -> int:
    """The history k of {x^k, u^k, z^10} for ``subject``'s run: ``k`` itself (a positive integer), or
    for None the k that Chapter 4 selected (:func:`selected_k`)."""
    check_subject(subject)
    return selected_k(subject) if k is None else _check_k(k)


def fit_model(subject: str, kind: str, k: int, seed: int = _SEED) -> HCSModel:
    """The ``kind`` model ("Cq", "Ck" linear, "Ck+1" with one hidden unit, "MLP") of ``subject``'s run.

    Input space {x^k, u^k, z^10}; trained on the run of :data:`RUNS` (cached).
    "Ck+1" always uses its hidden unit, whatever the test error says (Fig. 4-10).
    """
    check_subject(subject)
    _network(kind, seed)    # validates kind
    k = _check_k(k)
    road = RUNS[subject]
    params = {"subject": subject, "road": road, "kind": kind, "k": int(k), "n_r": N_R, "seed": int(seed),
              "cq": CQ, "ck": CK, "mlp": {a: list(b) if isinstance(b, tuple) else b for a, b in MLP.items()}}

    def compute():
        model = HCSModel(space_k(k), _network(kind, seed), random_state=seed)
        model.fit([load_run(subject, road)], [book_road(road)])
        return model.to_arrays()      # plain arrays: nothing in the cache is ever unpickled

    return from_arrays(cached("ch04_model", params, compute, deps=__name__))


#: Rough relative cost of a fit (only the order of the work depends on it, never a result).
_FIT_COST = {"Cq": 60, "MLP": 10, "Ck+1": 1, "Ck": 1}


def fit_models(specs, n_jobs: int = 2) -> list:
    """:func:`fit_model` for each (subject, kind, k[, seed]) in ``specs``, the missing fits in parallel."""
    specs = [tuple(s) for s in specs]
    for s in specs:
        if len(s) not in (3, 4):
            raise ValueError(f"each spec is (subject, kind, k) or (subject, kind, k, seed), got {s!r}")
        check_subject(s[0])
        _network(s[1], 0)
    return run_jobs(fit_model, specs, n_jobs=n_jobs, desc="Chapter 4 models", cost=lambda s: _FIT_COST[s[1]])


def chapter_fits(selected: dict) -> list:
    """Every model fit of Chapter 4 once each run's k is ``selected`` (subject -> k), as specs for :func:`fit_models`.

    The Cq, Ck and MLP models of Figs 4-6..4-9, Larry's Ck+1 (Fig. 4-10), Harpo's k = 20 models,
    and the seeds of the repeated trainings: computed in one parallel batch, costliest first,
    no chapter cell then waits on a serial tail of fits.
    """
    specs = [(s, kind, selected[s], _SEED) for s in RUNS for kind in ("Cq", "Ck", "MLP")]
    specs += [("Larry", "Ck+1", selected["Larry"], _SEED)] + [("Harpo", kind, 20, _SEED) for kind in ("Cq", "Ck")]
    specs += [(s, kind, selected[s], seed) for s in RUNS for kind in ("Cq", "Ck", "Ck+1") for seed in SEEDS]
    return list(dict.fromkeys(specs))


def _drive_one(model, road, v0=0.0):
    (run,) = drive(model, road, steps_to_drive(road), v0=v0, stop_offroad=LOST)
    return run


def drive_test_road(model, road: int = 5, v0: float = 0.0):
    """One closed-loop :class:`~hcs_lib.plant.runs.Run` of ``model`` over road #``road`` from rest
    (the subjects also start at rest); it ends where the car is :data:`LOST` metres off the median.
    Cached by the model's content (:func:`model_key`), the road and ``v0``."""
    road = check_road(road)
    v0 = check_real("v0", v0, low=0.0)
    params = {"model": model_key(model), "road": road, "v0": v0, "lost": LOST}

    def compute():
        run = _drive_one(model, book_road(road), v0)
        return dict(run.columns) | {"finished": np.array(bool(run.finished))}

    got = cached("ch04_drive", params, compute, deps=__name__)
    prov = {"source": "closed loop (hcs_lib.plant.control.drive)", "controller": type(model).__name__,
            "road": book_road(road).name, "stop_offroad": LOST, "finished": bool(got["finished"])}
    return Run({c: a for c, a in got.items() if c != "finished"}, {"provenance": prov})


def lost_at(run, lost: float = LOST) -> float:
    """When (s) ``run`` first strays more than ``lost`` metres from the median; NaN if it never does."""
    off = np.flatnonzero(np.abs(run["d_xi"]) > lost)
    return float(run["t"][off[0]]) if off.size else float("nan")


def selection_sweep(subject: str, seed: int = _SEED) -> dict:
    """Eqs 4-1..4-3: for each k in :data:`KS` a linear Ck model, its test RMS and max |d_xi| over road #4."""
    check_subject(subject)
    params = {"subject": subject, "ks": list(KS), "seed": seed, "lost": LOST}

    def compute():
        t0 = time.perf_counter()
        mx, te, ln = [], [], []
        road4 = book_road(4)
        for m in fit_models([(subject, "Ck", k, seed) for k in KS]):
            run = _drive_one(m, road4)
            mx.append(np.nanmax(np.abs(run.d_xi)))
            te.append(m.test_rms_)
            ln.append(float(np.nanmax(run.s)))
        return {"k": np.array(KS), "max_dxi": np.array(mx), "test_rms": np.array(te), "s_reached": np.array(ln),
                "seconds": time.perf_counter() - t0}

    return cached("ch04_sweep", params, compute, deps=__name__)


def selection_sweeps(subjects, seed: int = _SEED, n_jobs: int = 2) -> dict:
    """:func:`selection_sweep` of each of ``subjects``, in parallel: subject -> sweep."""
    subjects = list(subjects)
    for s in subjects:
        check_subject(s)
    return dict(zip(subjects, run_jobs(selection_sweep, [(s, seed) for s in subjects], n_jobs=n_jobs,
                                       desc="Chapter 4 selection sweeps")))


def sweep_replicates(subjects=tuple(RUNS), seeds=None, n_jobs: int = 2) -> dict:
    """:func:`selection_sweep` of every subject for every training seed (default :data:`SEEDS`), in
    parallel: (subject, seed) -> sweep.  The replicates of claim 3 (the closed-loop spread across k)."""
    subjects = list(subjects)
    for s in subjects:
        check_subject(s)
    seeds = list(SEEDS if seeds is None else seeds)
    jobs = [(s, int(seed)) for s in subjects for seed in seeds]
    return dict(zip(jobs, run_jobs(selection_sweep, jobs, n_jobs=n_jobs, desc="Chapter 4 sweep replicates")))


def selected_k(subject: str, seed: int = _SEED) -> int:
    """The k of eq 4-3: smallest max |d_xi| over road #4 (ties: the smaller k)."""
    sw = selection_sweep(subject, seed)
    return int(sw["k"][int(np.argmin(sw["max_dxi"]))])


#: Seeds of the repeated trainings (claims 1 and 2, and claim 3's sweep replicates): :data:`~.protocol.TRAINING_SEEDS`.
SEEDS = TRAINING_SEEDS
_REPEAT_FIELDS = ("test_rms", "n_hidden", "epochs", "share", "fit_seconds")


def repeated_trainings(subject: str, k: int, kinds=("Cq", "Ck", "Ck+1"), seeds=SEEDS) -> dict:
    """Claim 1's reliability: the ``kinds`` models of ``subject``'s run refitted for each seed.

    Each seed is a new learning trial (a new random half for training and new initial
    weights).  Returns, per kind, arrays over the seeds: ``test_rms``, ``n_hidden``,
    ``epochs`` (all phases), ``share`` (fraction of the stability profile's cells kept
    within 5 m) and ``fit_seconds``; plus ``seeds`` (cached).
    """
    check_subject(subject)
    for kind in kinds:
        _network(kind, 0)
    seeds = [int(x) for x in seeds]
    if len(seeds) < 2 or len(set(seeds)) != len(seeds):
        raise ValueError(f"seeds must hold at least two distinct integers, got {seeds!r}")
    params = {"subject": subject, "k": int(k), "kinds": list(kinds), "seeds": seeds,
              "radii": RADII.tolist(), "speeds": SPEEDS_MPH.tolist(), "lost": LOST}

    def compute():
        out = {"seeds": np.array(seeds)}
        jobs = [(subject, kind, int(k), seed) for kind in kinds for seed in seeds]
        rows = run_jobs(_repeat_row, jobs, desc=f"Chapter 4 repeated trainings ({subject})",
                        cost=lambda j: _FIT_COST[j[1]])
        for i, kind in enumerate(kinds):
            block = rows[i * len(seeds):(i + 1) * len(seeds)]
            for name in _REPEAT_FIELDS:
                out[f"{kind}__{name}"] = np.array([float(r[name]) for r in block])
        return out

    res = cached("ch04_repeats", params, compute, deps=__name__)
    return {"seeds": res["seeds"],
            **{kind: {name: res[f"{kind}__{name}"] for name in _REPEAT_FIELDS} for kind in kinds}}


def _repeat_row(subject, kind, k, seed) -> dict:
    """One row of :func:`repeated_trainings`: the model of one seed, its errors and its profile's share (cached)."""
    params = {"subject": subject, "kind": kind, "k": int(k), "seed": int(seed), "radii": RADII.tolist(),
              "speeds": SPEEDS_MPH.tolist(), "lost": LOST}

    def compute():
        m = fit_model(subject, kind, k, seed)
        net = m.network_
        # a cascade counts its epochs phase by phase; the MLP (a fixed network) has one count
        epochs = sum(net.history_["unit_epochs"]) if kind != "MLP" else net.epochs_
        return {"test_rms": m.test_rms_, "n_hidden": getattr(net, "n_hidden_", 0), "epochs": epochs,
                "share": kept_share(profile(m)), "fit_seconds": m.fit_seconds_}

    return cached("ch04_repeat_row", params, compute, deps=__name__)


def ck_first_epoch(subject: str, k: int, n_points: int = quick_or_full(20, 60), seed: int = _SEED) -> dict:
    """Fig. 4-16: RMS over the training and test sets after each of the first n patterns of linear Ck.

    Linear outputs under NDEKF with eta_Q = 0 form a recursive least-squares filter, so
    the weights after n patterns are those of one pass of the same kernel over the first
    n patterns of the epoch's order: each point is such a pass from the initial weights.
    """
    model = HCSModel(space_k(k), _network("Ck", seed), random_state=seed)
    run = load_run(subject, RUNS[subject])
    Ztr, Ttr, Zte, Tte = model.prepare([run], [book_road(RUNS[subject])])
    Btr = np.column_stack([np.ones(len(Ztr)), Ztr])
    Bte = np.column_stack([np.ones(len(Zte)), Zte])
    order = np.random.default_rng(seed).permutation(len(Btr))
    ns = np.unique(np.geomspace(2, len(Btr), n_points).astype(int))
    tr, te = [], []
    for n in ns:
        W = np.zeros((Ttr.shape[1], Btr.shape[1]))
        sub = order[:n]
        output_epochs(Btr[sub], Ttr[sub], W, np.arange(n, dtype=np.int64)[None], CK["eta_q"], CK["eta_p"])
        tr.append(rms(Btr @ W.T, Ttr))
        te.append(rms(Bte @ W.T, Tte))
    return {"n": ns, "train_rms": np.array(tr), "test_rms": np.array(te), "n_train": len(Btr)}


def cq_curve(model) -> dict:
    """Fig. 4-17 from a fitted Cq model: output-phase training RMS against cumulative epochs.

    Returns ``epoch`` and ``rms`` (one point per output-phase epoch), ``unit_at`` (the
    cumulative epoch at which each hidden unit was installed), ``stage_test_rms`` and
    ``stage_epoch`` (test RMS at the end of each output phase).
    """
    h = model.network_.history_
    phases = list(h["unit_epochs"])      # output 0, candidate 1, output 1, candidate 2, ...
    ep, vals, unit_at, stage_epoch = [], [], [], []
    pos, j = 0, 0
    for i, n in enumerate(phases):
        if i % 2 == 0:   # an output phase: its epochs are in epoch_rms
            ep += list(pos + np.arange(1, n + 1))
            vals += h["epoch_rms"][j:j + n]
            j += n
            stage_epoch.append(pos + n)
        else:
            unit_at.append(pos + n)
        pos += n
    return {"epoch": np.array(ep), "rms": np.array(vals), "unit_at": np.array(unit_at),
            "stage_epoch": np.array(stage_epoch), "stage_test_rms": np.array(h["val_rms"]),
            "best_stage": model.network_.best_stage_}


def switching_pca(subject: str, k: int) -> dict:
    """Eqs 4-5..4-9: principal components of the (normalised) input vectors and the pedal switches.

    Returns ``c`` (n, 2) the first two PC coefficients of every pattern, ``brake`` (phi(k) < 0),
    ``switch`` (brake to gas, eq 4-8, or gas to brake, eq 4-9, with "gas" meaning phi(k) >= 0 as
    in the panels of Fig. 4-19; eq 4-9 as printed says phi(k) > 0), and ``ratios``
    |sigma_i / sigma_1| of the eigenvalues (eq 4-6).
    """
    check_subject(subject)
    space = space_k(k)
    model = HCSModel(space, _network("Ck", 0))
    X, Y = model.training_data([load_run(subject, RUNS[subject])], [book_road(RUNS[subject])])
    Z = Normalizer().fit_transform(X)
    Zc = Z - Z.mean(axis=0)
    evals, evecs = np.linalg.eigh(np.cov(Zc, rowvar=False))
    order = np.argsort(evals)[::-1]
    evals, evecs = evals[order], evecs[:, order]
    phi_k = X[:, space.labels().index("phi(k)")]
    phi_next = Y[:, 1]
    brake = phi_k < 0
    switch = (brake & (phi_next > 0)) | (~brake & (phi_next < 0))
    return {"c": Zc @ evecs[:, :2], "brake": brake, "switch": switch, "ratios": np.abs(evals / evals[0]),
            "Z": Z, "phi_next": phi_next}


def switch_neighbours(pca: dict, n_neighbours: int = 10, max_switches: int = 400, seed: int = 0) -> dict:
    """How alike are the inputs of a switch and of a non-switch (Fig. 4-20, measured)?

    For (up to ``max_switches``) switching patterns, the ``n_neighbours`` nearest other
    patterns in the full normalised input space: the share of them that are not
    switches, and the mean |phi(k+1)| gap between a switch and its neighbours.
    """
    Z, sw, y = pca["Z"], pca["switch"], pca["phi_next"]
    idx = np.flatnonzero(sw)
    if idx.size == 0:
        return {"n_switch": 0, "share_nonswitch": float("nan"), "phi_gap": float("nan")}
    idx = np.random.default_rng(seed).permutation(idx)[:max_switches]
    share, gap = [], []
    for i in idx:
        d = np.sum((Z - Z[i]) ** 2, axis=1)
        d[i] = np.inf
        nn_ = np.argpartition(d, n_neighbours)[:n_neighbours]
        share.append(np.mean(~sw[nn_]))
        gap.append(np.mean(np.abs(y[nn_] - y[i])))
    return {"n_switch": int(sw.sum()), "share_nonswitch": float(np.mean(share)), "phi_gap": float(np.mean(gap))}


def curve_speeds(run, road: int = 5, radius: float = 150.0):
    """Mean speed (mi/h) of a run over road #``road`` in curves tighter than ``radius`` m, and on straights."""
    rd = book_road(road)
    s = run["s"] if "s" in run.columns else rd.track(run["x"], run["y"])[0]
    kap = np.abs(rd.curvature(np.clip(s, 0.0, rd.length)))
    v = np.hypot(run["v_xi"], run["v_eta"]) * MPS_TO_MPH
    return float(np.mean(v[kap > 1.0 / radius])), float(np.mean(v[kap == 0.0]))


def worst_point(run, subject_run, road: int = 5, before: float = 50.0, window: float = 150.0) -> dict:
    """Where a run over road #``road`` strays furthest, and how fast it came, beside its subject.

    Returns ``max_dxi`` (m), ``s`` (arc length of that point, m), ``radius`` (the tightest
    radius within ``window`` m before it), ``v`` and ``v_subject`` (mi/h, ``before`` m ahead
    of the point, for the run and for the subject's own run over the same road).
    """
    rd = book_road(road)
    d = np.asarray(run["d_xi"])
    i = int(np.nanargmax(np.abs(d)))
    s_run = np.asarray(run["s"])
    s_pt = float(s_run[i])
    ss = np.arange(max(s_pt - window, 0.0), max(s_pt, 1.0), 1.0)
    kmax = float(np.abs(rd.curvature(np.clip(ss, 0.0, rd.length))).max())
    v_run = np.hypot(run["v_xi"], run["v_eta"]) * MPS_TO_MPH
    s_subj = rd.track(subject_run.x, subject_run.y)[0]
    v_subj = subject_run.speed * MPS_TO_MPH
    target = max(s_pt - before, 0.0)
    return {"max_dxi": float(np.abs(d[i])), "s": s_pt, "radius": 1.0 / kmax if kmax > 0 else float("inf"),
            "v": float(v_run[np.nanargmin(np.abs(s_run - target))]),
            "v_subject": float(v_subj[np.argmin(np.abs(s_subj - target))])}


# ------------------------------------------------------------------ figures
def plot_controls(runs: dict, title: str = "", t_max: float | None = None, colors=None, width: float = 9.0,
                  height: float = 6.0):
    """Side-by-side panels (v, d_xi, delta, phi against time) of several runs: ``{label: run}``.

    ``colors``: one per run (default: the first, a subject's, black and the others, models, red);
    the figure is at most ``width`` inches wide (the page's width)."""
    import matplotlib.pyplot as plt

    colors = ["k"] + ["C3"] * (len(runs) - 1) if colors is None else list(colors)
    if len(colors) != len(runs):
        raise ValueError(f"give one colour per run: {len(runs)} runs, {len(colors)} colours")
    fig, axes = plt.subplots(4, len(runs), figsize=(min(width, 3.7 * len(runs)), height), sharex="col",
                             sharey="row", squeeze=False)
    for j, (label, run) in enumerate(runs.items()):
        t = run["t"]
        sel = slice(None) if t_max is None else t <= t_max
        panels = [(np.hypot(run["v_xi"], run["v_eta"]) * MPS_TO_MPH, "v (mi/h)"), (run["d_xi"], r"$d_\xi$ (m)"),
                  (run["delta"], r"$\delta$ (rad)"), (run["phi"] / 1000.0, r"$\phi$ (kN)")]
        for i, (y, lab) in enumerate(panels):
            ax = axes[i, j]
            ax.plot(t[sel], y[sel], lw=0.5, color=colors[j])
            if j == 0:
                ax.set_ylabel(lab)
        axes[1, j].axhspan(-5, 5, color="0.9", zorder=0)
        axes[1, j].set_ylim(-LOST, LOST)
        axes[0, j].set_title(label)
        axes[-1, j].set_xlabel("time (s)")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def plot_profiles(profiles: dict, title: str = "", width: float = 9.0, height: float = 3.4):
    """Stability profiles ``{label: profile}`` as images of max |d_xi| (lighter is better, as in the thesis).

    The contour marks |d_xi| = 5 m, the edge of the road; the figure is at most ``width`` inches wide.
    """
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(profiles), figsize=(min(width, 3.6 * len(profiles) + 0.8), height),
                             squeeze=False, layout="constrained")
    im = None
    for ax, (label, p) in zip(axes[0], profiles.items()):
        r, v, m = p["radii"], p["speeds_mph"], np.minimum(p["max_dxi"], LOST)
        ext = [v[0] - (v[1] - v[0]) / 2, v[-1] + (v[1] - v[0]) / 2, r[0] - (r[1] - r[0]) / 2, r[-1] + (r[1] - r[0]) / 2]
        im = ax.imshow(m, origin="lower", aspect="auto", extent=ext, cmap="magma_r", vmin=0, vmax=LOST)
        if m.min() < 5.0 < m.max():
            ax.contour(v, r, m, levels=[5.0], colors="c", linewidths=1.0)
        ax.set_title(label)
        ax.set_xlabel(r"$v_{init}$ (mi/h)")
        ax.set_ylabel("r (m)")
        ax.grid(False)
    fig.colorbar(im, ax=axes[0].tolist(), label=r"max $|d_\xi|$ (m)", shrink=0.9)
    if title:
        fig.suptitle(title)
    return fig
