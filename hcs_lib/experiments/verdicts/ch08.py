"""Verdicts of Chapter 8 (human-to-model validation): the chapter's judgements of the thesis's claims.

Each function takes numbers the chapter has already computed (with :mod:`hcs_lib.experiments.ch08`):
sigma per subject (mean over replicates and HMM seeds, 0 for a drive that lost the road), or a
model-by-human table, and returns a :class:`~hcs_lib.experiments.verdicts.Verdict`; in quick mode
every verdict is "not judged in quick mode".
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from . import Verdict, decide, estimate, is_quick, judge_cases, listing, need, not_judged

__all__ = ["diagonal_rows"]


def diagonal_rows(table) -> np.ndarray:
    """Rows (models) whose largest entry is in their own column (their own human): a boolean per row."""
    T = np.asarray(table, dtype=np.float64)
    if T.ndim != 2 or T.shape[0] != T.shape[1] or T.size == 0 or not np.all(np.isfinite(T)):
        raise ValueError(f"table must be a finite, non-empty square (model x human) table, got shape {T.shape}")
    return T.argmax(axis=1) == np.arange(len(T))



# ------------------------------------------------------------------ the scoreboard's claims, over the replicates

__all__ += ["own_sigma", "continuous_claim", "self_claim", "priors_claim", "own_human_margins", "table2_claim",
            "table3_claim", "best_k_claim", "bc_claim"]

#: A ratio whose denominator is 0 (both continuous models lost the road) is read as this large.
RATIO_CAP = 1000.0


def own_sigma(models, kinds: Sequence[str], kind: str) -> np.ndarray:
    """From Chapter 8's stacked comparisons ``models`` (rep, seed, model subject, kind, human), sigma
    between each subject's ``kind`` model and his own human, one value per replicate (rep x seed):
    shape (subjects, replicates)."""
    M = np.asarray(models, float)
    j = list(kinds).index(kind)
    n = M.shape[2]
    return np.stack([M[:, :, i, j, i].ravel() for i in range(n)])


def _ratio(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(b > 0, a / np.where(b > 0, b, 1.0), np.where(a > 0, RATIO_CAP, 0.0))
    return np.minimum(r, RATIO_CAP)


def continuous_claim(models, kinds, names, factor: float = 2.0, quick: bool | None = None) -> Verdict:
    """Table 8-1: the hybrid models resemble their humans far more than the Cq and Ck models: per
    subject, over the replicates (drive x HMM and codebook seed), the hybrid model's sigma over the
    better continuous model's of the same comparison, above ``factor`` (a drive that lost the road: sigma 0)."""
    h = own_sigma(models, kinds, "hybrid")
    c = np.maximum(own_sigma(models, kinds, "Cq"), own_sigma(models, kinds, "Ck"))
    return judge_cases({n: _ratio(h[i], c[i]) for i, n in enumerate(names)}, factor, ">",
                       what="the hybrid model's σ over the better continuous model's", quick=quick)


def self_claim(models, humans, kinds, names, quick: bool | None = None) -> Verdict:
    """Table 8-1: the hybrid models approach the humans' self-similarity: per subject and replicate,
    the hybrid model's sigma minus the midpoint of the better continuous model's and the human's own
    (his road-#5 drive against his training run), above 0."""
    h = own_sigma(models, kinds, "hybrid")
    c = np.maximum(own_sigma(models, kinds, "Cq"), own_sigma(models, kinds, "Ck"))
    Hm = np.asarray(humans, float)
    self_ = np.stack([Hm[:, :, i, i].ravel() for i in range(Hm.shape[2])])
    return judge_cases({n: h[i] - 0.5 * (self_[i] + c[i]) for i, n in enumerate(names)}, 0.0, ">",
                       what="the hybrid model's σ minus the midpoint of the continuous model's and the "
                            "self-similarity", quick=quick)


def priors_claim(models, kinds, names, quick: bool | None = None) -> Verdict:
    """Eqs 8-3/8-4: the priors alone resemble the human less: per subject and replicate, the hybrid
    model's sigma minus the priors-only controller's, above 0."""
    h, p = own_sigma(models, kinds, "hybrid"), own_sigma(models, kinds, "priors")
    return judge_cases({n: h[i] - p[i] for i, n in enumerate(names)}, 0.0, ">",
                       what="the hybrid model's σ minus the priors alone's", quick=quick)


def own_human_margins(models, kinds, kind: str) -> np.ndarray:
    """Per subject's ``kind`` model and replicate: sigma with his own human minus the largest with any
    other human (> 0: most similar to his own); shape (subjects, replicates)."""
    M = np.asarray(models, float)[:, :, :, list(kinds).index(kind), :]
    n = M.shape[2]
    out = []
    for i in range(n):
        others = np.delete(M[:, :, i, :], i, axis=2).max(axis=2)
        out.append((M[:, :, i, i] - others).ravel())
    return np.stack(out)


def table2_claim(models, kinds, names, quick: bool | None = None) -> Verdict:
    """Table 8-2: each hybrid model resembles its own human most: per subject, over the replicates,
    :func:`own_human_margins` above 0."""
    m = own_human_margins(models, kinds, "hybrid")
    return judge_cases({n: m[i] for i, n in enumerate(names)}, 0.0, ">",
                       what="σ with the own human minus the largest with another", quick=quick)


def table3_claim(models, kinds, names, quick: bool | None = None) -> Verdict:
    """Table 8-3: Ck models *need not* resemble their own human most: holds when for at least one
    subject the Ck model is significantly nearer another human (margin below 0), fails when every Ck
    model is significantly nearest its own, undecided otherwise."""
    m = own_human_margins(models, kinds, "Ck")
    ests = {n: estimate(m[i]) for i, n in enumerate(names)}
    each = {n: decide(m[i], 0.0, "<") for i, n in enumerate(names)}
    figures = dict(estimates=ests, outcomes=each)
    if is_quick(quick):
        return not_judged(**figures)
    other = [n for n in names if each[n] == "holds"]
    outcome = "holds" if other else ("fails" if all(o == "fails" for o in each.values()) else "undecided")
    txt = listing(f"{n} {ests[n]}" for n in names)
    lead = {"holds": f"holds: {listing(other)}'s Ck model is nearer another human than his own",
            "fails": "fails: every Ck model is significantly nearest its own human",
            "undecided": "undecided: no Ck model is significantly nearer another human, nor every one nearest its own"}
    return Verdict(f"{lead[outcome]} (σ with the own human minus the largest with another: {txt})",
                   figures=figures, outcome=outcome)


def best_k_claim(k_sigma: Mapping[str, object], ks, thesis_k: int = 3, quick: bool | None = None) -> Verdict:
    """Fig. 8-3: an input history of k = ``thesis_k`` is enough for the hybrid models, i.e. their drives
    are most like the human there: per subject, over the replicates (drive x seed), sigma at
    ``thesis_k`` minus the largest sigma at any other k, above 0 (``k_sigma``: subject -> (n_k, replicates))."""
    ks = list(ks)
    a = ks.index(thesis_k)
    cases = {}
    for n, sig in k_sigma.items():
        s = np.asarray(sig, float)
        cases[n] = s[a] - np.delete(s, a, axis=0).max(axis=0)
    return judge_cases(cases, 0.0, ">", what=f"σ at k = {thesis_k} minus the best at another k", quick=quick)


def bc_claim(models, kinds, names, quick: bool | None = None) -> Verdict:
    """1998 against today: per subject and replicate, the hybrid model's sigma minus behaviour cloning's
    ("holds": the thesis's model holds its own)."""
    h, b = own_sigma(models, kinds, "hybrid"), own_sigma(models, kinds, "bc")
    return judge_cases({n: h[i] - b[i] for i, n in enumerate(names)}, 0.0, ">",
                       what="the hybrid model's σ minus behaviour cloning's", quick=quick)


# ------------------------------------------------------------------ every claim of the scoreboard at once

__all__ += ["judge"]


def judge(results: Mapping, quick: bool | None = None) -> dict[str, Verdict]:
    """The verdict of every claim of Chapter 8 on the scoreboard, keyed as in :data:`~.scoreboard.CLAIMS`,
    from the chapter's ``results``, a mapping with these keys (a missing one raises a :class:`KeyError`):

    * ``models``: sigma of every model drive with every human, stacked (rep, seed, model subject, kind, human)
      ({x, u} encoding), as :func:`own_sigma` reads it;
    * ``humans``: sigma of every human's road-#5 drive with every human's run (rep, seed, human, human)
      (``ch8.self``);
    * ``kinds``: the model kinds along the fourth axis of ``models`` ("hybrid", "Cq", "Ck", "priors", "bc");
    * ``names``: the subjects, in the order of the model and human axes;
    * ``k_sigma``: per subject, sigma of the hybrid model with input history k against the human,
      (n_k, replicates); ``ks``: those k; ``thesis_k``: the thesis's k (``ch8.best_k``, :func:`best_k_claim`).

    ``ch8.continuous``, ``ch8.self``, ``ch8.priors``, ``ch8.table2``, ``ch8.table3`` and ``ch8.bc`` are
    :func:`continuous_claim`, :func:`self_claim`, :func:`priors_claim`, :func:`table2_claim`,
    :func:`table3_claim` and :func:`bc_claim` of ``models``.
    """
    M, H, kinds, names, k_sigma, ks, thesis_k = need(
        results, ("models", "humans", "kinds", "names", "k_sigma", "ks", "thesis_k"), "verdicts.ch08.judge")
    return {"ch8.continuous": continuous_claim(M, kinds, names, quick=quick),
            "ch8.self": self_claim(M, H, kinds, names, quick=quick),
            "ch8.priors": priors_claim(M, kinds, names, quick=quick),
            "ch8.table2": table2_claim(M, kinds, names, quick=quick),
            "ch8.table3": table3_claim(M, kinds, names, quick=quick),
            "ch8.best_k": best_k_claim(k_sigma, ks, thesis_k, quick=quick),
            "ch8.bc": bc_claim(M, kinds, names, quick=quick)}
