"""Cache keys follow what the code computes (its syntax tree), not how it is written."""
from __future__ import annotations

import pytest

from hcs_lib import _cache

#: The modules whose results the chapters cache (``deps=`` of every ``cached`` call) and the
#: pages they key.
EXPERIMENTS = {"hcs_lib.experiments.ch03": "ch03", "hcs_lib.experiments.ch04": "ch04",
               "hcs_lib.experiments.ch05": "ch05", "hcs_lib.experiments.ch07": "ch07",
               "hcs_lib.experiments.ch08": "ch08", "hcs_lib.experiments.ch09": "ch09",
               "hcs_lib.experiments.reader": "appC", "hcs_lib.experiments.data": "runs"}
NETWORKS = "hcs_lib.learning.networks"


def _keys() -> dict:
    _cache._closure_hash.cache_clear()
    return {m: _cache.cache_path("thing", {"n": 1}, deps=m).name for m in EXPERIMENTS}


def _with_source(monkeypatch, tmp_path, name: str, edit) -> None:
    real = _cache._module_file
    fake = tmp_path / (name + ".py")
    fake.write_text(edit(real(name).read_text()))
    monkeypatch.setattr(_cache, "_module_file", lambda m: fake if m == name else real(m))


@pytest.mark.parametrize("edit", [
    lambda s: s.replace('"""n_w of eq 3-1 (n_in counting the bias unit)."""',
                        '"""The number of weights of eq 3-1, reworded."""', 1),
    lambda s: s.replace("\n\n\n", "\n\n\n# a comment\n\n\n", 1),
    lambda s: s.replace("def _rms0(Y) -> float:", "def _rms0(Y: 'np.ndarray') -> 'float | None':", 1),
    lambda s: s.replace("    return", "    return  ", 1),
], ids=["docstring", "comment", "type-hints", "layout"])
def test_an_edit_that_computes_the_same_keeps_every_key(monkeypatch, tmp_path, edit):
    before = _keys()
    src = _cache._module_file(NETWORKS).read_text()
    assert edit(src) != src, "the edit must change the file, or this test tests nothing"
    _with_source(monkeypatch, tmp_path, NETWORKS, edit)
    try:
        assert _keys() == before
    finally:
        _cache._closure_hash.cache_clear()


def test_a_changed_constant_rekeys_chapters_3_to_9(monkeypatch, tmp_path):
    before = _keys()
    old = 'DEFAULT_POOL = (("sigmoid", 1.0), ("gaussian", 1.0),'
    assert old in _cache._module_file(NETWORKS).read_text()
    _with_source(monkeypatch, tmp_path, NETWORKS, lambda s: s.replace(old, old.replace('("gaussian", 1.0)',
                                                                                       '("gaussian", 1.5)'), 1))
    try:
        after = _keys()
    finally:
        _cache._closure_hash.cache_clear()
    changed = {EXPERIMENTS[m] for m in EXPERIMENTS if after[m] != before[m]}
    # the runs (data.py) and Chapter 7 (similarity of the humans' runs) do not depend on the networks;
    # Chapters 3, 4, 5, 8 and 9 and the reader's models do
    assert changed == {"ch03", "ch04", "ch05", "ch08", "ch09", "appC"}


def test_code_hash_sees_statements_and_not_docstrings():
    h = _cache._source_code_hash
    assert h('"""A."""\nx = 1\n') == h('"""B, longer."""\nx = 1  # one\n')
    assert h("def f(a: int) -> int:\n    'doc'\n    return a\n") == h("def f(a):\n    return a\n")
    assert h("x = 1\n") != h("x = 2\n")
    assert h("def f(a):\n    return a\n") != h("def f(b):\n    return b\n")
    # a dataclass field is declared by its annotation: the statement stays in the tree
    assert h("class C:\n    x: int = 1\n") != h("class C:\n    x = 1\n")
    assert h("class C:\n    x: int = 1\n") == h("class C:\n    x: float = 1\n")
    # a function whose whole body is its docstring is not the same as an empty module
    assert h("def f():\n    'doc'\n") == h("def f():\n    pass\n") != h("")


def test_make_rekeyed_counts_what_a_change_would_recompute(tmp_path):
    import os
    import subprocess
    import sys
    from pathlib import Path

    import numpy as np
    root = Path(__file__).resolve().parents[1]
    env = dict(os.environ, HCS_CACHE_DIR=str(tmp_path))
    code = ("from hcs_lib import _cache; import numpy as np; "
            "_cache.cached('ch03_trial', {'n': 1}, lambda: {'a': np.zeros(2)}, deps='hcs_lib.experiments.ch03'); "
            "_cache.cached('ch04_model', {'n': 2}, lambda: {'a': np.zeros(2)}, deps='hcs_lib.experiments.ch04')")
    subprocess.run([sys.executable, "-c", code], env=env, check=True, timeout=120)
    run = lambda: subprocess.run([sys.executable, str(root / "scripts" / "rekeyed.py")], env=env,  # noqa: E731
                                 capture_output=True, text=True, timeout=120)
    r = run()
    assert r.returncode == 0, r.stderr
    line = {ln.split()[0]: ln.split() for ln in r.stdout.splitlines() if ln.startswith("ch0")}
    assert line["ch03_cascade_ndekf"][1:3] == ["1", "0"] and line["ch04_continuous_hcs"][1:3] == ["1", "0"]
    # an entry of another code version (its file name is not the working tree's key) would be recomputed
    f = next(tmp_path.glob("ch04_model-*.npz"))
    f.rename(f.with_name("ch04_model-" + "0" * 32 + ".npz"))
    line = {ln.split()[0]: ln.split() for ln in run().stdout.splitlines() if ln.startswith("ch0")}
    assert line["ch04_continuous_hcs"][1:3] == ["1", "1"] and line["ch03_cascade_ndekf"][1:3] == ["1", "0"]
    assert np.isfinite(float(line["ch04_continuous_hcs"][3].rstrip("m")))


def test_the_robustness_check_perturbs_inputs_and_keys_the_rest_apart(tmp_path, monkeypatch):
    import numpy as np

    from hcs_lib import _config
    monkeypatch.setattr(_config, "CACHE_DIR", tmp_path)
    run = lambda: {"x": np.linspace(1.0, 2.0, 50), "n": np.arange(3), "t": np.arange(50) * 0.02}   # noqa: E731
    base = _cache.cached("run", {"r": 1}, run)
    drive_key = _cache.cache_path("ch04_drive", {"m": 1}, "hcs_lib.experiments.ch04")
    trial_key = _cache.cache_path("ch03_trial", {"t": 1}, "hcs_lib.experiments.ch03")
    monkeypatch.setenv("HCS_PERTURB", "1e-12")
    assert _cache.perturbation() == 1e-12
    p1 = _cache.cached("run", {"r": 1}, run)
    p2 = _cache.cached("run", {"r": 1}, run)
    rel = p1["x"] / base["x"] - 1
    assert 0 < np.abs(rel).max() < 1e-10 and np.std(rel) > 1e-14       # every number moved, at rounding level
    np.testing.assert_array_equal(p1["x"], p2["x"])                      # deterministic by the entry's key
    np.testing.assert_array_equal(p1["n"], base["n"])                    # integers are not signals
    np.testing.assert_array_equal(p1["t"], base["t"])                    # nor is a run's clock
    # the input is read at its unperturbed key; a result computed from inputs is keyed apart
    assert len(list(tmp_path.glob("run-*.npz"))) == 1
    assert _cache.cache_path("ch04_drive", {"m": 1}, "hcs_lib.experiments.ch04") != drive_key
    assert _cache.cache_path("ch03_trial", {"t": 1}, "hcs_lib.experiments.ch03") == trial_key
    monkeypatch.setenv("HCS_PERTURB", "abc")
    with pytest.raises(ValueError, match="HCS_PERTURB"):
        _cache.perturbation()
    monkeypatch.setenv("HCS_PERTURB", "0.5")
    with pytest.raises(ValueError, match="rounding level"):
        _cache.perturbation()
