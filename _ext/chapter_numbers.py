"""Exercises numbered per chapter: "Exercise 8.1", "Exercise A.2" (a local Sphinx extension).

The book's table of contents is not numbered (each chapter's title carries the thesis's own
chapter number), so Sphinx counts exercises across the whole book ("Exercise 22" in Chapter 8).
After Sphinx has assigned its numbers, this renumbers every exercise within its page, prefixed
by the page's chapter: ``chapters/ch08_*`` -> 8, ``chapters/appA_*`` -> A.  References
(``{ref}`` and ``{numref}``) and the solutions' titles read the same table, so they follow.
"""
from __future__ import annotations

import re

#: The enumerable kinds numbered per chapter (sphinx-exercise's exercises).
KINDS = ("exercise",)
_CHAPTER = re.compile(r"(?:^|/)(?:ch(\d+)|app([A-Z]))_")


def chapter_label(docname: str):
    """The chapter's number (int) or appendix letter (str) of a page, or None for front matter."""
    m = _CHAPTER.search(docname)
    if m is None:
        return None
    return int(m.group(1)) if m.group(1) else m.group(2)


def renumber(toc_fignumbers: dict) -> list:
    """Renumber each page's exercises (label, 1), (label, 2), ... in their order; the pages changed."""
    changed = []
    for docname, kinds in toc_fignumbers.items():
        label = chapter_label(docname)
        if label is None:
            continue
        for kind in KINDS:
            numbers = kinds.get(kind)
            if not numbers:
                continue
            order = sorted(numbers, key=lambda i: numbers[i])
            new = {ident: (label, k) for k, ident in enumerate(order, start=1)}
            if new != numbers:
                kinds[kind] = new
                changed.append(docname)
    return changed


def _env_updated(app, env):
    return renumber(env.toc_fignumbers)


def setup(app):
    # after Sphinx's own numbering (its collector listens at the default priority, 500)
    app.connect("env-get-updated", _env_updated, priority=900)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
