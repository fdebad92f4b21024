"""Each verdict module's ``judge``: every claim of its chapter on the scoreboard, judged once.

On small synthetic results: ``judge`` returns exactly the chapter's keys of ``scoreboard.CLAIMS``,
each a :class:`Verdict`, equal (text and outcome) to the claim function's own on the same inputs;
in quick mode each is "not judged"; a missing result is a KeyError that names it.  And each
chapter's source calls ``judge`` once and records what it returned.
"""
import re
from pathlib import Path

import numpy as np
import pytest

from hcs_lib import _config
from hcs_lib.experiments.verdicts import NOT_JUDGED, Verdict, appB, ch03, ch04, ch05, ch06, ch07, ch08, ch09
from hcs_lib.experiments.verdicts import scoreboard as SB

CHAPTERS = Path(__file__).resolve().parents[1] / "chapters"
SUBJ = ("Larry", "Moe", "Groucho", "Harpo")
RNG = np.random.default_rng(0)


def _ch03():
    res = {}
    for p in "ABCDE":
        base = 1e-3 * (1 + RNG.random(8))
        for m, f in (("Ck", 1.0), ("Fk", 1.5), ("Cq", 1.3), ("Adam", 0.8), ("LBFGS", 2.0)):
            res[(p, m)] = {"rms": f * base + 1e-5 * RNG.random(8)}
    results = {"trials": res}
    direct = {"ch3.ck_fk": lambda q: ch03.beats_claim(res, "Fk", quick=q),
              "ch3.ck_cq": lambda q: ch03.beats_claim(res, "Cq", quick=q),
              "ch3.modern": lambda q: ch03.modern_claim(res, quick=q)}
    return results, direct


def _ch04():
    n = 8
    reps = {s: {"Cq": {"epochs": 500 + RNG.integers(0, 100, n).astype(float), "test_rms": 0.1 + 0.02 * RNG.random(n),
                       "share": 0.3 + 0.2 * RNG.random(n)},
                "Ck": {"epochs": 10 + RNG.integers(0, 5, n).astype(float), "test_rms": 0.1 + 0.001 * RNG.random(n),
                       "share": 0.7 + 0.01 * RNG.random(n)},
                "MLP": {"test_rms": 0.12 + 0.01 * RNG.random(n)}} for s in SUBJ}
    sweeps = {(s, seed): {"k": np.arange(1, 7), "max_dxi": 1.0 + RNG.random(6)} for s in SUBJ for seed in range(n)}
    factors = list(1.5 + 3 * RNG.random(24))
    results = {"repeated_trainings": reps, "sweep_replicates": sweeps, "pedal_factors": factors}
    mlp = {s: np.minimum(reps[s]["Ck"]["test_rms"], reps[s]["Cq"]["test_rms"]) - reps[s]["MLP"]["test_rms"]
           for s in SUBJ}
    direct = {"ch4.claim1": lambda q: ch04.claim1_claim(reps, quick=q),
              "ch4.claim2": lambda q: ch04.claim2_claim(reps, quick=q),
              "ch4.claim3": lambda q: ch04.claim3_claim(sweeps, quick=q),
              "ch4.claim4": lambda q: ch04.claim4_claim(factors, quick=q),
              "ch4.mlp": lambda q: ch04.mlp_claim(mlp, quick=q)}
    return results, direct


def _ch05():
    n = 10
    fin = {s: (RNG.random(n) < 0.9).astype(float) for s in SUBJ}
    fin0 = {s: (RNG.random(n) < 0.3).astype(float) for s in SUBJ}
    fin_bc = {s: (RNG.random(n) < 0.5).astype(float) for s in SUBJ}
    eps = {"Larry": 0.1, "Moe": 0.0, "Groucho": 0.05, "Harpo": 0.2}
    err = {s: 3 * RNG.random(n) for s in SUBJ}
    hyb = {s: 0.4 + 0.1 * RNG.random(n) for s in SUBJ}
    ck = {s: 0.6 for s in SUBJ}
    gaps = {s: 0.1 * RNG.standard_normal(n) + 0.05 for s in SUBJ}
    results = {"finished": fin, "finished_none": fin0, "eps": eps, "curve_errors": err, "hybrid_shares": hyb,
               "ck_share": ck, "observable_gaps": gaps, "vmin_firings": 7, "vmin_km": 160.0, "vmin_thesis": 1.0,
               "finished_bc": fin_bc}
    direct = {"ch5.modification": lambda q: ch05.modification_claim(fin, fin0, eps, quick=q),
              "ch5.curve": lambda q: ch05.curve_claim(err, quick=q),
              "ch5.stability": lambda q: ch05.stability_claim(hyb, ck, quick=q),
              "ch5.observables": lambda q: ch05.observables_claim(gaps, quick=q),
              "ch5.vmin": lambda q: ch05.vmin_claim(7, 160.0, 1.0, quick=q),
              "ch5.bc": lambda q: ch05.bc_claim(fin, fin_bc, quick=q)}
    return results, direct


def _ch06():
    errors, poles = {"Γ₁": 0.25, "Γ₂": 0.25}, {"Γ₁": 0.93, "Γ₂": 1.07}
    found = [1.0] * 9 + [0.0]
    results = {"errors": errors, "poles": poles, "found": found}
    direct = {"ch6.dynamics": lambda q: ch06.dynamics_claim(errors, poles, quick=q),
              "ch6.correlation": lambda q: ch06.correlation_claim(found, quick=q)}
    return results, direct


def _ch07():
    n = 12
    sigma = 34 + RNG.integers(0, 3, n)
    rivals = {"one-sided σ~": 30 + RNG.integers(0, 4, n), "Bayes ζ": np.repeat(28 + RNG.integers(0, 4, 3), 4),
              "spectral σ_s": np.repeat(25 + RNG.integers(0, 4, 3), 4)}
    dtw = np.repeat(31 + RNG.integers(0, 4, 3), 4)
    single, frames = (RNG.random(72) < 0.8).astype(float), (RNG.random(72) < 0.7).astype(float)
    drift = list(RNG.integers(3, 7, n))
    acc = list(95 + 3 * RNG.random(n))
    ds_pre, ds_raw, ds_one = list(0.3 + 0.05 * RNG.random(n)), list(0.2 + 0.05 * RNG.random(n)), list(
        0.25 + 0.1 * RNG.random(n))
    results = {"sigma_counts": sigma, "rival_counts": rivals, "history_single": single, "history_frames": frames,
               "kappa": 3, "drift_counts": drift, "thesis_drift": 5, "vowel_accuracy": acc, "published_low": 94.1,
               "ds_pre": ds_pre, "ds_raw": ds_raw, "ds_one_state": ds_one, "n_states": 8, "dtw_counts": dtw}
    direct = {"ch7.identification": lambda q: ch07.identification_claim(sigma, quick=q),
              "ch7.ranking": lambda q: ch07.ranking_claim(sigma, rivals, quick=q),
              "ch7.history": lambda q: ch07.history_claim(single, frames, 3, quick=q),
              "ch7.drift": lambda q: ch07.drift_claim(drift, 5, quick=q),
              "ch7.real": lambda q: ch07.real_claim(acc, 94.1, quick=q),
              "ch7.preprocessing": lambda q: ch07.preprocessing_claim(ds_pre, ds_raw, quick=q),
              "ch7.states": lambda q: ch07.states_claim(ds_pre, ds_one, 8, quick=q),
              "ch7.dtw": lambda q: ch07.dtw_claim(sigma, dtw, quick=q)}
    return results, direct


def _ch08():
    kinds = ["hybrid", "Cq", "Ck", "priors", "bc"]
    n = len(SUBJ)
    M = 0.05 * RNG.random((3, 3, n, len(kinds), n))
    for i in range(n):
        M[:, :, i, 0, i] += 0.5                              # each hybrid model nearest its own human
        M[:, :, i, 4, i] += 0.2 * RNG.random((3, 3))
    H = 0.1 * RNG.random((3, 3, n, n)) + 0.6 * np.eye(n)
    ks = [1, 2, 3, 4, 5, 6]
    k_sigma = {s: RNG.random((len(ks), 9)) for s in SUBJ}
    results = {"models": M, "humans": H, "kinds": kinds, "names": list(SUBJ), "k_sigma": k_sigma, "ks": ks,
               "thesis_k": 3}
    direct = {"ch8.continuous": lambda q: ch08.continuous_claim(M, kinds, SUBJ, quick=q),
              "ch8.self": lambda q: ch08.self_claim(M, H, kinds, SUBJ, quick=q),
              "ch8.priors": lambda q: ch08.priors_claim(M, kinds, SUBJ, quick=q),
              "ch8.table2": lambda q: ch08.table2_claim(M, kinds, SUBJ, quick=q),
              "ch8.table3": lambda q: ch08.table3_claim(M, kinds, SUBJ, quick=q),
              "ch8.best_k": lambda q: ch08.best_k_claim(k_sigma, ks, 3, quick=q),
              "ch8.bc": lambda q: ch08.bc_claim(M, kinds, SUBJ, quick=q)}
    return results, direct


def _ch09():
    J0 = {s: 10.0 for s in SUBJ}
    J = {s: 8 + RNG.random(6) for s in SUBJ}
    H0 = {s: 12.0 for s in SUBJ}
    H = {s: 11 + 2 * RNG.random(6) for s in SUBJ}
    before = {s: list(0.5 + 0.1 * RNG.random(6)) for s in SUBJ}
    after = {s: 0.4 + 0.1 * RNG.random((6, 6)) for s in SUBJ}
    delays = np.array([3.0, 5.0, np.nan, 4.0, 2.0, 6.0, 3.5, 4.5])
    alarmed = np.array([0, 0, 1, 0, 0, 0, 0, 0], float)
    results = {"J0": J0, "J": J, "H0": H0, "H": H, "sigma_before": before, "sigma_after": after, "delays": delays,
               "unchanged_alarmed": alarmed, "max_delay": 10.0}
    direct = {"ch9.spsa": lambda q: ch09.spsa_claim(J0, J, H0, H, quick=q),
              "ch9.fidelity": lambda q: ch09.fidelity_claim(before, after, quick=q),
              "ch9.monitor": lambda q: ch09.monitor_claim(delays, alarmed, 10.0, quick=q)}
    return results, direct


def _appB():
    drops = {"corrected": 0, "printed": 0, "printed-weights": 3}
    rowdev = {"corrected": 0.0, "printed": 0.02, "printed-weights": 0.0}
    results = {"drops": drops, "row_deviation": rowdev, "n_iter": 40}
    direct = {"appB.baum_welch": lambda q: appB.baum_welch_verdict(drops, rowdev, 40, quick=q)}
    return results, direct


CASES = {"ch03_cascade_ndekf": (ch03, _ch03), "ch04_continuous_hcs": (ch04, _ch04),
         "ch05_discontinuous_hcs": (ch05, _ch05), "ch06_model_validation": (ch06, _ch06),
         "ch07_human_to_human": (ch07, _ch07), "ch08_human_to_model": (ch08, _ch08),
         "ch09_conclusion": (ch09, _ch09), "appB_hmm_training": (appB, _appB)}


def _keys(chapter):
    return [c.key for c in SB.CLAIMS if c.chapter == chapter]


def test_every_chapter_with_claims_has_a_judge():
    assert set(CASES) == {c.chapter for c in SB.CLAIMS}


@pytest.mark.parametrize("chapter", list(CASES))
def test_judge_returns_every_claim_of_its_chapter(chapter):
    mod, make = CASES[chapter]
    results, _ = make()
    got = mod.judge(results, quick=False)
    assert list(got) == _keys(chapter)
    assert all(isinstance(v, Verdict) for v in got.values())
    assert all(v.outcome != "not judged" for v in got.values())


@pytest.mark.parametrize("chapter", list(CASES))
def test_judge_equals_the_claim_functions(chapter):
    mod, make = CASES[chapter]
    results, direct = make()
    assert set(direct) == set(_keys(chapter))
    got = mod.judge(results, quick=False)
    for key, claim in direct.items():
        want = claim(False)
        assert (got[key].text, got[key].outcome) == (want.text, want.outcome), key
    outcomes = {v.outcome for v in got.values()}
    assert outcomes & {"holds", "partly", "fails", "undecided"}      # the synthetic results are judged


@pytest.mark.parametrize("chapter", list(CASES))
def test_judge_in_quick_mode_judges_nothing(chapter, monkeypatch):
    mod, make = CASES[chapter]
    results, _ = make()
    for got in (mod.judge(results, quick=True), _with_flag(monkeypatch, True, lambda: mod.judge(results))):
        assert list(got) == _keys(chapter)
        assert all(v.text == NOT_JUDGED and v.outcome == "not judged" for v in got.values())
    # and the library's flag off: judged
    assert all(v.outcome != "not judged" for v in _with_flag(monkeypatch, False, lambda: mod.judge(results)).values())


def _with_flag(monkeypatch, quick, fn):
    monkeypatch.setattr(_config, "QUICK", quick)
    return fn()


@pytest.mark.parametrize("chapter", list(CASES))
def test_judge_names_a_missing_result(chapter):
    mod, make = CASES[chapter]
    results, _ = make()
    for key in results:
        partial = {k: v for k, v in results.items() if k != key}
        with pytest.raises(KeyError, match=re.escape(repr(key))):
            mod.judge(partial, quick=False)
    with pytest.raises(TypeError):
        mod.judge([("trials", 1)], quick=False)


@pytest.mark.parametrize("chapter", list(CASES))
def test_judge_docstring_lists_every_result(chapter):
    mod, make = CASES[chapter]
    results, _ = make()
    for key in results:
        assert f"``{key}``" in mod.judge.__doc__, f"{chapter}: judge's docstring does not describe {key!r}"


def _code(chapter):
    """The code cells of a chapter's source (the prose left out)."""
    text = (CHAPTERS / f"{chapter}.md").read_text()
    return "\n".join(re.findall(r"```\{code-cell\}[^\n]*\n(.*?)```", text, flags=re.S))


@pytest.mark.parametrize("chapter", list(CASES))
def test_each_chapter_judges_once_and_records_what_judge_returned(chapter):
    code = _code(chapter)
    calls = re.findall(r"^(\w+) = (V\w+)\.judge\(", code, flags=re.M)
    assert len(re.findall(r"\.judge\(", code)) == 1 and len(calls) == 1, f"{chapter} must call judge once"
    name, alias = calls[0]
    mod = CASES[chapter][0]
    assert re.search(rf"^from hcs_lib\.experiments\.verdicts import .*\b{mod.__name__.rsplit('.', 1)[1]} as {alias}\b",
                     code, flags=re.M), f"{alias} is not verdicts.{mod.__name__}"
    assert re.search(rf'scoreboard\.record\("{chapter}", {name}\b', code), \
        f"{chapter} must record the dict {name} that judge returned"
    # no claim function of the scoreboard is called past judge (Appendix B's record_claim judges by judge)
    assert not re.search(r"\bV\w+\.(?!record_claim)\w+_claim\(", code), f"{chapter} calls a claim past judge"
    # and the name judge bound is not rebound before it is recorded
    assert len(re.findall(rf"^{name} = ", code, flags=re.M)) == 1


def test_chapter9_records_appendix_b_by_the_same_judge(tmp_path, monkeypatch):
    monkeypatch.setattr(_config, "CACHE_DIR", tmp_path)
    results, _ = _appB()
    v = appB.record_claim({k: results[k] for k in ("drops", "row_deviation")}, results["n_iter"])
    assert (v.text, v.outcome) == (appB.judge(results)["appB.baum_welch"].text,
                                   appB.judge(results)["appB.baum_welch"].outcome)
    assert SB.entries()[[c.key for c in SB.CLAIMS].index("appB.baum_welch")].status == v.outcome
