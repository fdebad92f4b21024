"""The executor (hcs_lib._executor): a set of independent Chapter 3 trials computed serially in this
process against the same trials on two local worker processes, each from an empty cache.

Reports the wall-time ratio (ideal: the number of cores, 2 here) and checks that both runs give
identical results.  Full-size trials of problem (A): Ck and Fk, four trials each.

Run: .venv/bin/python benchmarks/bench_executor.py
"""
import os
import tempfile
import time

import numpy as np

from hcs_lib import _config
from hcs_lib._executor import run_jobs
from hcs_lib.experiments import ch03

JOBS = [("A", m, t, 0.0, None) for m in ("Ck", "Fk") for t in range(4)]


def _timed(env):
    with tempfile.TemporaryDirectory() as d:
        _config.CACHE_DIR = d
        os.environ["HCS_CACHE_DIR"] = d
        os.environ.update(env)
        t0 = time.perf_counter()
        out = run_jobs(ch03.run_trial, JOBS, n_jobs=2)
        dt = time.perf_counter() - t0
        for k in env:
            os.environ.pop(k)
    return dt, out


def main():
    os.environ["HCS_PROGRESS"] = "0"
    t_ser, ser = _timed({"HCS_SERIAL": "1"})
    t_par, par = _timed({})
    same = all(np.array_equal(a[k], b[k], equal_nan=True) for a, b in zip(ser, par) for k in a if k != "seconds")
    print(f"executor, {len(JOBS)} full-size Chapter 3 trials: serial {t_ser:.1f} s, 2 processes {t_par:.1f} s, "
          f"ratio {t_ser / t_par:.2f}x; results identical: {same}")


if __name__ == "__main__":
    main()
