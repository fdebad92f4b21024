"""One small on-disk cache for expensive results.

A result is a dict of NumPy arrays, stored as one ``.npz`` file whose name is a
hash of (kind, parameters, hash of the library's source).  A changed library
therefore never serves stale data and an unchanged one never recomputes.  A
computation may name the module it lives in (``deps``): the key then hashes that
module and every ``hcs_lib`` module it imports, directly or not, so that editing
an unrelated module (a plot helper, the table of thesis numbers) does not throw
away hours of results.  Each
file carries a checksum of its contents and is written atomically (temporary
file, then rename); a corrupt, partial or tampered file is detected, deleted and
rebuilt, never loaded.
"""
from __future__ import annotations

import hashlib
import json
import os
import re
import tempfile
import warnings
import zipfile
from functools import lru_cache
from pathlib import Path

import numpy as np

from . import config

__all__ = ["library_hash", "module_closure", "cached", "cache_path"]

_CHECK = "__checksum__"


@lru_cache(maxsize=1)
def library_hash() -> str:
    """SHA-256 of every ``.py`` file of :mod:`hcs_lib` (names and contents)."""
    h = hashlib.sha256()
    root = Path(__file__).resolve().parent
    for p in sorted(root.rglob("*.py")):
        h.update(p.relative_to(root).as_posix().encode())
        h.update(p.read_bytes())
    return h.hexdigest()


_ROOT = Path(__file__).resolve().parent
_IMPORT = re.compile(r"^\s*(?:from\s+(\.[\w.]*|hcs_lib[\w.]*)\s+import\s+([\w, ()]+)|import\s+(hcs_lib[\w.]*))",
                     re.MULTILINE)


def _module_file(name: str) -> Path:
    rel = name.split(".")[1:] if name.startswith("hcs_lib") else name.split(".")
    p = _ROOT.joinpath(*rel)
    return p / "__init__.py" if p.is_dir() else p.with_suffix(".py")


def module_closure(name: str) -> list:
    """``name`` (e.g. ``"hcs_lib.nn"``) and every hcs_lib module it imports, transitively, sorted."""
    seen, todo = set(), [name]
    while todo:
        mod = todo.pop()
        if mod in seen:
            continue
        f = _module_file(mod)
        if not f.exists():
            continue
        seen.add(mod)
        for rel, names, absolute in _IMPORT.findall(f.read_text()):
            if absolute:
                todo.append(absolute)
                continue
            if rel.startswith("hcs_lib"):
                base = rel
            else:
                base = "hcs_lib" + ("." + rel.lstrip(".") if rel.strip(".") else "")
            todo.append(base)
            if base == "hcs_lib":   # "from . import a, b": the names are modules
                todo += ["hcs_lib." + n.split()[0] for n in names.replace("(", " ").replace(")", " ").split(",")
                         if n.strip()]
    return sorted(seen)


@lru_cache(maxsize=64)
def _closure_hash(name: str) -> str:
    h = hashlib.sha256()
    for mod in module_closure(name):
        h.update(mod.encode())
        h.update(_module_file(mod).read_bytes())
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


def cache_path(kind: str, params: dict, deps: str | None = None) -> Path:
    """The file a result of ``kind`` with ``params`` is cached in (``deps``: see :func:`cached`)."""
    if not kind.isidentifier():
        raise ValueError(f"cache kind must be an identifier-like name, got {kind!r}")
    if deps is not None and not _module_file(deps).exists():
        raise ValueError(f"deps must name an hcs_lib module, got {deps!r}")
    src = library_hash() if deps is None else _closure_hash(deps)
    try:
        blob = json.dumps({"kind": kind, "params": params, "lib": src}, sort_keys=True)
    except TypeError as exc:
        raise ValueError(f"cache parameters must be JSON-serialisable: {exc}") from None
    key = hashlib.sha256(blob.encode()).hexdigest()[:32]
    return Path(config.CACHE_DIR) / f"{kind}-{key}.npz"


def _read(path: Path) -> dict | None:
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, KeyError) as exc:
        warnings.warn(f"cache file {path.name} is unreadable ({exc}); rebuilding it", stacklevel=3)
        return None
    stored = arrays.pop(_CHECK, None)
    if stored is None or str(stored) != _checksum(arrays):
        warnings.warn(f"cache file {path.name} failed its checksum; rebuilding it", stacklevel=3)
        return None
    return arrays


def _write(path: Path, arrays: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = dict(arrays)
    payload[_CHECK] = np.array(_checksum(arrays))
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.stem, suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, **payload)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def cached(kind: str, params: dict, compute, deps: str | None = None):
    """Return ``compute()`` (a dict of arrays), from the cache when it holds a valid copy.

    ``deps``: the module the computation lives in (``__name__``); the key then depends on
    the source of that module and of the hcs_lib modules it imports.  Without it, on the
    whole library.
    """
    path = cache_path(kind, params, deps)
    if path.exists():
        got = _read(path)
        if got is not None:
            return got
        path.unlink(missing_ok=True)
    result = compute()
    if not isinstance(result, dict) or not all(isinstance(k, str) for k in result):
        raise TypeError("a cached computation must return a dict of arrays keyed by str")
    arrays = {k: np.asarray(v) for k, v in result.items()}
    if any(a.dtype == object for a in arrays.values()):
        raise TypeError("a cached computation must return plain (non-object) arrays")
    _write(path, arrays)
    return arrays
