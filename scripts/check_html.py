"""Checks of a built book's HTML that a reader would notice: run by ``make test`` on the quick build.

- No page loads a script or a stylesheet from the network (MathJax ships with the build), so the
  book renders offline.
- With ``--banner TEXT``: every page carries the quick-build banner.

Usage: ``python scripts/check_html.py _build/quick/_build/html [--banner TEXT]``; exits 1 with a
list of the offending pages.
"""
from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

_REMOTE = re.compile(r"""<(?:script|link)\b[^>]*\b(?:src|href)\s*=\s*["'](?:https?:)?//[^"']+["'][^>]*>""", re.I)
_LINK_KIND = re.compile(r"""\brel\s*=\s*["'](stylesheet|preload|modulepreload)["']""", re.I)


def remote_loads(html: str) -> list:
    """The tags of ``html`` that load a script or a stylesheet from another host."""
    out = []
    for m in _REMOTE.finditer(html):
        tag = m.group(0)
        if tag.lower().startswith("<link") and not _LINK_KIND.search(tag):
            continue            # a plain hyperlink-like <link> (canonical, icon elsewhere) loads no code
        out.append(tag)
    return out


def check(root: Path, banner: str | None = None) -> list:
    problems = []
    pages = sorted(p for p in root.rglob("*.html") if "_static" not in p.parts)
    if not pages:
        return [f"no HTML pages under {root}"]
    for p in pages:
        text = p.read_text(errors="replace")
        for tag in remote_loads(text):
            problems.append(f"{p.relative_to(root)}: loads from the network: {tag[:120]}")
        redirect = 'http-equiv="refresh"' in text.lower()
        if banner and not redirect and p.name not in {"genindex.html", "search.html"} and banner not in text:
            problems.append(f"{p.relative_to(root)}: no quick-build banner")
    return problems


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("root", type=Path)
    ap.add_argument("--banner", default=None)
    args = ap.parse_args(argv)
    problems = check(args.root, args.banner)
    for line in problems:
        print(line)
    print(f"checked {args.root}: {'OK' if not problems else f'{len(problems)} problem(s)'}")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
