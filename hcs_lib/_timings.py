"""Measured build times: what each page costs to execute, read from the logs of real builds.

``make book`` and the quick build of ``make test`` write their Jupyter Book log to ``_build/``;
``scripts/record_timings.py`` reads the lines in which myst-nb reports each executed notebook
(``<path>.md: Executed notebook in 12.34 seconds [mystnb]``) and stores them, with the commit,
the date and the number of cores, in ``book/timings.json`` under one of three kinds:

* ``cold``  -- a full-size ``make book`` from an empty ``.hcs_cache/``;
* ``warm``  -- a full-size ``make book`` whose results were all cached;
* ``quick`` -- the quick-mode build of ``make test``.

Each chapter states its expected run time at its top with :func:`glue_run_time`, and
``scripts/record_timings.py`` writes :func:`timing_rows` into the README as a table: both read that
file, so no time in the prose is typed by hand, and a page says "not measured yet" rather than guess.
Pages execute in the order of their file names (appendices first, then Chapters 1..9); a page's
cold time is its own work, with the results of the pages before it already cached.  So the cold
times of pages whose code changed can be taken from a build that found the other pages' results
cached (``record(..., merge=True)``): each page then names the commit it was measured on.
"""
from __future__ import annotations

import json
import re
from pathlib import Path

__all__ = ["KINDS", "parse_log", "load", "record", "run_time_note", "glue_run_time", "timing_rows", "format_seconds",
           "TIMINGS_PATH"]

#: The file the measurements live in (committed with the book).
TIMINGS_PATH = Path(__file__).resolve().parents[1] / "book" / "timings.json"
KINDS = {"cold": "from an empty cache", "warm": "with every result cached", "quick": "in quick mode"}
_LINE = re.compile(r"(?P<path>\S+?)\.(?:md|ipynb): Executed notebook in (?P<s>[0-9.]+) seconds")


def parse_log(text: str) -> dict:
    """``{page: seconds}`` from a Jupyter Book log; a page is its file's stem (``ch03_cascade_ndekf``).

    Raises ValueError when the log reports no executed notebook (the wrong file, or a build that
    stopped before executing anything).
    """
    if not isinstance(text, str):
        raise TypeError(f"text must be the log as a string, got {type(text).__name__}")
    text = re.sub(r"\x1b\[[0-9;]*m", "", text)          # the log's colour codes
    pages = {}
    for m in _LINE.finditer(text):
        pages[Path(m.group("path")).name] = float(m.group("s"))
    if not pages:
        raise ValueError("the log reports no executed notebook (no line 'X.md: Executed notebook in N seconds'): "
                         "give the log of a jupyter-book build that executed the pages")
    return pages


def load(path=TIMINGS_PATH) -> dict:
    """The recorded builds, ``{kind: {"commit", "date", "cores", "total_s", "pages": {page: s}}}`` (and
    ``page_commits`` where a kind's pages were measured on several commits); {} if none."""
    path = Path(path)
    if not path.exists():
        return {}
    data = json.loads(path.read_text())
    builds = data.get("builds") if isinstance(data, dict) else None
    if not isinstance(builds, dict):
        raise ValueError(f"{path} is not a timings file (no 'builds' object); "
                         "rewrite it with scripts/record_timings.py")
    return builds


def record(kind: str, pages: dict, commit: str, date: str, cores: int, total_s: float | None = None,
           path=TIMINGS_PATH, merge: bool = False) -> dict:
    """Store one build's page times under ``kind`` (replacing the previous build of that kind).

    With ``merge``, only the pages of this build are replaced and the others kept: a build that
    recomputed some pages from an empty cache (their code changed) and found the rest cached gives
    those pages' cold times.  Each page then keeps the commit it was measured on (``page_commits``), and
    the kind has no single wall-clock total unless ``total_s`` is given.
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {sorted(KINDS)}, got {kind!r}")
    if not pages or not all(isinstance(v, (int, float)) and v >= 0 for v in pages.values()):
        raise ValueError("pages must map each page to its non-negative execution seconds")
    builds = load(path)
    new = {k: round(float(v), 1) for k, v in pages.items()}
    entry = {"commit": str(commit), "date": str(date), "cores": int(cores),
             "total_s": None if total_s is None else float(total_s)}
    old = builds.get(kind)
    if merge and old is not None:
        if int(old["cores"]) != int(cores):
            raise ValueError(f"the {kind} times were measured on {old['cores']} cores, this build on {cores}: "
                             "record it without merge")
        commits = dict(old.get("page_commits") or {p: old["commit"] for p in old["pages"]})
        commits.update({p: str(commit) for p in new})
        entry["pages"] = dict(sorted((old["pages"] | new).items()))
        if len(set(commits.values())) > 1:
            entry["page_commits"] = dict(sorted(commits.items()))
    else:
        entry["pages"] = dict(sorted(new.items()))
    builds[kind] = entry
    Path(path).write_text(json.dumps({"builds": builds}, indent=1, sort_keys=True) + "\n")
    return builds


def format_seconds(s: float) -> str:
    """'40 s', '3.5 min', '1 h 12 min': the precision a reader plans with."""
    if s < 90:
        return f"{s:.0f} s"
    if s < 3600:
        m = s / 60
        return f"{m:.1f} min" if m < 10 else f"{m:.0f} min"
    h, m = divmod(round(s / 60), 60)
    return f"{h} h {m} min"


def _build_words(b: dict, page: str | None = None) -> str:
    """Which build: its commit (``page``'s own, where the pages were measured on several), date, cores."""
    commits = b.get("page_commits")
    if commits and page is None:
        c = "commits " + ", ".join(sorted({x[:7] for x in commits.values()}))
    else:
        c = f"commit {(commits or {}).get(page, b['commit'])[:7]}"
    return f"{c}, {b['date']}, {b['cores']} cores"


def run_time_note(page: str, builds: dict | None = None) -> str:
    """A chapter's run-time sentence (Markdown) from the recorded builds."""
    if not isinstance(page, str) or not page:
        raise ValueError("page must be a page's file stem, e.g. 'ch03_cascade_ndekf'")
    builds = load() if builds is None else builds
    parts = []
    for kind, words in KINDS.items():
        b = builds.get(kind)
        if b is None or page not in b.get("pages", {}):
            parts.append(f"not measured yet {words}")
        else:
            parts.append(f"**{format_seconds(b['pages'][page])}** {words} ({_build_words(b, page)})")
    return ("Run time of this page in the last measured builds of the whole book: " + "; ".join(parts)
            + ". The time from an empty cache is this page's own work; the pages before it in build order "
            "(the appendices, then Chapters 1 to 9) had already run.")


def glue_run_time(page: str, name: str = "run_time") -> str:
    """Glue :func:`run_time_note` of ``page`` as Markdown under ``name`` (a chapter's hidden cell)."""
    from IPython.display import Markdown
    from myst_nb import glue

    note = run_time_note(page)
    glue(name, Markdown(note), display=False)
    return note


def timing_rows(builds: dict | None = None) -> tuple[list, list]:
    """(header, rows) of a table of every page's times per kind, with a total row."""
    builds = load() if builds is None else builds
    kinds = [k for k in KINDS if k in builds]
    pages = sorted({p for k in kinds for p in builds[k]["pages"]})
    header = ["page"] + [f"{k} ({_build_words(builds[k])})" for k in kinds]
    rows = [[p] + [format_seconds(builds[k]["pages"][p]) if p in builds[k]["pages"] else "—" for k in kinds]
            for p in pages]
    rows.append(["all notebooks"] + [format_seconds(sum(builds[k]["pages"].values())) for k in kinds])
    rows.append(["whole build, wall clock"] + [format_seconds(builds[k]["total_s"]) if builds[k].get("total_s")
                                                is not None else "not measured" for k in kinds])
    return header, rows
