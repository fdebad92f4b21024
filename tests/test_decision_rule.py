"""The book's one decision rule (hcs_lib.experiments.verdicts.decide) against independent oracles:
scipy's exact binomial test, brute-force coverage of the median's interval, and scipy's chi-squared
quantiles for the Poisson interval; the four outcomes; digits that the spread justifies."""
from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.stats import binom, binomtest, poisson

from hcs_lib.experiments.verdicts import (
    NOT_JUDGED,
    OUTCOMES,
    Estimate,
    Verdict,
    combine,
    decide,
    estimate,
    judge_cases,
    judge_replicates,
    median_interval,
    rate_interval,
    round_to_spread,
    sign_test,
)


def test_six_agreeing_replicates_are_the_fewest_that_decide():
    # two-sided exact sign test at 5 %: 2/32 = 0.0625 > 0.05, 2/64 = 0.031 < 0.05
    assert decide([1, 2, 3, 4, 5], 0.0) == "undecided"
    assert decide([1, 2, 3, 4, 5, 6], 0.0) == "holds"
    assert decide([-1, -2, -3, -4, -5, -6], 0.0) == "fails"
    assert decide([1, 2, 3, 4, 5, -6], 0.0) == "undecided"
    assert median_interval([1, 2, 3, 4, 5])[:2] == (-np.inf, np.inf)
    assert median_interval([1, 2, 3, 4, 5, 6])[:2] == (1.0, 6.0)


@pytest.mark.parametrize("n", [6, 7, 10, 12, 20, 41])
def test_median_interval_is_the_widest_k_with_95_percent_coverage(n):
    x = np.arange(n, dtype=float)
    lo, hi, cov = median_interval(x)
    k = int(lo) + 1                              # x_(k) = k - 1
    assert hi == n - k
    # brute force: the coverage of (x_(k), x_(n+1-k)) is P(k <= B <= n - k), B ~ Bin(n, 1/2)
    brute = sum(binom.pmf(j, n, 0.5) for j in range(k, n - k + 1))
    assert cov == pytest.approx(brute) and cov >= 0.95
    # one step narrower would cover less than 95 %
    assert sum(binom.pmf(j, n, 0.5) for j in range(k + 1, n - k)) < 0.95


@pytest.mark.parametrize("seed", range(30))
def test_sign_test_matches_scipy_and_the_interval_without_ties(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(6, 30))
    x = rng.normal(loc=rng.normal(scale=1.5), size=n)
    t = sign_test(x, 0.0, ">")
    assert t["n_for"] == int(np.sum(x > 0)) and t["n_ties"] == 0
    assert t["p"] == pytest.approx(binomtest(int(np.sum(x > 0)), n, 0.5).pvalue)
    lo, hi, _ = median_interval(x)
    out = decide(x, 0.0, ">")
    assert (out == "holds") == (lo > 0) and (out == "fails") == (hi < 0)
    assert decide(x, 0.0, "<") == {"holds": "fails", "fails": "holds", "undecided": "undecided"}[out]


def test_ties_are_left_out_of_the_sign_test():
    # 8 discordant pairs all one way, 2 ties: decided (a paired binary outcome, e.g. finished or not)
    d = [1] * 8 + [0, 0]
    t = sign_test(d, 0.0)
    assert (t["n_for"], t["n_against"], t["n_ties"]) == (8, 0, 2)
    assert decide(d) == "holds"
    assert decide([0] * 10) == "undecided"


def test_rate_interval_against_poisson_quantiles():
    rate, lo, hi = rate_interval(4, 100.0)
    assert rate == 0.04
    # Garwood: P(N >= 4 | mu = lo) = 0.025 and P(N <= 4 | mu = hi) = 0.025
    assert poisson.sf(3, lo * 100) == pytest.approx(0.025)
    assert poisson.cdf(4, hi * 100) == pytest.approx(0.025)
    assert rate_interval(0, 10.0)[1] == 0.0
    with pytest.raises(ValueError, match="count"):
        rate_interval(-1, 1.0)
    with pytest.raises(ValueError, match="exposure"):
        rate_interval(1, 0.0)


def test_bad_replicates_are_refused():
    with pytest.raises(ValueError, match="empty"):
        decide([])
    with pytest.raises(ValueError, match="finite"):
        estimate([1.0, np.nan])
    with pytest.raises(TypeError, match="complex"):
        estimate(np.array([1 + 1j]))
    with pytest.raises(ValueError, match="side"):
        sign_test([1.0], 0.0, ">=")


def test_four_outcomes_and_combine():
    assert OUTCOMES == ("holds", "partly", "undecided", "fails")
    assert combine({"a": "holds", "b": "holds"}) == "holds"
    assert combine({"a": "holds", "b": "fails"}) == "partly"
    assert combine({"a": "holds", "b": "undecided"}) == "partly"
    assert combine({"a": "undecided", "b": "fails"}) == "fails"
    assert combine({"a": "undecided", "b": "undecided"}) == "undecided"
    with pytest.raises(ValueError):
        combine({"a": "maybe"})
    # holds stays for old callers: True only for "holds"
    assert Verdict("x", outcome="partly").holds is False and Verdict("x", outcome="undecided").holds is None
    assert Verdict("x", True).outcome == "holds" and Verdict("x", False).outcome == "fails"
    assert Verdict(NOT_JUDGED, None).outcome == "not judged"
    with pytest.raises(ValueError, match="contradicts"):
        Verdict("x", True, outcome="fails")


def test_judged_texts_carry_the_interval_and_quick_mode_judges_nothing():
    good = [3.1, 2.4, 3.9, 3.3, 2.8, 3.0, 3.5, 2.9, 3.6, 3.2]
    v = judge_replicates(good, 2.0, what="hybrid/continuous σ ratio", quick=False)
    assert v.outcome == "holds" and v.text == ("holds: hybrid/continuous σ ratio 3.2 [2.8, 3.6], "
                                               "10 of 10 replicates above 2")
    assert judge_replicates([1.0] * 10, 2.0, what="r", quick=False).outcome == "fails"
    assert judge_replicates(good, 2.0, what="r", quick=True).text == NOT_JUDGED
    cases = {"Larry": good, "Moe": [1.5, 2.5, 1.0, 3.0, 2.2, 1.9]}
    p = judge_cases(cases, 2.0, what="σ ratio", quick=False)
    assert p.outcome == "partly" and "holds for Larry" in p.text and "undecided for Moe" in p.text
    assert judge_cases({"Larry": good}, 2.0, what="r", quick=False).outcome == "holds"
    assert judge_cases(cases, 2.0, what="r", quick=True).outcome == "not judged"


@pytest.mark.parametrize("value, spread, text", [
    (0.4852, 0.013, "0.485"),      # leading digit 1: two significant digits of the spread
    (0.4852, 0.04, "0.49"),
    (0.4852, 0.3, "0.5"),
    (1234.5, 160, "1230"),
    (1234.5, 400, "1200"),
    (3.14159, 0.0, "3.14"),        # no spread (every replicate equal): three significant digits
    (-0.0004, 0.02, "0.000"),
])
def test_round_to_spread(value, spread, text):
    assert round_to_spread(value, spread)[1] == text


def test_estimate_reads_as_median_and_interval_and_carries_its_replicates():
    e = estimate([0.51, 0.48, 0.50, 0.49, 0.47, 0.52, 0.50], scale=100, unit="%")
    assert isinstance(e, Estimate) and e.n == 7 and str(e) == "50.0 [47.0, 52.0] %"
    import json

    from hcs_lib.experiments.verdicts import RECORD_MIME
    j = json.loads(e._repr_mimebundle_()[RECORD_MIME])["hcs_estimate"]
    assert j["values"] == list(e.values) and j["lo"] == 0.47 and j["n"] == 7
    assert "too few" in str(estimate([1.0, 2.0, 3.0]))
    assert str(estimate([0.2] * 8)) == "0.2"


def test_the_rule_is_symmetric_in_the_side():
    for signs in itertools.product([1, -1], repeat=6):
        x = np.array(signs, float) * np.arange(1, 7)
        a, b = decide(x, 0.0, ">"), decide(-x, 0.0, "<")
        assert a == b


def test_a_count_with_ties_says_how_many_fall_on_each_side():
    from hcs_lib.experiments.verdicts import judge_replicates

    v = judge_replicates([-1.0] * 17 + [1.0] * 10 + [0.0] * 81, 0.0, "<", what="x", quick=False)
    assert "17 of 108 replicates below 0, 10 above it and 81 equal to it" in v.text, v.text
    w = judge_replicates([-0.3, 0.2, 0.7, 0.5, 0.4, 0.6], 0.0, ">", what="d", quick=False)
    assert "−" in w.text and "-" not in w.text.split("d ", 1)[1], w.text     # the typographic minus


def test_a_conjunction_names_each_part_with_its_outcome_as_a_verb():
    from hcs_lib.experiments.verdicts import conjunction, judge_replicates

    fast = judge_replicates([2.0] * 8, 1.0, ">", what="speed-up", quick=False)
    steady = judge_replicates([0.1, -0.1] * 4, 0.0, "<", what="difference", quick=False)
    v = conjunction({"faster": fast, "steadier": steady}, quick=False)
    assert v.outcome == "partly"
    assert v.text.startswith("partly — faster holds (speed-up 2, 8 of 8 replicates above 1); "
                             "steadier is undecided (difference"), v.text
    assert ": holds:" not in v.text and "faster:" not in v.text


def test_count_interval_is_clopper_pearson_against_binomial_tails():
    from hcs_lib.experiments.verdicts import count
    events = np.array([True] * 16 + [False] * 24)
    e = count(events)
    assert e.median == 16 and e.n == 40 and e.integer
    p_lo, p_hi = e.lo / 40, e.hi / 40
    # the exact interval's ends: P(K >= 16 | p_lo) = 0.025 and P(K <= 16 | p_hi) = 0.025
    assert binom.sf(15, 40, p_lo) == pytest.approx(0.025)
    assert binom.cdf(16, 40, p_hi) == pytest.approx(0.025)
    # printed as whole numbers, the interval widened to the integers around it
    assert str(e) == f"16 [{int(np.floor(e.lo))}, {int(np.ceil(e.hi))}]"
    none = count(np.zeros(40, dtype=bool))
    assert none.lo == 0 and str(none).startswith("0 [0, ")
    with pytest.raises(TypeError, match="booleans"):
        count([0, 1, 1])
    with pytest.raises(ValueError, match="empty"):
        count(np.array([], dtype=bool))


def test_extremes_are_the_per_replicate_lowest_and_highest_case():
    from hcs_lib.experiments.verdicts import Estimates, extremes
    rng = np.random.default_rng(3)
    table = rng.normal(0.4, 0.02, size=(10, 4)) + np.array([0.0, 0.05, 0.1, 0.08])
    ex = extremes(table)
    assert isinstance(ex, Estimates)
    assert ex["lowest"].values == tuple(table.min(axis=1)) and ex["highest"].values == tuple(table.max(axis=1))
    assert str(ex) == f"{ex['lowest']} to {ex['highest']}"
    # not the extremes of the means: the median of each replicate's own extreme
    assert ex["highest"].median == pytest.approx(np.median(table.max(axis=1)))
    with pytest.raises(ValueError, match="2-D"):
        extremes(table[0])
    with pytest.raises(TypeError, match="real numbers"):
        extremes(table + 1j)
    with pytest.raises(ValueError, match="NaN"):
        extremes(np.where(table > 0.45, np.nan, table))


def test_labelled_estimates_carry_every_item_to_the_record():
    import json

    from hcs_lib.experiments.verdicts import RECORD_MIME, Estimates, estimates
    e = estimates({"Cq": estimate([0.3, 0.31, 0.29, 0.3, 0.32, 0.28]), "Ck": estimate([0.5] * 6)})
    assert str(e) == f"Cq {e['Cq']}, Ck 0.5"
    rec = json.loads(e._repr_mimebundle_()[RECORD_MIME])["hcs_estimates"]
    assert list(rec) == ["Cq", "Ck"] and rec["Ck"]["values"] == [0.5] * 6
    with pytest.raises(ValueError, match="distinct"):
        Estimates(())
    with pytest.raises(TypeError, match="Estimate"):
        Estimates((("a", 0.3),))


def test_a_count_per_replicate_prints_whole_numbers():
    e = estimate([3, 2, 2, 2, 3, 2, 3, 3, 2, 1], integer=True)
    assert str(e) == "2 [2, 3]" and e.integer
    assert str(estimate([3, 2, 2, 3, 3, 2, 3, 2], integer=True)).startswith("2.5 [")
    assert str(estimate([3, 3, 3, 3, 3, 3], integer=True)) == "3"
    assert "too few" in str(estimate([3, 2], integer=True))
    with pytest.raises(ValueError, match="whole-number"):
        estimate([2.5, 3.0], integer=True)
