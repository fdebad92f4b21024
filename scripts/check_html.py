"""Checks of a built book's HTML that a reader would notice: run by ``make test`` on the quick build.

- No page loads a script or a stylesheet from the network (MathJax ships with the build), so the
  book renders offline.
- With ``--banner TEXT``: every page carries the quick-build banner.
- The prose and printed outputs a reader sees (code cells, math and inline code left out) hold no
  formatted non-value ("nan", "None", "inf"), no empty glue (", ," or "[ ]"), no verdict phrase
  glued where a sentence wanted a predicate ("the claim not judged in quick mode"), and no empty
  box (an admonition with a title and nothing in it).  Each pattern is in :data:`PROSE_PATTERNS`.
- A chapter's exercises are numbered within it: "Exercise 8.1" on Chapter 8's page, "Exercise A.2"
  in Appendix A (``_ext/chapter_numbers.py``), never counted across the book.

Usage: ``python scripts/check_html.py _build/quick/_build/html [--banner TEXT]``; exits 1 with a
list of the offending pages.
"""
from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

_REMOTE = re.compile(r"""<(?:script|link)\b[^>]*\b(?:src|href)\s*=\s*["'](?:https?:)?//[^"']+["'][^>]*>""", re.I)
#: What a reader should never see in a sentence or a printed line, with why.
PROSE_PATTERNS = {
    "a formatted NaN": re.compile(r"\bnan\b"),
    "a formatted None": re.compile(r"(?<![.!?:] )(?<!^)(?<!=)\bNone\b(?! of\b)"),
    "a formatted infinity": re.compile(r"(?<![-+])\binf\b"),
    "an empty glue": re.compile(r"[,;] [,;]|\[\s*\]|\(\s+\)"),
    # "not judged in quick mode" after a word that wanted a predicate (after "is", "are", a colon
    # or a dash it reads as a sentence)
    "a verdict glued into a clause":
        re.compile(r"\b(?!is\b|are\b|was\b|were\b|be\b)[a-z’']+\)? not judged in quick mode"),
}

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


def prose_problems(html: str) -> list:
    """(pattern name, excerpt) for each :data:`PROSE_PATTERNS` match in the text a reader sees of ``html``."""
    from bs4 import BeautifulSoup

    soup = BeautifulSoup(html, "html.parser")
    main = soup.find("main") or soup
    out = []
    for box in main.select("div.admonition"):         # a box's code counts as content
        rest = [c for c in box.children
                if getattr(c, "name", None) and "admonition-title" not in (c.get("class") or [])]
        if not "".join(c.get_text().strip() for c in rest):
            title = box.find(class_="admonition-title")
            out.append(("an empty box", title.get_text().strip() if title else box.get_text()[:60]))
    for t in main.select("div.cell_input, script, style, nav"):
        t.decompose()
    for t in main.select(".math, code, mjx-container"):
        t.replace_with("‹x›")          # a symbol or a name in the sentence: it is not glue, and not a hole
    for blk in main.find_all(["p", "li", "td", "th", "caption", "pre", "dd", "dt", "figcaption"]):
        if blk.find(["p", "li", "td", "pre"]):
            continue                   # its own blocks are read one by one
        text = re.sub(r"\s+", " ", blk.get_text(" ")).strip()
        for name, pat in PROSE_PATTERNS.items():
            for m in pat.finditer(text):
                out.append((name, text[max(0, m.start() - 60): m.end() + 30]))
    return out


_EXERCISE = re.compile(r"\bExercise ([0-9A-Z]+(?:\.[0-9]+)?)\b")
_PAGE = re.compile(r"^(?:ch(\d+)|app([A-Z]))_")


def exercise_numbering(name: str, html: str) -> list:
    """The exercise numbers on the page ``name`` (e.g. ``ch08_human_to_model.html``) that are not its own."""
    m = _PAGE.match(name)
    if m is None:
        return []
    label = str(int(m.group(1))) if m.group(1) else m.group(2)
    found = sorted(set(_EXERCISE.findall(html)))
    return [n for n in found if n.split(".")[0] != label or "." not in n]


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
        if not redirect:
            problems += [f"{p.relative_to(root)}: {name}: ...{excerpt}..." for name, excerpt in prose_problems(text)]
            problems += [f"{p.relative_to(root)}: Exercise {n} is not numbered within its chapter"
                         for n in exercise_numbering(p.name, text)]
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
