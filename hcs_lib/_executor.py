"""One executor for every set of independent cached trials: local processes, or a Dask cluster.

:func:`run_jobs` ``(fn, jobs)`` returns ``[fn(*job) for job in jobs]``, with the missing
results computed in parallel.  ``fn`` is a module-level function of :mod:`hcs_lib` whose
work is one top-level :func:`~hcs_lib._cache.cached` call (a Chapter 3 trial, a Chapter 4
model fit, ...).  The run goes in three steps:

1. *Probe*, in this process: each job is called with the cache's miss handler set to stop
   at the first miss.  Jobs whose result is on disk are done; nothing is started for them,
   so a warm rebuild never starts a pool.
2. *Compute* the missing jobs, longest first when ``cost`` says which are long:

   * by default in ``n_jobs`` local worker processes (``HCS_JOBS=N`` makes it N for every call,
     for a machine with more cores), each with one BLAS thread (worker processes share the
     cores: a BLAS pool of its own in each oversubscribes them and slows every trial 2-4x,
     measured on 2 cores).  The workers write to the shared cache.
   * with ``HCS_DASK_SCHEDULER=tcp://host:8786`` on that Dask cluster (``dask.distributed``).
     A worker needs only the installed package; it computes the job and sends the arrays
     back, and they are stored in *this* machine's cache.  Each worker checks that its key
     is the one this machine asked for, so a worker with other library code or another
     quick-mode setting raises instead of returning other results.  Dask re-runs the tasks
     of a worker that dies; a job that raises on a worker raises the same error here.

3. *Collect*: each job is called again here and reads its result from the cache.

Results therefore do not depend on where or in what order they were computed.  A progress
bar (tqdm, on standard error) counts the computed jobs; ``HCS_PROGRESS=0`` turns it off, as
the book build and the tests do.  ``HCS_SERIAL=1`` computes everything in this process.
Inside a worker, :func:`run_jobs` runs its jobs serially (no pools within pools).
"""
from __future__ import annotations

import os
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

from . import _cache, _config

__all__ = ["run_jobs", "scheduler_address", "local_jobs", "progress_enabled", "WorkerMismatch"]

_IN_WORKER = False


class WorkerMismatch(RuntimeError):
    """A worker computed a result under another cache key than the one asked for."""


class _Miss(Exception):
    def __init__(self, name):
        super().__init__(name)
        self.name = name


def _probe_handler(path, compute):
    raise _Miss(path.name)


def scheduler_address() -> str | None:
    """The Dask scheduler named by ``HCS_DASK_SCHEDULER``, or None for local processes."""
    addr = os.environ.get("HCS_DASK_SCHEDULER", "").strip()
    return addr or None


def local_jobs(n_jobs: int) -> int:
    """The local worker processes of a call that asks for ``n_jobs``: ``HCS_JOBS`` when it is set (a
    positive integer; the number of cores to use), else ``n_jobs``.  The count changes no result."""
    raw = os.environ.get("HCS_JOBS", "").strip()
    if not raw:
        return n_jobs
    if not raw.isdigit() or int(raw) < 1:
        raise ValueError(f"HCS_JOBS must be a positive integer, the local worker processes to use "
                         f"(e.g. HCS_JOBS=8 on 8 cores), got {raw!r}")
    return int(raw)


local_jobs(1)      # a bad HCS_JOBS is refused at import, before any work reaches the workers


def progress_enabled() -> bool:
    """False when ``HCS_PROGRESS`` is 0/false/no/off (the book build and the tests)."""
    return _config.env_flag("HCS_PROGRESS", True)


def _worker_init():
    global _IN_WORKER
    _IN_WORKER = True
    _cache.one_blas_thread()       # for the rest of the worker's life (each cached computation sets it too)


def _local_call(fn, job):
    fn(*job)     # writes to the shared cache; nothing comes back through the pipe


def _remote_call(fn, job, expected):
    """On a Dask worker: compute ``fn(*job)``; return the arrays of every top-level cached call it made,
    by file name (a job's prerequisites, e.g. a model its result is computed from, come back too)."""
    global _IN_WORKER
    _IN_WORKER = True                 # (each cached computation limits BLAS to one thread itself)
    box = {}

    def keep(path, compute):
        box[path.name] = compute()
        return box[path.name]

    with _cache.top_level_paths() as seen, _cache.on_miss(keep):
        fn(*job)
    if expected not in seen.names:
        raise WorkerMismatch(f"the worker's keys for {fn.__name__}{job} are {seen.names}, this machine asked for "
                             f"{expected!r}: install the same hcs_lib on the workers and give them the same HCS_QUICK")
    for name in seen.names:
        if name not in box:                                # it was in the worker's own cache
            got = _cache.read_entry(_cache.cache_dir() / name)
            if got is None:
                raise RuntimeError(f"the worker's cached {name} could not be read back")
            box[name] = got
    return box


def _probe(fn, job):
    """The cache file name of ``fn(*job)`` if it is missing, else None (the job is done)."""
    with _cache.on_miss(_probe_handler):
        try:
            fn(*job)
        except _Miss as miss:
            return miss.name
    return None


def _bar(total, desc):
    if not progress_enabled() or total == 0:
        return None
    from tqdm import tqdm
    return tqdm(total=total, desc=desc, unit="job", smoothing=0.1)


def run_jobs(fn, jobs, n_jobs: int = 2, desc: str | None = None, cost=None) -> list:
    """``[fn(*job) for job in jobs]``, the missing ones computed in parallel (see the module's text).

    ``n_jobs``: local worker processes (:func:`local_jobs`: ``HCS_JOBS`` overrides it; ignored on a
    Dask cluster, whose workers decide);
    ``cost``: optional function of a job giving its expected cost; the costliest start first,
    so that no long job is left for the end.  The order of the results is that of ``jobs``.
    """
    if not callable(fn):
        raise TypeError(f"fn must be a function, got {type(fn).__name__}")
    jobs = [tuple(j) for j in jobs]
    if isinstance(n_jobs, bool) or not isinstance(n_jobs, int) or n_jobs < 1:
        raise ValueError(f"n_jobs must be a positive integer, got {n_jobs!r}")
    n_jobs = local_jobs(n_jobs)
    serial = _IN_WORKER or _config.env_flag("HCS_SERIAL")
    address = None if serial else scheduler_address()
    if serial or (address is None and n_jobs == 1):
        return [fn(*j) for j in jobs]
    missing, seen = {}, set()
    for i, j in enumerate(jobs):
        name = _probe(fn, j)
        key = repr(j)                             # jobs may hold lists: compare them by their text
        if name is not None and key not in seen:    # the first missing piece (it may be a prerequisite)
            missing[i] = name
            seen.add(key)
    order = sorted(missing, key=(lambda i: -cost(jobs[i])) if cost else None)
    desc = desc or fn.__name__
    if address is not None:
        _on_dask(fn, jobs, order, missing, address, desc)
    elif len(order) == 1:
        fn(*jobs[order[0]])
    elif order:
        _on_processes(fn, jobs, order, min(n_jobs, len(order)), desc)
    return [_collect(fn, j) for j in jobs]


def _collect(fn, job):
    def lost(path, compute):
        raise RuntimeError(f"{fn.__name__}{job} was computed, but its result {path.name} is not in the cache "
                           f"({_cache.cache_dir()}): do the workers and this process share HCS_CACHE_DIR?")
    with _cache.on_miss(lost):
        return fn(*job)


def _on_processes(fn, jobs, order, n_workers, desc):
    bar = _bar(len(order), desc)
    try:
        with ProcessPoolExecutor(max_workers=n_workers, initializer=_worker_init) as ex:
            pending = {ex.submit(_local_call, fn, jobs[i]) for i in order}
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for f in done:
                    f.result()         # a job that raised raises here, with its own error
                    if bar is not None:
                        bar.update(1)
    finally:
        if bar is not None:
            bar.close()


def _on_dask(fn, jobs, order, missing, address, desc):
    from distributed import Client, as_completed

    bar = _bar(len(order), desc)
    try:
        with Client(address, set_as_default=False) as client:
            futures = {client.submit(_remote_call, fn, jobs[i], missing[i], pure=False,
                                     key=f"{fn.__name__}-{missing[i]}-{i}"): i for i in order}
            # this client is not the process's default (a build holds none): as_completed must be
            # given its loop, or it looks for a default client and fails with "No clients found"
            for fut in as_completed(futures, loop=client.loop):
                i = futures.pop(fut)     # held by nobody once stored: the cluster may drop its result
                results = fut.result()             # a job that raised raises here, with its own error

                def store(path, compute, got=results, i=i):
                    if path.name not in got:
                        raise WorkerMismatch(f"{fn.__name__}{jobs[i]} needs {path.name}, which the worker did not "
                                             f"compute (it computed {sorted(got)}): install the same hcs_lib on "
                                             "the workers and give them the same HCS_QUICK")
                    return got[path.name]

                with _cache.on_miss(store):
                    fn(*jobs[i])                  # stores the worker's arrays under this machine's keys
                fut.release()
                if bar is not None:
                    bar.update(1)
    finally:
        if bar is not None:
            bar.close()
