"""Verdicts of Chapter 5 (the hybrid controller): the chapter's judgements of the thesis's claims.

Each function takes numbers the chapter has already computed (with :mod:`hcs_lib.experiments.ch05`)
and returns a :class:`~hcs_lib.experiments.verdicts.Verdict`; in quick mode every verdict is
"not judged in quick mode".
"""
from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from . import Verdict, judge, listing, spell

__all__ = ["less_stable_verdict", "modification_verdict", "vmin_verdict", "curve_time_verdict",
           "observables_verdict"]


def less_stable_verdict(hybrid_share: Mapping[str, float], ck_share: Mapping[str, float],
                        quick: bool | None = None) -> Verdict:
    """Section 5.2.2 / 5.3.3: the hybrid models are less stable than the linear Ck models.

    Per subject, the share of the stability profile's cells (Fig. 4-11 grid) kept within 5 m;
    holds when the hybrid model keeps a smaller share than the Ck model for a majority of subjects.
    """
    names = [n for n in hybrid_share if n in ck_share]
    if not names:
        raise ValueError("no subject has both shares")
    less = [n for n in names if hybrid_share[n] < ck_share[n]]
    return judge(2 * len(less) > len(names),
                 "holds: the hybrid model keeps a smaller share of the s-curve grid than the linear Ck model for "
                 "{n_less} of the {n} subjects ({which})",
                 "does not hold here: the hybrid model keeps a smaller share of the s-curve grid than the linear Ck "
                 "model for only {n_less} of the {n} subjects ({which})",
                 quick=quick, n_less=spell(len(less)), n=spell(len(names)), which=listing(less),
                 hybrid=dict(hybrid_share), ck=dict(ck_share))


def modification_verdict(finished_chosen: Mapping[str, float], finished_none: Mapping[str, float],
                         eps: Mapping[str, float], quick: bool | None = None) -> Verdict:
    """Section 5.1.5: without the prior modification (eps_s = 0) the controller is unstable.

    ``finished_*``: per subject the share of road-#5 drives that finished without losing the road,
    with the chosen eps_s and with none; ``eps`` the chosen eps_s.  Holds when, for every subject
    whose chosen eps_s is positive, fewer drives finish without the modification, and at least
    one subject needed one.
    """
    needed = [n for n in eps if eps[n] > 0]
    worse = [n for n in needed if finished_none[n] < finished_chosen[n]]
    return judge(bool(needed) and len(worse) == len(needed),
                 "holds: for each of the {n_needed} subjects whose validation drives needed a modification "
                 "({needed}), fewer test drives finish without it",
                 "holds only in part: road #4 asked for a modification for {n_needed} subjects ({needed}); for "
                 "{n_worse} of them ({worse}) fewer test drives finish without it",
                 quick=quick, n_needed=spell(len(needed)), needed=listing(needed), n_worse=spell(len(worse)),
                 worse=listing(worse))


def vmin_verdict(per_20km: float, thesis: float = 1.0, factor: float = 2.0, quick: bool | None = None) -> Verdict:
    """Section 5.1.5: rule 5-27 fires about once per 20 km; holds within ``factor`` of ``thesis``."""
    if not (per_20km >= 0 and np.isfinite(per_20km)):
        raise ValueError(f"per_20km must be a finite count >= 0, got {per_20km!r}")
    ok = thesis / factor <= per_20km <= thesis * factor
    return judge(ok, "agrees: {ours:.1f} firings per 20 km against the thesis's about {thesis:g}",
                 "differs: {ours:.1f} firings per 20 km against the thesis's about {thesis:g}",
                 quick=quick, ours=float(per_20km), thesis=float(thesis))


def curve_time_verdict(diff_pct: Mapping[str, float], thesis_max: float = 2.5, quick: bool | None = None) -> Verdict:
    """Section 5.3.1: each hybrid model completes the curve within 2.5 % of its human's time."""
    vals = {n: float(v) for n, v in diff_pct.items()}
    if not vals or not all(np.isfinite(v) for v in vals.values()):
        return judge(None, "", "", undecided="cannot be judged: a drive did not complete the curve", quick=quick)
    worst = max(vals, key=lambda n: abs(vals[n]))
    return judge(abs(vals[worst]) <= thesis_max,
                 "holds: every model's completion time is within {thesis_max:g} % of its human's (largest: "
                 "{worst}, {big:.1f} %)",
                 "does not hold: {worst}'s model differs by {big:.1f} % from his human's time (thesis: at most "
                 "{thesis_max:g} %)", quick=quick, worst=worst, big=abs(vals[worst]), thesis_max=thesis_max)


def observables_verdict(single: Mapping[str, float], best_sequence: Mapping[str, float],
                        quick: bool | None = None) -> Verdict:
    """Section 5.1.3: single-observable, single-state models work better than n_O > 1, n_s > 1.

    Per subject, the held-out mean log-probability of the actions taken (higher is better) of the
    thesis's model and of the best sequence model; holds when the thesis's is higher for every subject.
    """
    names = [n for n in single if n in best_sequence]
    if not names:
        raise ValueError("no subject has both scores")
    better = [n for n in names if single[n] > best_sequence[n]]
    return judge(len(better) == len(names),
                 "holds: the single-state, single-observable model predicts the held-out actions better than "
                 "every sequence model for all {n} subjects",
                 "holds for {n_better} of the {n} subjects ({which}) only",
                 quick=quick, n=spell(len(names)), n_better=spell(len(better)), which=listing(better))
