"""Jobs for the executor's tests: importable by the Dask workers the tests start (on their PYTHONPATH)."""
import os
import time

import numpy as np

from hcs_lib._cache import cached


def square(i: int, seconds: float = 0.0):
    """A cached job: i**2 and the process that computed it (after ``seconds`` of sleep)."""
    def compute():
        time.sleep(seconds)
        return {"value": np.array(i * i), "pid": np.array(os.getpid())}
    return cached("test_executor_square", {"i": int(i), "seconds": float(seconds)}, compute)


def failing(i: int):
    """A cached job whose computation raises."""
    def compute():
        raise ValueError(f"job {i} failed on purpose")
    return cached("test_executor_failing", {"i": int(i)}, compute)


def tagged(i: int):
    """A job whose key depends on the process's HCS_TEST_TAG: workers with another tag disagree."""
    tag = os.environ.get("HCS_TEST_TAG", "")
    return cached("test_executor_tagged", {"i": int(i), "tag": tag}, lambda: {"value": np.array(i)})


def uncached(i: int):
    """Not a cached job: run_jobs computes it in the calling process."""
    return {"value": np.array(i), "pid": np.array(os.getpid())}


def outer(n: int):
    """A cached job whose computation runs its own set of jobs (an executor inside a cached computation)."""
    from hcs_lib._executor import run_jobs

    def compute():
        got = run_jobs(square, [(i,) for i in range(n)])
        return {"values": np.array([int(r["value"]) for r in got]), "pids": np.array([int(r["pid"]) for r in got])}
    return cached("test_executor_outer", {"n": int(n)}, compute)


def after_square(i: int, tag: str):
    """A cached job with a prerequisite: square(i) is looked up (cached) before its own key is known."""
    base = int(square(i)["value"])
    return cached("test_executor_after", {"i": int(i), "tag": tag, "base": base},
                  lambda: {"value": np.array(base + len(tag)), "pid": np.array(os.getpid())})


def listed(values: list):
    """A cached job whose argument is a list (jobs need not be hashable)."""
    return cached("test_executor_listed", {"values": list(values)}, lambda: {"value": np.array(sum(values))})
