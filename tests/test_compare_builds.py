"""`make compare` (scripts/compare_builds.py) on doctored builds: the spread rule and the strict mode,
run as a user runs it, in a separate process."""
from __future__ import annotations

import copy
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hcs_lib.experiments.verdicts import estimate, judge_cases

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "scripts" / "compare_builds.py"


def _verdict(values):
    return judge_cases({"Larry": values}, 0.0, ">", what="a difference", quick=False)


PREFIX = "application/papermill.record/"       # myst_nb's glue prefix (display=False)


def _build(root: Path, glued: dict, records: dict, md: str = "") -> Path:
    """A build as make book leaves it: an executed notebook with glue outputs, the chapter's source, records."""
    (root / "_build" / "jupyter_execute" / "chapters").mkdir(parents=True)
    outputs = [{"output_type": "display_data", "metadata": {"scrapbook": {"name": name, "mime_prefix": PREFIX}},
                "data": {PREFIX + k: v for k, v in data.items()}} for name, data in glued.items()]
    nb = {"cells": [{"cell_type": "code", "outputs": [], "source": "", "metadata": {}}], "metadata": {},
          "nbformat": 4, "nbformat_minor": 5}
    (root / "_build" / "jupyter_execute" / "chapters" / "ch99_test.ipynb").write_text(json.dumps(nb))
    # myst-nb 1.4 keeps a page's glue beside its executed notebook, name -> output
    (root / "_build" / "jupyter_execute" / "chapters" / "ch99_test.glue.json").write_text(
        json.dumps({o["metadata"]["scrapbook"]["name"]: o for o in outputs}))
    (root / "chapters").mkdir()
    (root / "chapters" / "ch99_test.md").write_text(md)
    rec = root / ".hcs_cache" / "scoreboard" / "full"
    rec.mkdir(parents=True)
    (rec / "ch99_test.json").write_text(json.dumps({"claims": records}))
    return root


def _glue_of(obj) -> dict:
    from IPython.core.formatters import format_display_data
    return format_display_data(obj)[0]


def _run(a: Path, b: Path, *extra) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(SCRIPT), str(a), str(b), *extra], capture_output=True, text=True,
                          timeout=120)


BASE = [0.30, 0.32, 0.35, 0.31, 0.33, 0.36, 0.34, 0.29, 0.37, 0.30]


def _pair(tmp_path, after_values=BASE, after_number="0.4852", after_text="road #5"):
    v0, v1 = _verdict(BASE), _verdict(after_values)
    md = "σ is {glue:text}`sig:.3f` and {glue:md}`v`; {glue:text}`word`"
    rec = lambda v: {"c.1": {"outcome": v.outcome, "estimates": v.record()["estimates"], "text": v.text}}  # noqa: E731
    a = _build(tmp_path / "a", {"v": _glue_of(v0), "sig": {"text/plain": "0.4849"}, "word": {"text/plain": "road #5"},
                                "e": _glue_of(estimate(BASE))}, rec(v0), md)
    b = _build(tmp_path / "b", {"v": _glue_of(v1), "sig": {"text/plain": after_number},
                                "word": {"text/plain": after_text}, "e": _glue_of(estimate(after_values))}, rec(v1), md)
    return a, b


def test_identical_builds_pass_both_modes(tmp_path):
    a, b = _pair(tmp_path, after_number="0.4849")
    r = _run(a, b)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "violations: 0" in r.stdout


def test_a_move_within_the_spread_passes_and_is_printed(tmp_path):
    moved = list(np.array(BASE) + 0.004)        # well inside the interval's half-width (about 0.02)
    a, b = _pair(tmp_path, after_values=moved)
    r = _run(a, b)
    assert r.returncode == 0, r.stdout
    assert "(within)" in r.stdout and "spread" in r.stdout
    # a number without a spread that prints the same (0.4849 -> 0.4852 at .3f) is no move
    assert "MOVED WITH NO SPREAD" not in r.stdout
    # strict mode sees every change
    assert _run(a, b, "--strict", "--common-only").returncode == 1


def test_a_move_beyond_the_spread_fails(tmp_path):
    a, b = _pair(tmp_path, after_values=list(np.array(BASE) + 0.05))
    r = _run(a, b)
    assert r.returncode == 1 and "BEYOND ITS SPREAD" in r.stdout


def test_a_changed_outcome_fails(tmp_path):
    a, b = _pair(tmp_path, after_values=list(-np.array(BASE)))
    r = _run(a, b)
    assert r.returncode == 1 and "OUTCOME CHANGED holds -> fails" in r.stdout


def test_a_number_without_spread_must_print_the_same(tmp_path):
    a, b = _pair(tmp_path, after_number="0.4871")
    r = _run(a, b)
    assert r.returncode == 1 and "0.485 -> 0.487 as printed, MOVED WITH NO SPREAD STATED" in r.stdout


def test_a_changed_text_fails(tmp_path):
    a, b = _pair(tmp_path, after_text="road #4")
    r = _run(a, b)
    assert r.returncode == 1 and "TEXT CHANGED" in r.stdout


def test_a_record_changed_alone_is_caught(tmp_path):
    a, b = _pair(tmp_path, after_number="0.4849")
    f = b / ".hcs_cache" / "scoreboard" / "full" / "ch99_test.json"
    body = json.loads(f.read_text())
    body2 = copy.deepcopy(body)
    body2["claims"]["c.1"]["outcome"] = "undecided"
    f.write_text(json.dumps(body2))
    r = _run(a, b)
    assert r.returncode == 1 and "record c.1: OUTCOME CHANGED holds -> undecided" in r.stdout


def test_a_directory_without_a_build_is_a_clear_error(tmp_path):
    (tmp_path / "x").mkdir()
    a, _ = _pair(tmp_path)
    r = _run(a, tmp_path / "x")
    assert r.returncode != 0 and "no executed build" in (r.stdout + r.stderr)


@pytest.mark.parametrize("mode", [[], ["--strict"]])
def test_make_compare_route(tmp_path, mode):
    # the README's route: make compare A=... B=... (STRICT=1 for the strict mode)
    a, b = _pair(tmp_path, after_number="0.4849")
    args = ["make", "-s", "-C", str(ROOT), "compare", f"A={a}", f"B={b}"]
    if mode:
        args.append("STRICT=1")
    r = subprocess.run(args, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr


def test_strict_mode_reads_the_cache_folders_it_is_given(tmp_path):
    # a cache with two versions of one result (a stale key beside the current one) is refused; the folder
    # of the current entries, given as --cache-before, is what the strict mode then compares
    import numpy as np

    a, b = _pair(tmp_path, after_number="0.4849")
    for repo in (a, b):
        (repo / ".hcs_cache").mkdir(exist_ok=True)
    meta = np.array(json.dumps({"kind": "k", "params": {"i": 1}, "deps": None}))
    for name in ("k-old.npz", "k-new.npz"):
        np.savez(a / ".hcs_cache" / name, x=np.arange(3), __meta__=meta)
    np.savez(b / ".hcs_cache" / "k-new.npz", x=np.arange(3), __meta__=meta)
    r = _run(a, b, "--strict", "--common-only")
    assert r.returncode != 0 and "two cache files hold" in (r.stdout + r.stderr)
    cur = tmp_path / "current"
    cur.mkdir()
    (cur / "k-new.npz").write_bytes((a / ".hcs_cache" / "k-new.npz").read_bytes())
    r = _run(a, b, "--strict", "--common-only", "--cache-before", str(cur))
    assert r.returncode == 0, r.stdout + r.stderr
    assert "cache entries compared: 1" in r.stdout


def _labelled(values_by_label):
    from hcs_lib.experiments.verdicts import estimates
    return estimates({lab: estimate(v) for lab, v in values_by_label.items()})


def _pair_of_labelled(tmp_path, before, after):
    md = "ranges {glue:md}`r`"
    a = _build(tmp_path / "a", {"r": _glue_of(_labelled(before))}, {}, md)
    b = _build(tmp_path / "b", {"r": _glue_of(_labelled(after))}, {}, md)
    return a, b


def test_labelled_estimates_are_weighed_item_by_item(tmp_path):
    lo = list(np.array(BASE) - 0.1)
    a, b = _pair_of_labelled(tmp_path, {"lowest": lo, "highest": BASE},
                             {"lowest": list(np.array(lo) + 0.004), "highest": BASE})
    r = _run(a, b)
    assert r.returncode == 0, r.stdout
    assert "[lowest]" in r.stdout and "(within)" in r.stdout and "2 glued estimates" in r.stdout
    # one item beyond its own spread fails, though the other did not move
    a, b = _pair_of_labelled(tmp_path / "x", {"lowest": lo, "highest": BASE},
                             {"lowest": lo, "highest": list(np.array(BASE) + 0.05)})
    r = _run(a, b)
    assert r.returncode == 1 and "[highest]" in r.stdout and "BEYOND ITS SPREAD" in r.stdout


def test_labelled_estimates_must_keep_their_labels(tmp_path):
    a, b = _pair_of_labelled(tmp_path, {"Cq": BASE, "Ck": BASE}, {"Cq": BASE, "MLP": BASE})
    r = _run(a, b)
    assert r.returncode == 1 and "LABELS CHANGED" in r.stdout


def test_an_estimate_printed_differently_is_reported_though_its_number_stayed(tmp_path):
    from hcs_lib.experiments.verdicts import extremes
    table = np.array([BASE, list(np.array(BASE) + 0.1)]).T          # (replicate, case)
    md = "share {glue:md}`s`, count {glue:md}`c`"
    a = _build(tmp_path / "a", {"s": _glue_of(extremes(table, scale=100, unit="%")),
                                "c": _glue_of(estimate([2, 3, 2, 2, 3, 2], integer=True))}, {}, md)
    b = _build(tmp_path / "b", {"s": _glue_of(extremes(table)),
                                "c": _glue_of(estimate([2, 3, 2, 2, 3, 2]))}, {}, md)
    r = _run(a, b)
    assert r.returncode == 1, r.stdout
    assert "glue ch99_test:s [lowest]: PRINTED DIFFERENTLY (scale 100.0 -> 1.0; unit '%' -> '')" in r.stdout
    assert "glue ch99_test:c: PRINTED DIFFERENTLY (integer True -> False)" in r.stdout
    # the same estimates under another form (how the items are joined) are a change of the page too
    from hcs_lib.experiments.verdicts import estimates
    items = {"Cq": estimate(BASE), "Ck": estimate(BASE)}
    a = _build(tmp_path / "x", {"r": _glue_of(estimates(items))}, {}, "{glue:md}`r`")
    b = _build(tmp_path / "y", {"r": _glue_of(estimates(items, sep=" and "))}, {}, "{glue:md}`r`")
    r = _run(a, b)
    assert r.returncode == 1 and "PRINTED DIFFERENTLY (form" in r.stdout, r.stdout
    r = _run(a, a)
    assert r.returncode == 0, r.stdout


def test_the_work_a_time_covered_is_not_compared(tmp_path):
    md = "{glue:text}`drive_steps` steps"
    a = _build(tmp_path / "a", {"drive_steps": {"text/plain": "284183"}}, {}, md)
    b = _build(tmp_path / "b", {"drive_steps": {"text/plain": "284247"}}, {}, md)
    r = _run(a, b)
    assert r.returncode == 0 and "a wall-clock time, not compared" in r.stdout


def test_strict_mode_leaves_out_the_wall_clock_times_of_a_stored_estimator(tmp_path):
    # a cached model keeps its estimator as JSON (hcs_lib.base's plain-array storage), fit_seconds_ and all:
    # a different fit time is not a difference, a different learned value is
    def estimator(seconds, weight):
        return np.array(json.dumps({"class": "X", "params": {"k": 3}, "learned": {"w_": [weight, 2.0],
                                    "fit_seconds_": seconds, "history_": {"epochs": [1, 2]}}}))

    meta = np.array(json.dumps({"kind": "k", "params": {"i": 1}, "deps": None}))
    results = {}
    for seconds_after, weight_after in ((0.6760172389, 1.0), (0.73, 1.0 + 2**-52)):
        a, b = _pair(tmp_path / str(len(results)), after_number="0.4849")
        for repo, est in ((a, estimator(0.7302266789993155, 1.0)), (b, estimator(seconds_after, weight_after))):
            (repo / ".hcs_cache").mkdir(exist_ok=True)
            np.savez(repo / ".hcs_cache" / "k-1.npz", __estimator__=est, __meta__=meta)
        results[weight_after] = _run(a, b, "--strict")
    assert results[1.0].returncode == 0, results[1.0].stdout + results[1.0].stderr
    r = results[1.0 + 2**-52]
    assert r.returncode == 1 and "array '__estimator__' differs" in r.stdout, r.stdout + r.stderr


def test_a_value_no_page_prints_is_reported_not_judged(tmp_path):
    # "dead" is glued on both builds but no {glue} role of the page shows it: its move is reported and left out,
    # while the same move of a printed number ("sig") still fails
    a, b = _pair(tmp_path)
    for root, text in ((a, "0.24676538073659193"), (b, "0.24676538073659202")):
        f = root / "_build" / "jupyter_execute" / "chapters" / "ch99_test.glue.json"
        glued = json.loads(f.read_text())
        glued["dead"] = {**glued["sig"], "data": {PREFIX + "text/plain": text}}
        glued["gone" if root == a else "new"] = glued["dead"]
        f.write_text(json.dumps(glued))
    r = _run(a, b)
    assert r.returncode == 0, r.stdout
    assert "glue ch99_test:dead: changed, printed on no page (not compared)" in r.stdout
    assert "glue ch99_test:gone: only before, printed on no page" in r.stdout
    assert "3 changed values that no page prints left out; violations: 0" in r.stdout
    a2, b2 = _pair(tmp_path / "printed", after_number="0.4871")
    assert _run(a2, b2).returncode == 1
