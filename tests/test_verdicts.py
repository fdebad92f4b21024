"""Verdicts are code: every judgement of a thesis claim in Chapters 3, 4, 5, 7 and 8 comes from a
function tested here on plain synthetic numbers, once where the claim clearly holds and once
where it clearly fails (so that each test can fail), and in quick mode, where nothing is judged."""
import numpy as np
import pytest

from hcs_lib import thesis
from hcs_lib.experiments import verdicts
from hcs_lib.experiments.ch04 import LOST
from hcs_lib.experiments.verdicts import (
    NOT_JUDGED,
    Verdict,
    ch03,
    ch04,
    ch05,
    ch07,
    ch08,
    compare,
    listing,
    relation,
    spell,
    tally,
    verdict,
)


def flips(make):
    """``make(good: bool, quick)`` builds the verdict; check holds/fails/quick and return both texts."""
    yes, no, q = make(True, False), make(False, False), make(True, True)
    assert isinstance(yes, Verdict) and yes.holds is True, yes
    assert no.holds is False, no
    assert yes.text != no.text
    assert NOT_JUDGED not in yes.text and NOT_JUDGED not in no.text
    assert q.text == NOT_JUDGED and q.holds is None
    assert make(False, True).text == NOT_JUDGED
    return yes.text, no.text


# ---------------------------------------------------------------------------- shared helpers

def test_verdict_and_quick_default(monkeypatch):
    v = verdict(True, "holds: {n} of {m}", "fails", n=3, m=4, quick=False)
    assert (v.text, v.holds, v["n"]) == ("holds: 3 of 4", True, 3) and str(v) == v.text
    assert verdict(False, "a", "b: {n}", n=2, quick=False).text == "b: 2"
    assert verdict(None, "a", "b", undecided="open", quick=False).holds is None
    with pytest.raises(ValueError):
        verdict(None, "a", "b", quick=False)
    # the default follows the library's flag, read at call time
    from hcs_lib import _config
    monkeypatch.setattr(_config, "QUICK", True)
    assert verdict(True, "a", "b").text == NOT_JUDGED
    monkeypatch.setattr(_config, "QUICK", False)
    assert verdict(True, "a", "b").text == "a"


def test_small_helpers():
    assert relation(1.0, 1.1, 0.05) == "lower" and relation(1.2, 1.1, 0.05) == "higher"
    assert relation(1.12, 1.1, 0.05) == "within"
    assert listing([]) == "none" and listing(["a"]) == "a" and listing("abc") == "a, b and c"
    assert spell(4) == "four" and spell(20) == "20"


def test_compare_and_tally():
    v = compare({"x": 1.0, "y": 2.0, "z": 5.0}, {"x": 1.02, "y": 1.0, "z": None}, rel_tol=0.1, quick=False)
    assert v.holds is False and v["n"] == 2 and v.text == "within x; higher y"
    assert compare({"x": 1.0}, {"x": 1.02}, rel_tol=0.1, quick=False).holds is True
    assert compare({"x": 1.0}, {"x": 9.0}, quick=True).text == NOT_JUDGED
    yes, no = Verdict("y", True), Verdict("n", False)
    assert tally({"claim 1": yes, "claim 2": yes}, quick=False).holds is True
    t = tally({"claim 1": yes, "claim 2": no}, quick=False)
    assert t.holds is False and t.text == "1 of 2 holds (claim 1)"
    assert tally({"a": yes, "b": Verdict(NOT_JUDGED, None)}, quick=False).holds is None
    assert tally({"a": yes}, quick=True).text == NOT_JUDGED


# ---------------------------------------------------------------------------- Chapter 3

def test_mean_rms():
    res = {("A", "Ck"): {"rms": np.array([1.0, 3.0])}, ("A", "Fk"): {"rms": np.array([4.0])}}
    assert ch03.mean_rms(res, 1e3) == {"A": {"Ck": 2000.0, "Fk": 4000.0}}


def test_cost_bound_verdict():
    flips(lambda good, q: ch03.cost_bound_verdict(60.0 if good else 140.0, quick=q))



def test_thesis_rms_verdict():
    table = thesis.TABLE_3_2
    close = {p: {"Ck": table[p]["Ck"][0] * 1.1} for p in "ABCDE"}
    far = {p: {"Ck": table[p]["Ck"][0] * (3.0 if p in "CDE" else 1.0)} for p in "ABCDE"}
    yes, no = flips(lambda good, q: ch03.thesis_rms_verdict(close if good else far, table, "Ck", quick=q))
    assert no == "within 25 % of the thesis's on (A) and (B); higher than the thesis's on (C), (D) and (E)"
    fq = ch03.thesis_rms_verdict({p: {"Fq": 1.0} for p in "BDE"}, table, "Fq", quick=False)
    assert fq.holds is False and fq["n"] == 3 and "lower" in fq.text


def test_fk_minima_verdict():
    ck = [40.0, 42.0, 44.0]
    yes, no = flips(lambda good, q: ch03.fk_minima_verdict([40.0, 45.0, 300.0] if good else [41.0, 43.0, 60.0],
                                                           ck, quick=q))
    assert "in 1 of its 3 trials" in yes


def test_covariance_verdict():
    flips(lambda good, q: ch03.covariance_verdict([0.1, 0.5, 1.2] if good else [1.2, 0.5, 0.1], quick=q))
    assert ch03.covariance_verdict([np.nan], quick=False).holds is None


def _noisy(ck_better: bool, shrinking: bool, levels=(0.01, 0.02, 0.05)):
    out = {}
    for p in "ABCDE":
        for i, s in enumerate(levels):
            margin = (1.0 - 0.4 * i) if shrinking else (0.2 + 0.4 * i)      # other / Ck - 1
            out[(p, "Ck", s)] = 1.0
            for o in ("Fk", "Cq"):
                out[(p, o, s)] = 1.0 + margin if ck_better else 1.0 / (1.0 + margin)
    return out


def test_noisy_beats_verdict():
    flips(lambda good, q: ch03.noisy_beats_verdict(_noisy(good, True), "Fk", quick=q))
    # Cq: judged outside (B) only
    m = _noisy(True, True)
    m[("B", "Cq", 0.01)] = 0.5
    v = ch03.noisy_beats_verdict(m, "Cq", exempt=("B",), quick=False)
    assert v.holds is True and v["n"] == 12 and "outside (B)" in v.text


def test_noisy_margins_verdict():
    yes, no = flips(lambda good, q: ch03.noisy_margins_verdict(_noisy(True, good), quick=q))
    assert "shrink" in yes and "from 100 % to 20 % for Fk" in yes and "do not shrink for Fk and Cq" in no
    assert ch03.noisy_margins_verdict(_noisy(True, True, (0.05,)), noise_levels=(0.05,), quick=False).holds is None



# ---------------------------------------------------------------------------- Chapter 4

def test_profile_roughness():
    flat = {"max_dxi": np.full((3, 4), 2.0)}
    assert ch04.profile_roughness(flat) == 0.0
    ramp = {"max_dxi": np.add.outer(np.arange(3.0), np.arange(4.0))}
    assert ch04.profile_roughness(ramp) == pytest.approx(1.0)
    capped = {"max_dxi": np.array([[0.0, 1e6]])}
    assert ch04.profile_roughness(capped) == pytest.approx(LOST)


def test_hidden_unit_verdict():
    yes, no = flips(lambda good, q: ch04.hidden_unit_verdict(30.0, 60.0 if good else 20.0, 0.10, 0.10, quick=q))
    assert "does not add" in no
    gain = ch04.hidden_unit_verdict(30.0, 60.0, 0.10, 0.05, quick=False)
    assert gain.holds is False and "lowers the test error" in gain.text


def test_input_space_verdicts():
    flat, steep = {"Larry": 1.0, "Moe": 3.0}, {"Larry": 1.0, "Moe": 12.0}
    yes, no = flips(lambda good, q: ch04.fig45_flat_verdict(flat if good else steep, quick=q))
    assert "Moe" in no and "12.0 m" in no
    flips(lambda good, q: ch04.rms_flat_verdict({"Larry": 0.02, "Moe": 0.05 if good else 0.4}, quick=q))


def test_smoothness_verdict():
    lin = {"Larry": 0.5, "Moe": 0.6, "Groucho": 0.4, "Harpo": 0.7}
    yes, no = flips(lambda good, q: ch04.smoothness_verdict(lin, {s: v * (3 if good else 0.5) for s, v in lin.items()},
                                                            quick=q))
    assert "all four runs" in yes and "none of the four" in no


def test_harpo20_verdict():
    yes, no = flips(lambda good, q: ch04.harpo20_verdict(0.8, 0.0 if good else 0.3, 0.82, quick=q))
    assert "ours is" in no
    assert ch04.harpo20_verdict(0.2, 0.0, 0.82, quick=False).holds is False


def test_eigen_verdict():
    flips(lambda good, q: ch04.eigen_verdict([1.0, 0.4, 0.03 if good else 0.3], thesis.CH4_EIG_RATIOS, quick=q))


def test_cq_noise_verdict():
    ck = {"Larry": 10.0, "Moe": 10.0, "Groucho": 10.0, "Harpo": 10.0}
    yes, no = flips(lambda good, q: ch04.cq_noise_verdict({s: 20.0 if good else 5.0 for s in ck}, ck, quick=q))
    assert "none of the four" in no
    assert "3 of four runs only" in ch04.cq_noise_verdict({**{s: 20.0 for s in ck}, "Moe": 1.0}, ck, quick=False).text



# ---------------------------------------------------------------------------- Chapter 7

def test_overlap_verdict():
    rng = np.random.default_rng(0)
    overlapping = rng.normal(size=(6, 3, 2))                                   # every driver alike
    apart = overlapping.copy()
    apart[:, :, 1] = np.arange(6)[:, None] * 10 + 0.1 * rng.normal(size=(6, 3))  # the second one separates all
    yes, no = flips(lambda good, q: ch07.overlap_verdict(overlapping if good else apart, ["a", "b"], quick=q))
    assert "b alone separates all six" in no


def test_single_signal_verdict():
    base = {"v_xi": 60.0, "v_eta": 50.0, "omega": 55.0, "delta": 40.0, "phi": 70.0}
    yes, no = flips(lambda good, q: ch07.single_signal_verdict({**base, "d_xi": 30.0 if good else 80.0}, quick=q))
    assert "worse than all 5" in yes and "better than 5 of the 5" in no



def test_spectral_scale_verdict():
    yes, no = flips(lambda good, q: ch07.spectral_scale_verdict([0.5, 0.6] if good else [0.999, 0.9999],
                                                                thesis.CH7_SIGMA_S_RANGE, quick=q))
    assert "above" in no


def test_practice_verdicts():
    yes, no = flips(lambda good, q: ch07.practice_speed_verdict(62.0, 68.0 if good else 60.0, 65.9, 71.9, quick=q))
    assert "slower than the thesis's" in yes


def test_speaker_verdicts():
    flips(lambda good, q: ch07.hmm_vs_bayes_verdict(98.0 if good else 90.0, 95.0, quick=q))



def test_ranking_verdicts():
    good = {"σ": 36.0, "one-sided σ~": 32.0, "Bayes ζ": 20.0, "spectral σ_s": 25.0, "DTW 1-NN": 15.0}
    yes, no = flips(lambda ok, q: ch07.ranking_verdict(good if ok else {**good, "DTW 1-NN": 36.5}, quick=q))
    assert "DTW has the highest" in no
    mixed = ch07.ranking_verdict({**good, "Bayes ζ": 33.0}, quick=False)
    assert mixed.holds is False and "not come in the thesis's order" in mixed.text
    th = {"one-sided σ~": 32, "Bayes ζ": 27, "spectral σ_s": 21}
    yes, no = flips(lambda ok, q: ch07.rivals_vs_thesis_verdict(
        {k: v + 0.5 for k, v in th.items()} if ok else {"one-sided σ~": 32.0, "Bayes ζ": 20.0, "spectral σ_s": 30.0},
        th, quick=q))
    assert no == ("about the same for the one-sided σ̃ (32.0 against 32); lower for the Bayes classifier (20.0 against "
                  "27); higher for the whole-run spectra (30.0 against 21)")


def test_one_sided_example_verdicts():
    th = thesis.CH7_ONE_SIDED_EXAMPLE
    yes, no = flips(lambda good, q: ch07.worked_example_verdict(np.array(th) + (0.0004 if good else 0.02), th, quick=q))
    assert "6 of the thesis's 6" in no
    with pytest.raises(ValueError):
        ch07.worked_example_verdict([1.0], th, quick=False)
    yes, no = flips(lambda good, q: ch07.one_sided_properties_verdict(1.185 if good else 0.7, 0.644, quick=q))
    assert "exceeds one" in yes and "stays below one" in no
    assert ch07.one_sided_properties_verdict(0.9, 0.9, quick=False).holds is False


def test_every_verdict_function_is_tested():
    """A new verdict function must get a test above."""
    src = open(__file__).read()
    for mod in (ch03, ch04, ch05, ch07, ch08):
        for name in mod.__all__:
            if name.endswith("_verdict"):
                assert f"{mod.__name__.rsplit('.', 1)[1]}.{name}(" in src, f"{mod.__name__}.{name} has no test"
    assert verdicts.NOT_JUDGED == "not judged in quick mode"


# ---------------------------------------------------------------------------- Chapter 8


def test_diagonal_rows():
    T = np.array(thesis.TABLE_8_2)
    assert ch08.diagonal_rows(T).all()
    assert ch08.diagonal_rows(np.array(thesis.TABLE_8_3)).tolist() == [False, True, True, False]
    with pytest.raises(ValueError):
        ch08.diagonal_rows(np.ones((2, 3)))
    with pytest.raises(ValueError):
        ch08.diagonal_rows(np.array([[1.0, np.nan], [0.0, 1.0]]))


