"""The decorator of every compiled kernel: numba's ``njit`` with its on-disk cache, compiled once a machine.

numba caches a compiled kernel on disk (``cache=True``), but two processes that miss the cache at the same
moment both compile it: the workers of a parallel map, forked from one chapter, each compile every kernel
the map needs, and so do two test workers that start the same work.  On a fresh clone, where the cache is
empty, ``make test`` spent about 90 of its ~190 CPU-seconds of compilation on such second copies.

:func:`njit` gives each kernel a lock file a signature, beside its cache entries.  A process that must
compile the kernel for some argument types takes that lock first (an advisory ``flock``); one that finds
it taken waits, then loads what the other saved, while other signatures of the kernel compile meanwhile.
numba's own :meth:`Dispatcher.compile` does the work under the lock, unchanged: it looks in memory, then
on disk, and compiles only on a miss.  Locks are taken in the order kernels call each other (a caller
compiles its callees inside its own compilation), which is acyclic (a kernel that calls itself holds its
lock already), and always inside numba's process-wide compiler lock, so that no two threads of one
process wait on each other's files.  The operating system releases the lock of a process that dies.
A signature the process has compiled or loaded already (numba types every call to a kernel through its
``compile``) returns at once, without a lock.
Where ``fcntl`` is missing (Windows) the kernels compile as plain ``numba.njit(cache=True)`` ones do.

With ``HCS_STRICT_JIT`` set (``make test`` sets it), a kernel whose compilation gives a
``NumbaPerformanceWarning`` (numba falling back to slow code: a matrix product on non-contiguous arrays,
say) fails with a :class:`JitPerformanceError` that names it; numba's other warnings pass as they are.
A fresh clone's ``make test`` compiles every kernel its chapters and tests run, once each, so there
every one of them is checked; a kernel found in numba's disk cache is not compiled, and not checked.
numba warns once per implementation it compiles in a process, so there a second kernel with the same slow
operation compiles without the error: the run still fails, naming the first.
"""
from __future__ import annotations

import hashlib
import os
import threading
import warnings

import numba as nb
from numba.core import sigutils
from numba.core.compiler_lock import global_compiler_lock
from numba.core.errors import NumbaPerformanceWarning

try:
    import fcntl
except ImportError:                 # pragma: no cover - not on POSIX
    fcntl = None

_held = threading.local()


class JitPerformanceError(RuntimeError):
    """A kernel compiled with a ``NumbaPerformanceWarning`` while ``HCS_STRICT_JIT`` is set."""


def _strict() -> bool:
    """``HCS_STRICT_JIT`` read as :func:`hcs_lib._config.env_flag` reads a yes/no variable (this module imports
    nothing of hcs_lib: it is in every kernel's cache key, and so would be all it imported)."""
    raw = os.environ.get("HCS_STRICT_JIT", "").strip().lower()
    if raw in ("", "0", "false", "no", "off"):
        return False
    if raw in ("1", "true", "yes", "on"):
        return True
    raise ValueError(f"HCS_STRICT_JIT must be 1 or 0 (or true/false, yes/no, on/off), got {raw!r}")


def njit(**options):
    """``numba.njit(cache=True, **options)`` whose compilation takes the kernel's lock file (module docstring)."""
    if "cache" in options:
        raise TypeError("njit always caches its kernels on disk; do not pass cache")

    def decorate(func):
        dispatcher = nb.njit(cache=True, **options)(func)
        name = f"{func.__module__}.{func.__qualname__}"
        if fcntl is not None:
            _lock_compiles(dispatcher, name)
        _check_warnings(dispatcher, name)
        return dispatcher

    return decorate


def _check_warnings(dispatcher, name):
    """With ``HCS_STRICT_JIT`` set, a compilation of ``dispatcher`` that warns of slow code fails (module docstring)."""
    compile_plain = dispatcher.compile

    def compile(sig):
        if not _strict():
            return compile_plain(sig)
        caught = []
        # catch_warnings swaps the process's warning filters: one thread at a time (numba's lock is reentrant,
        # so a kernel compiling its callee inside its own compile takes it again)
        with global_compiler_lock:
            try:
                with warnings.catch_warnings(record=True) as caught:
                    warnings.simplefilter("always")
                    result = compile_plain(sig)
            finally:                    # numba's other warnings, shown as they would have been, even if it failed
                slow = [w for w in caught if issubclass(w.category, NumbaPerformanceWarning)]
                for w in caught:
                    if w not in slow:
                        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno, source=w.source)
        if slow:
            raise JitPerformanceError(f"{name} compiled for {sig} with numba's performance warning (HCS_STRICT_JIT "
                                      f"is set): {slow[0].message}")
        return result

    compile.__doc__ = compile_plain.__doc__
    dispatcher.compile = compile


def _lock_compiles(dispatcher, name):
    compile_unlocked = dispatcher.compile

    def compile(sig):
        with global_compiler_lock:
            args, _ = sigutils.normalize_signature(sig)
            if tuple(args) in dispatcher.overloads:     # compiled in this process already: nothing to wait for
                return compile_unlocked(sig)
            key = f"{name}-{hashlib.sha1(str(sig).encode()).hexdigest()[:16]}"     # one lock a signature
            held = _held.__dict__.setdefault("keys", set())
            if key in held:             # already this thread's (a kernel that calls itself)
                return compile_unlocked(sig)
            path = os.path.join(dispatcher.stats.cache_path, key + ".lock")
            try:
                os.makedirs(os.path.dirname(path), exist_ok=True)
                fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
            except OSError:             # an unwritable cache: numba will not save there either
                return compile_unlocked(sig)
            try:
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX)
                except OSError:         # a file system without locks (some network mounts): compile unlocked
                    return compile_unlocked(sig)
                held.add(key)
                try:
                    return compile_unlocked(sig)
                finally:
                    held.discard(key)
            finally:
                os.close(fd)           # releases the lock

    compile.__doc__ = compile_unlocked.__doc__
    dispatcher.compile = compile
