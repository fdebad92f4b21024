"""The reader's own driving (Appendix C): runs recorded with ``hcs-drive``, modelled and validated.

The runs are every ``.npz`` file in the folder named by the environment variable
:data:`READER_ENV` (``HCS_READER_RUNS``); without it, :func:`sample_runs`: drives of the
recorder's built-in scripted driver (:class:`~hcs_lib.plant.recorder.FollowScript`), made
through the recorder's own code path (its mouse events go through the pygame queue, under
SDL's dummy video driver).  The sample is a test driver, never a person.

A file that cannot be used is refused with a message naming it and what is wrong (not a
readable run, a missing column, not 50 Hz, NaN, shorter than :data:`MIN_SECONDS`, a road
the book cannot rebuild); the others are used.  Every result is cached under a digest of the
runs' contents, so a new or changed recording recomputes, and an unchanged one does not.
"""
from __future__ import annotations

import hashlib
import json
import os
import re
from pathlib import Path

import numpy as np

from .._cache import cached
from .._config import QUICK, quick_or_full
from ..learning.hybrid import HybridModel, linear_ck
from ..plant.control import drive, steps_to_drive
from ..plant.roads import Road, make_road, s_curve
from ..plant.runs import COLUMNS, OPTIONAL, Run
from ..plant.sim import DT
from ..plant.subjects import SUBJECT_NAMES
from . import ch04
from .data import book_road, load_run
from .encoding import compare
from .protocol import LOST, RADII, SIGNALS, SPEEDS_MPH, profile, run_signals, space_k

__all__ = ["READER_ENV", "MIN_SECONDS", "K", "N_CODES", "N_DRIVES", "road_of", "check_run", "load_folder",
           "sample_runs", "reader_runs", "digest", "whom_like", "reader_models"]

#: The environment variable naming the folder of the reader's runs.
READER_ENV = "HCS_READER_RUNS"
#: A run shorter than this (s) is refused: too little to model.
MIN_SECONDS = 60.0
#: The input space {x^k, u^k, z^10} of the reader's models: the thesis's section 8.3 found k = 3 enough
#: (this book's Fig. 8-3 tests that for the virtual subjects); another k: ``reader_models(runs, k)``.
K = 3
#: Codebook size of the reader's hybrid model (section 5.2.1), and its drives over road #5.
N_CODES = quick_or_full(64, 512)
N_DRIVES = quick_or_full(2, 5)
#: The sample: (road, seconds) of each scripted drive (seconds None: the whole road).
SAMPLE = quick_or_full(((1, 150.0),), ((1, None), (2, None)))

_ROAD = re.compile(r"^road #([1-5])$")
_SCURVE = re.compile(r"^s-curve r=([0-9.eE+-]+) m$")


def road_of(run: Run, name: str = "run") -> Road:
    """The road a recorded run was driven on, rebuilt from its provenance (``road #k`` or ``s-curve r=R m``)."""
    road = str(run.meta.get("provenance", {}).get("road", ""))
    m = _ROAD.match(road)
    if m:
        return make_road(int(m.group(1)))
    m = _SCURVE.match(road)
    if m:
        return s_curve(float(m.group(1)))
    raise ValueError(f"{name}: the road {road!r} of its provenance is not one the book can rebuild "
                     "('road #1'..'road #5' or 's-curve r=R m', as hcs-drive writes)")


def check_run(run: Run, name: str = "run") -> Road:
    """Refuse a run the models cannot use (ValueError naming ``name``); returns its road."""
    n = len(run.t)
    bad = [c for c in (*COLUMNS, *OPTIONAL) if c in run.columns and not np.all(np.isfinite(run.columns[c]))]
    if bad:
        raise ValueError(f"{name}: column(s) {bad} contain NaN or infinite values")
    if n * DT < MIN_SECONDS:
        raise ValueError(f"{name}: {n * DT:.1f} s is too short; record at least {MIN_SECONDS:g} s")
    dt = np.diff(run.t)
    if not np.allclose(dt, DT, rtol=0, atol=1e-9):
        raise ValueError(f"{name}: the time column does not step by {DT} s (50 Hz) throughout")
    return road_of(run, name)


def load_folder(folder) -> tuple[dict, dict]:
    """Every file of ``folder``: ``(runs, problems)``, name -> Run for the usable ones, name -> message for the rest."""
    folder = Path(folder)
    if not folder.is_dir():
        raise ValueError(f"{READER_ENV}={str(folder)!r} is not a folder")
    runs, problems = {}, {}
    for p in sorted(folder.iterdir()):
        if p.is_dir() or p.name.startswith("."):
            continue
        if p.suffix != ".npz":
            problems[p.name] = f"{p.name}: not an .npz run file"
            continue
        try:
            run = Run.load(p)
            check_run(run, p.name)
        except ValueError as exc:
            msg = str(exc)
            problems[p.name] = msg if msg.startswith(p.name) else f"{p.name}: {msg}"
            continue
        runs[p.name] = run
    return runs, problems


def _to_arrays(run: Run) -> dict:
    return {c: np.asarray(v) for c, v in run.columns.items()} | {"meta": np.array(json.dumps(run.meta))}


def _from_arrays(a: dict) -> Run:
    return Run({c: a[c] for c in (*COLUMNS, *OPTIONAL) if c in a}, json.loads(str(a["meta"])))


def sample_runs() -> dict:
    """The scripted driver's drives of :data:`SAMPLE`, recorded through the recorder (cached): name -> Run."""
    out = {}
    for road, seconds in SAMPLE:
        params = {"road": road, "seconds": seconds, "quick": QUICK}

        def compute(road=road, seconds=seconds):
            os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
            from ..plant.recorder import FollowScript, Recorder

            rec = Recorder(road, name="scripted driver (FollowScript, not a person)", seconds=seconds,
                           realtime=False, render=False)
            run = rec.run(FollowScript())
            # a cached result is a function of its key: the wall-clock start of the scripted drive is not
            run.meta["provenance"]["started"] = None
            return _to_arrays(run)

        out[f"sample-road{road}.npz"] = _from_arrays(cached("reader_sample", params, compute, deps=__name__))
    return out


def reader_runs(folder=None) -> tuple[dict, dict, str]:
    """``(runs, problems, source)``: the runs of ``folder`` (default: ``$HCS_READER_RUNS``), else the sample."""
    folder = folder if folder is not None else os.environ.get(READER_ENV) or None
    if folder is None:
        return sample_runs(), {}, "the scripted sample driver (no folder given)"
    runs, problems = load_folder(folder)
    return runs, problems, f"the folder {folder}"


def digest(runs: dict) -> str:
    """A digest of the runs' names and contents: the cache key of everything computed from them."""
    h = hashlib.sha256()
    for name in sorted(runs):
        h.update(name.encode())
        for c in (*COLUMNS, *OPTIONAL):
            if c in runs[name].columns:
                h.update(c.encode())
                h.update(np.ascontiguousarray(runs[name].columns[c], dtype="<f8").tobytes())
        h.update(str(runs[name].meta.get("provenance", {}).get("road", "")).encode())
    return h.hexdigest()


def _check_runs(runs):
    if not isinstance(runs, dict) or not runs or not all(isinstance(r, Run) for r in runs.values()):
        raise ValueError("runs must be a non-empty dict of name -> Run (see reader_runs)")


def whom_like(runs: dict, seed: int = 0) -> dict:
    """sigma (eq 6-15, Chapter 8's encoding) between each reader run and each virtual subject's runs on
    roads #1..#3, in one comparison (cached).  Returns ``sigma`` (n_runs, 6), the mean over the subject's
    three runs, ``names`` of the runs, and ``subjects``."""
    _check_runs(runs)
    names = sorted(runs)
    params = {"digest": digest(runs), "seed": int(seed), "quick": QUICK}

    def compute():
        sets = [run_signals(runs[n]) for n in names]
        sets += [run_signals(load_run(s, j)) for s in SUBJECT_NAMES for j in (1, 2, 3)]
        S = compare(sets, SIGNALS, [int(seed), 100], n_jobs=2)
        per = S[:len(names), len(names):].reshape(len(names), len(SUBJECT_NAMES), 3).mean(axis=2)
        return {"sigma": per, "names": np.array(names), "subjects": np.array(SUBJECT_NAMES)}

    return cached("reader_sigma", params, compute, deps=__name__)


def reader_models(runs: dict, k: int = K, seed: int = 0) -> dict:
    """The reader's linear Ck model and hybrid model on {x^k, u^k, z^10}, fitted on all the runs (cached).

    Each drives test road #5 (the hybrid model :data:`N_DRIVES` times) and the s-curve grid of
    Fig. 4-11 (``profile``); sigma compares each drive with each of the reader's runs.
    Returns ``sigma_ck`` (n_runs,), ``sigma_hybrid`` (N_DRIVES, n_runs) (0 for a lost drive),
    ``finished_ck``, ``finished_hybrid``, ``profile_ck``, ``profile_hybrid`` (max |d_xi| grids),
    ``eps_s`` and ``names``.
    """
    _check_runs(runs)
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 1:
        raise ValueError(f"k must be a positive integer, got {k!r}")
    names = sorted(runs)
    params = {"digest": digest(runs), "k": int(k), "seed": int(seed), "n_codes": N_CODES, "n": N_DRIVES,
              "lost": LOST, "radii": RADII.tolist(), "speeds": SPEEDS_MPH.tolist(), "quick": QUICK}

    def compute():
        rs = [runs[n] for n in names]
        roads = [check_run(r, n) for r, n in zip(rs, names)]
        space = space_k(k)
        ck = linear_ck(space, seed).fit(rs, roads)
        hyb = HybridModel(space, n_codes=N_CODES, steering=ck, n_check=quick_or_full(2, 4), lost=LOST,
                          random_state=seed).fit(rs, roads, validation_road=book_road(4))
        d_ck = ch04.drive_test_road(ck, 5)
        road5 = book_road(5)
        d_h = drive(hyb, [road5] * N_DRIVES, steps_to_drive(road5), v0=0.0, stop_offroad=LOST)
        drives_ = [d_ck] + list(d_h)
        sets = [run_signals(r) for r in rs] + [run_signals(d) if d.finished else None for d in drives_]
        S = compare(sets, SIGNALS, [int(seed), 101], n_jobs=2)
        n = len(rs)
        return {"sigma_ck": S[n, :n], "sigma_hybrid": S[n + 1:, :n], "finished_ck": np.array(bool(d_ck.finished)),
                "finished_hybrid": np.array([bool(d.finished) for d in d_h]),
                "profile_ck": profile(ck)["max_dxi"], "profile_hybrid": profile(hyb)["max_dxi"],
                "eps_s": np.array(hyb.eps_s_), "names": np.array(names)}

    return cached("reader_models", params, compute, deps=__name__)
