"""Check that two full builds of the book agree: by the spread rule (default) or bit for bit (``--strict``).

    make compare A=BEFORE_REPO B=AFTER_REPO          # the spread rule
    python scripts/compare_builds.py BEFORE_REPO AFTER_REPO [--strict] [--rename OLD=NEW ...]

**The spread rule** (the book's rule for a change that alters rounding; README and
``book/deviations.md``): the change is accepted when every verdict's outcome is unchanged and
every glued number moves by less than its own stated spread.  Read from each build:

* every glued value of every executed chapter (``_build/jupyter_execute``, its ``*.glue.json``).  A glued verdict
  (display type ``text/x-hcs-record+json``, :class:`hcs_lib.experiments.verdicts.Verdict`) must keep its
  outcome, and each of its estimates must move by less than its spread; a glued estimate
  (``hcs_estimate``) likewise.  The spread is half the width of the before build's interval of the
  median (an unbounded interval, too few replicates, accepts any move; a zero one, replicates all
  equal, accepts none); a count's is its exact binomial interval.  Labelled estimates glued as one
  (``hcs_estimates``: a range, a listing) are weighed item by item and must keep their labels.  A
  glued number with no spread must print the same at the precision its chapter prints it (the
  format spec of its ``{glue:text}`` role); any other glued text must be equal;
* every verdict record of the scoreboard (``.hcs_cache/scoreboard/full``): outcomes and estimates as above.

Glued wall-clock times (:data:`TIME_GLUE`: how long a page, a fit or a drive took, and the work a time
covered) are not results and are not compared.  Each number that moved is printed with its spread; the
exit status is 1 on a changed outcome, a move beyond its spread, a changed number without a spread, or a
changed text, and 0 otherwise.

**Strict mode** (``--strict``): (1) every cached result: the files of each repository's
``.hcs_cache`` are matched by the kind and parameters each records (``hcs_lib._cache.read_meta``) and
their arrays must be identical (dtype, shape and bytes); and (2) every glued value: its text and
HTML must be identical.  A byte array that holds a pickle is compared opcode by opcode with
:mod:`pickletools` (which reads a pickle without running it), module paths mapped through
``--rename`` (a refactor moves classes); figures are counted, not compared (their bytes carry
renderer details).  Exit status 0 when everything matches.
"""
from __future__ import annotations

import argparse
import json
import math
import pickletools
import re
import sys
from pathlib import Path

import numpy as np


def _meta_and_arrays(path: Path):
    with np.load(path, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    meta = json.loads(str(arrays.pop("__meta__")))
    arrays.pop("__checksum__", None)
    return (meta["kind"], json.dumps(meta["params"], sort_keys=True)), arrays


def _cache(repo: Path, folder: Path | None = None) -> dict:
    """The cached results of ``repo`` (its ``.hcs_cache``, or ``folder``) by (kind, parameters)."""
    out = {}
    for p in sorted((folder or repo / ".hcs_cache").glob("*.npz")):
        key, arrays = _meta_and_arrays(p)
        if key in out:
            raise SystemExit(f"{repo}: two cache files hold {key} (a stale one?)")
        out[key] = arrays
    return out


def _pickle_ops(blob: bytes, rename: dict, timing: frozenset = frozenset()) -> list:
    ops, skip = [], False
    for op, arg, _ in pickletools.genops(blob):
        if op.name in ("FRAME", "MEMOIZE"):
            continue
        if skip and op.name != "BINPUT":
            skip = False
            ops.append((op.name, "<timing>"))
            continue
        if isinstance(arg, str) and arg in timing:
            skip = True
        if isinstance(arg, str):
            for old, new in rename.items():
                if arg == old or arg.startswith(old + "."):
                    arg = new + arg[len(old):]
        ops.append((op.name, arg))
    return ops


def _without_timing(obj, timing: frozenset):
    """A JSON value with every member named in ``timing`` (a wall-clock time) left out, at any depth."""
    if isinstance(obj, dict):
        return {k: _without_timing(v, timing) for k, v in obj.items() if k not in timing}
    if isinstance(obj, list):
        return [_without_timing(v, timing) for v in obj]
    return obj


def _same(a: np.ndarray, b: np.ndarray, rename: dict, timing: frozenset = frozenset()) -> bool:
    if a.shape == b.shape and a.dtype.kind == b.dtype.kind == "U" and a.ndim == 0:
        if str(a) == str(b):
            return True
        # a stored estimator (JSON: hcs_lib.base's plain-array storage) may carry wall-clock times (fit_seconds_)
        try:
            ja, jb = json.loads(str(a)), json.loads(str(b))
        except ValueError:
            return False
        return _without_timing(ja, timing) == _without_timing(jb, timing)
    if a.dtype != b.dtype:
        return False
    if a.shape == b.shape and a.tobytes() == b.tobytes():
        return True
    if a.dtype == np.uint8 and a.ndim == b.ndim == 1 and a[:1].tobytes() == b[:1].tobytes() == b"\x80":
        # a pickle (longer module paths make it longer): compare it opcode by opcode
        try:
            return _pickle_ops(a.tobytes(), rename, timing) == _pickle_ops(b.tobytes(), rename, timing)
        except Exception:
            return False
    return False


def _glue_output(out: dict, page: str, name: str, o: dict) -> None:
    prefix = o.get("metadata", {}).get("scrapbook", {}).get("mime_prefix", "")
    # a notebook's glue output keeps its prefixed display types; myst-nb's glue.json has them without
    data = {(k[len(prefix):] if prefix and k.startswith(prefix) else k): v for k, v in o.get("data", {}).items()}
    out[(page, name)] = {k: v for k, v in data.items() if not k.startswith("image/")}


def _glued(repo: Path) -> dict:
    """(page, glue name) -> the glued value's data by display type, from an executed build: myst-nb's
    ``PAGE.glue.json`` beside each executed notebook, or glue outputs inside the notebook itself."""
    out: dict = {}
    root = repo / "_build" / "jupyter_execute"
    for f in sorted(root.rglob("*.glue.json")):
        for name, o in json.loads(f.read_text()).items():
            _glue_output(out, f.name[: -len(".glue.json")], name, o)
    for nb in sorted(root.rglob("*.ipynb")):
        for cell in json.loads(nb.read_text())["cells"]:
            for o in cell.get("outputs", []):
                name = o.get("metadata", {}).get("scrapbook", {}).get("name")
                if name is not None:
                    _glue_output(out, nb.stem, name, o)
    return out


RECORD_MIME = "text/x-hcs-record+json"     # hcs_lib.experiments.verdicts.RECORD_MIME


def _record_of(data: dict) -> dict:
    """The record a glued verdict or estimate carries (its outcome, estimates and replicates), or {}."""
    raw = data.get(RECORD_MIME)
    if raw is None:
        return {}
    return json.loads("".join(raw) if isinstance(raw, list) else raw)


# ---------------------------------------------------------------- the spread rule

_ROLE = re.compile(r"\{glue(?::([a-z]+))?\}`([^`:]+)(?::([^`]+))?`")


def _roles(repo: Path):
    """(chapter, role kind, glue name, format spec) of every {glue} role in the repository's chapters."""
    for md in sorted((repo / "chapters").glob("*.md")):
        for kind, name, spec in _ROLE.findall(md.read_text()):
            yield md.stem, kind, name, spec


def _format_specs(repo: Path) -> dict:
    """(chapter, glue name) -> the format spec its {glue:text} role prints it with ('' for none)."""
    out = {}
    for page, kind, name, spec in _roles(repo):
        if kind == "text":
            out.setdefault((page, name), spec or "")
    return out


def _printed_names(*repos: Path) -> set:
    """(chapter, glue name) of every glued value some page of these repositories prints (a {glue} role of any
    kind): a value no page prints is not part of the book a reader sees."""
    return {(page, name) for repo in repos for page, _, name, _ in _roles(repo)}


#: How an estimate is printed: a change of any of these is a change of the page, never a move within the spread
#: (a build recorded before a key existed is not held to it).
PRINTING = ("scale", "unit", "integer")


def _check_estimate(where: str, a: dict, b: dict, report: list) -> int:
    """0 when estimate ``b`` lies within the spread of ``a`` and is printed the same way; 1 (and a line
    in ``report``) when not."""
    changed = [f"{k} {a[k]!r} -> {b[k]!r}" for k in PRINTING if k in a and k in b and a[k] != b[k]]
    if changed:
        report.append(f"{where}: PRINTED DIFFERENTLY ({'; '.join(changed)})")
        return 1
    lo, hi = float(a["lo"]), float(a["hi"])     # "inf" and "-inf" read as floats
    spread = (hi - lo) / 2
    move = abs(float(b["median"]) - float(a["median"]))
    if move == 0:
        return 0
    scale = float(a.get("scale", 1.0))
    line = (f"{where}: median {scale * float(a['median']):.6g} -> {scale * float(b['median']):.6g}, "
            f"moved {scale * move:.3g}, spread {scale * spread:.3g}")
    if not math.isfinite(spread):
        report.append(line + " (too few replicates for an interval: accepted)")
        return 0
    if move < spread:
        report.append(line + " (within)")
        return 0
    report.append(line + " BEYOND ITS SPREAD")
    return 1


def _check_verdict(where: str, a: dict, b: dict, report: list) -> int:
    bad = 0
    if a["outcome"] != b["outcome"]:
        report.append(f"{where}: OUTCOME CHANGED {a['outcome']} -> {b['outcome']}")
        bad += 1
    for path, ea in a.get("estimates", {}).items():
        eb = b.get("estimates", {}).get(path)
        if eb is None:
            report.append(f"{where}: estimate {path} only before")
            bad += 1
            continue
        bad += _check_estimate(f"{where} [{path}]", ea, eb, report)
    return bad


def _as_printed(text: str, spec: str):
    """A glued number as its chapter prints it (None: not a number)."""
    try:
        x = float(text)
    except ValueError:
        return None
    try:
        return format(x, spec) if spec else text
    except ValueError:
        return text


def _records(repo: Path, mode: str = "full", cache: Path | None = None) -> dict:
    out = {}
    for f in sorted(((cache or repo / ".hcs_cache") / "scoreboard" / mode).glob("*.json")):
        body = json.loads(f.read_text())
        for key, rec in body.get("claims", {}).items():
            out[key] = rec
    return out


#: Glued values that are wall-clock times (how long a page, a fit or a drive took), or the work such a time
#: covered (``drive_steps``: the simulation steps behind Chapter 4's drive time), not results: reported,
#: never counted (the chapters' glue of time.perf_counter() and fit_seconds_; simulated times are results).
TIME_GLUE = re.compile(r"^(run_time|ch\d_minutes|t_(total|sweep|drive|h20|profile|repeats)|fit_(cq|mlp)|f[kq]_share"
                       r"|rec_steps_per_s|total_minutes|drive_steps)$")


def spread_rule(before: Path, after: Path, records=("full", "full"), caches=(None, None),
                common_only: bool = False) -> int:
    """Compare two builds by the spread rule; print what moved; return the number of violations.

    ``records``: the scoreboard folders (modes) of the two builds' verdict records; ``caches``: their
    cache folders (default each repository's ``.hcs_cache``)."""
    report: list = []
    bad = 0
    specs = _format_specs(after if (after / "chapters").is_dir() else before)
    gb, ga = _glued(before), _glued(after)
    rb, ra = _records(before, records[0], caches[0]), _records(after, records[1], caches[1])
    if common_only:       # e.g. an after build of one chapter (make chapter): what both builds hold
        pages = {k[0] for k in gb} & {k[0] for k in ga}
        gb = {k: v for k, v in gb.items() if k[0] in pages}
        ga = {k: v for k, v in ga.items() if k[0] in pages}
        rb = {k: v for k, v in rb.items() if k in ra}
        ra = {k: v for k, v in ra.items() if k in rb}
        report.append(f"common only: pages {', '.join(sorted(pages))}; {len(rb)} verdict records")
    printed = _printed_names(*(r for r in (before, after) if (r / "chapters").is_dir()))
    n_unprinted = 0
    for k in sorted(set(gb) ^ set(ga)):
        if k not in printed and not _record_of((gb if k in gb else ga)[k]):     # a plain value no page shows
            report.append(f"glue {k[0]}:{k[1]}: only {'before' if k in gb else 'after'}, printed on no page "
                          "(not compared)")
            n_unprinted += 1
            continue
        report.append(f"glue {k}: only {'before' if k in gb else 'after'}")
        bad += 1
    n_verdicts = n_estimates = n_numbers = n_texts = 0
    for k in sorted(set(gb) & set(ga)):
        a, b = gb[k], ga[k]
        ja, jb = _record_of(a), _record_of(b)
        where = f"glue {k[0]}:{k[1]}"
        if TIME_GLUE.match(k[1]):
            if a != b:
                report.append(f"{where}: a wall-clock time, not compared")
            continue
        if "hcs_verdict" in ja and "hcs_verdict" in jb:
            n_verdicts += 1
            bad += _check_verdict(where, ja["hcs_verdict"], jb["hcs_verdict"], report)
        elif "hcs_estimate" in ja and "hcs_estimate" in jb:
            n_estimates += 1
            bad += _check_estimate(where, ja["hcs_estimate"], jb["hcs_estimate"], report)
        elif "hcs_estimates" in ja and "hcs_estimates" in jb:        # labelled estimates glued as one
            ea, eb = ja["hcs_estimates"], jb["hcs_estimates"]
            if list(ea) != list(eb):
                report.append(f"{where}: LABELS CHANGED {list(ea)} -> {list(eb)}")
                bad += 1
                continue
            if "form" in ja and "form" in jb and ja["form"] != jb["form"]:
                report.append(f"{where}: PRINTED DIFFERENTLY (form {ja['form']!r} -> {jb['form']!r})")
                bad += 1
                continue
            n_estimates += len(ea)
            bad += sum(_check_estimate(f"{where} [{lab}]", ea[lab], eb[lab], report) for lab in ea)
        elif a == b:
            n_texts += 1
        elif k not in printed:       # a number or text glued, but no page shows it: nothing a reader sees moved
            report.append(f"{where}: changed, printed on no page (not compared)")
            n_unprinted += 1
        else:
            ta, tb = ("".join(x) if isinstance(x, list) else str(x)
                      for x in (a.get("text/markdown", a.get("text/plain", "")),
                                b.get("text/markdown", b.get("text/plain", ""))))
            pa, pb = _as_printed(ta, specs.get(k, "")), _as_printed(tb, specs.get(k, ""))
            if pa is not None and pb is not None and pa == pb:
                n_numbers += 1
                continue
            if pa is not None and pb is not None:
                n_numbers += 1
                if pa != pb:
                    report.append(f"{where}: {pa} -> {pb} as printed, MOVED WITH NO SPREAD STATED")
                    bad += 1
            else:
                n_texts += 1
                report.append(f"{where}: TEXT CHANGED {ta[:160]!r} -> {tb[:160]!r}")
                bad += 1
    for key in sorted(set(rb) ^ set(ra)):
        report.append(f"record {key}: only {'before' if key in rb else 'after'}")
        bad += 1
    for key in sorted(set(rb) & set(ra)):
        a, b = rb[key], ra[key]
        bad += _check_verdict(f"record {key}", {"outcome": a.get("outcome"), "estimates": a.get("estimates", {})},
                              {"outcome": b.get("outcome"), "estimates": b.get("estimates", {})}, report)
    for line in report:
        print(line)
    print(f"spread rule: {len(set(rb) & set(ra))} verdict records, {n_verdicts} glued verdicts, {n_estimates} glued "
          f"estimates, {n_numbers} changed numbers without a spread and {n_texts} other glued values compared, "
          f"{n_unprinted} changed values that no page prints left out; violations: {bad}")
    return bad


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("before", type=Path)
    ap.add_argument("after", type=Path)
    ap.add_argument("--strict", action="store_true",
                    help="every cached array and glued value identical (the rule within one version of the code)")
    ap.add_argument("--rename", action="append", default=[], metavar="OLD=NEW",
                    help="a module path that moved, e.g. hcs_lib.nn=hcs_lib.learning.networks")
    ap.add_argument("--timing", default="seconds,fit_seconds,fit_seconds_,time,elapsed",
                    help="comma-separated names of arrays (and pickled attributes) that hold wall-clock "
                         "times: reported, not required to match")
    ap.add_argument("--common-only", action="store_true",
                    help="compare only what both builds hold (a partial check while a build is unfinished)")
    ap.add_argument("--records-before", default="full", help="the before build's scoreboard folder (mode)")
    ap.add_argument("--records-after", default="full",
                    help="the after build's scoreboard folder, e.g. full-perturbed-1e-12 for make robustness")
    ap.add_argument("--cache-before", type=Path, default=None,
                    help="the before build's cache (default REPO/.hcs_cache)")
    ap.add_argument("--cache-after", type=Path, default=None, help="the after build's cache (default REPO/.hcs_cache)")
    args = ap.parse_args(argv)
    for repo in (args.before, args.after):
        if not (repo / "_build" / "jupyter_execute").is_dir():
            raise SystemExit(f"{repo} has no executed build (_build/jupyter_execute): run make book there first")
    if not args.strict:
        return 1 if spread_rule(args.before, args.after, (args.records_before, args.records_after),
                                (args.cache_before, args.cache_after), args.common_only) else 0
    return strict(args)


def strict(args) -> int:
    rename = dict(r.split("=", 1) for r in args.rename)
    # longest first so that hcs_lib.x.y maps before hcs_lib.x
    rename = dict(sorted(rename.items(), key=lambda kv: -len(kv[0])))
    timing = frozenset(t for t in args.timing.split(",") if t)
    n_timing = 0
    bad = 0
    cb, ca = _cache(args.before, args.cache_before), _cache(args.after, args.cache_after)
    only_b, only_a = sorted(set(cb) - set(ca)), sorted(set(ca) - set(cb))
    if args.common_only:
        print(f"cache: {len(only_b)} entries only before and {len(only_a)} only after, not compared")
        only_b, only_a = [], []
    for k in only_b:
        print(f"cache: only before: {k}")
        bad += 1
    for k in only_a:
        print(f"cache: only after: {k}")
        bad += 1
    n_arrays = n_pickles = 0
    for k in sorted(set(cb) & set(ca)):
        a, b = cb[k], ca[k]
        if set(a) != set(b):
            print(f"cache: {k}: different array names {sorted(a)} vs {sorted(b)}")
            bad += 1
            continue
        for name in a:
            n_arrays += 1
            if name in timing or name.split("__")[-1] in timing:
                n_timing += 1
                continue
            if not _same(a[name], b[name], rename, timing):
                print(f"cache: {k}: array {name!r} differs")
                bad += 1
            elif a[name].tobytes() != b[name].tobytes():
                n_pickles += 1
    gb, ga = _glued(args.before), _glued(args.after)
    if args.common_only:
        gb = {k: v for k, v in gb.items() if k in ga}
        ga = {k: v for k, v in ga.items() if k in gb}
    for k in sorted(set(gb) ^ set(ga)):
        print(f"glue: only {'before' if k in gb else 'after'}: {k}")
        bad += 1
    n_time_glue = 0
    for k in sorted(set(gb) & set(ga)):
        if TIME_GLUE.match(k[1]):
            n_time_glue += 1
            continue
        if gb[k] != ga[k]:
            print(f"glue: {k}: {str(gb[k])[:120]} != {str(ga[k])[:120]}")
            bad += 1
    print(f"cache entries compared: {len(set(cb) & set(ca))} ({n_arrays} arrays, {n_timing} of them wall-clock "
          f"times not compared, {n_pickles} pickles or stored estimators equal after renaming modules or leaving "
          f"out wall-clock times); glued values compared: "
          f"{len(set(gb) & set(ga)) - n_time_glue} ({n_time_glue} wall-clock times not compared); differences: {bad}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
