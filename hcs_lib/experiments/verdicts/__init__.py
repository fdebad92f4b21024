"""Verdicts: the book's judgements of the thesis's claims, computed rather than typed.

Every sentence of a chapter that says whether a claim of the thesis holds, or how our
numbers stand next to the thesis's, is glued from a :class:`Verdict` that a tested
function of the chapter's verdict module returns (:mod:`.ch03`, :mod:`.ch04`, :mod:`.ch07` of
this package, beside the experiment modules of the same names, which they never import
into: rewording a verdict leaves the cached results alone).  Those functions take the numbers the chapter has
already computed; they compute nothing expensive themselves.  Each chapter with claims on
Chapter 9's scoreboard judges them all at once, with its module's ``judge(results)``
(:func:`.ch05.judge`, ...), which calls those functions and returns ``{claim key: Verdict}``;
the generic :func:`verdict` (like :func:`estimate` for :class:`Estimate`) makes one verdict from
a yes/no and two texts.

A verdict in quick mode (:data:`hcs_lib.experiments.QUICK`, or ``quick=True``) is always
:data:`NOT_JUDGED` with ``holds=None``: shrunken experiments must not judge the thesis.

**The book's one decision rule** (:func:`decide`).  A claim is judged on a statistic computed
once per replicate of its experiment (a paired difference, a ratio, a share: one number per training
seed, stochastic drive, HMM and codebook seed, or trial), never on one draw or on a mean alone.
The claim "the statistic lies above (or below) a threshold" is put to the exact two-sided sign
test at 5 % (:func:`scipy.stats.binomtest`, replicates equal to the threshold left out):

* **holds** when significantly more replicates lie on the claim's side than on the other;
* **fails** when significantly more lie on the other side;
* **undecided** when the test cannot tell (the difference lies inside its uncertainty).

The interval printed beside the statistic's median is the sign test's own: the distribution-free
95 % confidence interval of the median from order statistics (:func:`median_interval`).  Without
ties, "holds" is exactly "the interval lies wholly on the claim's side".  It needs at least six
replicates that all agree (two-sided p = 2/64 = 0.031); with five or fewer nothing can be decided,
and the interval is unbounded.  A claim judged case by case (per subject, per run) is **partly**
when some cases hold and others do not (:func:`combine`, which names them).  A rate of rare events
is judged on the exact Poisson interval of its count (:func:`rate_interval`).  In quick mode every
outcome is "not judged".

A glued number of a judged quantity is an :class:`Estimate`: it reads as its median with its
interval, rounded to the interval's first significant digit (the second when that digit is 1 or
2, the convention of metrology's GUM; :func:`round_to_spread`), and it carries its replicates
to the build's record (display type :data:`RECORD_MIME`), where ``make compare`` reads them.
Numbers the prose gives together are :class:`Estimates` (labelled, each weighed on its own): a
range over the cases of each replicate is :func:`extremes`, a listing per kind is
:func:`estimates`; a count of events (drives that lost the road) is :func:`count`, with its exact
binomial interval.  A glued number without such an interval can only stay the same as printed, so
the ranges, counts and correlations the prose reads off replicated results carry one; what remains
bare (a count of subjects read off a table's means) is held as printed.  ``make
compare`` also holds each estimate's printing (scale, unit, whole numbers; an Estimates' form):
a change there is reported, never passed as a number within its spread.

This module imports nothing from the rest of the library but the quick flag, so that
the experiment modules can use it without tying their cached results to anything else.
"""
from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ... import _config

__all__ = ["NOT_JUDGED", "OUTCOMES", "LEVEL", "Verdict", "Estimate", "is_quick", "verdict", "not_judged", "relation",
           "listing", "spell", "compare", "tally", "median_interval", "rate_interval", "sign_test", "decide",
           "combine", "judge_replicates", "judge_cases", "round_to_spread", "estimate", "Estimates", "estimates",
           "extremes", "count"]

#: The display type under which a glued verdict or estimate carries its record (JSON text) to the build.
RECORD_MIME = "text/x-hcs-record+json"
#: The text of every verdict in quick mode.
NOT_JUDGED = "not judged in quick mode"
#: The four outcomes of a judged claim (and "not judged", quick mode's).
OUTCOMES = ("holds", "partly", "undecided", "fails")
_ALL_OUTCOMES = OUTCOMES + ("not judged",)
#: The confidence of every interval, and one minus the level of every test, of the book's verdicts.
LEVEL = 0.95


def _outcome_of(holds, text) -> str:
    if holds is True:
        return "holds"
    if holds is False:
        return "fails"
    return "not judged" if text == NOT_JUDGED else "undecided"


@dataclass(frozen=True, repr=False)
class Verdict:
    """A judgement and the figures it rests on.

    ``text``: a Markdown phrase for the prose (glued with ``{glue:md}``); ``outcome``: one of
    :data:`OUTCOMES` or "not judged" (quick mode); ``holds``: True exactly when the outcome is
    "holds", False for "fails" and "partly", None for "undecided" and "not judged" (kept for the
    callers that know two outcomes); ``figures``: the key numbers behind it.  Give ``holds`` or
    ``outcome``; the other follows.
    """

    text: str
    holds: bool | None = None
    figures: Mapping[str, Any] = field(default_factory=dict)
    outcome: str | None = None

    def __post_init__(self):
        if self.outcome is None:
            object.__setattr__(self, "outcome", _outcome_of(self.holds, self.text))
            return
        if self.outcome not in _ALL_OUTCOMES:
            raise ValueError(f"outcome must be one of {_ALL_OUTCOMES}, got {self.outcome!r}")
        holds = {"holds": True, "fails": False, "partly": False}.get(self.outcome)
        if self.holds is not None and self.holds is not holds:
            raise ValueError(f"holds={self.holds!r} contradicts outcome={self.outcome!r}")
        object.__setattr__(self, "holds", holds)

    def __str__(self) -> str:
        return self.text

    def __repr__(self) -> str:
        return f"Verdict({self.outcome}: {self.text!r})"

    def __getitem__(self, name):
        return self.figures[name]

    def _repr_markdown_(self) -> str:
        return self.text

    def estimates(self) -> dict:
        """Every :class:`Estimate` in ``figures`` (nested ones too), by its path ("estimates/Larry")."""
        out: dict = {}

        def walk(v, path):
            if isinstance(v, Estimate):
                out[path] = v
            elif isinstance(v, Mapping):
                for k, x in v.items():
                    walk(x, f"{path}/{k}" if path else str(k))
            elif isinstance(v, (list, tuple)):
                for i, x in enumerate(v):
                    walk(x, f"{path}/{i}")

        walk(self.figures, "")
        return out

    def record(self) -> dict:
        """What a build keeps of this verdict for ``make compare``: its outcome and its estimates."""
        return {"outcome": self.outcome, "estimates": {k: e.record() for k, e in self.estimates().items()}}

    def _repr_mimebundle_(self, include=None, exclude=None) -> dict:
        # a JSON string under a text type: a glue's mime types are prefixed, and nbformat wants a prefixed
        # type's value to be a string
        return {RECORD_MIME: json.dumps({"hcs_verdict": self.record()})}


def is_quick(quick: bool | None = None) -> bool:
    """``quick`` if given, else the library's quick flag (read at call time)."""
    return _config.QUICK if quick is None else bool(quick)


def not_judged(**figures) -> Verdict:
    """The quick-mode verdict: :data:`NOT_JUDGED`, ``holds=None``."""
    return Verdict(NOT_JUDGED, None, dict(figures))


def verdict(holds: bool | None, yes: str, no: str, *, undecided: str | None = None, quick: bool | None = None,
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
    """How several verdicts came out: "holds" only when all of them hold, else :func:`combine` of
    their outcomes.

    The text names the claims of each outcome (``"1 of 2 holds (claim 1); partly: claim 2"``).  In
    quick mode, or when any verdict was not judged, the tally is not judged either.
    """
    names = list(verdicts)
    by = {o: [n for n in names if verdicts[n].outcome == o] for o in _ALL_OUTCOMES}
    held = by["holds"]
    figures = dict(n_held=len(held), n=len(names), held=held, undecided=by["undecided"],
                   counts={o: len(v) for o, v in by.items()})
    if is_quick(quick):
        return not_judged(**figures)
    if by["not judged"]:
        return Verdict(f"{len(held)} of {len(names)} judged to hold; {listing(by['not judged'])} could not be judged",
                       None, figures)
    if len(held) == len(names):
        return Verdict(f"all {len(names)} hold", figures=figures, outcome="holds")
    verb = "holds" if len(held) == 1 else "hold"
    head = f"{len(held)} of {len(names)} {verb} ({listing(held)})" if held else f"none of the {len(names)} holds"
    rest = [f"{o}: {listing(by[o])}" for o in ("partly", "undecided", "fails") if by[o] and o != "fails"]
    text = "; ".join([head] + rest)
    return Verdict(text, figures=figures, outcome=combine({n: verdicts[n].outcome for n in names}))


# ------------------------------------------------------------------ the decision rule and its numbers

def _values(values, name: str = "values") -> np.ndarray:
    x = np.asarray(values, dtype=np.float64).ravel() if not np.iscomplexobj(values) else None
    if x is None:
        raise TypeError(f"{name} must be real numbers, got complex ones")
    if x.size == 0:
        raise ValueError(f"{name} is empty: give one number per replicate")
    if not np.all(np.isfinite(x)):
        raise ValueError(f"{name} must be finite (one number per replicate), got {x[~np.isfinite(x)][:3]}")
    return x


def median_interval(values, level: float = LEVEL) -> tuple:
    """The distribution-free ``level`` confidence interval of the median of ``values``: the order
    statistics (x_(k), x_(n+1-k)) with the largest k whose coverage 1 - 2 P(B <= k - 1), B ~ Bin(n, 1/2),
    is at least ``level`` (the interval of the sign test).  ``(-inf, inf)`` when even (min, max) covers
    less (n <= 5 at 95 %).  Returns (lo, hi, coverage)."""
    from scipy.stats import binom

    x = np.sort(_values(values))
    n = x.size
    if not 0 < level < 1:
        raise ValueError(f"level must lie in (0, 1), got {level!r}")
    k = 0
    while k + 1 <= (n + 1) // 2 and 1 - 2 * binom.cdf(k, n, 0.5) >= level:
        k += 1
    if k == 0:
        return -math.inf, math.inf, 1.0
    return float(x[k - 1]), float(x[n - k]), float(1 - 2 * binom.cdf(k - 1, n, 0.5))


def rate_interval(count: int, exposure: float, level: float = LEVEL) -> tuple:
    """The exact (Garwood) ``level`` interval of a Poisson rate: ``count`` events over ``exposure``
    (e.g. km).  Returns (rate, lo, hi)."""
    from scipy.stats import chi2

    if isinstance(count, bool) or int(count) != count or count < 0:
        raise ValueError(f"count must be a non-negative integer, got {count!r}")
    if not (exposure > 0 and np.isfinite(exposure)):
        raise ValueError(f"exposure must be positive and finite, got {exposure!r}")
    a = 1 - level
    lo = 0.0 if count == 0 else chi2.ppf(a / 2, 2 * count) / 2
    hi = chi2.ppf(1 - a / 2, 2 * count + 2) / 2
    return count / exposure, float(lo / exposure), float(hi / exposure)


def sign_test(values, threshold: float = 0.0, side: str = ">") -> dict:
    """The exact two-sided sign test of "``values`` lie ``side`` ``threshold``" (side ">" or "<").

    Returns ``n_for`` (replicates on the claim's side), ``n_against``, ``n_ties`` (equal to the
    threshold, left out) and ``p`` (:func:`scipy.stats.binomtest`; 1 when every replicate ties).
    """
    from scipy.stats import binomtest

    if side not in (">", "<"):
        raise ValueError(f"side must be '>' or '<', got {side!r}")
    x = _values(values)
    if not np.isfinite(threshold):
        raise ValueError(f"threshold must be finite, got {threshold!r}")
    d = (x - threshold) if side == ">" else (threshold - x)
    n_for, n_against = int(np.sum(d > 0)), int(np.sum(d < 0))
    m = n_for + n_against
    p = float(binomtest(n_for, m, 0.5).pvalue) if m else 1.0
    return {"n_for": n_for, "n_against": n_against, "n_ties": int(x.size - m), "p": p}


def decide(values, threshold: float = 0.0, side: str = ">", level: float = LEVEL) -> str:
    """The book's rule: "holds", "fails" or "undecided" for the claim "``values`` lie ``side``
    ``threshold``" (one value per replicate), by :func:`sign_test` at 1 - ``level``."""
    t = sign_test(values, threshold, side)
    if t["p"] < 1 - level:
        return "holds" if t["n_for"] > t["n_against"] else "fails"
    return "undecided"


def round_to_spread(value: float, spread: float) -> tuple:
    """The decimals that ``spread`` justifies for ``value`` (GUM: the spread's first significant
    digit, its second when that digit is 1 or 2).  Returns (decimals, text of value); a spread of 0
    or not finite keeps three significant digits."""
    value = float(value)
    if not np.isfinite(value):
        raise ValueError(f"value must be finite, got {value!r}")
    if not (np.isfinite(spread) and spread > 0):
        txt = f"{value:.3g}"
        return None, ("0" if txt in ("-0", "0") else txt)
    mant, _, exp = f"{spread:.1e}".partition("e")      # the spread's first digit and exponent, exactly
    e, lead = int(exp), int(mant[0])
    dec = -(e - 1) if lead < 3 else -e
    txt = f"{round(value, dec):.{max(dec, 0)}f}"
    return dec, (txt[1:] if txt.startswith("-") and txt.strip("-0.") == "" else txt)


def _fmt_at(x: float, dec) -> str:
    if dec is None:
        return f"{x:.3g}"
    txt = f"{round(x, dec):.{max(dec, 0)}f}"
    return txt[1:] if txt.startswith("-") and txt.strip("-0.") == "" else txt


@dataclass(frozen=True, repr=False)
class Estimate:
    """A judged number over its replicates: the median, the distribution-free interval of the median
    (:func:`median_interval`), and the replicates themselves.  ``str``/Markdown: "3.1 [2.4, 3.9]",
    rounded by :func:`round_to_spread` to the interval's half-width; ``scale`` multiplies what is
    printed (100 for a per cent), ``unit`` follows it."""

    values: tuple
    median: float
    lo: float
    hi: float
    coverage: float
    scale: float = 1.0
    unit: str = ""
    #: a count (:func:`count`): printed as whole numbers, the interval widened to the integers around it
    integer: bool = False

    @property
    def n(self) -> int:
        return len(self.values)

    @property
    def spread(self) -> float:
        """Half the interval's width (inf when the replicates are too few for an interval)."""
        return (self.hi - self.lo) / 2

    def text(self) -> str:
        s = self.scale
        if self.integer:
            med = s * self.median
            med = f"{med:.0f}" if med == round(med) else f"{med:.1f}"
            if not np.isfinite(self.spread):
                body = _minus(f"{med} ({spell(self.n)} replicates: too few for an interval)")
            else:
                lo, hi = f"{math.floor(s * self.lo + 1e-9):.0f}", f"{math.ceil(s * self.hi - 1e-9):.0f}"
                body = _minus(f"{med} [{lo}, {hi}]" if (lo, hi) != (med, med) else med)
            return f"{body} {self.unit}" if self.unit else body
        if not np.isfinite(self.spread):
            dec, med = round_to_spread(s * self.median, 0.0)
            body = f"{_minus(med)} ({spell(self.n)} replicates: too few for an interval)"
        else:
            dec, med = round_to_spread(s * self.median, s * self.spread)
            lo, hi = _fmt_at(s * self.lo, dec), _fmt_at(s * self.hi, dec)
            body = f"{_minus(med)} [{_minus(lo)}, {_minus(hi)}]" if lo != hi else _minus(med)
        return f"{body} {self.unit}" if self.unit else body

    def __str__(self) -> str:
        return self.text()

    def __repr__(self) -> str:
        return f"Estimate({self.text()}, n={self.n})"

    def _repr_markdown_(self) -> str:
        return self.text()

    def record(self) -> dict:
        """The numbers ``make compare`` weighs: median, interval, coverage, replicates."""
        fin = lambda x: x if np.isfinite(x) else ("inf" if x > 0 else "-inf")   # noqa: E731  (JSON has no inf)
        return {"median": self.median, "lo": fin(self.lo), "hi": fin(self.hi), "coverage": self.coverage,
                "n": self.n, "scale": self.scale, "unit": self.unit, "integer": self.integer,
                "values": list(self.values)}

    def _repr_mimebundle_(self, include=None, exclude=None) -> dict:
        return {RECORD_MIME: json.dumps({"hcs_estimate": self.record()})}

    def __float__(self) -> float:
        return float(self.median)


def estimate(values, scale: float = 1.0, unit: str = "", integer: bool = False) -> Estimate:
    """The :class:`Estimate` of ``values`` (one number per replicate); ``integer``: the values are
    counts, printed as whole numbers."""
    x = _values(values)
    if integer and not np.all(x == np.round(x)):
        raise ValueError("integer=True needs whole-number values (counts)")
    lo, hi, cov = median_interval(x)
    return Estimate(tuple(float(v) for v in x), float(np.median(x)), lo, hi, cov, float(scale), unit, bool(integer))


def count(events, level: float = LEVEL, unit: str = "") -> Estimate:
    """How many of ``events`` (one yes/no per trial, e.g. "this drive lost the road") happened, as an
    :class:`Estimate`: its centre is the count and its interval the exact binomial (Clopper-Pearson)
    ``level`` interval of the count over ``len(events)`` trials, printed as whole numbers (16 of 40
    drives: "16 [9, 23]")."""
    from scipy.stats import binomtest

    x = np.asarray(events)
    if x.dtype != bool:
        raise TypeError(f"events must be booleans (one per trial), got dtype {x.dtype}")
    x = x.ravel()
    if x.size == 0:
        raise ValueError("events is empty: a count needs at least one trial")
    if not 0 < level < 1:
        raise ValueError(f"level must lie in (0, 1), got {level!r}")
    k, n = int(x.sum()), int(x.size)
    ci = binomtest(k, n).proportion_ci(confidence_level=level, method="exact")
    return Estimate(tuple(float(v) for v in x), float(k), float(n * ci.low), float(n * ci.high), float(level),
                    1.0, unit, integer=True)


@dataclass(frozen=True, repr=False)
class Estimates:
    """Several labelled :class:`Estimate` glued as one value: printed as ``form`` per item (with
    ``{label}`` and ``{value}``) joined by ``sep``, e.g. "Cq 16 [9, 23], Ck 3 [0, 9]"; ``make
    compare`` weighs each item against its own spread (display type :data:`RECORD_MIME`)."""

    items: tuple
    form: str = "{label} {value}"
    sep: str = ", "

    def __post_init__(self):
        labels = [lab for lab, _ in self.items]
        if not labels or len(set(labels)) != len(labels):
            raise ValueError(f"Estimates needs one or more items with distinct labels, got {labels}")
        bad = [lab for lab, e in self.items if not isinstance(e, Estimate)]
        if bad:
            raise TypeError(f"every item of Estimates must be an Estimate; not for {bad}")

    def __getitem__(self, label: str) -> Estimate:
        return dict(self.items)[label]

    def text(self) -> str:
        return self.sep.join(self.form.format(label=lab, value=e.text()) for lab, e in self.items)

    __str__ = _repr_markdown_ = text

    def __repr__(self) -> str:
        return f"Estimates({self.text()})"

    def record(self) -> dict:
        return {lab: e.record() for lab, e in self.items}

    def _repr_mimebundle_(self, include=None, exclude=None) -> dict:
        return {RECORD_MIME: json.dumps({"hcs_estimates": self.record(), "form": [self.form, self.sep]})}


def estimates(items: Mapping[str, Estimate], form: str = "{label} {value}", sep: str = ", ") -> Estimates:
    """The :class:`Estimates` of ``items`` (label -> :class:`Estimate`, in order)."""
    return Estimates(tuple(items.items()), form, sep)


def extremes(table, scale: float = 1.0, unit: str = "") -> Estimates:
    """The lowest and the highest entry of each replicate, over its cases: ``table`` (replicate,
    case), e.g. each training seed's σ for four subjects.  Printed "0.39 [0.37, 0.41] to 0.48 [0.46,
    0.50]": the median over the replicates of each one's lowest case, and of its highest."""
    if np.iscomplexobj(table):
        raise TypeError("table must hold real numbers, got complex ones")
    x = np.asarray(table, dtype=float)
    if x.ndim != 2 or 0 in x.shape:
        raise ValueError(f"table must be 2-D (replicate, case) and non-empty, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError("table holds a NaN or an infinity")
    return Estimates((("lowest", estimate(x.min(axis=1), scale, unit)),
                      ("highest", estimate(x.max(axis=1), scale, unit))), "{value}", " to ")


def _minus(number: str) -> str:
    """A printed number with the typographic minus sign (−), as the book's prose writes it."""
    return number.replace("-", "\u2212")


def _threshold_text(side: str, threshold: float, scale: float, unit: str) -> str:
    t = f"{scale * threshold:g}"
    return f"{'above' if side == '>' else 'below'} {t}" + (f" {unit}" if unit else "")


def judge_replicates(values, threshold: float = 0.0, side: str = ">", *, what: str, scale: float = 1.0,
                     unit: str = "", quick: bool | None = None, **figures) -> Verdict:
    """A claim on one statistic over its replicates, by :func:`decide`.

    The text: "holds: ``what`` 3.1 [2.4, 3.9], 10 of 10 replicates above 2" (the outcome, the
    statistic's :class:`Estimate`, and the count behind the sign test).  ``figures`` gets
    ``estimate``, ``test`` and the caller's extras.
    """
    est = estimate(values, scale, unit)
    t = sign_test(est.values, threshold, side)
    figures = dict(figures, estimate=est, test=t, threshold=float(threshold), side=side)
    if is_quick(quick):
        return not_judged(**figures)
    outcome = decide(est.values, threshold, side)
    n_used = t["n_for"] + t["n_against"]
    where = _threshold_text(side, threshold, scale, unit)
    if t["n_ties"]:          # every replicate counted: those for, against, and on the threshold
        count = (f"{t['n_for']} of {n_used + t['n_ties']} replicates {where}, {t['n_against']} "
                 f"{'below' if side == '>' else 'above'} it and {t['n_ties']} equal to it")
    else:
        count = f"{t['n_for']} of {n_used} replicates {where}"
    return Verdict(f"{outcome}: {what} {est}, {count}", figures=figures, outcome=outcome)


def combine(outcomes: Mapping[str, str]) -> str:
    """One outcome from the outcomes of several cases of one claim (e.g. one per subject).

    Every case the same: that outcome.  Some hold and some do not: "partly".  None holds: "fails"
    if any case fails, else "undecided".
    """
    vals = list(outcomes.values())
    if not vals:
        raise ValueError("no case to combine")
    bad = [v for v in vals if v not in OUTCOMES]
    if bad:
        raise ValueError(f"every case's outcome must be one of {OUTCOMES}, got {bad}")
    if len(set(vals)) == 1:
        return vals[0]
    if "holds" in vals:
        return "partly"
    return "fails" if "fails" in vals else "undecided"


def judge_cases(cases: Mapping[str, object], threshold: float = 0.0, side: str = ">", *, what: str,
                case: str = "subject", scale: float = 1.0, unit: str = "", quick: bool | None = None,
                **figures) -> Verdict:
    """A claim judged case by case (``cases``: name -> one value per replicate) and combined (:func:`combine`).

    Each case is decided by :func:`decide`; the text gives the overall outcome and, per outcome,
    which cases and their estimates: "partly: ``what`` holds for Larry 3.1 [2.4, 3.9] and Moe …;
    undecided for Harpo 1.9 [1.2, 2.6]".
    """
    if not cases:
        raise ValueError(f"give at least one {case}")
    ests = {n: estimate(v, scale, unit) for n, v in cases.items()}
    each = {n: decide(e.values, threshold, side) for n, e in ests.items()}
    figures = dict(figures, estimates=ests, outcomes=each, threshold=float(threshold), side=side,
                   n_holds=sum(o == "holds" for o in each.values()), n=len(each))
    if is_quick(quick):
        return not_judged(**figures)
    outcome = combine(each)
    thr = _threshold_text(side, threshold, scale, unit)
    if outcome != "partly" and len(set(each.values())) == 1:
        word = {"holds": "for every", "fails": "for no", "undecided": "undecided for every"}[outcome]
        lead = f"{outcome}: {what} {thr} {word} {case}" if outcome != "undecided" else \
            f"undecided: {what} {thr} for no {case} beyond its uncertainty"
        return Verdict(f"{lead} ({listing(f'{n} {e}' for n, e in ests.items())})", figures=figures, outcome=outcome)
    parts = []
    for o in ("holds", "undecided", "fails"):
        names = [n for n in each if each[n] == o]
        if names:
            parts.append(f"{o} for {listing(f'{n} {ests[n]}' for n in names)}")
    return Verdict(f"{outcome}: {what} {thr} — " + "; ".join(parts), figures=figures, outcome=outcome)


def conjunction(parts: Mapping[str, Verdict], *, quick: bool | None = None) -> Verdict:
    """A claim made of several parts (e.g. "faster *and* more reliably"), each a judged :class:`Verdict`:
    its outcome is :func:`combine` of theirs; the text names each part's outcome and numbers."""
    if not parts:
        raise ValueError("give at least one part")
    figures = {"parts": {k: v.outcome for k, v in parts.items()}, "of": {k: dict(v.figures) for k, v in parts.items()}}
    if is_quick(quick) or any(v.outcome == "not judged" for v in parts.values()):
        return not_judged(**figures)
    outcome = combine({k: v.outcome for k, v in parts.items()})
    return Verdict(f"{outcome} — " + "; ".join(_part_text(k, v) for k, v in parts.items()), figures=figures,
                   outcome=outcome)


#: How a part of a claim reads with its outcome: "faster holds (…)", "steadier is undecided (…)".
_PART_VERB = {"holds": "holds", "fails": "fails", "partly": "holds in part", "undecided": "is undecided"}


def _part_text(name: str, v: Verdict) -> str:
    """One part of a :func:`conjunction`: its name, its outcome as a verb, and its figures in brackets
    (rather than a chain of colons, "faster: holds: ...")."""
    lead = f"{v.outcome}: "
    if v.text.startswith(lead):
        return f"{name} {_PART_VERB[v.outcome]} ({v.text[len(lead):]})"
    return f"{name}: {v.text}"


__all__ += ["conjunction"]


def judge_share(indicator, what: str, *, quick: bool | None = None, **figures) -> Verdict:
    """A claim about most cases, one 1/0 per case: by :func:`decide`, holds when significantly more than
    half are 1, fails when significantly fewer.  The text: "holds: ``what`` in 10 of 10 (sign test p = 0.002)"."""
    x = _values(indicator, "indicator")
    t = sign_test(x, 0.5, ">")
    figures = dict(figures, test=t, n=int(x.size), k=int(np.sum(x > 0.5)))
    if is_quick(quick):
        return not_judged(**figures)
    outcome = decide(x, 0.5, ">")
    return Verdict(f"{outcome}: {what} in {figures['k']} of {x.size} (sign test p = {t['p']:.2g})", figures=figures,
                   outcome=outcome)


__all__ += ["judge_share"]


def need(results: Mapping, keys, who: str) -> tuple:
    """The values of ``keys`` in a chapter's ``results`` (for its verdict module's ``judge``), in order;
    a :class:`KeyError` naming every missing key (and ``who`` needs it) when some are absent."""
    if not isinstance(results, Mapping):
        raise TypeError(f"{who} takes a mapping of the chapter's results, got {type(results).__name__}")
    missing = [k for k in keys if k not in results]
    if missing:
        raise KeyError(f"{who} needs the results {', '.join(map(repr, missing))} (see its docstring); "
                       f"got {sorted(map(str, results))}")
    return tuple(results[k] for k in keys)


__all__ += ["need"]
