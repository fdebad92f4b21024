"""A build that survives being killed, two builders sharing one cache, and a full disk (issue 31).

A set of Chapter 3's trials (quick mode) is computed in a separate process, as a reader's build
computes it: once uninterrupted (the reference), then killed with SIGKILL at seeded moments,
its worker processes with it, and resumed; and by two processes at once into one cache.  Each
ends with the reference's entries, array for array (a trial's wall-clock seconds aside).
"""
import errno
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from hcs_lib import _cache

ROOT = Path(__file__).resolve().parents[1]
JOBS = [("A", m, t, 0.0, None) for m in ("Ck", "Cq", "Fk") for t in range(3)]
SCRIPT = f"from hcs_lib.experiments import ch03\nch03.run_trials({JOBS!r}, n_jobs=2)\n"
TIMING = {"seconds"}           # what a trial measures of the clock, not of the network


def _start(cache: Path) -> subprocess.Popen:
    env = {k: v for k, v in os.environ.items() if not k.startswith("HCS_")}
    env.update(HCS_QUICK="1", HCS_PROGRESS="0", HCS_CACHE_DIR=str(cache))
    # a session of its own: the kill takes the worker processes with it, as a killed terminal does
    return subprocess.Popen([sys.executable, "-c", SCRIPT], cwd=ROOT, env=env, start_new_session=True,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def _finish(p: subprocess.Popen) -> None:
    out, _ = p.communicate(timeout=900)
    assert p.returncode == 0, out


def _entries(cache: Path) -> dict:
    out = {}
    for f in sorted(cache.glob("*.npz")):
        got = _cache.read_entry(f)
        assert got is not None, f"{f.name} is damaged"
        out[f.name] = got
    return out


def _same(a: dict, b: dict) -> None:
    assert sorted(a) == sorted(b)
    for name in a:
        keys = set(a[name]) - TIMING
        assert keys == set(b[name]) - TIMING, name
        for k in keys:
            np.testing.assert_array_equal(a[name][k], b[name][k], err_msg=f"{name}:{k}")


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    cache = tmp_path_factory.mktemp("reference")
    t0 = time.perf_counter()
    _finish(_start(cache))
    return _entries(cache), time.perf_counter() - t0


def test_a_build_killed_at_seeded_moments_resumes_to_the_same_results(reference, tmp_path):
    ref, seconds = reference
    rng = random.Random(31)
    kills = []
    for _ in range(3):
        before = {f.name for f in tmp_path.glob("*.npz")}
        p = _start(tmp_path)
        # the kill lands mid-work: after this run's first new entry, a seeded moment later
        while p.poll() is None and not ({f.name for f in tmp_path.glob("*.npz")} - before):
            time.sleep(0.05)
        time.sleep(rng.uniform(0.0, 0.1) * seconds)
        if p.poll() is not None:              # it finished first: nothing left to interrupt
            break
        os.killpg(p.pid, signal.SIGKILL)
        p.wait()
        time.sleep(0.5)                       # the killed workers' last file operations settle
        after = _entries(tmp_path)             # every entry left readable: none partial, none lost
        assert before <= set(after), "an entry that was complete before the kill is gone"
        assert not any(f.suffix == ".npz" for f in tmp_path.glob("*.tmp*"))
        kills.append(len(after))
    assert kills and min(kills) < len(ref), "no kill interrupted the work: the reference run was too quick"
    _finish(_start(tmp_path))                 # the resume
    _same(_entries(tmp_path), ref)
    print(f"kill/resume: {len(kills)} kills, entries left after each {kills} of {len(ref)}, none lost")


def test_two_builders_computing_the_same_results_into_one_cache(reference, tmp_path):
    ref, _ = reference
    a, b = _start(tmp_path), _start(tmp_path)
    _finish(a)
    _finish(b)
    _same(_entries(tmp_path), ref)
    assert not list(tmp_path.glob("*.tmp"))


def test_a_full_disk_leaves_no_partial_entry_and_names_the_folder(tmp_path, monkeypatch):
    monkeypatch.setattr(_cache._config, "CACHE_DIR", str(tmp_path))

    def savez_on_a_full_disk(fh, **arrays):
        fh.write(b"PK\x03\x04 half an entry")
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(_cache.np, "savez", savez_on_a_full_disk)
    with pytest.raises(OSError, match="no space left to cache a result in") as info:
        _cache.cached("test_full_disk", {"i": 1}, lambda: {"x": np.zeros(250_000)})
    assert info.value.errno == errno.ENOSPC
    assert str(tmp_path) in str(info.value) and "2.0 MB" in str(info.value)
    assert "HCS_CACHE_DIR" in str(info.value)
    assert list(tmp_path.iterdir()) == []          # no partial entry, no temporary file
    monkeypatch.undo()


def test_other_write_errors_pass_through_unchanged(tmp_path, monkeypatch):
    monkeypatch.setattr(_cache._config, "CACHE_DIR", str(tmp_path))

    def savez_denied(fh, **arrays):
        raise PermissionError(errno.EACCES, "Permission denied")

    monkeypatch.setattr(_cache.np, "savez", savez_denied)
    with pytest.raises(PermissionError, match="Permission denied"):
        _cache.cached("test_denied", {"i": 1}, lambda: {"x": np.zeros(3)})
    assert list(tmp_path.iterdir()) == []


def test_stale_temporaries_are_swept_and_fresh_ones_left(tmp_path):
    old, new = tmp_path / "abc123.tmp", tmp_path / "def456.tmp"
    old.write_bytes(b"killed write")
    new.write_bytes(b"a write in progress")
    past = time.time() - 2 * _cache.STALE_TEMPORARY_S
    os.utime(old, (past, past))
    keep = tmp_path / "entry.npz"
    keep.write_bytes(b"not a temporary")
    assert _cache.sweep_temporaries(tmp_path) == 1
    assert sorted(f.name for f in tmp_path.iterdir()) == ["def456.tmp", "entry.npz"]
    assert _cache.sweep_temporaries(tmp_path / "missing") == 0
