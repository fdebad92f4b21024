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

Every trial is cached on disk; :func:`run_trials` runs missing trials on two processes.
"""
from __future__ import annotations

import os
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from .._cache import cached
from .._config import QUICK, quick_or_full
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
    """A PyTorch MLP (two tanh layers of ``n_hidden``), early-stopped on the selection set.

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


def run_trial(problem: str, method: str, trial: int, noise: float = 0.0, max_hidden: int | None = None) -> dict:
    """One trial of one method on one problem (cached).

    ``max_hidden`` switches to the regime of problems (A) and (C) with that many units
    (selection on the cross-validation set), as section 3.4.3 does for the noisy runs.
    """
    if problem not in SETUP:
        raise ValueError(f"problem must be one of {sorted(SETUP)}, got {problem!r}")
    params = dict(problem=problem, method=method, trial=int(trial), noise=float(noise), quick=QUICK,
                  max_hidden=max_hidden, fq_epochs=FQ_EPOCHS)
    return cached("ch03_trial", params, lambda: _trial(problem, method, trial, noise, max_hidden), deps=__name__)


def _job(args):
    return run_trial(*args)


def _one_blas_thread():
    # Worker processes share the machine's cores: a BLAS pool of its own in each of them
    # oversubscribes the cores and slows every trial by 2-4x (measured on 2 cores).
    from threadpoolctl import threadpool_limits
    threadpool_limits(1)


def run_trials(jobs, n_jobs: int = 2):
    """Run (problem, method, trial, noise, max_hidden) jobs, ``n_jobs`` processes at a time; cached."""
    jobs = [tuple(j) for j in jobs]
    if any(len(j) != 5 for j in jobs):
        raise ValueError("each job is (problem, method, trial, noise, max_hidden)")
    if n_jobs <= 1 or os.environ.get("HCS_SERIAL"):
        return [_job(j) for j in jobs]
    with ProcessPoolExecutor(max_workers=n_jobs, initializer=_one_blas_thread) as ex:
        return list(ex.map(_job, jobs, chunksize=1))


def summary(problems=tuple(SETUP), noise: float = 0.0, n_jobs: int = 2) -> dict:
    """Mean, std, min and max test RMS and mean seconds per (problem, method), all trials."""
    jobs = [(p, m, t, noise, None) for p in problems for m in SETUP[p][3] for t in range(SETUP[p][0])]
    res = run_trials(jobs, n_jobs)
    out = {}
    for (p, m, _, _, _), r in zip(jobs, res):
        out.setdefault((p, m), []).append(r)
    return {k: {"rms": np.array([float(r["test_rms"]) for r in v]),
                "seconds": np.array([float(r["seconds"]) for r in v]), "trials": v} for k, v in out.items()}


# ---------------------------------------------------------------------------------------
# Verdicts: the chapter's judgements of the thesis's claims, from the numbers it computed
# (see hcs_lib.experiments.verdicts).  Nothing here runs an experiment.
# ---------------------------------------------------------------------------------------
from .verdicts import Verdict, compare, judge, listing  # noqa: E402

__all__ += ["mean_rms", "cost_bound_verdict", "ck_beats_verdict", "thesis_rms_verdict", "fk_minima_verdict",
            "covariance_verdict", "noisy_beats_verdict", "noisy_margins_verdict", "modern_baseline_verdict"]

_OLD_METHODS = ("Ck", "Fk", "Cq", "Fq")
_MODERN = ("Adam", "LBFGS")


def mean_rms(res: dict, scale: float = 1.0) -> dict:
    """``{problem: {method: mean test RMS * scale}}`` from :func:`summary`'s result."""
    out: dict = {}
    for (p, m), r in res.items():
        out.setdefault(p, {})[m] = scale * float(np.mean(r["rms"]))
    return out


def _label(problems) -> list:
    return [f"({p})" for p in problems]


def cost_bound_verdict(max_ratio: float, bound: float = 100.0, quick: bool | None = None) -> Verdict:
    """Section 3.3.2: the cost ratio of a Ck pattern to a backpropagation pattern stays below ``bound``
    (the thesis: 100, for n_h > 20 and n_in < 400); ``max_ratio`` is the largest ratio over that range."""
    return judge(max_ratio < bound, "it holds",
                 "it does not hold; the ratio reaches {max_ratio:.1f}", quick=quick,
                 max_ratio=float(max_ratio), bound=float(bound))


def ck_beats_verdict(means: dict, other: str, problems=tuple(SETUP), quick: bool | None = None) -> Verdict:
    """Table 3-2: "Ck beats ``other``" on every problem; ``means`` as :func:`mean_rms` returns it.

    Holds when Ck's mean test RMS is below ``other``'s on every problem both were run on.
    """
    both = [p for p in problems if "Ck" in means.get(p, {}) and other in means.get(p, {})]
    if not both:
        raise ValueError(f"no problem has both Ck and {other}")
    better = [p for p in both if means[p]["Ck"] < means[p][other]]
    worse = [p for p in both if p not in better]
    return judge(len(better) == len(both),
                 "it holds; Ck has the lower mean test RMS on all {n} problems",
                 f"it does not survive here; Ck has the lower mean test RMS on {{n_better}} of the {{n}} problems, "
                 f"{other} on {listing(_label(worse))}",
                 quick=quick, n_better=len(better), n=len(both), better=better, worse=worse)


def thesis_rms_verdict(means: dict, thesis_table: dict, method: str, rel_tol: float = 0.25,
                       quick: bool | None = None) -> Verdict:
    """Our mean test RMS of ``method`` against the thesis's Table 3-2, problem by problem.

    ``means``: ``{problem: {method: mean RMS}}`` in the units of ``thesis_table`` (x 1e-3 for
    :data:`hcs_lib.thesis.TABLE_3_2`, whose entries are (mean, std) or None).  Holds when ours is
    within ``rel_tol`` of the thesis's mean on every problem that both have.
    """
    ours = {f"({p})": v[method] for p, v in means.items() if method in v}
    theirs = {f"({p})": (None if thesis_table[p].get(method) is None else thesis_table[p][method][0])
              for p in thesis_table}
    pct = f"{100 * rel_tol:.0f} %"
    return compare(ours, theirs, rel_tol=rel_tol, quick=quick, group="{word} on {names}",
                   words=("lower than the thesis's", f"within {pct} of the thesis's", "higher than the thesis's"))


def fk_minima_verdict(fk_rms, ck_rms, factor: float = 2.0, quick: bool | None = None) -> Verdict:
    """Fig. 3-6: Fk sometimes stalls far from the solution (problem A).

    A trial stalls when its test RMS exceeds ``factor`` times the median of Ck's trials; the
    claim holds when at least one of Fk's trials stalls.  Inputs in the units the text prints.
    """
    fk, ck = np.asarray(fk_rms, float), np.asarray(ck_rms, float)
    limit = factor * float(np.median(ck))
    n_stalled = int(np.sum(fk > limit))
    times = "twice" if factor == 2 else f"{factor:g} times"
    return judge(n_stalled > 0,
                 f"as in the thesis, Fk stalls in {{n_stalled}} of its {{n}} trials (a test RMS above {times} Ck's "
                 "median)",
                 f"unlike the thesis's, our Fk does not stall; none of its {{n}} trials has a test RMS above {times} "
                 "Ck's median", quick=quick, n_stalled=n_stalled, n=int(fk.size), factor=factor, limit=limit,
                 fk_max=float(fk.max()), ck_max=float(ck.max()))


def covariance_verdict(p_ratio, quick: bool | None = None) -> Verdict:
    """Fig. 3-8: the output unit's off-diagonal covariance mass, relative to its diagonal, rises
    as hidden units are added (first against last value of ``p_ratio``)."""
    p = np.asarray(p_ratio, float)
    first, last = (float(p[0]), float(p[-1])) if p.size else (float("nan"), float("nan"))
    decidable = p.size >= 2 and np.isfinite(first) and np.isfinite(last)
    return judge(last > first if decidable else None, "rising, as in the thesis", "not rising, unlike the thesis's",
                 undecided="not measured", quick=quick, first=first, last=last)


def noisy_beats_verdict(means: dict, other: str, problems=tuple(SETUP), noise_levels=(0.01, 0.02, 0.05),
                        exempt=(), quick: bool | None = None) -> Verdict:
    """Fig. 3-9: Ck has a lower mean test RMS than ``other`` in every (problem, sigma) case outside
    ``exempt`` problems; ``means`` maps (problem, method, sigma) to the mean over trials."""
    cases = [(p, s) for p in problems if p not in exempt for s in noise_levels]
    better = [c for c in cases if means[(c[0], "Ck", c[1])] < means[(c[0], other, c[1])]]
    where = f" outside {listing(_label(exempt))}" if exempt else ""
    return judge(len(better) == len(cases), f"it holds; Ck has the lower mean test RMS in all {{n}} cases{where}",
                 f"it does not hold; Ck has the lower mean test RMS in {{n_better}} of the {{n}} cases{where}",
                 quick=quick, n_better=len(better), n=len(cases))


def noisy_margins_verdict(means: dict, others=("Fk", "Cq"), problems=tuple(SETUP), noise_levels=(0.01, 0.02, 0.05),
                          quick: bool | None = None) -> Verdict:
    """Fig. 3-9: the margins by which Ck beats ``others`` shrink as the noise grows.

    The margin of a method on a problem is its mean test RMS over Ck's, minus one; for each of
    ``others`` the median |margin| over the problems at the largest sigma is set against that at the
    smallest.  Holds when it is smaller for every one of ``others``; needs two noise levels at least.
    """
    levels = sorted(noise_levels)
    lo, hi = levels[0], levels[-1]

    def med(o, s):
        return float(np.median([abs(means[(p, o, s)] / means[(p, "Ck", s)] - 1) for p in problems]))

    margins = {o: (100 * med(o, lo), 100 * med(o, hi)) for o in others}
    figures = dict(margins=margins, sigma_lo=lo, sigma_hi=hi)
    shrink = [o for o, (a, b) in margins.items() if b < a]
    if len(levels) < 2:
        return judge(None, "", "", undecided="one noise level cannot show it", quick=quick, **figures)
    how = (f"from σ = {lo:g} to σ = {hi:g} the median margin goes "
           + listing(f"from {a:.0f} % to {b:.0f} % for {o}" for o, (a, b) in margins.items()))
    if len(shrink) == len(others):
        yes = f"they shrink, as in the thesis; {how}"
        return judge(True, yes, yes, quick=quick, **figures)
    grow = [o for o in others if o not in shrink]
    no = f"they do not shrink for {listing(grow)}, unlike the thesis's; {how}"
    return judge(False, no, no, quick=quick, **figures)


def modern_baseline_verdict(means: dict, problems=tuple(SETUP), quick: bool | None = None) -> Verdict:
    """Beyond the thesis: a fixed network trained by a modern optimiser (the better of Adam and
    L-BFGS) has a lower mean test RMS than every 1998 method of the problem; holds on most problems."""
    rows = [p for p in problems if any(m in means.get(p, {}) for m in _MODERN)]
    better = [p for p in rows if min(means[p][m] for m in _MODERN if m in means[p])
              < min(means[p][m] for m in _OLD_METHODS if m in means[p])]
    return judge(2 * len(better) > len(rows),
                 "it beats every 1998 method on {n_better} of the {n} problems",
                 "it beats every 1998 method on only {n_better} of the {n} problems",
                 quick=quick, n_better=len(better), n=len(rows), better=better)
