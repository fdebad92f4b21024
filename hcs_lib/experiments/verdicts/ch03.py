"""Verdicts of Chapter 3 (cascade networks and NDEKF): the chapter's judgements of the thesis's claims.

Each function takes numbers the chapter has already computed (with :mod:`hcs_lib.experiments.ch03`)
and returns a :class:`~hcs_lib.experiments.verdicts.Verdict` whose text the chapter glues into
its prose; in quick mode every verdict is "not judged in quick mode".  They live apart from the
experiment module so that rewording a verdict never invalidates the chapter's cached results.
"""
from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..ch03 import SETUP
from . import Verdict, compare, judge_cases, listing, need, verdict

__all__ = ["mean_rms", "cost_bound_verdict", "thesis_rms_verdict", "fk_minima_verdict",
           "covariance_verdict", "noisy_beats_verdict", "noisy_margins_verdict"]


__all__ += ["mean_rms", "cost_bound_verdict", "thesis_rms_verdict", "fk_minima_verdict",
            "covariance_verdict", "noisy_beats_verdict", "noisy_margins_verdict"]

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
    return verdict(max_ratio < bound, "it holds",
                 "it does not hold; the ratio reaches {max_ratio:.1f}", quick=quick,
                 max_ratio=float(max_ratio), bound=float(bound))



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
    return verdict(n_stalled > 0,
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
    return verdict(last > first if decidable else None, "rising, as in the thesis", "not rising, unlike the thesis's",
                 undecided="not measured", quick=quick, first=first, last=last)


def noisy_beats_verdict(means: dict, other: str, problems=tuple(SETUP), noise_levels=(0.01, 0.02, 0.05),
                        exempt=(), quick: bool | None = None) -> Verdict:
    """Fig. 3-9: Ck has a lower mean test RMS than ``other`` in every (problem, sigma) case outside
    ``exempt`` problems; ``means`` maps (problem, method, sigma) to the mean over trials."""
    cases = [(p, s) for p in problems if p not in exempt for s in noise_levels]
    better = [c for c in cases if means[(c[0], "Ck", c[1])] < means[(c[0], other, c[1])]]
    where = f" outside {listing(_label(exempt))}" if exempt else ""
    return verdict(len(better) == len(cases), f"it holds; Ck has the lower mean test RMS in all {{n}} cases{where}",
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
        return verdict(None, "", "", undecided="one noise level cannot show it", quick=quick, **figures)
    how = (f"from σ = {lo:g} to σ = {hi:g} the median margin goes "
           + listing(f"from {a:.0f} % to {b:.0f} % for {o}" for o, (a, b) in margins.items()))
    if len(shrink) == len(others):
        yes = f"they shrink, as in the thesis; {how}"
        return verdict(True, yes, yes, quick=quick, **figures)
    grow = [o for o in others if o not in shrink]
    no = f"they do not shrink for {listing(grow)}, unlike the thesis's; {how}"
    return verdict(False, no, no, quick=quick, **figures)



# ------------------------------------------------------------------ the scoreboard's claims, over the trials

__all__ += ["paired_differences", "beats_claim", "modern_claim"]


def paired_differences(res: dict, method: str, other, problem: str) -> np.ndarray:
    """Per trial of ``problem``, ``method``'s test RMS minus ``other``'s (a method, or a tuple of
    methods whose best test RMS of the trial counts).  Trial i of every method sees the same data
    (:mod:`hcs_lib.experiments.ch03`), so the differences are paired; the longer list is cut."""
    others = (other,) if isinstance(other, str) else tuple(other)
    a = np.asarray(res[(problem, method)]["rms"], float)
    b = np.min([np.asarray(res[(problem, o)]["rms"], float)[: a.size] for o in others], axis=0)
    n = min(a.size, b.size)
    return a[:n] - b[:n]


def beats_claim(res: dict, other: str, problems=tuple(SETUP), quick: bool | None = None) -> Verdict:
    """Table 3-2: Ck learns each benchmark with a lower test RMS than ``other``.

    Per problem both were run on, the paired per-trial differences Ck minus ``other`` (x 1e-3),
    decided by the book's sign test and combined over the problems (:func:`~.judge_cases`).
    """
    both = [p for p in problems if (p, "Ck") in res and (p, other) in res]
    if not both:
        raise ValueError(f"no problem has both Ck and {other}")
    return judge_cases({f"({p})": paired_differences(res, "Ck", other, p) for p in both}, 0.0, "<",
                       what=f"Ck's test RMS minus {other}'s (× 10⁻³, per trial)", case="problem", scale=1e3,
                       quick=quick)


def modern_claim(res: dict, problems=tuple(SETUP), quick: bool | None = None) -> Verdict:
    """Beyond the thesis, 1998 against today: Ck's test RMS against the better of the Adam and
    L-BFGS networks of the same trial.  "holds" means Ck held its own (lower RMS), "fails" that
    the modern optimisers win, problem by problem and combined."""
    rows = [p for p in problems if (p, "Ck") in res and any((p, m) in res for m in _MODERN)]
    if not rows:
        raise ValueError("no problem has Ck and a modern baseline")
    return judge_cases({f"({p})": paired_differences(res, "Ck", tuple(m for m in _MODERN if (p, m) in res), p)
                        for p in rows}, 0.0, "<", what="Ck's test RMS minus the better MLP's (× 10⁻³, per trial)",
                       case="problem", scale=1e3, quick=quick)


# ------------------------------------------------------------------ every claim of the scoreboard at once

__all__ += ["judge"]


def judge(results: Mapping, quick: bool | None = None) -> dict[str, Verdict]:
    """The verdict of every claim of Chapter 3 on the scoreboard, keyed as in :data:`~.scoreboard.CLAIMS`,
    from the chapter's ``results``, a mapping with this key (a missing one raises a :class:`KeyError`):

    * ``trials``: the benchmark trials, ``{(problem, method): {"rms": test RMS per trial, ...}}``
      (:func:`hcs_lib.experiments.ch03.summary`); ``ch3.ck_fk`` and ``ch3.ck_cq`` are :func:`beats_claim`
      against Fk and Cq, ``ch3.modern`` is :func:`modern_claim`.
    """
    (res,) = need(results, ("trials",), "verdicts.ch03.judge")
    return {"ch3.ck_fk": beats_claim(res, "Fk", quick=quick), "ch3.ck_cq": beats_claim(res, "Cq", quick=quick),
            "ch3.modern": modern_claim(res, quick=quick)}
