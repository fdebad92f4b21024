"""hcs_lib._jit: a kernel that several processes need at once compiles once, the others load it."""
import json
import os
import subprocess
import sys
import time
import warnings

import numba as nb
import numpy as np
import pytest

from hcs_lib._jit import njit
from hcs_lib.validation._kernels import dtw_cost

# each process: import, say it is ready, wait for the start signal, call the kernel, report numba's counts
_RACER = """
import json, os, sys, time
import numpy as np
from hcs_lib.validation._kernels import dtw_cost
open(sys.argv[1] + '.ready', 'w').close()
while not os.path.exists(sys.argv[2]):
    time.sleep(0.001)
d = dtw_cost(np.zeros((3, 2)), np.ones((4, 2)))
s = dtw_cost.stats
print(json.dumps({"d": d, "hits": sum(s.cache_hits.values()), "misses": sum(s.cache_misses.values())}))
"""


def test_processes_missing_the_cache_at_once_compile_a_kernel_once(tmp_path):
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    go = tmp_path / "go"
    procs = [subprocess.Popen([sys.executable, "-c", _RACER, str(tmp_path / f"p{i}"), str(go)], env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for i in range(2)]
    deadline = time.monotonic() + 300
    while not all((tmp_path / f"p{i}.ready").exists() for i in range(2)):
        assert time.monotonic() < deadline and all(p.poll() is None for p in procs), \
            [p.communicate()[1][-2000:] for p in procs if p.poll() is not None]
        time.sleep(0.01)
    go.touch()                          # both start compiling within a millisecond or so of each other
    out = []
    for p in procs:
        stdout, stderr = p.communicate(timeout=300)
        assert p.returncode == 0, stderr[-2000:]
        out.append(json.loads(stdout.strip().splitlines()[-1]))
    assert [o["d"] for o in out] == [out[0]["d"]] * 2 == [dtw_cost(np.zeros((3, 2)), np.ones((4, 2)))] * 2
    # one of them compiled (a miss), the other waited for it and loaded what it saved (a hit)
    assert sorted((o["misses"], o["hits"]) for o in out) == [(0, 1), (1, 0)], out


def test_njit_is_numbas_njit_with_its_disk_cache():
    def double(x):
        return 2 * x

    k = njit(nogil=True)(double)
    assert isinstance(k, nb.core.registry.CPUDispatcher)
    assert k.targetoptions["nogil"] and k._cache.__class__.__name__ == "FunctionCache"
    assert k(3) == 6 and k(1.5) == 3.0       # a second signature compiles under the same lock
    with pytest.raises(TypeError, match="always caches"):
        njit(cache=False)


def test_a_file_system_without_locks_compiles_unlocked(monkeypatch):
    import hcs_lib._jit as J

    def no_locks(fd, op):
        raise OSError(37, "No locks available")

    monkeypatch.setattr(J.fcntl, "flock", no_locks)

    def triple(x):
        return 3 * x

    assert njit()(triple)(2) == 6


def test_a_signature_compiled_in_this_process_takes_no_lock(monkeypatch):
    """numba types a call to a kernel through its ``compile`` each time another kernel that calls it
    compiles; once the signature is in memory that must not touch the lock files."""
    import hcs_lib._jit as J

    def quadruple(x):
        return 4 * x

    k = njit()(quadruple)
    assert k(2) == 8
    opened = []
    real_open = os.open
    monkeypatch.setattr(J.os, "open", lambda *a, **kw: opened.append(a[0]) or real_open(*a, **kw))
    entry = k.compile((nb.int64,))
    assert opened == [] and entry is k.overloads[(nb.int64,)].entry_point
    k.compile((nb.float64,))                  # a new signature takes its lock (numba may then save it)
    assert [str(p).endswith(".lock") for p in opened][:1] == [True]
    assert sum(str(p).endswith(".lock") for p in opened) == 1


_SLOW = """
from hcs_lib._jit import njit


@njit()
def {name}(a, b):
    return a @ b                 # numba warns: '@' is faster on contiguous arrays
"""


def _fresh_kernel(tmp_path, monkeypatch, name):
    """A kernel of hcs_lib's njit in a module of its own under tmp_path, so that its disk cache is empty."""
    import importlib

    (tmp_path / f"{name}_mod.py").write_text(_SLOW.format(name=name))
    monkeypatch.syspath_prepend(str(tmp_path))
    return getattr(importlib.import_module(f"{name}_mod"), name)


def test_a_kernel_compiled_with_a_performance_warning_fails_under_hcs_strict_jit(tmp_path, monkeypatch):
    from hcs_lib._jit import JitPerformanceError

    a = np.ones((4, 6))[:, ::2]                     # not contiguous
    monkeypatch.setenv("HCS_STRICT_JIT", "1")
    strict = _fresh_kernel(tmp_path, monkeypatch, "strict_product")
    with pytest.raises(JitPerformanceError, match=r"strict_product_mod\.strict_product compiled for .*contiguous"):
        strict(a, a.T)
    monkeypatch.delenv("HCS_STRICT_JIT")
    plain = _fresh_kernel(tmp_path, monkeypatch, "plain_product")
    b = np.ones((4, 6), np.float32)[:, ::2]     # other types: numba warns once per implementation it compiles
    with pytest.warns(nb.core.errors.NumbaPerformanceWarning, match="contiguous"):
        np.testing.assert_array_equal(plain(b, b.T), b @ b.T)


def test_hcs_strict_jit_takes_yes_or_no(monkeypatch):
    import hcs_lib._jit as J

    for raw, on in (("1", True), (" Yes", True), ("off", False), ("", False)):
        monkeypatch.setenv("HCS_STRICT_JIT", raw)
        assert J._strict() is on
    monkeypatch.setenv("HCS_STRICT_JIT", "maybe")
    with pytest.raises(ValueError, match="HCS_STRICT_JIT must be 1 or 0"):
        J._strict()


class _FakeDispatcher:
    """What _check_warnings wraps: a ``compile(sig)`` that warns, waits, then returns or fails."""

    def __init__(self, wait=0.0, fail=False):
        self.wait, self.fail = wait, fail

    def compile(self, sig):
        warnings.warn(f"numba says something about {sig}", UserWarning, stacklevel=1)
        time.sleep(self.wait)
        if self.fail:
            raise RuntimeError("typing failed")
        return sig


def test_a_strict_compile_that_fails_still_shows_numbas_other_warnings(monkeypatch):
    import hcs_lib._jit as J

    monkeypatch.setenv("HCS_STRICT_JIT", "1")
    d = _FakeDispatcher(fail=True)
    J._check_warnings(d, "fake")
    with pytest.warns(UserWarning, match="something about sig1"), pytest.raises(RuntimeError, match="typing failed"):
        d.compile("sig1")


def test_strict_compiles_in_two_threads_leave_the_warning_filters_as_they_were(monkeypatch):
    """Each strict compile swaps the process's warning filters; two threads that swapped them at once would
    restore them out of order and leave one's recording hook in place for good."""
    import threading

    import hcs_lib._jit as J

    monkeypatch.setenv("HCS_STRICT_JIT", "1")
    first, second = _FakeDispatcher(wait=0.15), _FakeDispatcher(wait=0.3)
    J._check_warnings(first, "first")
    J._check_warnings(second, "second")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        filters, show = list(warnings.filters), warnings.showwarning
        a = threading.Thread(target=first.compile, args=("a",))
        b = threading.Thread(target=second.compile, args=("b",))
        a.start()
        time.sleep(0.05)                # b starts while a is inside its compile, and would end after it
        b.start()
        a.join()
        b.join()
        assert warnings.showwarning is show
        assert warnings.filters == filters
