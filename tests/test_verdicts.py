"""Verdicts are code: every judgement of a thesis claim in Chapters 3, 4 and 7 comes from a
function tested here on plain synthetic numbers, once where the claim clearly holds and once
where it clearly fails (so that each test can fail), and in quick mode, where nothing is judged."""
import pytest

from hcs_lib.experiments.verdicts import NOT_JUDGED, Verdict, compare, judge, listing, relation, spell, tally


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

def test_judge_and_quick_default(monkeypatch):
    v = judge(True, "holds: {n} of {m}", "fails", n=3, m=4, quick=False)
    assert (v.text, v.holds, v["n"]) == ("holds: 3 of 4", True, 3) and str(v) == v.text
    assert judge(False, "a", "b: {n}", n=2, quick=False).text == "b: 2"
    assert judge(None, "a", "b", undecided="open", quick=False).holds is None
    with pytest.raises(ValueError):
        judge(None, "a", "b", quick=False)
    # the default follows the library's flag, read at call time
    from hcs_lib import _config
    monkeypatch.setattr(_config, "QUICK", True)
    assert judge(True, "a", "b").text == NOT_JUDGED
    monkeypatch.setattr(_config, "QUICK", False)
    assert judge(True, "a", "b").text == "a"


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
    assert t.holds is False and t.text == "1 of 2 hold (claim 1)"
    assert tally({"a": yes, "b": Verdict(NOT_JUDGED, None)}, quick=False).holds is None
    assert tally({"a": yes}, quick=True).text == NOT_JUDGED
