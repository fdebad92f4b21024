"""Verdicts of Chapter 7 (telling drivers apart): the chapter's judgements of the thesis's claims.

Each function takes numbers the chapter has already computed (with :mod:`hcs_lib.experiments.ch07`)
and returns a :class:`~hcs_lib.experiments.verdicts.Verdict` whose text the chapter glues into
its prose; in quick mode every verdict is "not judged in quick mode".  They live apart from the
experiment module so that rewording a verdict never invalidates the chapter's cached results.
"""
from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..ch07 import SIGNALS
from . import Verdict, compare, judge_cases, judge_replicates, listing, need, relation, spell, verdict

__all__ = ["overlap_verdict", "single_signal_verdict", "spectral_scale_verdict",
           "practice_speed_verdict", "hmm_vs_bayes_verdict", "ranking_verdict",
           "rivals_vs_thesis_verdict", "worked_example_verdict", "one_sided_properties_verdict"]


__all__ += ["overlap_verdict", "single_signal_verdict", "spectral_scale_verdict",
            "practice_speed_verdict", "hmm_vs_bayes_verdict", "ranking_verdict",
            "rivals_vs_thesis_verdict", "worked_example_verdict", "one_sided_properties_verdict", "MEASURE_NAMES",
            "THESIS_TIERS"]

#: How the prose names the measures of section 7.6's robustness table.
MEASURE_NAMES = {"σ": "σ", "one-sided σ~": "the one-sided σ̃", "Bayes ζ": "the Bayes classifier",
                 "spectral σ_s": "the whole-run spectra", "DTW 1-NN": "DTW"}
#: The thesis's order of the measures, best first (measures in one tier are not ordered).
THESIS_TIERS = (("σ",), ("one-sided σ~",), ("Bayes ζ", "spectral σ_s"))


def overlap_verdict(stats, stat_names, quick: bool | None = None) -> Verdict:
    """Fig. 7-1: no single aggregate statistic separates the drivers.

    ``stats``: (drivers, runs, statistics).  A statistic separates two drivers when the ranges
    of its values over their runs are disjoint; the claim holds when no statistic separates
    every pair of drivers.
    """
    a = np.asarray(stats, float)
    n_drv = a.shape[0]
    lo, hi = a.min(axis=1), a.max(axis=1)
    pairs = [(i, j) for i in range(n_drv) for j in range(i + 1, n_drv)]
    apart = [sum(lo[i, s] > hi[j, s] or lo[j, s] > hi[i, s] for i, j in pairs) for s in range(a.shape[2])]
    best = int(np.argmax(apart))
    return verdict(apart[best] < len(pairs),
                 "as in the thesis, no single one separates all {n_drivers} drivers; the most telling, {best}, "
                 "keeps apart {best_pairs} of the {n_pairs} pairs",
                 "unlike in the thesis, {best} alone separates all {n_drivers} drivers",
                 quick=quick, n_drivers=spell(n_drv), best=stat_names[best], best_pairs=apart[best],
                 n_pairs=len(pairs), apart=dict(zip(stat_names, apart)))


def single_signal_verdict(single: dict, signal: str = "d_xi", thesis_signals=SIGNALS,
                          quick: bool | None = None) -> Verdict:
    """Fig. 7-2: ``signal`` (the lateral offset) is a poor discriminator: alone it classifies
    better than fewer than half of the signals the thesis used.  ``single``: % correct per signal."""
    own = float(single[signal])
    beaten = [c for c in thesis_signals if single[c] < own]
    n = len(thesis_signals)
    than = f"better than only {len(beaten)} of the {n}" if beaten else f"worse than all {n}"
    return verdict(2 * len(beaten) < n,
                 f"a poor one too; alone it classifies {{pct:.0f}} % of the runs, {than} signals the thesis used",
                 f"not a poor one; alone it classifies {{pct:.0f}} % of the runs, better than {len(beaten)} of the {n} "
                 "signals the thesis used", quick=quick, pct=own, n_beaten=len(beaten), n=n)



def spectral_scale_verdict(values, thesis_range, quick: bool | None = None) -> Verdict:
    """Tables 7-7..7-9: our sigma_s on the thesis's scale, i.e. their range overlapping the thesis's."""
    v = np.asarray(values, float)
    lo, hi = float(v.min()), float(v.max())
    t_lo, t_hi = map(float, thesis_range)
    side = "above" if lo > t_hi else "below"
    return verdict(lo <= t_hi and hi >= t_lo, "between {lo:.6f} and {hi:.6f}, on the thesis's scale",
                 f"between {{lo:.6f}} and {{hi:.6f}}, all {side} the thesis's range", quick=quick, lo=lo, hi=hi)


def practice_speed_verdict(first: float, fourth: float, thesis_first: float, thesis_fourth: float,
                           rel_tol: float = 0.01, quick: bool | None = None) -> Verdict:
    """Section 7.1.6: Groucho speeds up with practice (mean v of his fourth run above his first);
    the text also sets his fourth run beside the thesis's (within ``rel_tol`` counts as as fast)."""
    than = relation(fourth, thesis_fourth, rel_tol, ("slower than", "about as fast as", "faster than"))
    return verdict(fourth > first, f"he speeds up with practice, as the thesis's Groucho did, and his fourth run is "
                 f"{than} the thesis's", "he does not speed up with practice, unlike the thesis's Groucho",
                 quick=quick, first=float(first), fourth=float(fourth), thesis_first=float(thesis_first),
                 thesis_fourth=float(thesis_fourth))



def hmm_vs_bayes_verdict(acc_hmm: float, acc_bayes: float, quick: bool | None = None) -> Verdict:
    """Section 7.4: the HMM classifier beats the Gaussian Bayes classifier (per-utterance accuracy, %)."""
    return verdict(acc_hmm > acc_bayes,
                 "the HMM classifier keeps its lead over the Bayes classifier ({hmm:.1f} % against {bayes:.1f} %)",
                 "the Bayes classifier does as well or better ({bayes:.1f} % against the HMM classifier's "
                 "{hmm:.1f} %)", quick=quick, hmm=float(acc_hmm), bayes=float(acc_bayes))



def ranking_verdict(mean_counts: dict, tiers=THESIS_TIERS, names=MEASURE_NAMES, quick: bool | None = None) -> Verdict:
    """Sections 7.1, 7.3: sigma wins (the highest mean count of all measures) and the rivals the thesis
    ranked come in its order (every measure of a tier above every measure of the next)."""
    best = tiers[0][0]
    top = max(mean_counts, key=mean_counts.get)
    wins = all(mean_counts[best] > v for m, v in mean_counts.items() if m != best)
    ordered = all(min(mean_counts[m] for m in a) > max(mean_counts[m] for m in b) for a, b in zip(tiers, tiers[1:]))
    order = ", then ".join(listing([names.get(m, m) for m in t]) for t in tiers)
    if wins and ordered:
        text = f"σ wins, as in the thesis, and the order of its rivals is the thesis's too ({order})"
    elif wins:
        text = f"σ wins, as in the thesis, but its rivals do not come in the thesis's order ({order})"
    else:
        text = f"σ does not win, unlike in the thesis; {names.get(top, top)} has the highest mean count"
    return verdict(wins and ordered, text, text, quick=quick, wins=bool(wins), ordered=bool(ordered), top=top)


def rivals_vs_thesis_verdict(mean_counts: dict, thesis_counts: dict, names=MEASURE_NAMES, rel_tol: float = 0.05,
                             quick: bool | None = None) -> Verdict:
    """Our mean correct counts against the thesis's, measure by measure (within ``rel_tol`` counts as
    the same); ``thesis_counts`` may hold None for a measure the thesis did not have."""
    ours = {names.get(m, m): v for m, v in mean_counts.items()}
    theirs = {names.get(m, m): v for m, v in thesis_counts.items()}
    return compare(ours, theirs, rel_tol=rel_tol, words=("lower", "about the same", "higher"),
                   group="{word} for {names}", item="{name} ({ours:.1f} against {theirs:.0f})", quick=quick)


def worked_example_verdict(ours, thesis_values, decimals: int = 3, quick: bool | None = None) -> Verdict:
    """Eqs 7-28..7-33: our numbers for the thesis's worked example of the one-sided measure agree
    with the values it prints, to the ``decimals`` it prints them with."""
    a, b = np.asarray(ours, float), np.asarray(thesis_values, float)
    if a.shape != b.shape:
        raise ValueError("ours and thesis_values must have the same length")
    off = np.abs(np.round(a, decimals) - b) > 0.5 * 10.0 ** -decimals
    return verdict(not off.any(), "our code reproduces the thesis's values to their {decimals} decimals",
                 "our code departs from {n_off} of the thesis's {n} values (by up to {max_diff:.3f})",
                 quick=quick, decimals=decimals, n_off=int(off.sum()), n=int(a.size),
                 max_diff=float(np.abs(a - b).max()))


def one_sided_properties_verdict(s12: float, s21: float, quick: bool | None = None) -> Verdict:
    """Section 7.3.1: the one-sided measure loses sigma's properties: it is not symmetric
    (``s12`` != ``s21``, beyond rounding) and can exceed one."""
    asym, above = abs(s12 - s21) > 1e-9, max(s12, s21) > 1.0
    parts = [("it is not symmetric" if asym else "it is symmetric here") + " ({s12:.3f} against {s21:.3f})",
             "it exceeds one" if above else "it stays below one here"]
    text = "; ".join(parts)
    return verdict(asym and above, "as the thesis shows, " + text, "unlike the thesis's example, " + text,
                 quick=quick, s12=float(s12), s21=float(s21))


# ------------------------------------------------------------------ the scoreboard's claims, over the replicates

__all__ += ["identification_claim", "ranking_claim", "history_claim", "drift_claim", "real_claim",
            "preprocessing_claim", "states_claim", "dtw_claim", "row_correct"]


def row_correct(table, truth, larger_is_better: bool = True) -> np.ndarray:
    """Per row of a (roads, rows, subjects) table, 1 when its best column is its own subject (``truth``,
    the same shape as the first two axes), else 0: the rows :func:`~hcs_lib.experiments.ch07.count_correct`
    counts."""
    t = np.asarray(table)
    best = t.argmax(axis=2) if larger_is_better else t.argmin(axis=2)
    return (best == np.asarray(truth)).astype(float).ravel()


def identification_claim(counts, total: int = 36, quick: bool | None = None) -> Verdict:
    """Tables 7-4..7-9: sigma tells the six drivers apart, i.e. classifies all ``total`` runs correctly,
    over the replicates (subject-noise trials x HMM/codebook seeds): the runs it gets wrong, below 1/2
    (none) in significantly most replicates."""
    wrong = total - np.asarray(counts, float)
    return judge_replicates(wrong, 0.5, "<", what=f"runs of {total} that σ gets wrong", quick=quick)


def ranking_claim(sigma_counts, rival_counts: dict, names=MEASURE_NAMES, quick: bool | None = None) -> Verdict:
    """Section 7.4: sigma groups a driver's data better than each rival measure: per rival, paired by
    replicate, sigma's correct count minus the rival's, above 0 (``rival_counts``: name -> counts, one per
    replicate of sigma's; a measure without a seed repeats its trial's count)."""
    s = np.asarray(sigma_counts, float)
    return judge_cases({names.get(m, m): s - np.asarray(c, float) for m, c in rival_counts.items()}, 0.0, ">",
                       what="σ's runs identified minus the rival's", case="rival", quick=quick)


def history_claim(correct_single, correct_frames, kappa: int = 3, quick: bool | None = None) -> Verdict:
    """Fig. 7-3: a time history (frames of ``kappa`` samples) does not rescue the Bayes classifier.

    Paired by run and trial: correct with frames minus correct with single samples (1/0 each).  By
    the book's rule it holds when the frames do significantly worse, fails when they do
    significantly better; an effect the sign test cannot see is undecided (a claim of no effect
    cannot be shown by a test).
    """
    d = np.asarray(correct_frames, float) - np.asarray(correct_single, float)
    return judge_replicates(d, 0.0, "<", what=f"runs right with κ = {kappa} minus with single samples (per run)",
                            quick=quick)


def drift_claim(n_drift, thesis_n: int, quick: bool | None = None) -> Verdict:
    """Table 7-14 (a): sigma detects the drift of Groucho's practice as often as in the thesis: per
    replicate (HMM and codebook seed), the comparisons (of 6) that put an early run nearer his fourth,
    at least the thesis's count."""
    return judge_replicates(np.asarray(n_drift, float), thesis_n - 0.5, ">",
                            what=f"comparisons of 6 that put Groucho's early runs nearer his fourth "
                                 f"(thesis {thesis_n})",
                            quick=quick)


def real_claim(accuracy, low: float, quick: bool | None = None) -> Verdict:
    """Section 7.6: on the spoken vowels the HMM classifier performs in the published range (not
    below ``low`` %), over its replicates (HMM and codebook seeds)."""
    return judge_replicates(np.asarray(accuracy, float), low, ">", what="the HMM classifier's accuracy",
                            unit="%", quick=quick)


def preprocessing_claim(ds_pre, ds_raw, quick: bool | None = None) -> Verdict:
    """Fig. 7-6: the spectral preprocessing of eq 7-6 helps sigma discriminate: per replicate (trial x
    seed), Delta_sigma with it minus the better of the raw encodings (``ds_raw``: one per replicate)."""
    d = np.asarray(ds_pre, float) - np.asarray(ds_raw, float)
    return judge_replicates(d, 0.0, ">", what="Δσ with eq 7-6 minus the better raw encoding's", quick=quick)


def states_claim(ds_many, ds_one, n_states: int, quick: bool | None = None) -> Verdict:
    """Fig. 7-7: more HMM states help sigma discriminate: per replicate (trial x seed), Delta_sigma with
    ``n_states`` states minus with one."""
    d = np.asarray(ds_many, float) - np.asarray(ds_one, float)
    return judge_replicates(d, 0.0, ">", what=f"Δσ with n_s = {n_states} minus with n_s = 1", quick=quick)


def dtw_claim(sigma_counts, dtw_counts, quick: bool | None = None) -> Verdict:
    """1998 against today: paired by replicate, sigma's runs identified minus nearest-neighbour DTW's,
    above 0 ("holds": sigma holds its own)."""
    d = np.asarray(sigma_counts, float) - np.asarray(dtw_counts, float)
    return judge_replicates(d, 0.0, ">", what="σ's runs identified minus DTW 1-NN's", quick=quick)


# ------------------------------------------------------------------ every claim of the scoreboard at once

__all__ += ["judge"]


def judge(results: Mapping, quick: bool | None = None) -> dict[str, Verdict]:
    """The verdict of every claim of Chapter 7 on the scoreboard, keyed as in :data:`~.scoreboard.CLAIMS`,
    from the chapter's ``results``, a mapping with these keys (a missing one raises a :class:`KeyError`):

    * ``sigma_counts``: sigma's runs identified (of 36), one per replicate (trial x HMM seed)
      (``ch7.identification``, :func:`identification_claim`);
    * ``rival_counts``: rival measure -> its counts, one per replicate of sigma's (``ch7.ranking``,
      :func:`ranking_claim`);
    * ``history_single``, ``history_frames``: per run and trial, 1/0 correct by the Bayes classifier with
      single samples and with frames of ``kappa`` samples (``ch7.history``, :func:`history_claim`);
    * ``drift_counts``: per seed, comparisons (of 6) that put Groucho's early runs nearer his fourth;
      ``thesis_drift``: the thesis's count (``ch7.drift``, :func:`drift_claim`);
    * ``vowel_accuracy``: the HMM classifier's accuracy (%) on the vowels, per seed; ``published_low``: the
      bottom of the published range (``ch7.real``, :func:`real_claim`);
    * ``ds_pre``, ``ds_raw``: per replicate, Delta_sigma with eq 7-6 and with the better raw encoding
      (``ch7.preprocessing``, :func:`preprocessing_claim`);
    * ``ds_one_state``: per replicate, Delta_sigma with n_s = 1 against ``ds_pre``'s ``n_states``
      (``ch7.states``, :func:`states_claim`);
    * ``dtw_counts``: nearest-neighbour DTW's runs identified, per replicate of sigma's (``ch7.dtw``,
      :func:`dtw_claim`).
    """
    (sigma, rivals, single, frames, kappa, drift, th_drift, acc, low, ds_pre, ds_raw, ds_one, n_states,
     dtw) = need(results, ("sigma_counts", "rival_counts", "history_single", "history_frames", "kappa",
                           "drift_counts", "thesis_drift", "vowel_accuracy", "published_low", "ds_pre", "ds_raw",
                           "ds_one_state", "n_states", "dtw_counts"), "verdicts.ch07.judge")
    return {"ch7.identification": identification_claim(sigma, quick=quick),
            "ch7.ranking": ranking_claim(sigma, rivals, quick=quick),
            "ch7.history": history_claim(single, frames, kappa, quick=quick),
            "ch7.drift": drift_claim(drift, th_drift, quick=quick),
            "ch7.real": real_claim(acc, low, quick=quick),
            "ch7.preprocessing": preprocessing_claim(ds_pre, ds_raw, quick=quick),
            "ch7.states": states_claim(ds_pre, ds_one, n_states, quick=quick),
            "ch7.dtw": dtw_claim(sigma, dtw, quick=quick)}
