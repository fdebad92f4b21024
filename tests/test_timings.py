"""Measured build times: the log parser, the timings file and the sentences and table made from it."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

from hcs_lib import _timings as T

ROOT = Path(__file__).resolve().parents[1]

LOG = """\x1b[01mreading sources... \x1b[39;49;00m
/x/chapters/appA_human_control_data.md: Executing notebook using local CWD [mystnb]
/x/chapters/appA_human_control_data.md: Executed notebook in 24.25 seconds [mystnb]
/x/chapters/ch03_cascade_ndekf.md: Executed notebook in 3954.99 seconds [mystnb]
"""


def test_parse_log_reads_every_executed_page():
    assert T.parse_log(LOG) == {"appA_human_control_data": 24.25, "ch03_cascade_ndekf": 3954.99}


def test_parse_log_refuses_a_log_without_executions():
    with pytest.raises(ValueError, match="no executed notebook"):
        T.parse_log("building [html]: targets for 0 source files")
    with pytest.raises(TypeError):
        T.parse_log(b"bytes")


def test_record_load_and_sentences(tmp_path):
    path = tmp_path / "timings.json"
    assert T.load(path) == {}
    T.record("cold", {"ch03_cascade_ndekf": 1830.0, "ch01_introduction": 7.0}, "abcdef123", "2026-12-15", 2, 2000,
             path=path)
    builds = T.record("quick", {"ch03_cascade_ndekf": 40.0}, "1234567aa", "2026-12-16", 2, path=path)
    assert T.load(path) == builds
    note = T.run_time_note("ch03_cascade_ndekf", builds)
    assert "**30 min** from an empty cache (commit abcdef1, 2026-12-15, 2 cores)" in note
    assert "not measured yet with every result cached" in note
    assert "**40 s** in quick mode" in note
    assert "not measured yet from an empty cache" in T.run_time_note("appZ_missing", builds)
    header, rows = T.timing_rows(builds)
    assert header[0] == "page" and len(header) == 3
    assert rows[0] == ["ch01_introduction", "7 s", "—"]
    assert rows[-2] == ["all notebooks", "31 min", "40 s"]
    assert rows[-1] == ["whole build, wall clock", "33 min", "not measured"]


def test_record_refuses_bad_input(tmp_path):
    with pytest.raises(ValueError, match="kind must be one of"):
        T.record("tepid", {"a": 1.0}, "c", "d", 2, path=tmp_path / "t.json")
    with pytest.raises(ValueError, match="non-negative"):
        T.record("cold", {"a": -1.0}, "c", "d", 2, path=tmp_path / "t.json")
    (tmp_path / "bad.json").write_text("[1, 2]")
    with pytest.raises(ValueError, match="not a timings file"):
        T.load(tmp_path / "bad.json")


def test_merge_replaces_only_the_pages_measured_and_keeps_their_commits(tmp_path):
    path = tmp_path / "timings.json"
    T.record("cold", {"ch03_cascade_ndekf": 4200.0, "ch05_discontinuous_hcs": 320.0}, "aaaaaaa11", "2026-12-15", 2,
             7000, path=path)
    builds = T.record("cold", {"ch05_discontinuous_hcs": 250.0, "ch08_human_to_model": 300.0}, "bbbbbbb22",
                      "2026-12-16", 2, path=path, merge=True)
    cold = builds["cold"]
    assert cold["pages"] == {"ch03_cascade_ndekf": 4200.0, "ch05_discontinuous_hcs": 250.0,
                             "ch08_human_to_model": 300.0}
    assert cold["page_commits"] == {"ch03_cascade_ndekf": "aaaaaaa11", "ch05_discontinuous_hcs": "bbbbbbb22",
                                    "ch08_human_to_model": "bbbbbbb22"}
    assert cold["total_s"] is None                        # pages of two builds: no single wall-clock total
    assert "(commit aaaaaaa, " in T.run_time_note("ch03_cascade_ndekf", builds)
    assert "**4.2 min** from an empty cache (commit bbbbbbb, " in T.run_time_note("ch05_discontinuous_hcs", builds)
    header, rows = T.timing_rows(builds)
    assert "commits aaaaaaa, bbbbbbb" in header[1] and rows[-1][1] == "not measured"
    with pytest.raises(ValueError, match="cores"):
        T.record("cold", {"ch01_introduction": 5.0}, "c", "d", 4, path=path, merge=True)
    # without merge the kind is replaced as a whole
    assert T.record("cold", {"ch01_introduction": 5.0}, "c", "d", 2, path=path)["cold"]["pages"] == {
        "ch01_introduction": 5.0}


@pytest.mark.parametrize("s, text", [(12.4, "12 s"), (150, "2.5 min"), (1830, "30 min"), (4330, "1 h 12 min")])
def test_format_seconds(s, text):
    assert T.format_seconds(s) == text


def test_record_script_writes_the_file_and_the_readme_block(tmp_path):
    log = tmp_path / "book.log"
    log.write_text(LOG)
    readme = tmp_path / "README.md"
    readme.write_text("intro\n<!-- timings:start -->\nold\n<!-- timings:end -->\nrest\n")
    out = tmp_path / "timings.json"
    subprocess.run([sys.executable, str(ROOT / "scripts" / "record_timings.py"), str(log), "--kind", "warm",
                    "--total", "100", "--out", str(out), "--readme", str(readme)], check=True, capture_output=True)
    data = json.loads(out.read_text())["builds"]["warm"]
    assert data["pages"] == {"appA_human_control_data": 24.2, "ch03_cascade_ndekf": 3955.0}
    assert data["total_s"] == 100.0 and data["cores"] >= 1
    text = readme.read_text()
    assert "old" not in text and "| ch03_cascade_ndekf | 1 h 6 min |" in text and text.endswith("rest\n")
    # a partly cached build: only the named pages, merged
    subprocess.run([sys.executable, str(ROOT / "scripts" / "record_timings.py"), str(log), "--kind", "warm",
                    "--merge", "--pages", "appA_human_control_data", "--out", str(out), "--readme", str(readme),
                    "--commit", "fedcba987"], check=True, capture_output=True)
    data = json.loads(out.read_text())["builds"]["warm"]
    assert data["page_commits"]["appA_human_control_data"] == "fedcba987" and data["total_s"] is None
    bad = subprocess.run([sys.executable, str(ROOT / "scripts" / "record_timings.py"), str(log), "--kind", "warm",
                          "--merge", "--pages", "ch09_conclusion", "--out", str(out)], capture_output=True, text=True)
    assert bad.returncode != 0 and "ch09_conclusion" in bad.stderr


def test_every_page_states_its_run_time():
    """Each page of the table of contents glues the run-time note at its top (before its first section)."""
    for md in sorted((ROOT / "chapters").glob("*.md")):
        text = md.read_text()
        assert f'glue_run_time("{md.stem}")' in text, md.name
        first_section = text.index("\n## ")
        assert text.index("{glue:md}`run_time`") < first_section, md.name


def test_readme_has_the_timings_block():
    text = (ROOT / "README.md").read_text()
    assert text.index("<!-- timings:start -->") < text.index("<!-- timings:end -->")
