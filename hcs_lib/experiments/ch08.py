"""Chapter 8: human-to-model validation — the similarity measure sigma turned on the models.

The models of Chapters 4 and 5 (Cq, linear Ck, the hybrid controller, and beside them the
hybrid controller without its statistical models, the behaviour-cloning pedal and the
switched architecture of Fig. 5-13) drive test road #5 from rest; each drive is compared
with the human runs by the sigma of eq 6-15, under the encoding of eq 8-1: the transforms of
Chapter 7 (:data:`~hcs_lib.experiments.ch07.TRANSFORMS`), kappa1 = 16, kappa2 = 8, L = 128,
n_s = 8, with the scale vector and the codebook fitted over every trajectory of one
comparison (eq 8-2).

One *comparison* (:func:`similarity_tables`) takes replicate ``rep`` of every model of every
subject: the continuous models of training seed ``TRAINING_SEEDS[rep]`` (Chapter 4's repeated
trainings) and drive ``rep`` of each stochastic model (the cars of one seeded batch, each
car its own random draws), together with the four humans' training runs X^(i,j) and their
own drives of road #5 (the reference of a human's self-similarity).  A drive that loses the
road scores sigma = 0, as in Table 8-1, and takes no part in the encoding.

Drives are cached as their five signals (float32) and pedal statistics; comparisons as
their sigma tables.
"""
from __future__ import annotations

import copy

import numpy as np

from .._cache import cached
from .._config import QUICK, quick_or_full
from .._executor import run_jobs
from ..learning.hybrid import HybridModel, posterior_table
from ..plant.control import drive, steps_to_drive
from . import ch04
from . import ch05 as C5
from .data import ROAD_LENGTH, book_road, check_road, load_run
from .encoding import KAPPA1, KAPPA2, N_STATES, N_SYMBOLS, compare
from .protocol import KS, LOST, NAMES, RUNS, SIGNALS, TRAINING_SEEDS, phi_statistics, run_signals

__all__ = ["NAMES", "KINDS", "KIND_LABELS", "CONTINUOUS", "N_REPS", "HMM_SEEDS", "DIMS", "KAPPA1", "KAPPA2",
           "N_SYMBOLS", "N_STATES", "K_HYBRID", "CK_SUBJECT", "priors_only", "model_for", "drives",
           "compare", "similarity_tables", "k_distances", "ck_distances", "summary", "fidelity", "chapter_work"]

#: The four runs of Chapters 4 and 5, in the thesis's order.
#: The models compared: Chapter 4's two, the thesis's "just P(A_i)" and hybrid, and two beyond the thesis.
KINDS = ("Cq", "Ck", "priors", "hybrid", "bc", "switched")
KIND_LABELS = {"Cq": "Cq", "Ck": "Ck", "priors": "just P(A_i)", "hybrid": "hybrid",
               "bc": "behaviour cloning", "switched": "Fig. 5-13 switched"}
#: The deterministic (continuous) models; the others draw their pedal actions at random.
CONTINUOUS = ("Cq", "Ck")
_PEDAL = {"priors": "vq", "hybrid": "vq", "bc": "mlp", "switched": "switched"}
#: Replicates of every comparison: the seeds of Chapter 4's repeated trainings, as many drives of each stochastic model.
N_REPS = len(TRAINING_SEEDS)
#: Seeds of each similarity replicate's random draws: the HMMs' initialisation and the LBG codebook's splits.
HMM_SEEDS = quick_or_full((0,), (0, 1))
#: The signals compared: {x, u} (all five) and {u} (delta and phi only), Table 8-1.
DIMS = {"xu": SIGNALS, "u": ("delta", "phi")}
#: Fig. 8-3: the hybrid models' k (thesis: 1..6).
K_HYBRID = quick_or_full((1, 2, 3), tuple(range(1, 7)))
#: Fig. 8-2's subject.
CK_SUBJECT = "Groucho"


def _check_subject(subject):
    if subject not in NAMES:
        raise ValueError(f"subject must be one of {list(NAMES)} (the runs of Chapters 4 and 5), got {subject!r}")


def _check_kind(kind):
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {list(KINDS)}, got {kind!r}")


def priors_only(model: HybridModel) -> HybridModel:
    """The hybrid model with uniform lambda_i (eqs 8-3/8-4): each action drawn with its prior alone.

    A copy of ``model`` whose emission vectors are uniform over the codes, so that
    P(A_i | S_l) = P(A_i) (over the active pedal) wherever the car is; the priors (as modified by
    eps_s), the steering and rule 5-27 stay as they are.
    """
    if not isinstance(model, HybridModel) or not hasattr(model, "emission_"):
        raise TypeError("model must be a fitted HybridModel with the thesis's pedal (pedal='vq')")
    m = copy.deepcopy(model)
    m.emission_ = np.full_like(m.emission_, 1.0 / m.emission_.shape[1])
    m.posterior_table_ = posterior_table(m.emission_, m.priors_)
    return m


def model_for(subject: str, kind: str, k: int | None = None, seed: int = TRAINING_SEEDS[0]):
    """The ``kind`` model of ``subject``'s run on {x^k, u^k, z^10} (None: Chapter 4's k), from the caches
    of Chapters 4 and 5; ``seed`` is the training seed of a continuous model."""
    _check_subject(subject)
    _check_kind(kind)
    k = ch04.resolve_k(subject, k)
    if kind in CONTINUOUS:
        return ch04.fit_model(subject, kind, k, seed)
    m = C5.fit_hybrid(subject, pedal=_PEDAL[kind], k=k)
    return priors_only(m) if kind == "priors" else m


def drives(subject: str, kind: str, k: int | None = None, road: int = 5, n: int = N_REPS, seed: int = 0) -> dict:
    """``n`` closed-loop drives of ``subject``'s ``kind`` model over road #``road`` from rest (cached).

    A continuous model's drives are those of its first ``n`` training seeds (``TRAINING_SEEDS``); a
    stochastic model's are ``n`` cars of one batch, its random draws seeded by ``seed``.  A drive
    ends when it reaches the end of the road or strays ``LOST`` m from the median.

    Returns ``x<r>`` (T_r, 5) the signals of :data:`~hcs_lib.experiments.ch07.SIGNALS` of drive r
    (float32), ``finished`` (n,), ``max_dxi`` (n,) and ``stats`` (n, 5) of
    :func:`~hcs_lib.experiments.phi_statistics`.
    """
    _check_subject(subject)
    _check_kind(kind)
    road = check_road(road)
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"n must be a positive integer, got {n!r}")
    if kind in CONTINUOUS and n > len(TRAINING_SEEDS):
        raise ValueError(f"a continuous model has {len(TRAINING_SEEDS)} training seeds (protocol.TRAINING_SEEDS); "
                         f"n={n} is too many")
    k = ch04.resolve_k(subject, k)
    params = {"subject": subject, "kind": kind, "k": k, "road": int(road), "n": int(n), "seed": int(seed),
              "lost": LOST, "length": ROAD_LENGTH, "quick": QUICK}

    def compute():
        rd = book_road(int(road))
        steps = steps_to_drive(rd)
        if kind in CONTINUOUS:     # one car per training seed, each its own controller, in one drive
            models = [model_for(subject, kind, k, s) for s in TRAINING_SEEDS[:n]]
            runs = drive(models, [rd] * len(models), steps, v0=0.0, stop_offroad=LOST)
        else:
            m = model_for(subject, kind, k).set_params(random_state=int(seed))
            runs = drive(m, [rd] * int(n), steps, v0=0.0, stop_offroad=LOST)
        out = {f"x{r}": run_signals(run).astype(np.float32) for r, run in enumerate(runs)}
        out["finished"] = np.array([bool(run.finished) for run in runs])
        out["max_dxi"] = np.array([float(np.max(np.abs(run["d_xi"]))) for run in runs])
        out["stats"] = np.array([phi_statistics(run) for run in runs])
        return out

    return cached("ch08_drives", params, compute, deps=__name__)


def _columns(dims):
    if dims not in DIMS:
        raise ValueError(f"dims must be one of {list(DIMS)}, got {dims!r}")
    cols = DIMS[dims]
    return cols, [SIGNALS.index(c) for c in cols]


def similarity_tables(rep: int = 0, seed: int = 0, dims: str = "xu", n_jobs: int = 2) -> dict:
    """One comparison: replicate ``rep`` of every model, the humans' runs, HMM seed ``seed`` (cached).

    Returns ``models`` (4, len(KINDS), 4): sigma between the drive of subject i's model of each
    kind and subject j's training run (0 where the drive lost road #5); ``stable`` (4, len(KINDS));
    ``humans`` (4, 4): sigma between subject i's own drive of road #5 and subject j's training
    run (the diagonal is each human's self-similarity); ``training`` (4, 4) between the training runs.
    """
    if isinstance(rep, bool) or not isinstance(rep, (int, np.integer)) or not 0 <= rep < N_REPS:
        raise ValueError(f"rep must be an integer in 0..{N_REPS - 1}, got {rep!r}")
    cols, idx = _columns(dims)
    params = {"rep": int(rep), "seed": int(seed), "dims": dims, "kinds": list(KINDS), "n": N_REPS,
              "kappa": [KAPPA1, KAPPA2], "L": N_SYMBOLS, "n_s": N_STATES, "length": ROAD_LENGTH, "quick": QUICK}

    def compute():
        n = len(NAMES)
        sets = [run_signals(load_run(s, RUNS[s]), cols) for s in NAMES]
        sets += [run_signals(load_run(s, 5), cols) for s in NAMES]
        stable = np.zeros((n, len(KINDS)), dtype=bool)
        for i, s in enumerate(NAMES):
            for kk, kind in enumerate(KINDS):
                d = drives(s, kind)
                stable[i, kk] = d["finished"][rep]
                sets.append(d[f"x{rep}"][:, idx] if stable[i, kk] else None)
        seeds = [int(seed), 8, int(rep), list(DIMS).index(dims)]
        S = compare(sets, cols, seeds, n_jobs, vq_seed=seeds)     # a replicate draws its codebook too
        models = S[2 * n:, :n].reshape(n, len(KINDS), n)
        return {"models": models, "stable": stable, "humans": S[n:2 * n, :n], "training": S[:n, :n]}

    return cached("ch08_sigma", params, compute, deps=__name__)


def k_distances(subject: str, seed: int = 0, dims: str = "xu", n_jobs: int = 2) -> dict:
    """Fig. 8-3 (eq 8-7): sigma between ``subject``'s training run and each drive of his hybrid
    models on {x^k, u^k, z^10}, k in :data:`K_HYBRID`, over road #5 (cached).

    Returns ``k``, ``sigma`` (n_k, N_REPS) (0 for a drive that lost the road) and ``stable``.
    """
    _check_subject(subject)
    cols, idx = _columns(dims)
    params = {"subject": subject, "seed": int(seed), "dims": dims, "ks": list(K_HYBRID), "n": N_REPS,
              "kappa": [KAPPA1, KAPPA2], "L": N_SYMBOLS, "n_s": N_STATES, "length": ROAD_LENGTH, "quick": QUICK}

    def compute():
        sets = [run_signals(load_run(subject, RUNS[subject]), cols)]
        stable = np.zeros((len(K_HYBRID), N_REPS), dtype=bool)
        for a, k in enumerate(K_HYBRID):
            d = drives(subject, "hybrid", k)
            stable[a] = d["finished"]
            sets += [d[f"x{r}"][:, idx] if stable[a, r] else None for r in range(N_REPS)]
        seeds = [int(seed), 83, NAMES.index(subject)]
        S = compare(sets, cols, seeds, n_jobs, vq_seed=seeds)
        return {"k": np.array(K_HYBRID), "sigma": S[0, 1:].reshape(stable.shape), "stable": stable}

    return cached("ch08_kdist", params, compute, deps=__name__)


def ck_distances(subject: str = CK_SUBJECT, seed: int = 0, dims: str = "xu", n_jobs: int = 2) -> dict:
    """Fig. 8-2 (eqs 8-5/8-6): d(Gamma_k, Gamma_k+1) = -log sigma (eq 6-28) between the drives over
    validation road #4 of ``subject``'s linear Ck models for consecutive k of ``KS`` (cached;
    the models are those of Chapter 4's selection sweep).

    Returns ``k`` (the smaller k of each pair), ``d`` (inf where either drive lost the road) and
    ``stable`` (one per k of ``KS``).
    """
    _check_subject(subject)
    cols, idx = _columns(dims)
    params = {"subject": subject, "seed": int(seed), "dims": dims, "ks": list(KS),
              "kappa": [KAPPA1, KAPPA2], "L": N_SYMBOLS, "n_s": N_STATES, "length": ROAD_LENGTH, "quick": QUICK}

    def compute():
        runs = [drives(subject, "Ck", k, road=4, n=1) for k in KS]
        stable = np.array([bool(d["finished"][0]) for d in runs])
        if stable.sum() < 2:
            raise ValueError(f"fewer than two of {subject}'s Ck models finish road #4: no distance to compute")
        seeds = [int(seed), 82, NAMES.index(subject)]
        S = compare([d["x0"][:, idx] if ok else None for d, ok in zip(runs, stable)], cols, seeds, n_jobs,
                    vq_seed=seeds)
        pair = np.array([S[a, a + 1] for a in range(len(KS) - 1)])
        with np.errstate(divide="ignore"):
            dist = -np.log(pair)                  # d of eq 6-28; inf where a drive lost the road (sigma = 0)
        return {"k": np.array(KS[:-1]), "k_next": np.array(KS[1:]), "d": dist, "stable": stable}

    return cached("ch08_ckdist", params, compute, deps=__name__)


def summary(dims: str = "xu", reps=None, seeds=None) -> dict:
    """Every comparison of ``dims`` stacked: arrays with leading axes (rep, seed).

    ``models`` (R, H, 4, len(KINDS), 4), ``stable`` (R, 4, len(KINDS)), ``humans`` (R, H, 4, 4),
    ``training`` (R, H, 4, 4); ``mean``, ``worst`` (smallest) and ``spread`` (standard deviation)
    of ``models`` over replicates and seeds, (4, len(KINDS), 4).
    """
    reps = range(N_REPS) if reps is None else reps
    seeds = HMM_SEEDS if seeds is None else seeds
    tabs = [[similarity_tables(r, s, dims) for s in seeds] for r in reps]
    M = np.array([[t["models"] for t in row] for row in tabs])
    out = {"models": M, "stable": np.array([row[0]["stable"] for row in tabs]),
           "humans": np.array([[t["humans"] for t in row] for row in tabs]),
           "training": np.array([[t["training"] for t in row] for row in tabs])}
    flat = M.reshape(-1, *M.shape[2:])
    out |= {"mean": flat.mean(axis=0), "worst": flat.min(axis=0), "spread": flat.std(axis=0)}
    return out


def fidelity(subject: str, kind: str) -> dict:
    """Explainable fidelity figures of ``subject``'s ``kind`` drives over road #5 beside his training run:
    the gaps (model minus human) in gas/brake switches per minute and in braking share (% of time),
    one per drive (NaN-free: every drive, finished or not, has both)."""
    human = phi_statistics(load_run(subject, RUNS[subject]))
    st = drives(subject, kind)["stats"]
    return {"switch_gap": st[:, 3] - human[3], "brake_gap": st[:, 2] - human[2], "human": human, "model": st}


def _comparison_job(what, *args):
    """One comparison in a worker process (``what``: "sigma", "k" or "ck"), its HMMs fitted serially
    (the worker is one of the cores already)."""
    fn = {"sigma": similarity_tables, "k": k_distances, "ck": ck_distances}[what]
    return fn(*args, n_jobs=1)


def chapter_work(n_jobs: int = 2) -> None:
    """Everything this chapter computes, the independent parts side by side: the drives of every
    model (Fig. 8-3's hybrid models of other k fitted on the way, the costliest first), then every
    comparison of Tables 8-1..8-3 and Figs 8-2 and 8-3 in one pool (the longest first)."""
    specs = [(s, kind, ch04.selected_k(s)) for s in NAMES for kind in KINDS]
    specs += [(s, "hybrid", k) for s in NAMES for k in K_HYBRID if k != ch04.selected_k(s)]
    specs += [(CK_SUBJECT, "Ck", k, 4, 1) for k in KS]
    cost = {"Cq": 2, "Ck": 1, "priors": 1, "hybrid": 1, "bc": 2, "switched": 1}

    def drive_cost(job):
        if len(job) == 5:                      # one Ck drive of road #4
            return 0
        fit = job[1] == "hybrid" and job[2] != ch04.selected_k(job[0])    # a Chapter 5 model to fit first
        return 4 if fit else cost[job[1]]

    run_jobs(drives, list(dict.fromkeys(specs)), n_jobs=n_jobs, desc="Chapter 8 drives", cost=drive_cost)
    jobs = [("sigma", r, s, d) for d in DIMS for r in range(N_REPS) for s in HMM_SEEDS]
    jobs += [("k", s, seed) for s in NAMES for seed in HMM_SEEDS]
    jobs += [("ck", CK_SUBJECT, seed) for seed in HMM_SEEDS]
    n_sets = {"sigma": len(NAMES) * (2 + len(KINDS)), "k": 1 + N_REPS * len(K_HYBRID), "ck": len(KS)}
    run_jobs(_comparison_job, jobs, n_jobs=n_jobs, desc="Chapter 8 comparisons", cost=lambda j: n_sets[j[0]])
