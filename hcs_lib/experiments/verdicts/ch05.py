"""Verdicts of Chapter 5 (the hybrid controller): the chapter's judgements of the thesis's claims.

Each function takes numbers the chapter has already computed (with :mod:`hcs_lib.experiments.ch05`)
and returns a :class:`~hcs_lib.experiments.verdicts.Verdict`; in quick mode every verdict is
"not judged in quick mode".
"""
from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from . import Verdict, is_quick, judge_cases, need, not_judged, rate_interval, round_to_spread

# ------------------------------------------------------------------ the scoreboard's claims, over the replicates

__all__ = ["modification_claim", "curve_claim", "stability_claim", "observables_claim", "vmin_claim", "bc_claim",
            "curve_errors"]


def modification_claim(finished: Mapping[str, object], finished_none: Mapping[str, object],
                       eps: Mapping[str, float], quick: bool | None = None) -> Verdict:
    """Section 5.1.5: without the prior modification (eps_s = 0) the controller is unstable.

    ``finished``/``finished_none``: per subject, 1/0 per road-#5 drive (the same random draws,
    drive i against drive i) with the chosen eps_s and with none.  Judged for every subject whose
    chosen eps_s is positive: the paired difference (kept the road with it minus without) above 0.
    Undecided when no subject needed a modification.
    """
    needed = [n for n in eps if eps[n] > 0]
    if not needed:
        figures = dict(needed=[])
        if is_quick(quick):
            return not_judged(**figures)
        return Verdict("undecided: road #4 asked for a modification for no subject, so nothing tests it",
                       figures=figures, outcome="undecided")
    return judge_cases({n: np.asarray(finished[n], float) - np.asarray(finished_none[n], float) for n in needed},
                       0.0, ">", what="drives that keep road #5 with the modification minus without it", quick=quick,
                       needed=needed)


def curve_errors(human_duration: float, model_durations, lost: float = 100.0) -> np.ndarray:
    """Per model drive through the curve of section 5.3.1, |its time - the human's| in % of the human's;
    a drive that did not complete the curve (NaN) counts as ``lost`` %."""
    d = np.asarray(model_durations, float)
    e = 100 * np.abs(d - human_duration) / human_duration
    return np.where(np.isfinite(e), e, lost)


def curve_claim(errors: Mapping[str, object], thesis_max: float = 2.5, quick: bool | None = None) -> Verdict:
    """Section 5.3.1: each hybrid model takes the curve within ``thesis_max`` % of its human's time;
    per subject, over his model's drives (:func:`curve_errors`)."""
    return judge_cases(dict(errors), thesis_max, "<", what="the model's time through the curve off the human's",
                       unit="%", quick=quick)


def stability_claim(hybrid_shares: Mapping[str, object], ck_share: Mapping[str, float],
                    quick: bool | None = None) -> Verdict:
    """Section 5.3: hybrid models are less stable than linear Ck models: per subject, over the seeds of
    the hybrid model's random draws, its share of s-curve cells kept within 5 m minus the (deterministic)
    Ck model's, below 0."""
    return judge_cases({n: np.asarray(v, float) - float(ck_share[n]) for n, v in hybrid_shares.items()}, 0.0, "<",
                       what="the hybrid model's share of s-curve cells within 5 m minus linear Ck's", scale=100,
                       unit="points", quick=quick)


def observables_claim(gaps: Mapping[str, object], quick: bool | None = None) -> Verdict:
    """Section 5.1.3: single-state, single-observable models serve the pedal better: per subject, over
    the replicates (codebook and HMM seeds), the thesis model's held-out log-probability per step
    minus the best sequence model's, above 0."""
    return judge_cases(dict(gaps), 0.0, ">", what="the thesis model's held-out log P(action) per step minus the "
                                                   "best sequence model's", unit="nats", quick=quick)


def vmin_claim(firings: int, km: float, thesis: float = 1.0, factor: float = 2.0,
               quick: bool | None = None) -> Verdict:
    """Eq 5-27: the v_min rule fires about once per 20 km (within ``factor`` of ``thesis``), judged on the
    exact Poisson interval of the rate (:func:`~.rate_interval`): holds when the interval lies inside
    [thesis / factor, thesis x factor], fails when it lies wholly outside, undecided otherwise."""
    rate, lo, hi = rate_interval(int(firings), float(km) / 20.0)
    band = (thesis / factor, thesis * factor)
    figures = dict(rate=rate, lo=lo, hi=hi, firings=int(firings), km=float(km), band=band)
    if is_quick(quick):
        return not_judged(**figures)
    outcome = ("holds" if band[0] <= lo and hi <= band[1] else
               "fails" if hi < band[0] or lo > band[1] else "undecided")
    dec, r = round_to_spread(rate, (hi - lo) / 2)
    txt = (f"{outcome}: {r} [{lo:.{max(dec or 2, 0)}f}, {hi:.{max(dec or 2, 0)}f}] firings per 20 km "
           f"({int(firings)} in {km:.0f} km; the thesis's about {thesis:g}, within a factor {factor:g}: "
           f"{band[0]:g} to {band[1]:g})")
    return Verdict(txt, figures=figures, outcome=outcome)


def bc_claim(finished_hybrid: Mapping[str, object], finished_bc: Mapping[str, object],
             quick: bool | None = None) -> Verdict:
    """1998 against today: per subject, road-#5 drives kept by the HMM/VQ pedal minus those kept by
    behaviour cloning (drive i against drive i), above 0 ("holds": the thesis's pedal holds its own)."""
    return judge_cases({n: np.asarray(finished_hybrid[n], float) - np.asarray(finished_bc[n], float)
                        for n in finished_hybrid}, 0.0, ">",
                       what="drives that keep road #5, HMM/VQ pedal minus behaviour cloning", quick=quick)



# ------------------------------------------------------------------ every claim of the scoreboard at once

__all__ += ["judge"]


def judge(results: Mapping, quick: bool | None = None) -> dict[str, Verdict]:
    """The verdict of every claim of Chapter 5 on the scoreboard, keyed as in :data:`~.scoreboard.CLAIMS`,
    from the chapter's ``results``, a mapping with these keys (a missing one raises a :class:`KeyError`):

    * ``finished``, ``finished_none``: per subject, 1/0 per road-#5 drive (kept the road) with the chosen
      eps_s and with eps_s = 0, the same draws (drive i against drive i);
    * ``eps``: per subject, the chosen eps_s (``ch5.modification``, :func:`modification_claim`);
    * ``curve_errors``: per subject, |model's time - human's| in % per drive through the curve
      (:func:`curve_errors`; ``ch5.curve``, :func:`curve_claim`);
    * ``hybrid_shares``: per subject, the hybrid model's share of s-curve cells within 5 m, one per seed;
    * ``ck_share``: per subject, the linear Ck model's share (``ch5.stability``, :func:`stability_claim`);
    * ``observable_gaps``: per subject, one per seed, the thesis model's held-out log P(action) per step
      minus the best sequence model's (``ch5.observables``, :func:`observables_claim`);
    * ``vmin_firings``, ``vmin_km``: how often rule 5-27 fired over all hybrid drives of road #5, and their
      km; ``vmin_thesis``: the thesis's firings per 20 km (``ch5.vmin``, :func:`vmin_claim`);
    * ``finished_bc``: per subject, 1/0 per road-#5 drive of the behaviour-cloning pedal, the same draws as
      ``finished`` (``ch5.bc``, :func:`bc_claim`).
    """
    fin, fin0, eps, err, hyb, ck, gaps, fired, km, th, fin_bc = need(
        results, ("finished", "finished_none", "eps", "curve_errors", "hybrid_shares", "ck_share", "observable_gaps",
                  "vmin_firings", "vmin_km", "vmin_thesis", "finished_bc"), "verdicts.ch05.judge")
    return {"ch5.modification": modification_claim(fin, fin0, eps, quick=quick),
            "ch5.curve": curve_claim(err, quick=quick),
            "ch5.stability": stability_claim(hyb, ck, quick=quick),
            "ch5.observables": observables_claim(gaps, quick=quick),
            "ch5.vmin": vmin_claim(fired, km, th, quick=quick),
            "ch5.bc": bc_claim(fin, fin_bc, quick=quick)}
