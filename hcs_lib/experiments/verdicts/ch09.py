"""Verdicts of Chapter 9 (beside :mod:`hcs_lib.experiments.ch09`): the two experiments of section 9.2."""
from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from . import Verdict, conjunction, is_quick, judge_cases, judge_share, listing, need, not_judged

__all__ = ["spsa_claim", "fidelity_claim", "monitor_claim", "share_claim"]


def _arrays(m: Mapping, name: str) -> dict:
    if not m:
        raise ValueError(f"{name} is empty: give one entry per subject")
    return {k: np.atleast_1d(np.asarray(v, dtype=np.float64)) for k, v in m.items()}


# ------------------------------------------------------------------ the scoreboard's claims, over the replicates


def spsa_claim(J0: Mapping[str, float], J: Mapping[str, object], H0: Mapping[str, float],
               H: Mapping[str, object], quick: bool | None = None) -> Verdict:
    """Section 9.2: SPSA improves a learned model against a task criterion, on held-out curves too.

    Per subject, over the SPSA replicates (seeds), the relative change of J (optimised curves) and of
    H (held-out curves) from the learned model's, below 0; both parts must hold (:func:`~.conjunction`).
    """
    J, H = _arrays(J, "J"), _arrays(H, "H")
    if set(J) != set(J0) or set(J) != set(H0) or set(J) != set(H):
        raise ValueError("J0, J, H0 and H must have the same subjects")
    parts = {"optimised curves": judge_cases({n: J[n] / J0[n] - 1 for n in J}, 0.0, "<", scale=100, unit="%",
                                             what="the change of J", quick=quick),
             "held-out curves": judge_cases({n: H[n] / H0[n] - 1 for n in H}, 0.0, "<", scale=100, unit="%",
                                            what="the change of the held-out J", quick=quick)}
    return conjunction(parts, quick=quick)


def fidelity_claim(before: Mapping[str, object], after: Mapping[str, object], quick: bool | None = None) -> Verdict:
    """Skill against fidelity: optimising for the task costs the model fidelity to its human.

    ``before``: per subject, sigma of the learned model's drive, one per sigma replicate (HMM and
    codebook seed); ``after``: per subject, (sigma replicates, SPSA replicates).  Per sigma replicate,
    the mean over the SPSA replicates of sigma after minus sigma before (the same encoding and HMMs),
    below 0.
    """
    names = list(after)
    if set(names) != set(before):
        raise ValueError("before and after must have the same subjects")
    d = {}
    for n in names:
        b = np.asarray(before[n], float).ravel()
        a = np.asarray(after[n], float)
        if a.ndim != 2 or a.shape[0] != b.size:
            raise ValueError(f"after[{n!r}] must be (sigma replicates, SPSA replicates) with {b.size} rows, "
                             f"got shape {a.shape}")
        d[n] = a.mean(axis=1) - b
    return judge_cases(d, 0.0, "<", what="σ to the human after minus before", quick=quick)


def share_claim(indicator, what: str, quick: bool | None = None) -> Verdict:
    """A claim about most cases, one 1/0 per case (:func:`~hcs_lib.experiments.verdicts.judge_share`)."""
    return judge_share(indicator, what, quick=quick)


def monitor_claim(delays, unchanged_alarmed, max_delay: float, quick: bool | None = None) -> Verdict:
    """sigma as an online monitor: a change detected within ``max_delay`` s (``delays``: one per changed
    drive, NaN for never) and no alarm on an unchanged drive (``unchanged_alarmed``: 1/0 per unchanged
    drive), each in significantly most drives (:func:`share_claim`); both parts must hold."""
    d = np.asarray(delays, float).ravel()
    if d.size == 0:
        raise ValueError("delays is empty: give one per changed drive")
    in_time = np.where(np.isfinite(d), d, np.inf) <= max_delay
    quiet = 1.0 - np.asarray(unchanged_alarmed, float).ravel()
    return conjunction({"changes": share_claim(in_time, f"detected within {max_delay:.0f} s", quick=quick),
                        "unchanged drives": share_claim(quiet, "no alarm", quick=quick)}, quick=quick)


__all__ += ["robustness_verdict"]


def robustness_verdict(outcomes: Mapping[str, str], perturbed: Mapping[str, str],
                       quick: bool | None = None) -> Verdict:
    """How fragile is the book: the claims' outcomes with the inputs as they are and perturbed at
    rounding level.  The target (and so "holds"): no claim moves between "holds" and "fails" (a move
    to or from "undecided" or "partly" is the rule doing its work and is listed, not counted against it)."""
    keys = [k for k in outcomes if k in perturbed and outcomes[k] not in ("not judged", "pending")]
    if not keys:
        raise ValueError("no claim has an outcome in both builds")
    moved = {k: (outcomes[k], perturbed[k]) for k in keys if outcomes[k] != perturbed[k]}
    flips = [k for k, (a, b) in moved.items() if {a, b} == {"holds", "fails"}]
    figures = dict(n=len(keys), n_same=len(keys) - len(moved), moved=moved, flips=flips)
    if is_quick(quick):
        return not_judged(**figures)
    others = listing(f"{k} ({a} → {b})" for k, (a, b) in moved.items() if k not in flips)
    if flips:
        return Verdict(f"fails: {listing(flips)} moved between holds and fails; the rule is wrong for "
                       f"{'it' if len(flips) == 1 else 'them'}", figures=figures, outcome="fails")
    tail = f"; {others} moved, each to or from an outcome that admits its noise" if moved else ""
    return Verdict(f"holds: no claim moved between holds and fails; {len(keys) - len(moved)} of {len(keys)} kept "
                   f"their outcome{tail}", figures=figures, outcome="holds")


# ------------------------------------------------------------------ every claim of the scoreboard at once

__all__ += ["judge"]


def judge(results: Mapping, quick: bool | None = None) -> dict[str, Verdict]:
    """The verdict of every claim of Chapter 9 on the scoreboard, keyed as in :data:`~.scoreboard.CLAIMS`,
    from the chapter's ``results``, a mapping with these keys (a missing one raises a :class:`KeyError`):

    * ``J0``, ``J``, ``H0``, ``H``: per subject, the task criterion of the learned model and of each SPSA
      replicate, on the optimised curves (J) and on held-out ones (H) (``ch9.spsa``, :func:`spsa_claim`);
    * ``sigma_before``: per subject, sigma of the learned model's drive, one per sigma replicate;
      ``sigma_after``: per subject, (sigma replicates, SPSA replicates) of the optimised ones
      (``ch9.fidelity``, :func:`fidelity_claim`);
    * ``delays``: per changed drive, seconds from the change to the first alarm (NaN: none);
      ``unchanged_alarmed``: per unchanged drive, 1/0 it raised an alarm; ``max_delay``: the time a change
      must be seen in (``ch9.monitor``, :func:`monitor_claim`).
    """
    J0, J, H0, H, before, after, delays, alarmed, max_delay = need(
        results, ("J0", "J", "H0", "H", "sigma_before", "sigma_after", "delays", "unchanged_alarmed", "max_delay"),
        "verdicts.ch09.judge")
    return {"ch9.spsa": spsa_claim(J0, J, H0, H, quick=quick),
            "ch9.fidelity": fidelity_claim(before, after, quick=quick),
            "ch9.monitor": monitor_claim(delays, alarmed, max_delay, quick=quick)}
