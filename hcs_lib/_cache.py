"""One small on-disk cache for expensive results.

A result is a dict of NumPy arrays, stored as one ``.npz`` file whose name is a
hash of (kind, parameters, hash of the library's code).  A changed library
therefore never serves stale data and an unchanged one never recomputes.  A
computation may name the module it lives in (``deps``): the key then hashes that
module and every ``hcs_lib`` module it imports, directly or not (each import read
with :mod:`ast` and resolved against its own module's package, as Python resolves
it), so that editing an unrelated module (a plot helper, the table of thesis
numbers) does not throw away hours of results.  A module is hashed by its syntax tree with
docstrings and type hints removed (:func:`code_hash`): rewording a docstring, a comment or the
layout re-keys nothing; changing a statement or a constant re-keys every result that depends on it.
Each file records what it holds (kind, parameters, deps: :func:`read_meta`) and carries a
checksum of its contents and is written atomically (temporary file, then rename); a corrupt,
partial or tampered file is detected, deleted and rebuilt, never loaded.

Every result is computed with one BLAS thread, so that it does not depend on the machine's
core count or on the process that computed it (a multi-threaded matrix product may round
differently); parallelism comes from running independent results side by side
(:mod:`hcs_lib._executor`).

The cache's own machinery (this module and :mod:`hcs_lib._executor`, which decides only
*where* a result is computed) is left out of every key: editing it never throws results away.

**The robustness check** (``HCS_PERTURB=1e-12``; Chapter 9's section on how fragile the book is):
with it set, every subject run (kind ``run``) and every learned model (:data:`INPUT_KINDS`) is
read at its unperturbed key and returned with each floating-point array multiplied by
(1 + eps N(0, 1)), N drawn with a seed from the entry's own key; every other result (the drives,
profiles, sigma tables and optimisations computed from them) is keyed with the perturbation too,
so it is recomputed from the perturbed inputs and cached beside the unperturbed one, never in its
place.  Chapter 3's trials (synthetic benchmarks, no run, no closed loop) are left as they are.
Without the variable nothing changes.
"""
from __future__ import annotations

import ast
import contextvars
import errno
import hashlib
import importlib.util
import json
import os
import shutil
import tempfile
import time
import warnings
from functools import lru_cache
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from . import _config

__all__ = ["library_hash", "code_hash", "perturbation", "module_closure", "cached", "cache_path", "cache_dir",
           "read_meta", "read_entry", "on_miss", "top_level_paths", "one_blas_thread"]

_CHECK = "__checksum__"
_META = "__meta__"   # JSON of kind, parameters and deps: what the file holds, for readers and checks


def one_blas_thread():
    """``threadpool_limits(1)`` over every BLAS a computation may call, SciPy's own included.

    The limit reaches only the libraries loaded when it is set; SciPy's own OpenBLAS (which
    ``scipy.linalg`` and numba's ``np.dot`` call, apart from NumPy's) loads on first use, and loaded inside
    a computation it would keep a thread a core.  It is loaded here first.
    """
    import scipy.linalg.cython_blas  # noqa: F401
    return threadpool_limits(1)


@lru_cache(maxsize=1)
def library_hash() -> str:
    """SHA-256 of every ``.py`` file of :mod:`hcs_lib`: its name and its code (:func:`code_hash`)."""
    h = hashlib.sha256()
    root = Path(__file__).resolve().parent
    for p in sorted(root.rglob("*.py")):
        h.update(p.relative_to(root).as_posix().encode())
        h.update(_source_code_hash(p.read_text(), str(p)).encode())
    return h.hexdigest()


def _strip(tree: ast.AST) -> ast.AST:
    """``tree`` without what does not change what the code computes: docstrings and type hints.

    A docstring (the first statement of a module, class or function, when it is a string) is
    dropped (``pass`` stands in for a body left empty); argument and return annotations are
    removed; a variable annotation becomes ``None`` but its statement stays, since a dataclass
    field is declared by it.  Comments and formatting never reach the tree.
    """
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if (body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant)
                    and isinstance(body[0].value.value, str)):
                node.body = body[1:] or [ast.Pass()]
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            node.returns = None
        elif isinstance(node, ast.arg):
            node.annotation = None
        elif isinstance(node, ast.AnnAssign):
            node.annotation = ast.Constant(None)
    return tree


@lru_cache(maxsize=1024)
def _source_code_hash(source: str, filename: str = "<source>") -> str:
    # memoised on the source text itself: a file is parsed once per process however many
    # closures hold it, and an edited file (new text) is hashed afresh
    tree = _strip(ast.parse(source, filename=filename))
    return hashlib.sha256(ast.dump(tree, annotate_fields=True, include_attributes=False).encode()).hexdigest()


def code_hash(name: str) -> str:
    """SHA-256 of what module ``name`` computes: its syntax tree without docstrings and type hints.

    Editing a docstring, a comment, a type hint or the layout of a module keeps its hash (and so
    every cache key); any change to a statement, name or constant changes it.
    """
    f = _module_file(name)
    return _source_code_hash(f.read_text(), str(f))


_ROOT = Path(__file__).resolve().parent
_TOP = _ROOT.name


def _module_file(name: str) -> Path:
    """The source file of module ``name`` of this package (it need not exist)."""
    parts = name.split(".")
    if parts[0] != _TOP:
        raise ValueError(f"{name!r} is not a module of {_TOP}")
    p = _ROOT.joinpath(*parts[1:])
    return p / "__init__.py" if p.is_dir() else p.with_suffix(".py")


def _is_module(name: str) -> bool:
    return name.split(".")[0] == _TOP and _module_file(name).exists()


def _direct_imports(name: str) -> set:
    """Every module of this package that module ``name`` imports anywhere in its source.

    Each import is resolved against ``name``'s own package (its parent, or itself for a
    package's ``__init__``), as Python does; ``from X import a`` counts ``X.a`` when that is
    a module.  Importing ``a.b.c`` runs ``a`` and ``a.b`` first, so parent packages count.
    """
    f = _module_file(name)
    package = name if f.name == "__init__.py" else name.rpartition(".")[0]
    return {m for m in _imported_names(f.read_text(), str(f), package) if _is_module(m) and m != name}


@lru_cache(maxsize=1024)
def _imported_names(source: str, filename: str, package: str) -> frozenset:
    # every dotted name the source imports, with its parents (memoised on the text, as above)
    found = set()
    for node in ast.walk(ast.parse(source, filename=filename)):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = importlib.util.resolve_name("." * node.level + (node.module or ""), package)
            targets = [base] + [f"{base}.{a.name}" for a in node.names if a.name != "*"]
        else:
            continue
        for t in targets:
            parts = t.split(".")
            found.update(".".join(parts[:i]) for i in range(1, len(parts) + 1))
    return frozenset(found)


def module_closure(name: str) -> list:
    """``name`` (e.g. ``"hcs_lib.learning.networks"``) and every hcs_lib module it imports, transitively, sorted."""
    if not _is_module(name):
        raise ValueError(f"deps must name an {_TOP} module, got {name!r}")
    seen, todo = set(), [name]
    while todo:
        mod = todo.pop()
        if mod not in seen:
            seen.add(mod)
            parts = mod.split(".")         # importing a.b.c runs a and a.b first: their code counts too
            parents = {".".join(parts[:i]) for i in range(1, len(parts))}
            todo.extend((_direct_imports(mod) | {q for q in parents if _is_module(q)}) - seen)
    return sorted(seen)


#: Modules that decide how and where results are computed and stored, never what they are.
PLUMBING = frozenset({f"{_TOP}._cache", f"{_TOP}._executor"})

#: The book's inputs for the robustness check: subject runs and learned models (read at their
#: unperturbed keys, returned perturbed); and the kinds left alone by it (Chapter 3's benchmarks).
INPUT_KINDS = frozenset({"run", "ch04_model", "ch05_model", "reader_models", "reader_sample"})
UNPERTURBED_KINDS = frozenset({"ch03_trial"})


def perturbation() -> float:
    """The relative size eps of the robustness check's perturbation (``HCS_PERTURB``; 0: none)."""
    raw = os.environ.get("HCS_PERTURB", "").strip()
    if not raw or _NO_PERTURB.get():
        return 0.0
    try:
        eps = float(raw)
    except ValueError:
        raise ValueError(f"HCS_PERTURB must be a small number such as 1e-12, got {raw!r}") from None
    if not (0.0 <= eps < 1e-3):
        raise ValueError(f"HCS_PERTURB must lie in [0, 1e-3) (a perturbation at rounding level), got {raw!r}")
    return eps


#: Arrays the robustness check leaves alone: a run's clock (its time column ``t``) is not a measured
#: signal, and a reader's run must keep stepping by exactly DT (:func:`hcs_lib.experiments.reader.check_run`).
CLOCK_ARRAYS = frozenset({"t"})


def _perturbed(arrays: dict, eps: float, seed_text: str) -> dict:
    """``arrays`` with every floating-point array (but a clock, :data:`CLOCK_ARRAYS`) multiplied by
    (1 + eps N(0, 1)), seeded by ``seed_text``."""
    rng = np.random.default_rng(int.from_bytes(hashlib.sha256(seed_text.encode()).digest()[:8], "little"))
    out = {}
    for k in sorted(arrays):
        a = arrays[k]
        if np.issubdtype(a.dtype, np.floating) and a.size and k not in CLOCK_ARRAYS:
            a = (a * (1.0 + eps * rng.standard_normal(a.shape))).astype(a.dtype)
        out[k] = a
    return out


@lru_cache(maxsize=64)
def _closure_hash(name: str) -> str:
    h = hashlib.sha256()
    for mod in module_closure(name):
        if mod in PLUMBING:
            continue
        h.update(mod.encode())
        h.update(code_hash(mod).encode())
    return h.hexdigest()


def _checksum(arrays: dict) -> str:
    h = hashlib.sha256()
    for k in sorted(arrays):
        a = np.ascontiguousarray(arrays[k])
        h.update(k.encode())
        h.update(str(a.dtype).encode())
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def _plain(v):
    """NumPy scalars and arrays as the Python values JSON knows (so ``np.int64(1)`` keys like ``1``)."""
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray) and v.dtype != object:
        return v.tolist()
    raise TypeError(f"Object of type {type(v).__name__} is not JSON serializable")


def cache_path(kind: str, params: dict, deps: str | None = None) -> Path:
    """The file a result of ``kind`` with ``params`` is cached in (``deps``: see :func:`cached`)."""
    if not kind.isidentifier():
        raise ValueError(f"cache kind must be an identifier-like name, got {kind!r}")
    if deps is not None and not (isinstance(deps, str) and _is_module(deps)):
        raise ValueError(f"deps must name an hcs_lib module, got {deps!r}")
    src = library_hash() if deps is None else _closure_hash(deps)
    key_of = {"kind": kind, "params": params, "lib": src}
    eps = perturbation()
    if eps and kind not in INPUT_KINDS and kind not in UNPERTURBED_KINDS:
        key_of["perturb"] = eps              # computed from perturbed inputs: its own entry
    try:
        blob = json.dumps(key_of, sort_keys=True, default=_plain)
    except TypeError as exc:
        raise ValueError(f"cache parameters must be JSON-serialisable: {exc}") from None
    key = hashlib.sha256(blob.encode()).hexdigest()[:32]
    return cache_dir() / f"{kind}-{key}.npz"


def cache_dir() -> Path:
    """The folder of the cache (``HCS_CACHE_DIR``, or ``.hcs_cache`` beside the package)."""
    return Path(_config.CACHE_DIR)


def read_entry(path: Path) -> dict | None:
    """The arrays of the cache file ``path``, or None (with a warning) if it is damaged or fails its checksum
    (used by :mod:`hcs_lib._executor` to read back what a worker found in its own cache)."""
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except Exception as exc:   # any damage (zip, compression, header, truncation): rebuild, never crash
        warnings.warn(f"cache file {path.name} is unreadable ({type(exc).__name__}: {exc}); rebuilding it",
                      stacklevel=3)
        return None
    stored = arrays.pop(_CHECK, None)
    if stored is None or str(stored) != _checksum(arrays):
        warnings.warn(f"cache file {path.name} failed its checksum; rebuilding it", stacklevel=3)
        return None
    arrays.pop(_META, None)
    return arrays


def read_meta(path) -> dict:
    """The kind, parameters and deps a cache file was computed for (its ``__meta__`` entry)."""
    with np.load(path, allow_pickle=False) as z:
        return json.loads(str(z[_META]))


#: A temporary file older than this (seconds) belongs to a write that was killed (a live write takes
#: seconds): :func:`sweep_temporaries` removes it.  A younger one may be another builder's.
STALE_TEMPORARY_S = 3600.0


def sweep_temporaries(folder: Path | None = None, older_than: float = STALE_TEMPORARY_S) -> int:
    """Remove the temporary files that killed writes left in the cache ``folder``; return how many.

    A write goes to ``<key>*.tmp`` and is renamed to ``<key>.npz`` only when complete, so a
    temporary file is never read as a result; this only gives the disk space back.  Files younger
    than ``older_than`` seconds are left alone: another process may be writing them.
    """
    folder = Path(folder) if folder is not None else cache_dir()
    if not folder.is_dir():
        return 0
    now, n = time.time(), 0
    for f in folder.glob("*.tmp"):
        try:
            if now - f.stat().st_mtime > older_than:
                f.unlink()
                n += 1
        except FileNotFoundError:       # another process swept or renamed it first
            pass
    return n


_SWEPT: set = set()


def _write(path: Path, arrays: dict, meta: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.parent not in _SWEPT:           # once per folder and process: what a killed build left
        _SWEPT.add(path.parent)
        sweep_temporaries(path.parent)
    payload = dict(arrays)
    payload[_META] = np.array(json.dumps(meta, sort_keys=True))
    payload[_CHECK] = np.array(_checksum(payload))
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.stem, suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, **payload)
        os.replace(tmp, path)
    except BaseException as exc:
        if os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(exc, OSError) and exc.errno in (errno.ENOSPC, errno.EDQUOT):
            raise _no_space(path, payload) from exc
        raise


def _no_space(path: Path, payload: dict) -> OSError:
    """The error for a cache write that found the disk full: the folder, the space needed and what to do."""
    need = sum(np.asarray(a).nbytes for a in payload.values()) + 1024 * len(payload)
    try:
        free = f"{shutil.disk_usage(path.parent).free / 1e6:,.1f} MB free there"
    except OSError:
        free = "free space unknown"
    return OSError(errno.ENOSPC, f"no space left to cache a result in {path.parent}: the entry needs about "
                   f"{need / 1e6:,.1f} MB ({free}); nothing partial was kept. Free some space, or point "
                   f"HCS_CACHE_DIR at a folder on a larger disk, and run again", str(path))


# Hooks for the executor (hcs_lib._executor): what happens at a cache miss, and which
# top-level (not nested) cached calls a computation made.
_ON_MISS = contextvars.ContextVar("hcs_on_miss", default=None)
_TOP_PATHS = contextvars.ContextVar("hcs_top_paths", default=None)
_DEPTH = contextvars.ContextVar("hcs_cache_depth", default=0)
_NO_PERTURB = contextvars.ContextVar("hcs_no_perturb", default=False)


class on_miss:
    """Within this block, a top-level cache miss calls ``handler(path, compute)`` instead of ``compute()``.

    ``handler`` may raise (the executor's probe for what is missing), or return the result's
    dict of arrays (computed by ``compute`` or elsewhere, e.g. on a Dask worker), which is
    then checked and stored under ``path`` as if computed here.  Nested cached calls (those
    made inside a computation) are not affected.
    """

    def __init__(self, handler):
        self.handler = handler

    def __enter__(self):
        self._token = _ON_MISS.set((self.handler, _DEPTH.get()))
        return self

    def __exit__(self, *exc):
        _ON_MISS.reset(self._token)


class top_level_paths:
    """Within this block, record the file name of every top-level cached call (hit or miss) in ``.names``.

    "Top-level" here and in :class:`on_miss` means made directly in the block, not inside the
    computation of another cached result, however deep the block itself is nested.
    """

    def __enter__(self):
        self.names = []
        self._token = _TOP_PATHS.set((self.names, _DEPTH.get()))
        return self

    def __exit__(self, *exc):
        _TOP_PATHS.reset(self._token)


class _unperturbed:
    """Within this block (this thread's context only), no perturbation: an input is read, or computed,
    as in the unperturbed book."""

    def __enter__(self):
        self._token = _NO_PERTURB.set(True)

    def __exit__(self, *exc):
        _NO_PERTURB.reset(self._token)


def cached(kind: str, params: dict, compute, deps: str | None = None):
    """Return ``compute()`` (a dict of arrays), from the cache when it holds a valid copy.

    ``deps``: the module the computation lives in (``__name__``); the key then depends on
    the source of that module and of the hcs_lib modules it imports.  Without it, on the
    whole library.
    """
    eps = perturbation()
    if eps and kind in INPUT_KINDS:          # the robustness check: the unperturbed input, perturbed
        with _unperturbed():
            got = cached(kind, params, compute, deps)
        return _perturbed(got, eps, f"{kind}|{cache_path(kind, params, deps).name}")
    path = cache_path(kind, params, deps)
    depth = _DEPTH.get()
    seen = _TOP_PATHS.get()
    if seen is not None and seen[1] == depth:
        seen[0].append(path.name)
    if path.is_dir():        # not an entry: something else stands where the entry belongs
        raise IsADirectoryError(errno.EISDIR, "a folder stands where a cache entry belongs; remove it", str(path))
    if path.exists():
        got = read_entry(path)
        if got is not None:
            return got
        path.unlink(missing_ok=True)
    handler = _ON_MISS.get()
    handler = handler[0] if handler is not None and handler[1] == depth else None
    token = _DEPTH.set(depth + 1)
    try:
        # one BLAS thread: a multi-threaded matrix product may round differently, and a result must
        # not depend on the machine's core count or on which process computed it
        with one_blas_thread():
            result = compute() if handler is None else handler(path, compute)
    finally:
        _DEPTH.reset(token)
    if not isinstance(result, dict) or not all(isinstance(k, str) for k in result):
        raise TypeError("a cached computation must return a dict of arrays keyed by str")
    arrays = {k: np.asarray(v) for k, v in result.items()}
    if any(a.dtype == object for a in arrays.values()):
        raise TypeError("a cached computation must return plain (non-object) arrays")
    if _CHECK in arrays or _META in arrays:
        raise ValueError(f"{_CHECK!r} and {_META!r} are reserved names in a cached result")
    _write(path, arrays, {"kind": kind, "params": json.loads(json.dumps(params, default=_plain)), "deps": deps})
    return arrays
