"""Check that two full builds of the book computed the same things.

    python scripts/compare_builds.py BEFORE_REPO AFTER_REPO [--rename OLD=NEW ...]

Compares (1) every cached result: the files of each repository's ``.hcs_cache`` are
matched by the kind and parameters each records (``hcs_lib._cache.read_meta``) and
their arrays must be identical (dtype, shape and bytes); and (2) every glued value of
every executed chapter (``_build/jupyter_execute``): its text and HTML must be
identical.  A byte array that holds a pickle is compared opcode by opcode with
:mod:`pickletools` (which reads a pickle without running it), module paths mapped
through ``--rename`` (a refactor moves classes); figures are counted, not compared
(their bytes carry renderer details).  Exit status 0 when everything matches.
"""
from __future__ import annotations

import argparse
import json
import pickletools
import sys
from pathlib import Path

import numpy as np


def _meta_and_arrays(path: Path):
    with np.load(path, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    meta = json.loads(str(arrays.pop("__meta__")))
    arrays.pop("__checksum__", None)
    return (meta["kind"], json.dumps(meta["params"], sort_keys=True)), arrays


def _cache(repo: Path) -> dict:
    out = {}
    for p in sorted((repo / ".hcs_cache").glob("*.npz")):
        key, arrays = _meta_and_arrays(p)
        if key in out:
            raise SystemExit(f"{repo}: two cache files hold {key} (a stale one?)")
        out[key] = arrays
    return out


def _pickle_ops(blob: bytes, rename: dict, timing: frozenset = frozenset()) -> list:
    ops, skip = [], False
    for op, arg, _ in pickletools.genops(blob):
        if op.name in ("FRAME", "MEMOIZE"):
            continue
        if skip and op.name != "BINPUT":
            skip = False
            ops.append((op.name, "<timing>"))
            continue
        if isinstance(arg, str) and arg in timing:
            skip = True
        if isinstance(arg, str):
            for old, new in rename.items():
                if arg == old or arg.startswith(old + "."):
                    arg = new + arg[len(old):]
        ops.append((op.name, arg))
    return ops


def _same(a: np.ndarray, b: np.ndarray, rename: dict, timing: frozenset = frozenset()) -> bool:
    if a.dtype != b.dtype:
        return False
    if a.shape == b.shape and a.tobytes() == b.tobytes():
        return True
    if a.dtype == np.uint8 and a.ndim == b.ndim == 1 and a[:1].tobytes() == b[:1].tobytes() == b"\x80":
        # a pickle (longer module paths make it longer): compare it opcode by opcode
        try:
            return _pickle_ops(a.tobytes(), rename, timing) == _pickle_ops(b.tobytes(), rename, timing)
        except Exception:
            return False
    return False


def _glued(repo: Path) -> dict:
    out = {}
    for nb in sorted((repo / "_build" / "jupyter_execute").rglob("*.ipynb")):
        cells = json.loads(nb.read_text())["cells"]
        for cell in cells:
            for o in cell.get("outputs", []):
                name = o.get("metadata", {}).get("scrapbook", {}).get("name")
                if name is None:
                    continue
                data = o.get("data", {})
                out[(nb.stem, name)] = {k: v for k, v in data.items() if not k.startswith("image/")}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("before", type=Path)
    ap.add_argument("after", type=Path)
    ap.add_argument("--rename", action="append", default=[], metavar="OLD=NEW",
                    help="a module path that moved, e.g. hcs_lib.nn=hcs_lib.learning.networks")
    ap.add_argument("--timing", default="seconds,fit_seconds,fit_seconds_,time,elapsed",
                    help="comma-separated names of arrays (and pickled attributes) that hold wall-clock "
                         "times: reported, not required to match")
    ap.add_argument("--common-only", action="store_true",
                    help="compare only what both builds hold (a partial check while a build is unfinished)")
    args = ap.parse_args(argv)
    rename = dict(r.split("=", 1) for r in args.rename)
    # longest first so that hcs_lib.x.y maps before hcs_lib.x
    rename = dict(sorted(rename.items(), key=lambda kv: -len(kv[0])))
    timing = frozenset(t for t in args.timing.split(",") if t)
    n_timing = 0
    bad = 0
    cb, ca = _cache(args.before), _cache(args.after)
    only_b, only_a = sorted(set(cb) - set(ca)), sorted(set(ca) - set(cb))
    if args.common_only:
        print(f"cache: {len(only_b)} entries only before and {len(only_a)} only after, not compared")
        only_b, only_a = [], []
    for k in only_b:
        print(f"cache: only before: {k}")
        bad += 1
    for k in only_a:
        print(f"cache: only after: {k}")
        bad += 1
    n_arrays = n_pickles = 0
    for k in sorted(set(cb) & set(ca)):
        a, b = cb[k], ca[k]
        if set(a) != set(b):
            print(f"cache: {k}: different array names {sorted(a)} vs {sorted(b)}")
            bad += 1
            continue
        for name in a:
            n_arrays += 1
            if name in timing or name.split("__")[-1] in timing:
                n_timing += 1
                continue
            if not _same(a[name], b[name], rename, timing):
                print(f"cache: {k}: array {name!r} differs")
                bad += 1
            elif a[name].tobytes() != b[name].tobytes():
                n_pickles += 1
    gb, ga = _glued(args.before), _glued(args.after)
    if args.common_only:
        gb = {k: v for k, v in gb.items() if k in ga}
        ga = {k: v for k, v in ga.items() if k in gb}
    for k in sorted(set(gb) ^ set(ga)):
        print(f"glue: only {'before' if k in gb else 'after'}: {k}")
        bad += 1
    for k in sorted(set(gb) & set(ga)):
        if gb[k] != ga[k]:
            print(f"glue: {k}: {str(gb[k])[:120]} != {str(ga[k])[:120]}")
            bad += 1
    print(f"cache entries compared: {len(set(cb) & set(ca))} ({n_arrays} arrays, {n_timing} of them wall-clock "
          f"times not compared, {n_pickles} pickles equal after renaming modules); glued values compared: "
          f"{len(set(gb) & set(ga))}; differences: {bad}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
