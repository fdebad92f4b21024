"""Verdicts of Chapter 4 (continuous HCS models): the chapter's judgements of the thesis's claims.

Each function takes numbers the chapter has already computed (with :mod:`hcs_lib.experiments.ch04`)
and returns a :class:`~hcs_lib.experiments.verdicts.Verdict` whose text the chapter glues into
its prose; in quick mode every verdict is "not judged in quick mode".  They live apart from the
experiment module so that rewording a verdict never invalidates the chapter's cached results.
"""
from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ...plant.roads import OFFROAD_DXI
from ..ch04 import LOST
from . import Verdict, conjunction, judge_cases, judge_replicates, need, spell, verdict

__all__ = ["profile_roughness", "hidden_unit_verdict", "fig45_flat_verdict", "rms_flat_verdict",
           "smoothness_verdict", "harpo20_verdict", "eigen_verdict", "cq_noise_verdict"]


__all__ += ["profile_roughness", "hidden_unit_verdict", "fig45_flat_verdict", "rms_flat_verdict",
            "smoothness_verdict", "harpo20_verdict", "eigen_verdict", "cq_noise_verdict"]


def profile_roughness(prof: dict) -> float:
    """Mean absolute change of max |d_xi| (capped at :data:`LOST`) between neighbouring cells of a
    stability profile, along r and along v_init (m): small for a profile that varies smoothly."""
    m = np.minimum(np.asarray(prof["max_dxi"], float), LOST)
    steps = [np.abs(np.diff(m, axis=a)).ravel() for a in (0, 1) if m.shape[a] > 1]
    return float(np.mean(np.concatenate(steps))) if steps else 0.0


def hidden_unit_verdict(dphi_linear: float, dphi_unit: float, rms_linear: float, rms_unit: float,
                        gain_tol: float = 0.01, quick: bool | None = None) -> Verdict:
    """Fig. 4-10: one hidden unit adds high-frequency pedal motion to a linear Ck model and no accuracy.

    More motion: a larger mean |dphi| per step; no accuracy: a test RMS not below
    (1 - ``gain_tol``) times the linear model's.
    """
    noisier = dphi_unit > dphi_linear
    no_gain = rms_unit >= (1 - gain_tol) * rms_linear
    no = ("the unit adds pedal motion, but it also lowers the test error, unlike the thesis's" if noisier else
          "unlike the thesis's, this unit does not add high-frequency pedal motion")
    return verdict(noisier and no_gain, "as in the thesis, the unit adds pedal motion and no accuracy", no,
                 quick=quick, noisier=bool(noisier), no_gain=bool(no_gain))


def _worst(spread: dict):
    run = max(spread, key=spread.get)
    return run, float(spread[run])


def fig45_flat_verdict(spread_dxi: dict, limit: float = OFFROAD_DXI, quick: bool | None = None) -> Verdict:
    """Fig. 4-5: for k >= 3 the curves are flat.  ``spread_dxi``: per run, the range (m) of the
    max |d_xi| on road #4 across k >= 3; flat when no run's range exceeds ``limit``."""
    run, worst = _worst(spread_dxi)
    return verdict(worst <= limit,
                 "ours are flat too; across k ≥ 3 no run's worst offset varies by more than {worst:.1f} m",
                 "ours are not flat; across k ≥ 3 the worst offset of {run}'s models varies by {worst:.1f} m",
                 quick=quick, run=run, worst=worst, limit=limit)


def rms_flat_verdict(rms_spread: dict, tol: float = 0.10, quick: bool | None = None) -> Verdict:
    """Section 4.2: in test error the input space matters little for k >= 3.  ``rms_spread``: per run,
    the range of the test RMS across k >= 3 over its median; little when none exceeds ``tol``."""
    run, worst = _worst(rms_spread)
    return verdict(worst <= tol,
                 "little; for k ≥ 3 no run's test RMS varies by more than {pct:.0f} % across k",
                 "more than a little; for k ≥ 3 the test RMS of {run}'s models varies by {pct:.0f} % across k",
                 quick=quick, run=run, worst=worst, pct=100 * worst, tol=tol)


def smoothness_verdict(rough_linear: dict, rough_nonlinear: dict, quick: bool | None = None) -> Verdict:
    """Section 4.4: the linear models' stability profiles vary smoothly with r and v_init, the
    nonlinear models' do not.  Per run, :func:`profile_roughness` of the linear Ck model and of the
    nonlinear (Cq) model; holds when the linear one is the smoother in every run."""
    runs = list(rough_linear)
    smoother = [s for s in runs if rough_linear[s] < rough_nonlinear[s]]
    figs = dict(n_smoother=len(smoother), n=len(runs), smoother=smoother,
                lin=float(np.median([rough_linear[s] for s in runs])),
                nonlin=float(np.median([rough_nonlinear[s] for s in runs])))
    tail = " (median change between neighbouring cells {lin:.2f} m against {nonlin:.2f} m)"
    n = spell(len(runs))
    some = f"in {len(smoother)} of {n} runs only" if smoother else f"in none of the {n} runs"
    return verdict(len(smoother) == len(runs), f"as in the thesis, linear Ck's profile is the smoother in all "
                 f"{spell(len(runs))} runs" + tail, f"linear Ck's profile is the smoother {some}" + tail,
                 quick=quick, **figs)


def harpo20_verdict(ck20: float, cq20: float, ck_base: float, tol: float = 0.05, quick: bool | None = None) -> Verdict:
    """Fig. 4-18: with n_x = n_u = 20 the Ck model stays as stable as with the run's own input space,
    and the Cq model is stable in no cell.  Shares of profile cells kept within 5 m (0..1);
    "as stable" allows ``tol`` less than ``ck_base``."""
    ck_ok, cq_none = ck20 >= ck_base - tol, cq20 == 0
    ck = (f"as in the thesis, the Ck model is at least about as stable as with its own input space "
          f"({100 * ck20:.0f} % against {100 * ck_base:.0f} %)" if ck_ok else
          f"unlike the thesis's, the Ck model is less stable than with its own input space "
          f"({100 * ck20:.0f} % against {100 * ck_base:.0f} %)")
    cq = ("as in the thesis, the Cq model is stable in no cell" if cq_none else
          "the thesis's Cq model was stable in no cell; ours is")
    text = f"{ck}; {cq}"
    return verdict(ck_ok and cq_none, text, text, quick=quick, ck_ok=bool(ck_ok), cq_none=bool(cq_none))


def eigen_verdict(ratios, thesis_ratios, quick: bool | None = None) -> Verdict:
    """Eq 4-6: two directions carry almost all of the variance of the input vectors, i.e.
    |sigma_3 / sigma_1| is within the thesis's bound (``thesis_ratios[1]``)."""
    r3, bound = float(ratios[2]), float(thesis_ratios[1])
    return verdict(r3 <= bound, "like the thesis's, two directions carry almost all of the variance",
                 "our inputs are less dominated by two directions than the thesis's, so the plane of Fig. 4-19 "
                 "shows less of them", quick=quick, ratio3=r3, bound=bound)


def cq_noise_verdict(dphi_cq: dict, dphi_ck: dict, quick: bool | None = None) -> Verdict:
    """Section 4.3: the Cq models' phi carries high-frequency noise, measured as a larger mean |dphi|
    per step than the run's linear Ck model; holds when it is larger in every run."""
    runs = list(dphi_cq)
    noisier = [s for s in runs if dphi_cq[s] > dphi_ck[s]]
    n = spell(len(runs))
    return verdict(len(noisier) == len(runs), f"the Cq models show it in all {n} runs",
                 f"the Cq models show it in {len(noisier)} of {n} runs only" if noisier else
                 f"the Cq models show it in none of the {n} runs",
                 quick=quick, n_noisier=len(noisier), n=len(runs), noisier=noisier)



# ------------------------------------------------------------------ the scoreboard's claims, over the seeds

__all__ += ["claim1_claim", "claim2_claim", "claim3_claim", "claim4_claim", "mlp_claim", "deviation_differences",
            "pedal_factor", "k_range"]


def deviation_differences(a, b, relative: bool = False) -> np.ndarray:
    """Paired by seed: |a_i - median(a)| - |b_i - median(b)| (over the medians when ``relative``): negative
    where ``a``'s replicate lies nearer its centre than ``b``'s, i.e. ``a`` is the steadier."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.shape != b.shape or a.ndim != 1:
        raise ValueError(f"a and b must be 1-D and of one length (one value per seed), got {a.shape}, {b.shape}")
    da, db = np.abs(a - np.median(a)), np.abs(b - np.median(b))
    if relative:
        da, db = da / abs(np.median(a)), db / abs(np.median(b))
    return da - db


def claim1_claim(reps: dict, speed_factor: float = 10.0, quick: bool | None = None) -> Verdict:
    """Claim 1: Ck converges faster and more reliably than Cq, over the repeated trainings.

    ``reps``: per run, :func:`~hcs_lib.experiments.ch04.repeated_trainings` (arrays over the seeds).
    Pooled over runs and seeds (pairs of one run and seed): faster, Cq's epochs over Ck's above
    ``speed_factor``; more reliably, Ck's test RMS and its profile share each nearer their run's
    median than Cq's (:func:`deviation_differences`).  All three parts must hold.
    """
    runs = list(reps)
    ratio = np.concatenate([reps[s]["Cq"]["epochs"] / reps[s]["Ck"]["epochs"] for s in runs])
    rms_dev = np.concatenate([deviation_differences(reps[s]["Ck"]["test_rms"], reps[s]["Cq"]["test_rms"], True)
                              for s in runs])
    share_dev = np.concatenate([deviation_differences(reps[s]["Ck"]["share"], reps[s]["Cq"]["share"]) for s in runs])
    parts = {"faster": judge_replicates(ratio, speed_factor, ">", what="Cq's epochs over Ck's", quick=quick),
             "steadier test RMS": judge_replicates(rms_dev, 0.0, "<", scale=100, unit="%",
                                                   what="Ck's minus Cq's distance from the run's median",
                                                   quick=quick),
             "steadier closed loop": judge_replicates(share_dev, 0.0, "<", scale=100, unit="points",
                                                      what="Ck's minus Cq's distance of the profile share from the "
                                                           "run's median", quick=quick)}
    return conjunction(parts, quick=quick)


def claim2_claim(reps: dict, quick: bool | None = None) -> Verdict:
    """Claim 2: Ck models are stable over a wider range than Cq's: per run, paired by seed, Ck's share
    of stability-profile cells kept within 5 m minus Cq's, above 0."""
    return judge_cases({s: np.asarray(reps[s]["Ck"]["share"]) - np.asarray(reps[s]["Cq"]["share"]) for s in reps},
                       0.0, ">", what="Ck's share of profile cells within 5 m minus Cq's", case="run", scale=100,
                       unit="points", quick=quick)


def k_range(sweep: dict, k_min: int = 3) -> float:
    """The range (m) across k >= ``k_min`` of a selection sweep's max |d_xi| on road #4 (capped at :data:`LOST`)."""
    k = np.asarray(sweep["k"])
    m = np.minimum(np.asarray(sweep["max_dxi"], float)[k >= k_min], LOST)
    return float(np.ptp(m))


def claim3_claim(sweep_reps: dict, limit: float = OFFROAD_DXI, quick: bool | None = None) -> Verdict:
    """Claim 3: once k >= 3 the input representation matters little, in closed loop: per run, over
    the seeds' selection sweeps (``sweep_reps``: (run, seed) -> sweep), the range of max |d_xi| on
    road #4 across k >= 3 (:func:`k_range`) below ``limit``."""
    cases: dict = {}
    for (s, _seed), sw in sweep_reps.items():
        cases.setdefault(s, []).append(k_range(sw))
    return judge_cases(cases, limit, "<", what="the range of max |d_ξ| on road #4 across k ≥ 3", case="run",
                       unit="m", quick=quick)


def pedal_factor(model_stats, human_stats) -> float:
    """How far a drive's pedal use is from its human's: the larger of the factors (>= 1) by which the
    gas/brake switching rate and the mean step |dphi| differ (:data:`~hcs_lib.experiments.ch04.PHI_STAT_NAMES`
    columns 3 and 4)."""
    m, h = np.asarray(model_stats, float), np.asarray(human_stats, float)
    f = [max(m[j], 1e-9) / max(h[j], 1e-9) for j in (3, 4)]
    return float(max(max(x, 1 / x) for x in f))


def claim4_claim(factors, factor: float = 2.0, quick: bool | None = None) -> Verdict:
    """Claim 4: continuous models cannot reproduce their human's gas/brake use: over every continuous
    model drive (runs x kinds x seeds), :func:`pedal_factor` above ``factor`` (the typical model is off
    by more than a factor of two)."""
    return judge_replicates(np.asarray(factors, float), factor, ">",
                            what="the factor by which a model's switching rate or pedal step is off its human's",
                            quick=quick)


def mlp_claim(rms_pairs: dict, quick: bool | None = None) -> Verdict:
    """1998 against today: per run, the better cascade's test RMS minus the MLP's (one value per seed
    given; holds when the cascade's is lower)."""
    return judge_cases(rms_pairs, 0.0, "<", what="the better cascade's test RMS minus the MLP's", case="run",
                       scale=1e3, unit="× 10⁻³", quick=quick)


# ------------------------------------------------------------------ every claim of the scoreboard at once

__all__ += ["judge"]


def judge(results: Mapping, quick: bool | None = None) -> dict[str, Verdict]:
    """The verdict of every claim of Chapter 4 on the scoreboard, keyed as in :data:`~.scoreboard.CLAIMS`,
    from the chapter's ``results``, a mapping with these keys (a missing one raises a :class:`KeyError`):

    * ``repeated_trainings``: per run, :func:`~hcs_lib.experiments.ch04.repeated_trainings` of Cq, Ck and
      the MLP (arrays over the seeds): ``ch4.claim1`` (:func:`claim1_claim`), ``ch4.claim2``
      (:func:`claim2_claim`) and ``ch4.mlp`` (:func:`mlp_claim`: per run and seed, the better cascade's
      test RMS minus the MLP's);
    * ``sweep_replicates``: (run, seed) -> that seed's selection sweep (``ch4.claim3``, :func:`claim3_claim`);
    * ``pedal_factors``: :func:`pedal_factor` of every continuous model drive of road #5 (``ch4.claim4``,
      :func:`claim4_claim`).
    """
    reps, sweeps, factors = need(results, ("repeated_trainings", "sweep_replicates", "pedal_factors"),
                                 "verdicts.ch04.judge")
    cascade_minus_mlp = {s: np.minimum(r["Ck"]["test_rms"], r["Cq"]["test_rms"]) - r["MLP"]["test_rms"]
                         for s, r in reps.items()}
    return {"ch4.claim1": claim1_claim(reps, quick=quick), "ch4.claim2": claim2_claim(reps, quick=quick),
            "ch4.claim3": claim3_claim(sweeps, quick=quick), "ch4.claim4": claim4_claim(factors, quick=quick),
            "ch4.mlp": mlp_claim(cascade_minus_mlp, quick=quick)}
