"""Verdicts of Chapter 6 (why a static error is not enough): the chapter's judgements of its two claims.

Table 6-1's models are exact arithmetic, with no replicate to vary: their verdict is decided by
the numbers themselves.  Fig. 6-2's finding rests on a driver's run, so it is judged over
replicate runs (noise seeds) by the book's sign test (:func:`~hcs_lib.experiments.verdicts.judge_share`).
"""
from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from . import Verdict, is_quick, judge_share, listing, need, not_judged

__all__ = ["dynamics_claim", "correlation_claim", "correlation_holds"]


def dynamics_claim(errors: Mapping[str, float], poles: Mapping[str, float], rel_tol: float = 1e-9,
                   quick: bool | None = None) -> Verdict:
    """Tables 6-1/6-2, Fig. 6-1: models with one training error can have different dynamics.

    ``errors``/``poles``: per model, its training error and the modulus of its dominant pole.  Holds
    when the errors agree to ``rel_tol`` and the poles lie on both sides of 1 (one model unstable,
    one stable); exact arithmetic, so there is no spread to weigh.
    """
    names = list(errors)
    e = np.array([errors[n] for n in names], float)
    p = {n: float(poles[n]) for n in names}
    same = bool(np.ptp(e) <= rel_tol * np.max(np.abs(e)))
    both = max(p.values()) > 1.0 > min(p.values())
    figures = dict(same_error=same, poles=p, error=float(e[0]))
    if is_quick(quick):
        return not_judged(**figures)
    txt = listing(f"{n} {v:.3f}" for n, v in p.items())
    if same and both:
        return Verdict(f"holds: one training error, and dominant poles |z| on both sides of 1 ({txt})",
                       figures=figures, outcome="holds")
    why = "the training errors differ" if not same else "no model's pole lies beyond 1"
    return Verdict(f"fails: {why} ({txt})", figures=figures, outcome="fails")


def correlation_holds(rms_road: float, rms_self: float, off_road: float, off_self: float,
                      edge: float = 5.0) -> float:
    """One replicate of Fig. 6-2's finding: 1 when the model of its own past steering (Γ₂) has the lower
    training error *and* leaves the road (max |d_xi| > ``edge``) while the road-viewing model (Γ₁) keeps
    it, else 0."""
    return float(rms_self < rms_road and off_self > edge >= off_road)


def correlation_claim(found, quick: bool | None = None) -> Verdict:
    """Fig. 6-2: the model with the lower training error is the one that cannot drive, over replicate
    runs (``found``: :func:`correlation_holds` per run); by the book's rule, holds when it is found in
    significantly more than half of them, fails when significantly fewer."""
    return judge_share(found, "the lower-error model is the one that cannot drive", quick=quick)


# ------------------------------------------------------------------ every claim of the scoreboard at once

__all__ += ["judge"]


def judge(results: Mapping, quick: bool | None = None) -> dict[str, Verdict]:
    """The verdict of every claim of Chapter 6 on the scoreboard, keyed as in :data:`~.scoreboard.CLAIMS`,
    from the chapter's ``results``, a mapping with these keys (a missing one raises a :class:`KeyError`):

    * ``errors``, ``poles``: per model of Table 6-1, its training error and the modulus of its dominant
      pole (``ch6.dynamics``, :func:`dynamics_claim`);
    * ``found``: per replicate run, :func:`correlation_holds` (``ch6.correlation``, :func:`correlation_claim`).
    """
    errors, poles, found = need(results, ("errors", "poles", "found"), "verdicts.ch06.judge")
    return {"ch6.dynamics": dynamics_claim(errors, poles, quick=quick),
            "ch6.correlation": correlation_claim(found, quick=quick)}
