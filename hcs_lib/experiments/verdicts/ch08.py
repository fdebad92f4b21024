"""Verdicts of Chapter 8 (human-to-model validation): the chapter's judgements of the thesis's claims.

Each function takes numbers the chapter has already computed (with :mod:`hcs_lib.experiments.ch08`):
sigma per subject (mean over replicates and HMM seeds, 0 for a drive that lost the road), or a
model-by-human table, and returns a :class:`~hcs_lib.experiments.verdicts.Verdict`; in quick mode
every verdict is "not judged in quick mode".
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from . import Verdict, decide, estimate, is_quick, judge_cases, listing, need, not_judged, spell, verdict

__all__ = ["continuous_verdict", "self_similarity_verdict", "priors_verdict", "matching_verdict", "best_k_verdict",
           "diagonal_rows"]


def _some(ok, n):
    """``"two of the four subjects (Larry and Moe)"``, or ``"none of the four subjects"``."""
    if not ok:
        return f"none of the {spell(n)} subjects"
    return f"{spell(len(ok))} of the {spell(n)} subjects ({listing(ok)})"


def _common(*maps):
    names = [n for n in maps[0] if all(n in m for m in maps[1:])]
    if not names:
        raise ValueError("no subject has a number in every mapping")
    for m in maps:
        for n in names:
            if not np.isfinite(m[n]) or m[n] < 0:
                raise ValueError(f"sigma must be finite and >= 0, got {m[n]!r} for {n}")
    return names


def continuous_verdict(hybrid: Mapping[str, float], cq: Mapping[str, float], ck: Mapping[str, float],
                       factor: float = 2.0, quick: bool | None = None) -> Verdict:
    """Section 8.1: the hybrid models resemble their humans far more than the Cq and Ck models do.

    Holds when, for every subject, the hybrid model's sigma is at least ``factor`` times the larger
    of the Cq and the Ck model's ("far more": the thesis's smallest such ratio is about 2.8).
    """
    if not factor >= 1:
        raise ValueError(f"factor must be >= 1, got {factor!r}")
    names = _common(hybrid, cq, ck)
    best = {n: max(cq[n], ck[n]) for n in names}
    ratio = {n: hybrid[n] / best[n] if best[n] > 0 else np.inf for n in names}
    ok = [n for n in names if ratio[n] >= factor]
    low = min(names, key=lambda n: ratio[n])
    return verdict(len(ok) == len(names),
                 "holds: for every subject the hybrid model's σ is at least {factor:g} times the better "
                 "continuous model's (smallest ratio {low_ratio:.1f}, {low})",
                 "holds for {some}; the smallest ratio of the hybrid model's σ to the better continuous model's "
                 "is {low_ratio:.2f} ({low})",
                 quick=quick, factor=factor, some=_some(ok, len(names)), n_ok=len(ok),
                 low=low, low_ratio=float(ratio[low]), ratio=ratio)


def self_similarity_verdict(hybrid: Mapping[str, float], continuous: Mapping[str, float],
                            self_sim: Mapping[str, float], quick: bool | None = None) -> Verdict:
    """Section 8.1: the hybrid models' sigma approaches the humans' self-similarity.

    ``continuous``: per subject the better continuous model's sigma; ``self_sim``: the human's
    sigma with his own drive of road #5.  Holds when, for every subject, the hybrid model's sigma
    lies nearer the human's self-similarity than the continuous model's (above their midpoint).
    """
    names = _common(hybrid, continuous, self_sim)
    ok = [n for n in names if hybrid[n] > 0.5 * (self_sim[n] + continuous[n])]
    share = {n: hybrid[n] / self_sim[n] if self_sim[n] > 0 else np.inf for n in names}
    return verdict(len(ok) == len(names),
                 "holds: every hybrid model's σ lies nearer its human's self-similarity than the continuous "
                 "models' (at {lo:.0%} to {hi:.0%} of it)",
                 "holds for {some}: the hybrid models' σ reaches {lo:.0%} to {hi:.0%} of the human's "
                 "self-similarity",
                 quick=quick, some=_some(ok, len(names)), n_ok=len(ok),
                 lo=float(min(share.values())), hi=float(max(share.values())), share=share)


def priors_verdict(hybrid: Mapping[str, float], priors: Mapping[str, float], quick: bool | None = None) -> Verdict:
    """Section 8.1: without the statistical models lambda_i (priors alone) the controller loses its fidelity.

    Holds when, for every subject, the priors-only controller's sigma is below the hybrid model's.
    """
    names = _common(hybrid, priors)
    ok = [n for n in names if priors[n] < hybrid[n]]
    return verdict(len(ok) == len(names),
                 "holds: for every subject the priors alone give a smaller σ than the full hybrid model",
                 "holds for {some} only: elsewhere the priors alone do as well as the codes",
                 quick=quick, some=_some(ok, len(names)), n_ok=len(ok))


def diagonal_rows(table) -> np.ndarray:
    """Rows (models) whose largest entry is in their own column (their own human): a boolean per row."""
    T = np.asarray(table, dtype=np.float64)
    if T.ndim != 2 or T.shape[0] != T.shape[1] or T.size == 0 or not np.all(np.isfinite(T)):
        raise ValueError(f"table must be a finite, non-empty square (model x human) table, got shape {T.shape}")
    return T.argmax(axis=1) == np.arange(len(T))


def matching_verdict(table, names: Sequence[str], expect_diagonal: bool, model: str = "hybrid",
                     quick: bool | None = None) -> Verdict:
    """Tables 8-2 and 8-3: is each model most similar to its own human?

    ``table[i, j]``: sigma between subject i's model and subject j's run.  With
    ``expect_diagonal`` (Table 8-2, the hybrid models) the claim holds when every row's largest
    entry is its own human; without (Table 8-3, the Ck models: "not necessarily") when at least
    one row's is not.
    """
    hit = diagonal_rows(table)
    names = list(names)
    if len(names) != len(hit):
        raise ValueError(f"give one name per row: {len(hit)} rows, {len(names)} names")
    own = [n for n, h in zip(names, hit) if h]
    other = [n for n, h in zip(names, hit) if not h]
    f = dict(quick=quick, model=model, n_own=spell(len(own)), n=spell(len(names)), own=listing(own, "none"),
             other=listing(other, "none"))
    if expect_diagonal:
        no = ("does not hold: none of the {n} {model} models is most similar to its own human" if not own else
              "does not hold in full: {n_own} of the {n} {model} models are most similar to their own human "
              "({own}); not {other}'s")
        return verdict(not other, "holds: each of the {n} {model} models is most similar to its own human", no, **f)
    return verdict(bool(other), "holds: not every {model} model is most similar to its own human ({other}'s is not)",
                 "does not hold: every {model} model is most similar to its own human, which the thesis found only "
                 "for the hybrid models", **f)


def best_k_verdict(best_k: Mapping[str, int], thesis_k: int = 3, quick: bool | None = None) -> Verdict:
    """Section 8.3 (Fig. 8-3): for every subject, d(X, Gamma_k) is smallest at k = ``thesis_k``."""
    if not best_k:
        raise ValueError("best_k is empty")
    at = [n for n, k in best_k.items() if int(k) == thesis_k]
    ks = {n: int(k) for n, k in best_k.items()}
    return verdict(len(at) == len(ks), "holds: every subject's hybrid model is nearest its human at k = {k}",
                 "does not hold: the nearest k is {ks} (thesis: {k} for everyone)",
                 quick=quick, k=thesis_k, ks=listing(f"{k} for {n}" for n, k in ks.items()), n_at=len(at))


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
