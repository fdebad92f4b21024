"""Verdicts: the book's judgements of the thesis's claims, computed rather than typed.

Every sentence of a chapter that says whether a claim of the thesis holds, or how our
numbers stand next to the thesis's, is glued from a :class:`Verdict` that a tested
function of the chapter's verdict module returns (:mod:`.ch03`, :mod:`.ch04`, :mod:`.ch07` of
this package, beside the experiment modules of the same names, which they never import
into: rewording a verdict leaves the cached results alone).  Those functions take the numbers the chapter has
already computed; they compute nothing expensive themselves.

A verdict in quick mode (:data:`hcs_lib.experiments.QUICK`, or ``quick=True``) is always
:data:`NOT_JUDGED` with ``holds=None``: shrunken experiments must not judge the thesis.

This module imports nothing from the rest of the library but the quick flag, so that
the experiment modules can use it without tying their cached results to anything else.
"""
from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

from ... import _config

__all__ = ["NOT_JUDGED", "Verdict", "is_quick", "judge", "not_judged", "relation", "listing", "spell", "compare",
           "tally"]

#: The text of every verdict in quick mode.
NOT_JUDGED = "not judged in quick mode"


@dataclass(frozen=True)
class Verdict:
    """A judgement and the figures it rests on.

    ``text``: a Markdown phrase for the prose (glued with ``{glue:md}``); ``holds``: True when
    the claim holds, False when it does not, None when it was not judged (quick mode) or
    cannot be judged from the numbers given; ``figures``: the key numbers behind it.
    """

    text: str
    holds: bool | None
    figures: Mapping[str, Any] = field(default_factory=dict)

    def __str__(self) -> str:
        return self.text

    def __getitem__(self, name):
        return self.figures[name]

    def _repr_markdown_(self) -> str:
        return self.text


def is_quick(quick: bool | None = None) -> bool:
    """``quick`` if given, else the library's quick flag (read at call time)."""
    return _config.QUICK if quick is None else bool(quick)


def not_judged(**figures) -> Verdict:
    """The quick-mode verdict: :data:`NOT_JUDGED`, ``holds=None``."""
    return Verdict(NOT_JUDGED, None, dict(figures))


def judge(holds: bool | None, yes: str, no: str, *, undecided: str | None = None, quick: bool | None = None,
          **figures) -> Verdict:
    """The verdict ``yes`` when ``holds`` is true, ``no`` when it is false.

    ``yes``, ``no`` and ``undecided`` are format strings filled in from ``figures``
    (``"{n} of {total}"``).  ``holds=None`` gives ``undecided`` (required then) with
    ``holds=None``.  In quick mode (``quick``, default the library's flag) the verdict
    is :data:`NOT_JUDGED` whatever ``holds`` is.
    """
    if is_quick(quick):
        return not_judged(**figures)
    if holds is None:
        if undecided is None:
            raise ValueError("holds is None but no 'undecided' text was given")
        return Verdict(undecided.format(**figures), None, dict(figures))
    holds = bool(holds)
    return Verdict((yes if holds else no).format(**figures), holds, dict(figures))


def relation(ours: float, theirs: float, rel_tol: float = 0.0, words=("lower", "within", "higher")) -> str:
    """How ``ours`` stands to ``theirs``: ``words[0]`` below ``theirs * (1 - rel_tol)``,
    ``words[2]`` above ``theirs * (1 + rel_tol)``, ``words[1]`` in between (inclusive)."""
    if not rel_tol >= 0:
        raise ValueError("rel_tol must be >= 0")
    lo, hi = theirs * (1 - rel_tol), theirs * (1 + rel_tol)
    lo, hi = min(lo, hi), max(lo, hi)
    if ours < lo:
        return words[0]
    if ours > hi:
        return words[2]
    return words[1]


_WORDS = ("no", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten", "eleven", "twelve")


def spell(n: int) -> str:
    """``n`` in words up to twelve (``"four"``), in digits beyond."""
    n = int(n)
    return _WORDS[n] if 0 <= n < len(_WORDS) else str(n)


def listing(items: Iterable, none: str = "none") -> str:
    """``"a"``, ``"a and b"``, ``"a, b and c"``; ``none`` for no items."""
    items = [str(i) for i in items]
    if not items:
        return none
    if len(items) == 1:
        return items[0]
    return ", ".join(items[:-1]) + " and " + items[-1]


def compare(ours: Mapping[str, float], theirs: Mapping[str, float | None], *, rel_tol: float = 0.0,
            words=("lower", "within", "higher"), item: str = "{name}", group: str = "{word} {names}",
            quick: bool | None = None) -> Verdict:
    """Set our numbers beside the thesis's, item by item: holds when every item is ``within``.

    Each name of ``ours`` that ``theirs`` has a number for (None: no entry, skipped) falls
    under one of ``words`` by :func:`relation` with ``rel_tol``; the text lists the groups
    in the order their first item appears, each as ``group`` (fields ``word``, ``names``),
    every item rendered by ``item`` (fields ``name``, ``ours``, ``theirs``).
    """
    pairs = {n: (float(o), float(theirs[n])) for n, o in ours.items() if theirs.get(n) is not None}
    if not pairs:
        raise ValueError("no item has a number on both sides")
    rel = {n: relation(o, t, rel_tol, words) for n, (o, t) in pairs.items()}
    figures = dict(relation=rel, ours={n: o for n, (o, _) in pairs.items()},
                   theirs={n: t for n, (_, t) in pairs.items()}, n_within=sum(r == words[1] for r in rel.values()),
                   n=len(rel))
    if is_quick(quick):
        return not_judged(**figures)
    groups: dict = {}
    for n, r in rel.items():
        groups.setdefault(r, []).append(item.format(name=n, ours=pairs[n][0], theirs=pairs[n][1]))
    text = "; ".join(group.format(word=w, names=listing(g)) for w, g in groups.items())
    return Verdict(text, figures["n_within"] == figures["n"], figures)


def tally(verdicts: Mapping[str, Verdict], *, quick: bool | None = None) -> Verdict:
    """How many of several verdicts hold: ``holds`` only when all of them do.

    The text names the claims that hold (``"2 of 4 hold (claim 1 and claim 3)"``).  In
    quick mode, or when any verdict was not judged, the tally is not judged either.
    """
    names = list(verdicts)
    held = [n for n in names if verdicts[n].holds is True]
    undecided = [n for n in names if verdicts[n].holds is None]
    figures = dict(n_held=len(held), n=len(names), held=held, undecided=undecided)
    if is_quick(quick):
        return not_judged(**figures)
    which = f" ({listing(held)})" if held else ""
    if undecided:
        return Verdict(f"{len(held)} of {len(names)} judged to hold{which}; {listing(undecided)} could not be judged",
                       None, figures)
    if len(held) == len(names):
        return Verdict(f"all {len(names)} hold", True, figures)
    verb = "holds" if len(held) == 1 else "hold"
    return Verdict(f"{len(held)} of {len(names)} {verb}{which}" if held else f"none of the {len(names)} holds",
                   False, figures)
