"""Which pages' cached results would the working tree recompute, and about how long would that take?

    make rekeyed            # or: python scripts/rekeyed.py [--cache DIR] [--timings book/timings.json]

A cached result's key hashes the code of the module that computes it and of every ``hcs_lib``
module that module imports (each by its syntax tree, docstrings and type hints left out:
:func:`hcs_lib._cache.code_hash`).  This reads every entry of the cache, recomputes the key it
would have under the working tree's code, and counts, page by page, the results that would no
longer be found (an entry of an older version whose current twin is also there counts as found).
The time is the page's cold time in ``book/timings.json`` times the share of its results that
would be recomputed: a rough price, since results differ in cost.  It also lists the modules whose
code differs from git's HEAD, and which computations import them.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hcs_lib import _cache  # noqa: E402

#: The page that computes each kind of result first (the build runs the appendices, then Chapters 1-9).
PAGE_OF = {"run": "appA_human_control_data", "ch03": "ch03_cascade_ndekf", "ch04": "ch04_continuous_hcs",
           "ch05": "ch05_discontinuous_hcs", "ch07": "ch07_human_to_human", "ch08": "ch08_human_to_model",
           "ch09": "ch09_conclusion", "reader": "appC_your_driving"}


def page_of(kind: str) -> str:
    return PAGE_OF.get(kind.split("_")[0], "other")


def changed_modules() -> list:
    """hcs_lib modules whose code (syntax tree without docstrings and type hints) differs from HEAD's."""
    out = []
    for f in sorted((ROOT / "hcs_lib").rglob("*.py")):
        rel = f.relative_to(ROOT).as_posix()
        head = subprocess.run(["git", "-C", str(ROOT), "show", f"HEAD:{rel}"], capture_output=True, text=True)
        name = rel[:-3].replace("/", ".").removesuffix(".__init__")
        if head.returncode != 0:
            out.append((name, "new"))
        elif _cache._source_code_hash(head.stdout) != _cache._source_code_hash(f.read_text()):
            out.append((name, "changed"))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cache", type=Path, default=None, help="the cache folder (default: HCS_CACHE_DIR or .hcs_cache)")
    ap.add_argument("--timings", type=Path, default=ROOT / "book" / "timings.json")
    args = ap.parse_args(argv)
    cache = args.cache or _cache.cache_dir()
    if not cache.is_dir():
        raise SystemExit(f"no cache at {cache}: nothing is cached yet, so a build computes everything")
    groups: dict = defaultdict(lambda: {"found": False, "kind": None})
    unreadable = 0
    for f in sorted(cache.glob("*.npz")):
        try:
            meta = _cache.read_meta(f)
        except Exception:   # a damaged file is rebuilt by the cache itself; it says nothing about keys
            unreadable += 1
            continue
        key = (meta["kind"], json.dumps(meta["params"], sort_keys=True), meta.get("deps"))
        g = groups[key]
        g["kind"] = meta["kind"]
        try:
            now = _cache.cache_path(meta["kind"], meta["params"], meta.get("deps")).name
        except ValueError:          # its module no longer exists
            now = None
        g["found"] |= now == f.name
    per_page: dict = defaultdict(lambda: [0, 0])
    for g in groups.values():
        page = page_of(g["kind"])
        per_page[page][0] += 1
        per_page[page][1] += 0 if g["found"] else 1
    cold = {}
    if args.timings.exists():
        cold = json.loads(args.timings.read_text()).get("builds", {}).get("cold", {}).get("pages", {})
    print(f"cache {cache}: {sum(v[0] for v in per_page.values())} results"
          + (f" ({unreadable} unreadable files left out)" if unreadable else ""))
    print(f"{'page':28s} {'results':>8s} {'recomputed':>11s} {'about':>9s}")
    total = 0.0
    for page in sorted(per_page):
        n, stale = per_page[page]
        t = cold.get(page, 0.0) * stale / n if n else 0.0
        total += t
        print(f"{page:28s} {n:8d} {stale:11d} {t / 60:8.1f}m")
    print(f"{'in all':28s} {'':8s} {sum(v[1] for v in per_page.values()):11d} {total / 60:8.1f}m "
          "(the page's cold time times its share of results recomputed)")
    mods = changed_modules()
    if mods:
        closure = {d: set(_cache.module_closure(d)) for d in {k[2] for k in groups if k[2] is not None}
                   if _cache._is_module(d)}
        users = {m: sorted({page_of(g["kind"]) for k, g in groups.items() if m in closure.get(k[2], ())})
                 for m, _ in mods}
        print("modules whose code differs from HEAD (docstrings, comments and type hints aside):")
        for m, how in mods:
            print(f"  {m} ({how}): keys the results of {', '.join(users[m]) or 'no cached page'}")
    else:
        print("no module's code differs from HEAD (docstrings, comments and type hints aside)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
