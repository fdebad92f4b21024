"""The executor (hcs_lib._executor): local processes, and a real Dask cluster started here.

The cluster is a scheduler and two worker processes (``dask scheduler`` / ``dask worker``),
each worker with its own cache folder, so that a result found in this process's cache can
only have come back from a worker.
"""
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from hcs_lib import _cache, _config, _executor
from hcs_lib._executor import WorkerMismatch, run_jobs
from hcs_lib.experiments import ch03

sys.path.insert(0, str(Path(__file__).parent))
import dask_jobs  # noqa: E402

BIN = Path(sys.executable).parent
QUICK_JOBS = [("A", "Ck", 0, 0.0, None), ("A", "Cq", 1, 0.0, None), ("C", "Ck", 1, 0.0, None),
              ("B", "Fq", 0, 0.0, None)]


@pytest.fixture
def cache(tmp_path, monkeypatch):
    d = tmp_path / "client_cache"
    monkeypatch.setattr(_config, "CACHE_DIR", d)
    monkeypatch.setenv("HCS_CACHE_DIR", str(d))      # local workers inherit it
    monkeypatch.setenv("HCS_PROGRESS", "0")
    monkeypatch.delenv("HCS_SERIAL", raising=False)
    monkeypatch.delenv("HCS_DASK_SCHEDULER", raising=False)
    monkeypatch.delenv("HCS_JOBS", raising=False)
    return d


def _same(a, b):
    assert a.keys() == b.keys()
    for k in a:
        if k != "seconds":                      # wall clock
            assert np.array_equal(a[k], b[k], equal_nan=True), k


# ---- local processes ---------------------------------------------------------------------------

def test_local_processes_give_the_serial_results(cache, monkeypatch):
    par = run_jobs(ch03.run_trial, QUICK_JOBS)
    assert len(list(cache.glob("ch03_trial-*.npz"))) == len(QUICK_JOBS)
    for f in cache.glob("*.npz"):
        f.unlink()
    monkeypatch.setenv("HCS_SERIAL", "1")
    ser = run_jobs(ch03.run_trial, QUICK_JOBS)
    for a, b in zip(par, ser):
        _same(a, b)


def test_jobs_run_in_worker_processes_and_come_back_in_order(cache):
    out = run_jobs(dask_jobs.square, [(i,) for i in range(5)], cost=lambda job: job[0])
    assert [int(r["value"]) for r in out] == [0, 1, 4, 9, 16]
    assert os.getpid() not in {int(r["pid"]) for r in out}


def test_a_warm_run_starts_no_pool(cache, monkeypatch):
    run_jobs(dask_jobs.square, [(i,) for i in range(3)])

    def no_pool(*a, **k):
        raise AssertionError("a pool was started although every result is cached")
    monkeypatch.setattr(_executor, "ProcessPoolExecutor", no_pool)
    assert [int(r["value"]) for r in run_jobs(dask_jobs.square, [(i,) for i in range(3)])] == [0, 1, 4]


def test_duplicate_jobs_are_computed_once(cache):
    out = run_jobs(dask_jobs.square, [(3,), (3,), (2,)])
    assert [int(r["value"]) for r in out] == [9, 9, 4]
    assert len(list(cache.glob("test_executor_square-*.npz"))) == 2


def test_jobs_run_in_parallel_inside_a_cached_computation(cache):
    got = dask_jobs.outer(4)
    assert got["values"].tolist() == [0, 1, 4, 9]
    assert os.getpid() not in set(got["pids"].tolist())
    # and the outer job itself, run as a job, runs its inner jobs serially in its worker
    for f in cache.glob("*.npz"):
        f.unlink()
    (got,) = run_jobs(dask_jobs.outer, [(3,)], n_jobs=1)
    assert got["values"].tolist() == [0, 1, 4]


def test_jobs_sharing_a_prerequisite_are_all_computed(cache):
    # both jobs' first missing piece is square(3): each must still get its own result
    out = run_jobs(dask_jobs.after_square, [(3, "a"), (3, "bb"), (2, "a")])
    assert [int(r["value"]) for r in out] == [10, 11, 5]


def test_jobs_may_hold_lists(cache):
    out = run_jobs(dask_jobs.square, [(2, 0.0), (3, 0.0)])
    assert [int(r["value"]) for r in out] == [4, 9]
    out = run_jobs(dask_jobs.listed, [([1, 2],), ([1, 2],), ([3],)])
    assert [int(r["value"]) for r in out] == [3, 3, 3]


def test_an_uncached_job_runs_here(cache):
    out = run_jobs(dask_jobs.uncached, [(1,), (2,)])
    assert [int(r["pid"]) for r in out] == [os.getpid()] * 2


def test_a_job_that_raises_in_a_worker_raises_here(cache):
    with pytest.raises(ValueError, match=r"job [01] failed on purpose"):
        run_jobs(dask_jobs.failing, [(0,), (1,)])


def test_bad_arguments_are_refused(cache):
    with pytest.raises(TypeError, match="fn"):
        run_jobs("square", [(1,)])
    for bad in (0, -1, 1.5, True):
        with pytest.raises(ValueError, match="n_jobs"):
            run_jobs(dask_jobs.square, [(1,)], n_jobs=bad)


def test_hcs_jobs_sets_the_local_worker_processes(cache, monkeypatch):
    asked = []

    def here(fn, jobs, order, n_workers, desc):       # record the pool size, compute in this process
        asked.append(n_workers)
        for i in order:
            fn(*jobs[i])

    monkeypatch.setattr(_executor, "_on_processes", here)
    jobs = [(i,) for i in range(5)]
    monkeypatch.setenv("HCS_JOBS", "3")
    assert [int(r["value"]) for r in run_jobs(dask_jobs.square, jobs, n_jobs=2)] == [0, 1, 4, 9, 16]
    assert asked == [3]
    for f in cache.glob("*.npz"):
        f.unlink()
    monkeypatch.setenv("HCS_JOBS", "1")                   # one: everything here, no pool
    assert [int(r["value"]) for r in run_jobs(dask_jobs.square, jobs)] == [0, 1, 4, 9, 16]
    assert asked == [3]
    for f in cache.glob("*.npz"):
        f.unlink()
    monkeypatch.delenv("HCS_JOBS")
    run_jobs(dask_jobs.square, jobs, n_jobs=2)
    assert asked == [3, 2]
    for bad in ("0", "-2", "two", "1.5"):
        monkeypatch.setenv("HCS_JOBS", bad)
        with pytest.raises(ValueError, match="HCS_JOBS must be a positive integer"):
            run_jobs(dask_jobs.square, [(7,)])


def test_hcs_jobs_worker_processes_are_real(cache, monkeypatch):
    monkeypatch.setenv("HCS_JOBS", "3")
    out = run_jobs(dask_jobs.square, [(i,) for i in range(6)])
    pids = {int(r["pid"]) for r in out}
    assert os.getpid() not in pids and 1 <= len(pids) <= 3
    assert [int(r["value"]) for r in out] == [i * i for i in range(6)]


def test_progress_switch(monkeypatch):
    for off in ("0", "false", "no", "off"):
        monkeypatch.setenv("HCS_PROGRESS", off)
        assert not _executor.progress_enabled()
    monkeypatch.setenv("HCS_PROGRESS", "1")
    assert _executor.progress_enabled()


def test_plumbing_is_left_out_of_the_keys(tmp_path, monkeypatch):
    # editing the cache or the executor must not throw away results; editing a module that computes must
    closure = _cache.module_closure("hcs_lib.experiments.ch03")
    assert "hcs_lib._cache" in closure
    assert _cache.PLUMBING == {"hcs_lib._cache", "hcs_lib._executor"}
    h = _cache._closure_hash("hcs_lib.experiments.ch03")
    real = _cache._module_file

    def edited(names):
        def module_file(m):
            if m not in names:
                return real(m)
            f = tmp_path / (m + ".py")
            f.write_text(real(m).read_text() + "\n_EDITED = 1\n")
            return f
        return module_file

    for names, same in (({"hcs_lib._cache"}, True), ({"hcs_lib.learning.networks"}, False)):
        monkeypatch.setattr(_cache, "_module_file", edited(names))
        _cache._closure_hash.cache_clear()
        assert (_cache._closure_hash("hcs_lib.experiments.ch03") == h) is same
    _cache._closure_hash.cache_clear()


# ---- a real Dask cluster -----------------------------------------------------------------------

def _start_scheduler(root, env):
    """A Dask scheduler on a free local port, started in ``root`` with ``env``: ([its process], its address)."""
    sfile = root / "scheduler.json"
    proc = subprocess.Popen([str(BIN / "dask"), "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                             "--scheduler-file", str(sfile)], env=env, cwd=root,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    # the scheduler writes its file in more than one step: wait until it parses (an empty or half-written file
    # was read once on a loaded machine, and every test of the cluster errored at setup)
    deadline = time.time() + 60
    while time.time() < deadline and proc.poll() is None:
        try:
            return [proc], json.loads(sfile.read_text())["address"]
        except (OSError, ValueError, KeyError):
            time.sleep(0.2)
    proc.kill()
    raise RuntimeError(f"the Dask scheduler wrote no address to {sfile} within 60 s (exit status {proc.poll()})")


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """A scheduler and two workers (no nanny, one thread each), each worker with its own cache."""
    root = tmp_path_factory.mktemp("dask")
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).parent), HCS_QUICK="1", HCS_TEST_TAG="worker",
               HCS_PROGRESS="0")
    procs, address = _start_scheduler(root, env)
    for w in range(2):
        wenv = dict(env, HCS_CACHE_DIR=str(root / f"worker{w}_cache"))
        procs.append(subprocess.Popen([str(BIN / "dask"), "worker", address, "--nthreads", "1", "--no-nanny",
                                       "--no-dashboard", "--name", f"w{w}", "--local-directory", str(root / f"w{w}")],
                                      env=wenv, cwd=root, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
    from distributed import Client
    # not the test process's default client: run_jobs must work in a process that holds none, as a
    # build or a user's script does (a default client here hid the README's route failing)
    client = Client(address, timeout=60, set_as_default=False)
    client.wait_for_workers(2, timeout=60)
    yield {"address": address, "client": client, "root": root, "procs": procs}
    client.close()
    for p in procs:
        p.kill()
        p.wait()


def _workers(client):
    return client.scheduler_info()["workers"]


def test_dask_results_are_identical_to_the_local_run(cache, cluster, monkeypatch):
    local = run_jobs(ch03.run_trial, QUICK_JOBS, n_jobs=1)
    for f in cache.glob("*.npz"):
        f.unlink()
    monkeypatch.setenv("HCS_DASK_SCHEDULER", cluster["address"])
    t0 = time.time()
    remote = run_jobs(ch03.run_trial, QUICK_JOBS)
    for a, b in zip(local, remote):
        _same(a, b)
    # they landed in this machine's cache ...
    assert len(list(cache.glob("ch03_trial-*.npz"))) == len(QUICK_JOBS)
    # ... and were computed on the workers: the scheduler's log has each task go from processing to
    # memory, and each worker's own cache holds what it computed
    log = cluster["client"].run_on_scheduler(
        lambda dask_scheduler: [(str(t.key), t.start, t.finish, t.timestamp) for t in dask_scheduler.transition_log])
    done = {k.rsplit("-", 1)[0] for k, a, b, ts in log
            if k.startswith("run_trial-") and (a, b) == ("processing", "memory") and ts >= t0}
    names = {f.name for f in cache.glob("ch03_trial-*.npz")}
    assert done == {"run_trial-" + n for n in names}
    on_workers = [f.name for f in cluster["root"].glob("worker*_cache/ch03_trial-*.npz")]
    assert sorted(on_workers) == sorted(names)


def _readme_worker_line():
    """The README's worker command: (its environment assignments, its arguments after the address)."""
    import shlex
    readme = (Path(__file__).parents[1] / "README.md").read_text()
    lines = [ln for ln in readme.splitlines() if "dask worker tcp://SCHEDULER:8786" in ln]
    assert len(lines) == 1, lines
    words = shlex.split(lines[0].split("#")[0])
    i = next(k for k, w in enumerate(words) if w.endswith("/dask"))
    assert words[i + 1:i + 3] == ["worker", "tcp://SCHEDULER:8786"], words
    env = dict(w.split("=", 1) for w in words[:i])
    return env, words[i + 3:]


@pytest.fixture(scope="module")
def readme_cluster(tmp_path_factory):
    """A scheduler and two workers started exactly as the README's lines give them (its environment
    settings and flags), each worker with its own cache; no client in this process."""
    root = tmp_path_factory.mktemp("dask_readme")
    env = {k: v for k, v in os.environ.items() if not k.startswith(("HCS_", "DASK_"))}
    env.update(HCS_QUICK="1", HCS_PROGRESS="0")
    procs, address = _start_scheduler(root, env)
    wenv, wargs = _readme_worker_line()
    for w in range(2):
        procs.append(subprocess.Popen([str(BIN / "dask"), "worker", address, *wargs, "--no-dashboard",
                                       "--local-directory", str(root / f"w{w}")],
                                      env=dict(env, **wenv, HCS_CACHE_DIR=str(root / f"worker{w}_cache")),
                                      cwd=root, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
    yield {"address": address, "root": root}
    for p in procs:
        p.kill()
        p.wait()


def test_the_readme_workers_run_without_the_profiler_and_one_thread(readme_cluster):
    """The settings of the README's worker line take effect: Dask's 10-ms stack profiler off (it made
    Chapter 3's trials take 1.2-1.6x their CPU time), one thread, one BLAS thread (the job's own limit)."""
    from distributed import Client
    with Client(readme_cluster["address"], timeout=60, set_as_default=False) as client:
        client.wait_for_workers(2, timeout=60)
        got = client.run(lambda dask_worker: (sorted(dask_worker.periodic_callbacks), dask_worker.state.nthreads))
    assert len(got) == 2
    for callbacks, nthreads in got.values():
        assert nthreads == 1
        assert not any(c.startswith("profile") for c in callbacks), callbacks


def test_dask_route_as_the_readme_gives_it(readme_cluster, tmp_path):
    """Chapter 3's run_trials in a separate process with only HCS_DASK_SCHEDULER set (and the quick flag
    and a cache folder), no Dask client of its own, on workers started by the README's command: the
    trials run on the workers and land here."""
    cluster = readme_cluster
    from distributed import default_client
    with pytest.raises(ValueError, match="No clients found"):
        default_client()                                 # the test process holds no default client either
    env = {k: v for k, v in os.environ.items() if not k.startswith(("HCS_", "DASK_"))}
    env.update(HCS_DASK_SCHEDULER=cluster["address"], HCS_QUICK="1", HCS_PROGRESS="0",
               HCS_CACHE_DIR=str(tmp_path / "cache"))
    code = ("from hcs_lib.experiments import ch03\n"
            f"out = ch03.run_trials({QUICK_JOBS[:2]!r})\n"
            "print(len(out), sorted(out[0]))")
    done = subprocess.run([sys.executable, "-c", code], env=env, cwd=tmp_path, capture_output=True, text=True,
                          timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    assert done.stdout.startswith("2 ")
    assert len(list((tmp_path / "cache").glob("ch03_trial-*.npz"))) == 2
    on_workers = {f.name for f in cluster["root"].glob("worker*_cache/ch03_trial-*.npz")}
    assert {f.name for f in (tmp_path / "cache").glob("ch03_trial-*.npz")} <= on_workers


def test_dask_jobs_sharing_a_prerequisite_all_come_back(cache, cluster, monkeypatch):
    monkeypatch.setenv("HCS_DASK_SCHEDULER", cluster["address"])
    out = run_jobs(dask_jobs.after_square, [(5, "a"), (5, "bb"), (4, "a")])
    assert [int(r["value"]) for r in out] == [26, 27, 17]
    assert os.getpid() not in {int(r["pid"]) for r in out}
    # the prerequisites came back too: this machine's cache holds them
    assert len(list(cache.glob("test_executor_square-*.npz"))) == 2


def test_dask_worker_error_surfaces(cache, cluster, monkeypatch):
    monkeypatch.setenv("HCS_DASK_SCHEDULER", cluster["address"])
    with pytest.raises(ValueError, match=r"job [78] failed on purpose"):
        run_jobs(dask_jobs.failing, [(7,)] + [(8,)])


def test_dask_worker_with_other_code_is_caught(cache, cluster, monkeypatch):
    monkeypatch.setenv("HCS_DASK_SCHEDULER", cluster["address"])
    monkeypatch.setenv("HCS_TEST_TAG", "client")
    with pytest.raises(WorkerMismatch, match="same hcs_lib"):
        run_jobs(dask_jobs.tagged, [(1,), (2,)])


def test_dask_reruns_the_tasks_of_a_killed_worker(cache, cluster, monkeypatch):
    """Kill a worker while it computes: its task is re-run on the other, and every result comes back."""
    client = cluster["client"]
    monkeypatch.setenv("HCS_DASK_SCHEDULER", cluster["address"])
    jobs = [(i, 3.0) for i in range(10, 14)]
    box = {}
    th = threading.Thread(target=lambda: box.setdefault("out", run_jobs(dask_jobs.square, jobs)), daemon=True)
    th.start()
    victim = None
    deadline = time.time() + 60
    while victim is None and time.time() < deadline:
        busy = client.processing()
        victim = next((w for w, keys in busy.items() if keys), None)
        time.sleep(0.2)
    assert victim is not None, "no task started on a worker"
    pids = client.run(os.getpid)
    pid = pids[victim]
    survivor = next(p for a, p in pids.items() if a != victim)
    time.sleep(0.5)
    os.kill(pid, signal.SIGKILL)
    th.join(timeout=120)
    assert not th.is_alive(), "the run did not finish after a worker was killed"
    assert [int(r["value"]) for r in box["out"]] == [i * i for i, _ in jobs]
    # the killed worker finished nothing: every result, its lost task's too, is the survivor's
    assert {int(r["pid"]) for r in box["out"]} == {survivor}
    assert list(_workers(client)) == [a for a in pids if a != victim]
