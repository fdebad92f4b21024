"""One small on-disk cache for expensive results.

A result is a dict of NumPy arrays, stored as one ``.npz`` file whose name is a
hash of (kind, parameters, hash of the library's source).  A changed library
therefore never serves stale data and an unchanged one never recomputes.  Each
file carries a checksum of its contents and is written atomically (temporary
file, then rename); a corrupt, partial or tampered file is detected, deleted and
rebuilt, never loaded.
"""
from __future__ import annotations

import hashlib
import json
import os
import tempfile
import warnings
import zipfile
from functools import lru_cache
from pathlib import Path

import numpy as np

from . import config

__all__ = ["library_hash", "cached", "cache_path"]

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


def _checksum(arrays: dict) -> str:
    h = hashlib.sha256()
    for k in sorted(arrays):
        a = np.ascontiguousarray(arrays[k])
        h.update(k.encode())
        h.update(str(a.dtype).encode())
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def cache_path(kind: str, params: dict) -> Path:
    """The file a result of ``kind`` with ``params`` is cached in."""
    if not kind.isidentifier():
        raise ValueError(f"cache kind must be an identifier-like name, got {kind!r}")
    try:
        blob = json.dumps({"kind": kind, "params": params, "lib": library_hash()}, sort_keys=True)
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


def cached(kind: str, params: dict, compute):
    """Return ``compute()`` (a dict of arrays), from the cache when it holds a valid copy."""
    path = cache_path(kind, params)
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
