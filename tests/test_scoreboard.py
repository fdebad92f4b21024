"""The scoreboard of Chapter 9 (hcs_lib.experiments.verdicts.scoreboard) and Appendix B's verdict."""
import json

import pytest

from hcs_lib import _config
from hcs_lib.experiments.verdicts import Verdict
from hcs_lib.experiments.verdicts import scoreboard as SB
from hcs_lib.experiments.verdicts.appB import baum_welch_verdict

CH8 = "ch08_human_to_model"


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setattr(_config, "CACHE_DIR", tmp_path)
    return tmp_path


def _ch8_verdicts(holds=True):
    keys = [c.key for c in SB.CLAIMS if c.chapter == CH8]
    return {k: Verdict(f"{k} verdict", holds if i else not holds) for i, k in enumerate(keys)}


def test_every_claim_key_is_unique_and_names_a_chapter():
    keys = [c.key for c in SB.CLAIMS]
    assert len(keys) == len(set(keys))
    assert {c.kind for c in SB.CLAIMS} == {"thesis", "modern"}
    assert all(c.chapter.startswith(("ch0", "app")) for c in SB.CLAIMS)


def test_unrecorded_claims_are_pending_never_holding(cache):
    rows = SB.entries()
    assert rows and all(e.status == "pending" for e in rows)
    assert SB.board_counts()["pending"] == sum(c.kind == "thesis" for c in SB.CLAIMS)


def test_recorded_verdicts_show_on_the_board_with_their_evidence(cache):
    SB.record(CH8, _ch8_verdicts(), {"ch8.table2": "3 of 4 on the diagonal"})
    got = {e.claim.key: e for e in SB.entries()}
    first = next(c.key for c in SB.CLAIMS if c.chapter == CH8)
    assert got[first].status == "fails"
    assert got["ch8.table2"].status == "holds"
    assert got["ch8.table2"].evidence == "3 of 4 on the diagonal"
    assert got["ch8.table2"].text == "ch8.table2 verdict"
    assert got["ch3.ck_fk"].status == "pending"
    rows = SB.board("modern")
    assert [r[1] for r in rows] == [c.statement for c in SB.CLAIMS if c.kind == "modern"]


def test_a_record_from_other_code_is_stale_and_shows_as_pending(cache):
    path = SB.record(CH8, _ch8_verdicts())
    body = json.loads(path.read_text())
    body["fingerprint"]["library"] = "another version"
    path.write_text(json.dumps(body))
    assert all(e.status == "pending" for e in SB.entries() if e.claim.chapter == CH8)


def test_quick_and_full_records_are_kept_apart(cache, monkeypatch):
    SB.record(CH8, _ch8_verdicts())
    monkeypatch.setattr(_config, "QUICK", not _config.QUICK)
    assert all(e.status == "pending" for e in SB.entries() if e.claim.chapter == CH8)


def test_record_rejects_unknown_missing_and_malformed_claims(cache):
    v = _ch8_verdicts()
    with pytest.raises(ValueError, match="no claim"):
        SB.record("ch02_experimental_design", {})
    with pytest.raises(ValueError, match="not claims of"):
        SB.record(CH8, {**v, "ch3.ck_fk": Verdict("x", True)})
    with pytest.raises(ValueError, match="missing"):
        SB.record(CH8, dict(list(v.items())[1:]))
    with pytest.raises(TypeError, match="must be a Verdict"):
        SB.record(CH8, {**v, "ch8.table2": "holds"})
    with pytest.raises(ValueError, match="kind"):
        SB.entries("other")



def test_baum_welch_verdict_on_hand_made_counts():
    ok = baum_welch_verdict({"corrected": 0, "printed": 3, "printed-weights": 12},
                            {"corrected": 0.0, "printed": 0.4, "printed-weights": 0.0}, 200, quick=False)
    assert ok.holds is True and "12 times" in ok.text
    bad = baum_welch_verdict({"corrected": 2, "printed": 3, "printed-weights": 12},
                             {"corrected": 0.0, "printed": 0.4, "printed-weights": 0.0}, 200, quick=False)
    assert bad.holds is False
    same = baum_welch_verdict({"corrected": 0, "printed": 0, "printed-weights": 0},
                              {"corrected": 0.0, "printed": 0.0, "printed-weights": 0.0}, 200, quick=False)
    assert same.holds is False
    with pytest.raises(ValueError, match="forms"):
        baum_welch_verdict({"corrected": 0}, {"corrected": 0.0}, 10, quick=False)



def test_four_outcomes_are_counted_and_shown(cache):
    keys = [c.key for c in SB.CLAIMS if c.chapter == CH8]
    outcomes = ["holds", "partly", "undecided", "fails"] * 3
    SB.record(CH8, {k: Verdict(f"{o}: {k}", outcome=o) for k, o in zip(keys, outcomes)})
    got = {e.claim.key: e.status for e in SB.entries()}
    assert [got[k] for k in keys] == outcomes[:len(keys)]
    counts = SB.board_counts("thesis")
    thesis_keys = [k for k in keys if SB._BY_KEY[k].kind == "thesis"]
    for o in ("holds", "partly", "undecided", "fails"):
        assert counts[o] == sum(outcomes[keys.index(k)] == o for k in thesis_keys)
    marks = {r[2] for r in SB.board("thesis") if r[1] in {SB._BY_KEY[k].statement for k in thesis_keys}}
    assert marks <= {"✓ holds", "◐ partly", "? undecided", "✗ fails"} and len(marks) > 1


def test_every_chapter_that_judges_has_claims_chapter_6_and_9_included():
    chapters = {c.chapter for c in SB.CLAIMS}
    assert {"ch03_cascade_ndekf", "ch04_continuous_hcs", "ch05_discontinuous_hcs", "ch06_model_validation",
            "ch07_human_to_human", "ch08_human_to_model", "ch09_conclusion", "appB_hmm_training"} == chapters
    from pathlib import Path
    root = Path(__file__).resolve().parents[1] / "chapters"
    for ch in chapters:                      # each chapter records its claims on the board itself
        src = (root / f"{ch}.md").read_text()
        assert "scoreboard.record(" in src or "record_claim(" in src, ch


def test_robust_column_reads_the_perturbed_outcomes(cache):
    keys = [c.key for c in SB.CLAIMS if c.chapter == CH8]
    SB.record(CH8, {k: Verdict(f"holds: {k}", outcome="holds") for k in keys})
    assert all(e.robust == "not measured" for e in SB.entries())
    SB.record_robustness({keys[0]: "holds", keys[1]: "undecided"})
    got = {e.claim.key: e.robust for e in SB.entries()}
    assert got[keys[0]] == "yes" and got[keys[1]] == "no (holds → undecided)" and got[keys[2]] == "not measured"
    c = SB.board_counts("thesis")
    assert c["robust"] + c["fragile"] == sum(SB._BY_KEY[k].kind == "thesis" for k in keys[:2])
    with pytest.raises(ValueError, match="not claims"):
        SB.record_robustness({"ch99.nothing": "holds"})
