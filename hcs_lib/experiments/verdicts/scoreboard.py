"""The scoreboard of Chapter 9: every headline claim of the thesis with the verdict its chapter computed.

Each chapter that judges a claim of :data:`CLAIMS` hands its :class:`~.Verdict` objects, with
a short line of the numbers behind each, to :func:`record` as it executes; the record is a
small JSON file beside the cache (one per chapter and per mode, quick or full).  Chapter 9
reads them back with :func:`entries` and lays them out with :func:`board`.  Nothing is retyped
and nothing is recomputed here: a verdict on the board is the one the chapter glued into its
own prose, produced by the same tested function from the same numbers.

A record carries the fingerprint of what produced it (the chapter's source file and the
library's code).  A claim whose chapter has no record, or only one from other code, shows as
*pending* ("not yet computed by this build"), never as holding.  In a ``make book`` every
chapter runs before Chapter 9, so every record is fresh.

A chapter judges its claims once, with its verdict module's ``judge(results)`` (e.g.
:func:`.ch05.judge`), which returns them keyed as in :data:`CLAIMS`; it glues each and records
that same dict here.
"""
from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ... import _cache, _config
from . import Estimate, Verdict

__all__ = ["Claim", "CLAIMS", "Entry", "record", "entries", "board", "board_counts",
           "record_path", "record_robustness", "robustness_path", "perturbed_outcomes", "claim_records",
           "shift_ratio"]


@dataclass(frozen=True)
class Claim:
    """A headline claim: ``key`` (``"ch4.claim1"``), the ``chapter`` file that judges it, where the
    thesis makes it, the claim in the book's words, and ``kind`` ("thesis" or "modern": a
    modern baseline set against the thesis's method)."""

    key: str
    chapter: str
    where: str
    statement: str
    kind: str = "thesis"


_C3, _C4, _C5, _C6, _C7, _C8, _C9, _CB = (
    "ch03_cascade_ndekf", "ch04_continuous_hcs", "ch05_discontinuous_hcs", "ch06_model_validation",
    "ch07_human_to_human", "ch08_human_to_model", "ch09_conclusion", "appB_hmm_training")

#: Every claim on the board, in the order of the thesis.
CLAIMS = (
    Claim("ch3.ck_fk", _C3, "Table 3-2", "Cascade/NDEKF (Ck) learns the benchmark functions with lower error than "
                                         "a fixed network trained by NDEKF (Fk)"),
    Claim("ch3.ck_cq", _C3, "Table 3-2", "Ck learns them with lower error than cascade/quickprop (Cq)"),
    Claim("ch4.claim1", _C4, "section 4.7, claim 1", "Ck converges faster and more reliably than Cq "
                                                     "(Cq needs many more epochs)"),
    Claim("ch4.claim2", _C4, "section 4.7, claim 2", "Ck models of human driving are stable over a wider "
                                                     "range of curves and speeds than Cq models"),
    Claim("ch4.claim3", _C4, "section 4.7, claim 3", "Once the input history k ≥ 3, the input "
                                                     "representation matters little"),
    Claim("ch4.claim4", _C4, "section 4.8", "Continuous models cannot reproduce the human's gas/brake switching"),
    Claim("ch5.modification", _C5, "section 5.2.4", "Without the prior modifications 5-25/5-26 the hybrid "
                                                    "controller is unstable"),
    Claim("ch5.curve", _C5, "Figs 5-7..5-10", "The hybrid models take the 150 m curve within 2.5 % of "
                                              "their humans' time"),
    Claim("ch5.stability", _C5, "section 5.3", "Hybrid models are less stable than linear Ck models"),
    Claim("ch5.observables", _C5, "section 5.1.3", "Single-state, single-observable HMMs serve the pedal "
                                                   "better than richer ones"),
    Claim("ch5.vmin", _C5, "eq 5-27", "The v_min rule fires about once per 20 km"),
    Claim("ch6.dynamics", _C6, "Tables 6-1/6-2, Fig. 6-1", "Models with one training error can have "
                                                           "different dynamics (dominant poles)"),
    Claim("ch6.correlation", _C6, "Fig. 6-2", "The steering model with the lower training error (Γ₂, its own "
                                              "past steering) is the one that cannot drive"),
    Claim("ch7.identification", _C7, "Tables 7-4..7-9", "σ tells the six drivers apart"),
    Claim("ch7.ranking", _C7, "section 7.4", "σ groups a driver's data better than the Bayes classifier, "
                                             "the spectral measure and the one-sided measure"),
    Claim("ch7.history", _C7, "section 7.3.1", "A time history does not rescue the Bayes classifier"),
    Claim("ch7.drift", _C7, "Table 7-14", "σ detects the drift of a driver's practice"),
    Claim("ch7.real", _C7, "section 7.6", "On real data (spoken vowels) the HMM classifier performs "
                                          "in the published range"),
    Claim("ch7.preprocessing", _C7, "Fig. 7-6", "The spectral preprocessing of eq 7-6 helps σ discriminate"),
    Claim("ch7.states", _C7, "Fig. 7-7", "More HMM states n_s help σ discriminate"),
    Claim("ch8.continuous", _C8, "Table 8-1", "Hybrid models resemble their humans far more than Cq and Ck models"),
    Claim("ch8.self", _C8, "Table 8-1", "Hybrid models approach the humans' self-similarity"),
    Claim("ch8.priors", _C8, "eqs 8-3/8-4", "The hybrid model's statistical models matter: the priors alone "
                                            "resemble the human less"),
    Claim("ch8.table2", _C8, "Table 8-2", "Each hybrid model resembles its own human most"),
    Claim("ch8.table3", _C8, "Table 8-3", "Ck models need not resemble their own human most"),
    Claim("ch8.best_k", _C8, "Fig. 8-3", "An input history of k = 3 is enough for the hybrid models"),
    Claim("ch9.spsa", _C9, "section 9.2", "SPSA improves a learned model against a task criterion, on held-out "
                                          "curves too"),
    Claim("ch9.fidelity", _C9, "section 9.2", "Optimising a model for the task costs it fidelity to its human (σ)"),
    Claim("ch9.monitor", _C9, "section 9.2", "σ over a moving window detects a change of driver in time, "
                                             "without false alarms"),
    Claim("appB.baum_welch", _CB, "eqs B-30..B-35", "The printed multi-sequence Baum-Welch equations need the "
                                                    "correction; the corrected ones never lower the likelihood"),
    Claim("ch3.modern", _C3, "Table 3-2", "An MLP (Adam, L-BFGS) against Ck on the benchmark functions",
          "modern"),
    Claim("ch4.mlp", _C4, "section 4.5", "A behaviour-cloning MLP against Ck/Cq as a driver model "
                                         "(test RMS)", "modern"),
    Claim("ch5.bc", _C5, "section 5.4", "Behaviour cloning (softmax MLP over the eight actions) against the "
                                        "HMM/VQ pedal (keeping road #5)", "modern"),
    Claim("ch7.dtw", _C7, "section 7.3", "Nearest-neighbour DTW against σ at telling drivers apart", "modern"),
    Claim("ch8.bc", _C8, "Table 8-1", "Behaviour cloning against the hybrid model in σ to the human", "modern"),
)
_BY_KEY = {c.key: c for c in CLAIMS}


@dataclass(frozen=True)
class Entry:
    """A claim's place on the board: ``status`` is an outcome ("holds", "partly", "undecided",
    "fails"), "not judged" or "pending"; ``robust`` says whether its outcome survives a
    rounding-level perturbation of the book's inputs (Chapter 9's robustness section): "yes",
    "no (holds → undecided)", or "not measured"."""

    claim: Claim
    status: str
    text: str
    evidence: str
    robust: str = "not measured"


def _mode() -> str:
    """"quick" or "full"; the robustness check's perturbed build (HCS_PERTURB) keeps its own records."""
    base = "quick" if _config.QUICK else "full"
    eps = _cache.perturbation()
    return f"{base}-perturbed-{eps:g}" if eps else base


def claim_records() -> dict:
    """This build's record of every claim (claim key -> outcome, estimates, text), from fresh records only."""
    out = {}
    for c in {c.chapter for c in CLAIMS}:
        path = record_path(c)
        if path.exists():
            body = json.loads(path.read_text())
            if body.get("fingerprint") == _fingerprint(c):
                out.update(body["claims"])
    return out


def shift_ratio(before: Mapping, after: Mapping) -> float:
    """The largest move of a claim's estimates between two records, in units of the before record's
    spread (half its interval); 0 when nothing moved, inf when an estimate with no spread moved."""
    worst = 0.0
    for path, a in before.get("estimates", {}).items():
        b = after.get("estimates", {}).get(path)
        if b is None:
            continue
        move = abs(float(b["median"]) - float(a["median"]))
        spread = (float(a["hi"]) - float(a["lo"])) / 2
        if move > 0:
            worst = max(worst, move / spread if spread > 0 else float("inf"))
    return worst


def perturbed_outcomes(eps: float = 1e-12) -> dict | None:
    """Each claim's outcome in the build whose inputs were perturbed by ``eps`` (claim key -> outcome),
    from that build's records (made with this code), or None when there is no such build."""
    base = "quick" if _config.QUICK else "full"
    folder = _cache.cache_dir() / "scoreboard" / f"{base}-perturbed-{eps:g}"
    if not folder.is_dir():
        return None
    out = {}
    for c in {c.chapter for c in CLAIMS}:
        path = folder / f"{c}.json"
        if not path.exists():
            continue
        body = json.loads(path.read_text())
        fp = body.get("fingerprint", {})
        if fp.get("library") != _cache.library_hash() or fp.get("source") != _source_hash(c):
            continue
        out.update({k: {"outcome": r.get("outcome"), "estimates": r.get("estimates", {})}
                    for k, r in body["claims"].items()})
    return out or None


def record_path(chapter: str) -> Path:
    """Where ``chapter``'s record lives (under the cache folder, per mode)."""
    return _cache.cache_dir() / "scoreboard" / _mode() / f"{chapter}.json"


def _source_hash(chapter: str) -> str | None:
    path = Path(__file__).resolve().parents[3] / "chapters" / f"{chapter}.md"
    return hashlib.sha256(path.read_bytes()).hexdigest() if path.exists() else None


def _fingerprint(chapter: str) -> dict:
    return {"source": _source_hash(chapter), "library": _cache.library_hash(), "mode": _mode()}


def _plain(v):
    if isinstance(v, Estimate):
        return v.record()
    if isinstance(v, Mapping):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple, np.ndarray)):
        return [_plain(x) for x in v]
    if isinstance(v, (np.bool_, bool)):
        return bool(v)
    if isinstance(v, (np.integer, int)):
        return int(v)
    if isinstance(v, (np.floating, float)):
        return float(v) if np.isfinite(v) else str(v)
    return str(v)


def record(chapter: str, verdicts: Mapping[str, Verdict], evidence: Mapping[str, str] | None = None) -> Path:
    """Record ``chapter``'s verdicts on its claims of :data:`CLAIMS` (keys as there), each with an
    optional ``evidence`` line (the key numbers, formatted by the chapter from its results).

    Every claim of :data:`CLAIMS` that belongs to ``chapter`` must be given; the record replaces
    the chapter's previous one.  Returns the path written.
    """
    mine = [c.key for c in CLAIMS if c.chapter == chapter]
    if not mine:
        raise ValueError(f"no claim of the scoreboard belongs to {chapter!r}; chapters with claims: "
                         f"{sorted({c.chapter for c in CLAIMS})}")
    evidence = dict(evidence or {})
    unknown = sorted(set(verdicts) - set(mine)) + sorted(set(evidence) - set(mine))
    if unknown:
        raise ValueError(f"{unknown} are not claims of {chapter} (its claims: {mine})")
    missing = [k for k in mine if k not in verdicts]
    if missing:
        raise ValueError(f"{chapter} must record all its claims; missing {missing}")
    for k, v in verdicts.items():
        if not isinstance(v, Verdict):
            raise TypeError(f"the verdict of {k} must be a Verdict, got {type(v).__name__}")
    body = {"fingerprint": _fingerprint(chapter),
            "claims": {k: {"text": v.text, "holds": v.holds, "outcome": v.outcome, "figures": _plain(v.figures),
                           "estimates": v.record()["estimates"], "evidence": str(evidence.get(k, ""))}
                       for k, v in verdicts.items()}}
    path = record_path(chapter)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(body, indent=1, sort_keys=True, ensure_ascii=False))
    tmp.replace(path)
    return path


def _status(rec) -> str:
    if "outcome" in rec:
        return rec["outcome"]
    return {True: "holds", False: "fails", None: "not judged"}[rec["holds"]]


def robustness_path() -> Path:
    """Where Chapter 9's robustness section records, per claim, its outcome under perturbed inputs."""
    return _cache.cache_dir() / "scoreboard" / _mode() / "robustness.json"


def record_robustness(perturbed: Mapping[str, str]) -> Path:
    """Record each claim's outcome recomputed from inputs perturbed at rounding level (claim key -> outcome)."""
    unknown = sorted(set(perturbed) - set(_BY_KEY))
    if unknown:
        raise ValueError(f"{unknown} are not claims of the scoreboard")
    path = robustness_path()
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps({"fingerprint": {"library": _cache.library_hash(), "mode": _mode()},
                               "perturbed": dict(perturbed)}, indent=1, sort_keys=True))
    tmp.replace(path)
    return path


def _robust(key: str, status: str, perturbed: Mapping[str, str] | None) -> str:
    if perturbed is None or key not in perturbed or status in ("pending", "not judged"):
        return "not measured"
    after = perturbed[key]
    return "yes" if after == status else f"no ({status} → {after})"


def _perturbed() -> dict | None:
    path = robustness_path()
    if not path.exists():
        return None
    body = json.loads(path.read_text())
    fresh = body.get("fingerprint") == {"library": _cache.library_hash(), "mode": _mode()}
    return body["perturbed"] if fresh else None


def entries(kind: str | None = None) -> list:
    """Every claim of :data:`CLAIMS` (of ``kind``, if given) with its recorded verdict, in order.

    A claim is "pending" when its chapter has no record in this mode or the record was made by
    another version of the chapter or of the library.
    """
    if kind not in (None, "thesis", "modern"):
        raise ValueError(f"kind must be None, 'thesis' or 'modern', got {kind!r}")
    loaded: dict = {}
    perturbed = _perturbed()
    out = []
    for c in CLAIMS:
        if kind is not None and c.kind != kind:
            continue
        if c.chapter not in loaded:
            path = record_path(c.chapter)
            body = json.loads(path.read_text()) if path.exists() else None
            fresh = body is not None and body.get("fingerprint") == _fingerprint(c.chapter)
            loaded[c.chapter] = body["claims"] if fresh else None
        rec = (loaded[c.chapter] or {}).get(c.key)
        if rec is None:
            out.append(Entry(c, "pending", f"pending: {c.chapter} has not been executed by this build", ""))
        else:
            status = _status(rec)
            out.append(Entry(c, status, rec["text"], rec["evidence"], _robust(c.key, status, perturbed)))
    return out


_MARK = {"holds": "✓ holds", "partly": "◐ partly", "undecided": "? undecided", "fails": "✗ fails",
         "not judged": "– not judged", "pending": "… pending"}
#: The marks of the "1998 against today" rows: ``holds`` there means the thesis's method held its own.
_MODERN_MARK = {"holds": "1998 holds its own", "partly": "◐ mixed", "undecided": "? undecided",
                "fails": "today's wins", "not judged": "– not judged", "pending": "… pending"}


def board(kind: str = "thesis") -> list:
    """Rows for a table: [where, claim, outcome mark, verdict text, key numbers, robust to rounding]."""
    marks = _MODERN_MARK if kind == "modern" else _MARK
    return [[e.claim.where, e.claim.statement, marks[e.status], e.text, e.evidence, e.robust]
            for e in entries(kind)]


def board_counts(kind: str = "thesis") -> dict:
    """How many claims have each outcome ("holds", "partly", "undecided", "fails"), were not judged
    or are pending; ``robust``/``fragile``: how many judged claims kept / changed their outcome
    under perturbed inputs (claims not measured count in neither)."""
    counts = dict.fromkeys(_MARK, 0) | {"robust": 0, "fragile": 0}
    for e in entries(kind):
        counts[e.status] += 1
        if e.robust == "yes":
            counts["robust"] += 1
        elif e.robust.startswith("no ("):
            counts["fragile"] += 1
    return counts


