"""Rebuild the book executing one chapter only: ``make chapter CH=ch08_human_to_model [QUICK=1]``.

Every page of the table of contents is built, so the chapter's citations, cross-references and
links to other pages work; only the chosen chapter's notebook is executed (the others are rendered
from their source, without outputs or glued numbers, and a banner on every page says so; their
missing-glue warnings are suppressed, so a glue error of the chapter itself shows only in the
strict builds of ``make test`` and ``make book``).  Results come from
``.hcs_cache/`` as usual, so a chapter whose prerequisites are cached rebuilds in its own time.

Usage: ``python scripts/build_chapter.py CHAPTER [--quick] [--strict] [--out DIR]``; CHAPTER is a file name of
``chapters/`` with or without ``.md``.  The HTML lands in ``DIR/_build/html`` (default ``_build/chapter``).
"""
from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def chapter_config(chapter: str, quick: bool) -> str:
    """_config.yml with every other chapter excluded from execution, and a banner naming the chapter."""
    chapters = sorted(p.stem for p in (ROOT / "chapters").glob("*.md"))
    if chapter not in chapters:
        raise SystemExit(f"no chapter {chapter!r}; choose one of: {', '.join(chapters)}")
    text = (ROOT / "_config.yml").read_text()
    others = [f'"chapters/{c}.md"' for c in chapters if c != chapter]
    mode = "quick mode (HCS_QUICK=1: shrunken experiments, no claim judged)" if quick else "full size"
    banner = f"Only {chapter} was executed here ({mode}); the other pages show their text without outputs."
    if "\nexecute:\n" not in text or "\nhtml:\n" not in text:
        raise SystemExit("_config.yml needs its execute: and html: sections")
    text = text.replace("\nexecute:\n", f"\nexecute:\n  exclude_patterns: [{', '.join(others)}]\n", 1)
    # the pages not executed have no glue data: their missing-glue warnings are expected, not the chapter's
    text = text.replace('suppress_warnings: ["mystnb.unknown_mime_type"]',
                        'suppress_warnings: ["mystnb.unknown_mime_type", "mystnb.glue"]', 1)
    # this config lives in _build/: a local extension's folder is read relative to it
    text = re.sub(r"(?m)^(\s+\w+): _ext\b", lambda m: f"{m.group(1)}: {ROOT / '_ext'}", text)
    return text.replace("\nhtml:\n", f'\nhtml:\n  announcement: "{banner}"\n', 1)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("chapter")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default=str(ROOT / "_build" / "chapter"))
    ap.add_argument("--strict", action="store_true", help="turn warnings into errors (-W -n), as make book does")
    args = ap.parse_args(argv)
    chapter = Path(args.chapter).name.removesuffix(".md")
    cfg = ROOT / "_build" / f"_config_{chapter}.yml"
    cfg.parent.mkdir(parents=True, exist_ok=True)
    cfg.write_text(chapter_config(chapter, args.quick))
    env = dict(os.environ, HCS_QUICK="1" if args.quick else "0")
    jb = Path(sys.executable).with_name("jupyter-book")
    cmd = [str(jb), "build", str(ROOT), "--all", "--keep-going", "--path-output", args.out, "--config", str(cfg)]
    if args.strict:
        cmd[2:2] = ["-W", "-n"]
    print(" ".join(cmd), flush=True)
    return subprocess.call(cmd, env=env, cwd=ROOT)


if __name__ == "__main__":
    sys.exit(main())
