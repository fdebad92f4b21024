"""Chapter 7: telling drivers apart — the classification experiments of section 7.1.

Protocol (eqs 7-1..7-4): for each road k, the six runs on road k are *labelled*
data, one class per subject; the twelve runs of the same subjects on the other two
roads are *unlabelled* and are assigned to the class that scores highest.  Every
table here has that shape: for road k, 12 rows (subject i, road j != k, in the
thesis's order) by 6 columns (subject l's run on road k).

Expensive tables go through :mod:`hcs_lib._cache`, keyed by their parameters and
by the trial (noise seed) of the runs.
"""
from __future__ import annotations

import numpy as np

from .._cache import cached
from .._config import QUICK, quick_or_full
from .._executor import run_jobs
from ..plant.runs import run_statistics
from ..plant.subjects import SUBJECT_NAMES, SUBJECTS_VERSION
from ..validation.dtw import dtw_distance
from ..validation.hmm import check_sequences
from ..validation.similarity import (
    GaussianBayes,
    SymbolEncoder,
    cross_probabilities,
    fit_hmms,
    spectral_features,
    spectral_similarity,
)
from ..validation.spectral import feature_matrix, normalize, scale_vector
from .data import ROAD_LENGTH, book_road, load_run
from .protocol import SIGNALS, TRANSFORMS, check_columns, run_signals

__all__ = ["SIGNALS", "TRANSFORMS", "run_signals", "row_index", "similarity_tables", "bayes_tables",
           "spectral_tables", "dtw_tables", "count_correct", "discrimination", "sigma_matrix",
           "maneuver_segments", "dtw_distance", "task_tables", "drift_tables", "vowels_tables",
           "compute_tables", "chapter_tables", "TRIALS", "SEEDS", "N_STATES",
           "KAPPAS", "REPLICATE_SEEDS", "PLAIN_FRAMES"]

ROADS = (1, 2, 3)
N_SUBJ = len(SUBJECT_NAMES)


def row_index(k: int):
    """Rows of the road-k tables: (subject index i, road j) for j != k, in the thesis's order."""
    return [(i, j) for i in range(N_SUBJ) for j in ROADS if j != k]


def _runs(trial):
    return {(i, j): load_run(n, j, trial) for i, n in enumerate(SUBJECT_NAMES) for j in ROADS}


def _key(trial, **kw):
    return dict(trial=int(trial), length=ROAD_LENGTH, subjects=SUBJECTS_VERSION, quick=QUICK, **kw)


def sigma_matrix(P: np.ndarray) -> np.ndarray:
    """sigma for every pair from a table P[a, b] = P(O_a | lambda_b)^(1/T_a) (eq 6-15)."""
    d = np.diag(P)
    return np.sqrt(P * P.T / np.outer(d, d))


def similarity_tables(trial: int = 0, seed: int = 0, columns=SIGNALS, transforms=None, kappa1: int = 16,
                      kappa2: int = 8, n_symbols: int = 128, n_states: int = 8, n_jobs: int = 2) -> dict:
    """sigma (eq 6-15) and the one-sided measure (eq 7-24) for the road-k protocol of section 7.1.2.

    Returns a dict of arrays: ``sigma`` and ``one_sided``, each (3, 12, 6) — road k, row
    (i, j != k), labelled column l; ``one_sided[k, r, l]`` is sigma~(lambda_(l,k), O(i,j,k)) =
    P(O(i,j,k) | lambda_(l,k)) / P(O(l,k,k) | lambda_(l,k)).  ``n_iter`` gives the Baum-Welch
    iterations of every model.
    """
    columns = check_columns(columns)
    transforms = tuple(TRANSFORMS[c] for c in columns) if transforms is None else tuple(transforms)
    params = _key(trial, seed=int(seed), columns=list(columns), transforms=list(transforms), kappa1=kappa1,
                  kappa2=kappa2, n_symbols=n_symbols, n_states=n_states)

    def compute():
        runs = _runs(trial)
        X = {key: run_signals(r, columns) for key, r in runs.items()}
        sig = np.empty((3, 2 * N_SUBJ, N_SUBJ))
        one = np.empty_like(sig)
        iters = []
        for kk, k in enumerate(ROADS):
            # each replicate (seed) draws its LBG codebook as well as its HMMs
            enc = SymbolEncoder(transforms, kappa1, kappa2, n_symbols,
                                vq_params={"random_state": [seed, k]}).fit([X[(i, k)] for i in range(N_SUBJ)])
            keys = [(i, k) for i in range(N_SUBJ)] + row_index(k)
            O = [check_sequences([enc.transform(X[key])], n_symbols) for key in keys]    # checked once
            models = fit_hmms(O, n_states, n_symbols, random_state=[seed, k], n_jobs=n_jobs)
            iters += [m.n_iter_ for m in models]
            P = cross_probabilities(O, models)
            S = sigma_matrix(P)
            sig[kk] = S[N_SUBJ:, :N_SUBJ]
            one[kk] = P[N_SUBJ:, :N_SUBJ] / np.diag(P)[None, :N_SUBJ]
        return {"sigma": sig, "one_sided": one, "n_iter": np.array(iters)}

    return cached("ch07_sigma", params, compute, deps=__name__)


def bayes_tables(trial: int = 0, kappa: int = 1, columns=SIGNALS) -> dict:
    """zeta of eq 7-12 and the share-of-vectors criterion, for the road-k protocol.

    Features are the normalised signals (scale s^k of eq 7-1) in frames of ``kappa``
    samples with the unity transform G (eq 7-14; kappa > 1 gives the time histories of Fig. 7-3).
    Returns ``zeta`` and ``fraction``, each (3, 12, 6).
    """
    params = _key(trial, kappa=int(kappa), columns=list(columns))

    def compute():
        runs = _runs(trial)
        X = {key: run_signals(r, columns) for key, r in runs.items()}
        zeta = np.empty((3, 2 * N_SUBJ, N_SUBJ))
        frac = np.empty_like(zeta)
        G = ["G"] * len(columns)
        for kk, k in enumerate(ROADS):
            s = scale_vector([X[(i, k)] for i in range(N_SUBJ)])
            U = {key: feature_matrix(normalize(x, s), G, kappa, kappa) for key, x in X.items()}
            bayes = GaussianBayes().fit([U[(i, k)] for i in range(N_SUBJ)])
            for r, key in enumerate(row_index(k)):
                zeta[kk, r] = bayes.zeta(U[key])
                frac[kk, r] = bayes.fraction(U[key])
        return {"zeta": zeta, "fraction": frac}

    return cached("ch07_bayes", params, compute, deps=__name__)


def spectral_tables(trial: int = 0, length: int = 2**16) -> dict:
    """sigma_s of eqs 7-16..7-20 (zero-padded whole-run Fourier PSDs), for the road-k protocol."""
    params = _key(trial, frame=int(length))

    def compute():
        runs = _runs(trial)
        X = {key: run_signals(r) for key, r in runs.items()}
        s = scale_vector(list(X.values()))
        v = {key: spectral_features(x, s, length) for key, x in X.items()}
        out = np.empty((3, 2 * N_SUBJ, N_SUBJ))
        dist = np.empty_like(out)
        for kk, k in enumerate(ROADS):
            for r, key in enumerate(row_index(k)):
                for l in range(N_SUBJ):
                    out[kk, r, l] = spectral_similarity(v[key], v[(l, k)], length)
                    dist[kk, r, l] = np.sqrt(np.sum((v[key] - v[(l, k)]) ** 2) / length)
        return {"sigma_s": out, "d_s": dist}

    return cached("ch07_spectral", params, compute, deps=__name__)


def dtw_tables(trial: int = 0, rate_hz: float = 2.0) -> dict:
    """1-nearest-neighbour DTW: distances (3, 12, 6) between the normalised signals, averaged to ``rate_hz``."""
    params = _key(trial, rate_hz=float(rate_hz))

    def compute():
        runs = _runs(trial)
        X = {key: run_signals(r) for key, r in runs.items()}
        s = scale_vector(list(X.values()))
        step = int(round(50 / rate_hz))
        Z = {}
        for key, x in X.items():
            u = normalize(x, s)
            n = len(u) // step
            Z[key] = u[: n * step].reshape(n, step, -1).mean(axis=1)
        out = np.empty((3, 2 * N_SUBJ, N_SUBJ))
        for kk, k in enumerate(ROADS):
            for r, key in enumerate(row_index(k)):
                for l in range(N_SUBJ):
                    out[kk, r, l] = dtw_distance(Z[key], Z[(l, k)])
        return {"dist": out}

    return cached("ch07_dtw", params, compute, deps=__name__)


def count_correct(table, larger_is_better: bool = True) -> int:
    """Rows whose best column is their own subject (eq 7-4 / 7-13), over a (3, 12, 6) table."""
    table = np.asarray(table)
    truth = np.array([[i for i, _ in row_index(k)] for k in ROADS])
    best = table.argmax(axis=2) if larger_is_better else table.argmin(axis=2)
    return int(np.sum(best == truth))


def discrimination(table):
    """delta_sigma of eq 7-34 per row (3, 12) and Delta_sigma of eq 7-36, whose logarithm is to base 10.

    Eq 7-36 writes "log"; the thesis's own Delta_sigma = 0.345 for Tables 7-1..7-3 is what -log10
    of their mean delta_sigma gives (0.343 from the printed three digits; the natural log would
    give 0.791), so base 10 is what it used (book/deviations.md).
    """
    table = np.asarray(table)
    delta = np.empty(table.shape[:2])
    for kk, k in enumerate(ROADS):
        for r, (i, _) in enumerate(row_index(k)):
            others = np.delete(table[kk, r], i)
            delta[kk, r] = others.max() / table[kk, r, i]
    return delta, float(-np.log10(delta.mean()))


def maneuver_segments(run, road, min_len: int = 16):
    """Left-hand and right-hand maneuvers of a run: contiguous stretches on left (right) curves.

    Returns two lists of (start, stop) sample ranges, each at least ``min_len`` samples.
    """
    s, _ = road.track(run.x, run.y)
    kap = road.curvature(s)
    out = []
    for sign in (-1, 1):
        on = np.sign(kap) == sign
        edges = np.flatnonzero(np.diff(np.concatenate([[0], on.astype(int), [0]])))
        segs = [(a, b) for a, b in zip(edges[::2], edges[1::2]) if b - a >= min_len]
        out.append(segs)
    return out[0], out[1]


def task_tables(trial: int = 0, seed: int = 0, kappa1: int = 16, kappa2: int = 8, n_symbols: int = 128,
                n_states: int = 8, n_jobs: int = 2) -> dict:
    """Section 7.1.5: left- and right-hand maneuvers of each subject, split into two halves.

    Returns ``sigma`` (2, 6, 6): [turn, row = second half of subject j, column = first half of
    subject i], and ``zeta`` (2, 6, 6), the Bayes measure with the first halves as classes.
    """
    params = _key(trial, seed=int(seed), kappa1=kappa1, kappa2=kappa2, n_symbols=n_symbols, n_states=n_states)

    def compute():
        runs = _runs(trial)
        transforms = [TRANSFORMS[c] for c in SIGNALS]
        halves = {}   # (turn, subject, half) -> list of (t, D) arrays
        for (i, j), run in runs.items():
            X = run_signals(run)
            left, right = maneuver_segments(run, book_road(j), min_len=kappa1)
            for turn, segs in enumerate((left, right)):
                for n, (a, b) in enumerate(segs):
                    halves.setdefault((turn, i, n % 2), []).append(X[a:b])
        allX = [x for v in halves.values() for x in v]
        s = scale_vector(allX)
        sig = np.empty((2, N_SUBJ, N_SUBJ))
        zeta = np.empty_like(sig)
        for turn in (0, 1):
            first = [halves[(turn, i, 0)] for i in range(N_SUBJ)]
            second = [halves[(turn, i, 1)] for i in range(N_SUBJ)]
            enc = SymbolEncoder(transforms, kappa1, kappa2, n_symbols, vq_params={"random_state": [seed, 7, turn]})
            enc.fit([x for S in first for x in S], scale=s)
            sets = [check_sequences([enc.transform(x) for x in S], n_symbols) for S in first + second]
            models = fit_hmms(sets, n_states, n_symbols, random_state=[seed, 7, turn], n_jobs=n_jobs)
            S_ = sigma_matrix(cross_probabilities(sets, models))
            sig[turn] = S_[N_SUBJ:, :N_SUBJ]
            bayes = GaussianBayes().fit([normalize(np.concatenate(S), s) for S in first])
            for r in range(N_SUBJ):
                zeta[turn, r] = bayes.zeta(normalize(np.concatenate(second[r]), s))
        return {"sigma": sig, "zeta": zeta}

    return cached("ch07_task", params, compute, deps=__name__)


def drift_tables(seed: int = 0, n_symbols: int = 64, n_states: int = 8, kappa1: int = 16, kappa2: int = 8,
                 n_jobs: int = 2) -> dict:
    """Section 7.1.6: Groucho's four practice runs on road #1 against one run each of Curly and Moe.

    Groucho's run r (r = 1..4) is driven at practice level (r - 1)/3.  Returns ``speed``
    (6,) mean speeds (mi/h) of [G1, G2, G3, G4, Curly, Moe]; ``sigma`` (2, 3, 2): for rival
    Curly (0) and Moe (1), rows G1..G3, columns [G4, rival]; ``zeta`` the same for Bayes.
    """
    from ..plant.subjects import drive_subject, run_seed

    params = dict(seed=int(seed), n_symbols=n_symbols, n_states=n_states, kappa1=kappa1, kappa2=kappa2,
                  length=ROAD_LENGTH, subjects=SUBJECTS_VERSION, quick=QUICK)

    def compute():
        road = book_road(1)
        runs = [drive_subject("Groucho", road, run_seed("Groucho", 1, 20 + r), practice=r / 3) for r in range(4)]
        runs += [drive_subject(n, road, run_seed(n, 1, 20)) for n in ("Curly", "Moe")]
        X = [np.column_stack([r[c] for c in SIGNALS]) for r in runs]
        speed = np.array([run_statistics(r)[0] for r in runs])
        enc = SymbolEncoder([TRANSFORMS[c] for c in SIGNALS], kappa1, kappa2, n_symbols,
                            vq_params={"random_state": [seed, 11]}).fit(X)
        O = [check_sequences([enc.transform(x)], n_symbols) for x in X]
        models = fit_hmms(O, n_states, n_symbols, random_state=[seed, 11], n_jobs=n_jobs)
        S = sigma_matrix(cross_probabilities(O, models))
        s = scale_vector(X)
        U = [normalize(x, s) for x in X]
        sig = np.empty((2, 3, 2))
        zeta = np.empty_like(sig)
        for rv, rival in enumerate((4, 5)):
            bayes = GaussianBayes().fit([U[3], U[rival]])
            for r in range(3):
                sig[rv, r] = [S[r, 3], S[r, rival]]
                zeta[rv, r] = bayes.zeta(U[r])
        return {"speed": speed, "sigma": sig, "zeta": zeta}

    return cached("ch07_drift", params, compute, deps=__name__)


def vowels_tables(seed: int = 0, n_symbols: int = 64, n_states: int = 8, n_jobs: int = 2) -> dict:
    """Section 7.2's experiment on real data: the nine Japanese Vowels speakers.

    Frames (12 LPC cepstra) are normalised with the training data's scale vector and
    vector-quantised directly (unity transform, kappa = 1: utterances are only 7..29
    frames long).  One HMM per speaker is trained on his 30 training utterances and,
    for sigma, one on his test utterances taken together.

    Returns ``sigma`` (9, 9) [test set of speaker j, training set of speaker i], ``zeta`` (9, 9)
    (Bayes, training frames as classes), per-utterance predictions ``pred_ml`` (maximum
    likelihood under the speakers' models), ``pred_one_sided`` (sigma~ of eq 7-24) and
    ``pred_bayes`` (zeta per utterance), and ``y_test``.
    """
    from ..datasets import load_japanese_vowels

    params = dict(seed=int(seed), n_symbols=n_symbols, n_states=n_states)

    def compute():
        Xtr, ytr, Xte, yte = load_japanese_vowels()
        s = scale_vector(Xtr)
        enc = SymbolEncoder(["G"] * 12, 1, 1, n_symbols, vq_params={"random_state": [seed, 13]})
        enc.fit(Xtr, scale=s)
        Otr = [enc.transform(x) for x in Xtr]
        Ote = [enc.transform(x) for x in Xte]
        speakers = np.arange(1, 10)
        train_sets = [check_sequences([o for o, y in zip(Otr, ytr) if y == c], n_symbols) for c in speakers]
        test_sets = [check_sequences([o for o, y in zip(Ote, yte) if y == c], n_symbols) for c in speakers]
        models = fit_hmms(train_sets + test_sets, n_states, n_symbols, random_state=[seed, 13], n_jobs=n_jobs)
        P = cross_probabilities(train_sets + test_sets, models)
        sigma = sigma_matrix(P)[9:, :9]
        Utr = [normalize(x, s) for x in Xtr]
        bayes = GaussianBayes().fit([np.concatenate([u for u, y in zip(Utr, ytr) if y == c]) for c in speakers])
        zeta = np.array([bayes.zeta(np.concatenate([normalize(x, s) for x, y in zip(Xte, yte) if y == c]))
                         for c in speakers])
        spk = models[:9]
        P_self = np.diag(P)[:9]
        ll_utt = np.array([[m.log_likelihood([o])[0] for m in spk] for o in Ote])
        lens = np.array([len(o) for o in Ote])[:, None]
        pred_ml = speakers[ll_utt.argmax(axis=1)]
        pred_one = speakers[(np.exp(ll_utt / lens) / P_self[None, :]).argmax(axis=1)]
        pred_bayes = speakers[np.array([bayes.zeta(normalize(x, s)).argmax() for x in Xte])]
        return {"sigma": sigma, "zeta": zeta, "pred_ml": pred_ml, "pred_one_sided": pred_one,
                "pred_bayes": pred_bayes, "y_test": yte}

    return cached("ch07_vowels", params, compute, deps=__name__)


_TABLES = {"similarity": similarity_tables, "bayes": bayes_tables, "spectral": spectral_tables,
           "dtw": dtw_tables, "task": task_tables, "drift": drift_tables, "vowels": vowels_tables}
_THREADED = {"similarity", "task", "drift", "vowels"}     # those that fit their HMMs on threads (n_jobs)
_TABLE_COST = {"similarity": 10, "task": 10, "drift": 10, "vowels": 10, "bayes": 2, "spectral": 2, "dtw": 5}


def _table_job(name, items):
    kw = dict(items)
    if name in _THREADED:
        kw["n_jobs"] = 1       # a worker process is one of the cores already
    return _TABLES[name](**kw)


def compute_tables(requests, n_jobs: int = 2) -> list:
    """The tables of ``requests`` (each ``(name, keyword arguments)``, name one of ``similarity``, ``bayes``,
    ``spectral``, ``dtw``, ``task``, ``drift``, ``vowels``), the missing ones in parallel processes."""
    jobs = []
    for name, kw in requests:
        if name not in _TABLES:
            raise ValueError(f"table must be one of {sorted(_TABLES)}, got {name!r}")
        if "n_jobs" in kw:
            raise ValueError("n_jobs is the executor's: leave it out of a request")
        jobs.append((name, tuple(sorted(kw.items()))))
    return run_jobs(_table_job, jobs, n_jobs=n_jobs, desc="Chapter 7 tables", cost=lambda j: _TABLE_COST[j[0]])


#: Section 7.6's repetitions: subject-noise trials and HMM seeds; the state-count sweep; Bayes frame lengths.
TRIALS = quick_or_full((0, 1), (0, 1, 2))
SEEDS = quick_or_full((0, 1), (0, 1, 2))
N_STATES = quick_or_full((1, 2, 4, 8), tuple(range(1, 11)))
KAPPAS = (1, 2, 3)
#: Replicates of the drift and the vowels experiments (each draws its HMMs and its LBG codebook): 10, so
#: that the sign test of the verdicts can decide (at least 6 are needed: 2/64 < 0.05).
REPLICATE_SEEDS = quick_or_full((0, 1), tuple(range(10)))
#: The preprocessing variants of Fig. 7-6 set against eq 7-6's: raw samples ((1, 1) frames) and the
#: identity transform on eq 7-6's frames.
PLAIN_FRAMES = ((1, 1), (16, 8))


def chapter_tables(trials=TRIALS, seeds=SEEDS, n_states=N_STATES, kappas=KAPPAS) -> list:
    """The requests of every table Chapter 7 shows (for :func:`compute_tables`, which computes them up front).

    Only the order of the work depends on this list: a table left out is computed when the chapter asks for it.
    """
    req = [("similarity", {"trial": 0, "seed": 0}), ("task", {"trial": 0, "seed": 0}), ("drift", {"seed": 0}),
           ("vowels", {"seed": 0})]
    req += [("similarity", {"trial": 0, "seed": 0, "columns": (c,)}) for c in SIGNALS]
    req += [("similarity", {"trial": 0, "seed": 0, "transforms": ["G"] * 5, "kappa1": k1, "kappa2": k2})
            for k1, k2 in PLAIN_FRAMES]
    req += [("similarity", {"trial": 0, "seed": 0, "n_states": n}) for n in n_states]
    req += [("similarity", {"trial": t, "seed": s}) for t in trials for s in seeds]
    # the replicates of the preprocessing and n_s claims: every trial and seed, as for Tables 7-4..7-9
    req += [("similarity", {"trial": t, "seed": s, "transforms": ["G"] * 5, "kappa1": k1, "kappa2": k2})
            for t in trials for s in seeds for k1, k2 in PLAIN_FRAMES]
    req += [("similarity", {"trial": t, "seed": s, "n_states": 1}) for t in trials for s in seeds]
    req += [("drift", {"seed": s}) for s in REPLICATE_SEEDS] + [("vowels", {"seed": s}) for s in REPLICATE_SEEDS]
    req += [("bayes", {"trial": t, "kappa": k}) for t in trials for k in kappas]
    req += [(name, {"trial": t}) for t in trials for name in ("bayes", "spectral", "dtw")]
    seen, out = set(), []
    for name, kw in req:
        key = (name, repr(sorted(kw.items())))
        if key not in seen:
            seen.add(key)
            out.append((name, kw))
    return out

