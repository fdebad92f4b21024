"""Chapter 3's comparison experiments (section 3.4): Ck, Cq, Fk, Fq and modern baselines on problems A-E.

Protocols, as in section 3.4.1:

* (A), (C): 25 trials, cascade networks grown to 15 hidden units; the network
  size is chosen on the cross-validation set and its test RMS reported.  Fk uses
  a fixed network with about the weights of a 15-unit cascade (eq 3-20), trained
  150 epochs, the epoch chosen on the cross-validation set.
* (B), (D), (E): 15 trials, cascades grown to 50 hidden units; following
  Fahlman et al. (the thesis's [33]) the *best test-set RMS* reached during
  training is recorded, for every method alike.  Fq (quickprop, fixed network of
  about the weights of a 50-unit cascade) trains up to 60,000 epochs, ending earlier
  once its best test RMS has not improved by 1 % in 5,000 epochs.

Every trial is cached on disk; :func:`run_trials` computes the missing ones on two local
processes, or on a Dask cluster (:mod:`hcs_lib._executor`), the longest first.
"""
from __future__ import annotations

import time

import numpy as np

from .._cache import cached
from .._config import QUICK, quick_or_full
from .._executor import run_jobs
from ..learning.mlp import MLPRegressor
from ..learning.networks import CascadeNetwork, FixedNetwork, equivalent_fixed_size, rms
from ..learning.problems import PROBLEMS

__all__ = ["SETUP", "run_trial", "run_trials", "summary", "torch_mlp"]

#: Per problem: (trials, max hidden units, select on "val" or "test", methods).
SETUP = {
    "A": (quick_or_full(3, 25), quick_or_full(4, 15), "val", ("Ck", "Fk", "Cq", "Adam", "LBFGS")),
    "B": (quick_or_full(2, 15), quick_or_full(6, 50), "test", ("Ck", "Fk", "Cq", "Fq", "Adam", "LBFGS")),
    "C": (quick_or_full(3, 25), quick_or_full(4, 15), "val", ("Ck", "Fk", "Cq", "Adam", "LBFGS")),
    "D": (quick_or_full(2, 15), quick_or_full(6, 50), "test", ("Ck", "Fk", "Cq", "Fq", "Adam", "LBFGS")),
    "E": (quick_or_full(2, 15), quick_or_full(6, 50), "test", ("Ck", "Fk", "Cq", "Fq", "Adam", "LBFGS")),
}
FK_EPOCHS = 150
FQ_EPOCHS = quick_or_full(200, 60_000)
#: Modern baselines: at most this many epochs, stopping after PATIENCE without improvement.
MLP_EPOCHS, MLP_PATIENCE = quick_or_full(60, 1000), quick_or_full(10, 50)


def _data(problem, noise, trial):
    d = PROBLEMS[problem](trial if problem in "ABC" else 0)
    if noise > 0:
        rng = np.random.default_rng([trial, 77])
        d = {k: (x + noise * rng.normal(size=x.shape), y + noise * rng.normal(size=y.shape)) for k, (x, y) in d.items()}
    return d


def torch_mlp(d, n_hidden, select, optimizer="adam", seed=0, max_epochs=1000, patience=50):
    """The MLP baseline (two tanh layers of ``n_hidden``; torch's initial weights), early-stopped on the selection set.

    :class:`hcs_lib.learning.mlp.MLPRegressor` on inputs and targets standardised on the training
    set, as any practitioner would.  Adam: learning rate 3e-3, mini-batches of 64, at
    most ``max_epochs`` epochs, stopping after ``patience`` epochs without improvement.
    L-BFGS: full batch, strong-Wolfe line search, 20 iterations per step, the same
    patience in steps of 20 iterations.  Returns (test RMS, epochs, weights).
    """
    (X, Y), (Xv, Yv) = d["train"], d[select]
    mx, sx = X.mean(axis=0), X.std(axis=0) + 1e-12
    my, sy = Y.mean(axis=0), Y.std(axis=0) + 1e-12
    m = MLPRegressor(hidden=(n_hidden, n_hidden), optimizer=optimizer, lr=3e-3, batch_size=64,
                     max_epochs=max_epochs, patience=patience, random_state=seed)
    m.fit((X - mx) / sx, (Y - my) / sy, (Xv - mx) / sx, (Yv - my) / sy)
    pred = m.predict((d["test"][0] - mx) / sx).reshape(len(d["test"][0]), -1) * sy + my
    return rms(pred, d["test"][1]), m.epochs_, m.n_weights_


def _trial(problem, method, trial, noise, max_hidden=None):
    n_trials, mh, select, _ = SETUP[problem]
    if max_hidden is not None:
        # the regime of problems (A) and (C) (section 3.4.3): 15 units, chosen on the validation set
        mh, select = max_hidden, "val"
    d = _data(problem, noise, trial)
    n_in, n_o = d["train"][0].shape[1], d["train"][1].shape[1]
    sel = d["val"] if select == "val" else d["test"]
    h = equivalent_fixed_size(n_in + 1, mh, n_o)
    t0 = time.perf_counter()
    out = {}
    if method in ("Ck", "Cq"):
        m = CascadeNetwork(trainer="ndekf" if method == "Ck" else "quickprop", max_hidden=mh,
                           random_state=[trial, 1]).fit(*d["train"], *sel)
        staged = np.array([rms(p, d["test"][1]) for p in m.staged_predict(d["test"][0])])
        out.update(test_rms=staged[m.best_stage_], staged_test=staged, n_hidden=m.n_hidden_,
                   epochs=int(sum(m.history_["unit_epochs"])), n_weights=m.n_weights_,
                   p_ratio=np.array(m.history_["p_ratio"] or [np.nan]),
                   epoch_rms=np.array(m.history_["epoch_rms"]))
    elif method in ("Fk", "Fq"):
        best = None
        for act in (("sigmoid", "sin") if method == "Fk" else ("sigmoid",)):
            f = FixedNetwork(trainer="ndekf" if method == "Fk" else "quickprop", n_hidden=h, activation=act,
                             epochs=FK_EPOCHS if method == "Fk" else FQ_EPOCHS, random_state=[trial, 2],
                             eval_every=1 if method == "Fk" else 100,
                             plateau=None if method == "Fk" else 5000).fit(*d["train"], *sel)
            r = rms(f.predict(d["test"][0]), d["test"][1])
            out[f"test_rms_{act}"] = r
            if best is None or r < best:
                best = r
        out.update(test_rms=best, n_weights=f.n_weights_, epochs=f.epochs_run_)
    else:
        r, ep, nw = torch_mlp(d, h, select, "adam" if method == "Adam" else "lbfgs", seed=trial,
                              max_epochs=MLP_EPOCHS, patience=MLP_PATIENCE)
        out.update(test_rms=r, epochs=ep, n_weights=nw)
    out["seconds"] = time.perf_counter() - t0
    return {k: np.asarray(v) for k, v in out.items()}


_METHODS = ("Ck", "Cq", "Fk", "Fq", "Adam", "LBFGS")


def _check_job(problem, method, trial, noise, max_hidden):
    if problem not in SETUP:
        raise ValueError(f"problem must be one of {sorted(SETUP)}, got {problem!r}")
    if method not in _METHODS:
        raise ValueError(f"method must be one of {list(_METHODS)}, got {method!r}")


def run_trial(problem: str, method: str, trial: int, noise: float = 0.0, max_hidden: int | None = None) -> dict:
    """One trial of one method on one problem (cached).

    ``max_hidden`` switches to the regime of problems (A) and (C) with that many units
    (selection on the cross-validation set), as section 3.4.3 does for the noisy runs.
    """
    _check_job(problem, method, trial, noise, max_hidden)
    params = dict(problem=problem, method=method, trial=int(trial), noise=float(noise), quick=QUICK,
                  max_hidden=max_hidden, fq_epochs=FQ_EPOCHS)
    return cached("ch03_trial", params, lambda: _trial(problem, method, trial, noise, max_hidden), deps=__name__)


#: Relative cost of a trial, so that the long trials start first; only the order of the work depends
#: on it, never a result.  Mean seconds per trial of each method in a cold full-size build (2026-12-15,
#: problems B, D and E counted as 4 by :func:`_cost`): Ck 0.43, Cq 0.19, Fk 1.9, Fq 1.6, Adam 4.0,
#: L-BFGS 3.0; times 5, rounded.
_COST = {"Ck": 2, "Cq": 1, "Fk": 10, "Fq": 8, "Adam": 20, "LBFGS": 15}


def _cost(job):
    problem, method = job[0], job[1]
    return _COST.get(method, 10) * (1 if problem in "AC" or job[4] is not None else 4)


def run_trials(jobs, n_jobs: int = 2):
    """Run (problem, method, trial, noise, max_hidden) jobs, ``n_jobs`` processes at a time; cached.

    On a Dask cluster when ``HCS_DASK_SCHEDULER`` names one (see :mod:`hcs_lib._executor`).
    """
    jobs = [tuple(j) for j in jobs]
    if any(len(j) != 5 for j in jobs):
        raise ValueError("each job is (problem, method, trial, noise, max_hidden)")
    for j in jobs:
        _check_job(*j)
    return run_jobs(run_trial, jobs, n_jobs=n_jobs, desc="Chapter 3 trials", cost=_cost)


def summary(problems=tuple(SETUP), noise: float = 0.0, n_jobs: int = 2) -> dict:
    """Mean, std, min and max test RMS and mean seconds per (problem, method), all trials."""
    jobs = [(p, m, t, noise, None) for p in problems for m in SETUP[p][3] for t in range(SETUP[p][0])]
    res = run_trials(jobs, n_jobs)
    out = {}
    for (p, m, _, _, _), r in zip(jobs, res):
        out.setdefault((p, m), []).append(r)
    return {k: {"rms": np.array([float(r["test_rms"]) for r in v]),
                "seconds": np.array([float(r["seconds"]) for r in v]), "trials": v} for k, v in out.items()}
