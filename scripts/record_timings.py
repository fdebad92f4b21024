"""Record a build's page times in ``book/timings.json`` (and the README's table) from its log.

Usage: ``python scripts/record_timings.py LOG --kind cold|warm|quick [--total SECONDS] [--merge --pages P ...]``.
``make book`` writes its log to ``_build/book.log`` and ``make test`` its quick build's to
``_build/quick/book.log``; ``make timings KIND=cold`` runs this on the first (``--total`` is the
build's wall time, when it was measured, e.g. with ``/usr/bin/time``).  The commit recorded is
the checkout's HEAD (run it in the clone that built the book) unless ``--commit`` names it.  The README's block between
``<!-- timings:start -->`` and ``<!-- timings:end -->`` is rewritten from the file.
"""
from __future__ import annotations

import argparse
import datetime
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from hcs_lib import _timings as T  # noqa: E402

START, END = "<!-- timings:start -->", "<!-- timings:end -->"


def readme_block(builds: dict) -> str:
    header, rows = T.timing_rows(builds)
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def rewrite_readme(readme: Path, builds: dict) -> bool:
    text = readme.read_text()
    if START not in text or END not in text:
        return False
    head, rest = text.split(START, 1)
    _, tail = rest.split(END, 1)
    readme.write_text(f"{head}{START}\n{readme_block(builds)}\n{END}{tail}")
    return True


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("log", type=Path)
    ap.add_argument("--kind", required=True, choices=sorted(T.KINDS))
    ap.add_argument("--total", type=float, default=None, help="the build's wall-clock seconds")
    ap.add_argument("--out", type=Path, default=T.TIMINGS_PATH)
    ap.add_argument("--readme", type=Path, default=ROOT / "README.md")
    ap.add_argument("--commit", default=None, help="the commit that was built (default: this checkout's HEAD)")
    ap.add_argument("--merge", action="store_true",
                    help="replace only the pages this log executed, keep the others (a partly cached build: "
                         "--kind cold with the pages that were recomputed; give them with --pages)")
    ap.add_argument("--pages", nargs="*", default=None, help="record only these pages of the log (file stems)")
    args = ap.parse_args(argv)
    pages = T.parse_log(args.log.read_text(errors="replace"))
    if args.pages is not None:
        missing = sorted(set(args.pages) - set(pages))
        if missing:
            raise SystemExit(f"the log executed no page {missing}")
        pages = {p: pages[p] for p in args.pages}
    commit = args.commit or subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True,
                                           text=True).stdout.strip()
    builds = T.record(args.kind, pages, commit or "unknown", datetime.date.today().isoformat(), os.cpu_count() or 1,
                      args.total, path=args.out, merge=args.merge)
    print(f"{args.kind}: {len(pages)} pages, {sum(pages.values()):.0f} s of notebooks -> {args.out}")
    if args.readme.exists() and rewrite_readme(args.readme, builds):
        print(f"rewrote the timings table of {args.readme}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
