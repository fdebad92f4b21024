"""Verdicts of Chapter 8 (human-to-model validation): the chapter's judgements of the thesis's claims.

Each function takes numbers the chapter has already computed (with :mod:`hcs_lib.experiments.ch08`):
sigma per subject (mean over replicates and HMM seeds, 0 for a drive that lost the road), or a
model-by-human table, and returns a :class:`~hcs_lib.experiments.verdicts.Verdict`; in quick mode
every verdict is "not judged in quick mode".
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from . import Verdict, judge, listing, spell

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
    return judge(len(ok) == len(names),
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
    return judge(len(ok) == len(names),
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
    return judge(len(ok) == len(names),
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
        return judge(not other, "holds: each of the {n} {model} models is most similar to its own human", no, **f)
    return judge(bool(other), "holds: not every {model} model is most similar to its own human ({other}'s is not)",
                 "does not hold: every {model} model is most similar to its own human, which the thesis found only "
                 "for the hybrid models", **f)


def best_k_verdict(best_k: Mapping[str, int], thesis_k: int = 3, quick: bool | None = None) -> Verdict:
    """Section 8.3 (Fig. 8-3): for every subject, d(X, Gamma_k) is smallest at k = ``thesis_k``."""
    if not best_k:
        raise ValueError("best_k is empty")
    at = [n for n, k in best_k.items() if int(k) == thesis_k]
    ks = {n: int(k) for n, k in best_k.items()}
    return judge(len(at) == len(ks), "holds: every subject's hybrid model is nearest its human at k = {k}",
                 "does not hold: the nearest k is {ks} (thesis: {k} for everyone)",
                 quick=quick, k=thesis_k, ks=listing(f"{k} for {n}" for n, k in ks.items()), n_at=len(at))
