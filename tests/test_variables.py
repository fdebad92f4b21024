"""The environment variables and make variables a reader sets are read strictly (issue 33): a value
that means nothing is refused with a message, never silently taken as "full size" or "serial"."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hcs_lib import _config
from hcs_lib.plant.runs import Run
from hcs_lib.validation.vq import LBGQuantizer

ROOT = Path(__file__).resolve().parent.parent


def _import(env: dict, module: str = "hcs_lib.experiments.ch03"):
    base = {k: v for k, v in os.environ.items() if not k.startswith("HCS_")}
    return subprocess.run([sys.executable, "-c", f"import {module}; from hcs_lib import _config; "
                           "print(_config.QUICK)"], env={**base, **env}, capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize("value,quick", [("1", True), ("yes", True), ("TRUE", True), ("on", True), ("0", False),
                                         ("no", False), ("false", False), ("", False)])
def test_hcs_quick_reads_the_usual_spellings(monkeypatch, value, quick):
    monkeypatch.setenv("HCS_QUICK", value)
    assert _config.env_flag("HCS_QUICK") is quick


def test_hcs_quick_refuses_anything_else_at_import():
    done = _import({"HCS_QUICK": "maybe"})
    assert done.returncode != 0 and "HCS_QUICK must be 1 or 0" in done.stderr and "'maybe'" in done.stderr
    assert _import({"HCS_QUICK": "yes"}).stdout.strip() == "True"


def test_hcs_jobs_is_checked_at_import():
    done = _import({"HCS_JOBS": "abc"})
    assert done.returncode != 0 and "HCS_JOBS must be a positive integer" in done.stderr
    assert _import({"HCS_JOBS": "3"}).returncode == 0


def test_hcs_serial_and_progress_are_flags(monkeypatch):
    from hcs_lib import _executor
    monkeypatch.setenv("HCS_PROGRESS", "no")
    assert not _executor.progress_enabled()
    monkeypatch.setenv("HCS_PROGRESS", "sometimes")
    with pytest.raises(ValueError, match="HCS_PROGRESS"):
        _executor.progress_enabled()


def test_make_quick_refuses_a_value_it_does_not_know():
    done = subprocess.run(["make", "-s", "chapter", "CH=ch01_introduction", "QUICK=maybe"], cwd=ROOT,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode != 0 and "QUICK must be" in done.stdout + done.stderr


def test_a_missing_file_is_file_not_found_with_its_path(tmp_path):
    missing = tmp_path / "nope" / "run.npz"
    with pytest.raises(FileNotFoundError, match="no such run file") as info:
        Run.load(missing)
    assert info.value.filename == str(missing)
    with pytest.raises(FileNotFoundError, match="not a file"):
        Run.load(tmp_path)
    with pytest.raises(FileNotFoundError, match="no such estimator file"):
        LBGQuantizer.load(tmp_path / "q.npz")
    q = LBGQuantizer(2).fit(np.random.default_rng(0).normal(size=(20, 2)))
    assert isinstance(LBGQuantizer.load(q.save(tmp_path / "q.npz")), LBGQuantizer)


def test_saving_a_run_into_a_missing_folder_names_the_folder(tmp_path):
    """Fuzz finding NEW-D8."""
    from hcs_lib.plant.runs import COLUMNS
    run = Run({c: np.arange(5) * 0.02 for c in COLUMNS})
    with pytest.raises(FileNotFoundError, match="create it first") as info:
        run.save(tmp_path / "no" / "such" / "r.npz")
    assert info.value.filename == str(tmp_path / "no" / "such")
    assert run.save(tmp_path / "r.npz").exists()
