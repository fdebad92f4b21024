"""The book's data: roads #1..#5 at the book's length and the virtual subjects' runs over them.

Every chapter drives the same roads and reads the same runs X^(i,j) (Appendix A).
At full size a road is the thesis's 20 km; in quick mode (``HCS_QUICK=1``, the tests)
3 km, so that every chapter executes in seconds.  This is the one place that
decides it: the plant (:mod:`hcs_lib.plant`) knows nothing of quick mode.
"""
from __future__ import annotations

import numbers

import numpy as np

from .._cache import cached
from .._config import quick_or_full
from ..plant import roads as _roads
from ..plant.roads import Road, make_road
from ..plant.runs import COLUMNS, Run
from ..plant.subjects import SUBJECT_NAMES, SUBJECTS, SUBJECTS_VERSION, drive_subject, run_seed

__all__ = ["ROAD_LENGTH", "book_road", "check_road", "load_run"]

#: The road rule of the book's roads, as the library ships it (see :func:`book_road`).
_BOOK_P_STRAIGHT = _roads.P_CURVE_TO_STRAIGHT
#: Length of the book's roads #1..#5 (m): 20 km at full size, 3 km in quick mode.
ROAD_LENGTH = quick_or_full(3000.0, 20000.0)


def book_road(k: int) -> Road:
    """Road #k (1..5) at the book's length (:data:`ROAD_LENGTH`): the road the book's runs use.

    The book's roads follow the road rule as the library ships it.  Every cached result
    rests on them, so a changed :data:`~hcs_lib.plant.roads.P_CURVE_TO_STRAIGHT` is refused
    here rather than silently mixed with results cached for the old roads: build other roads
    with ``make_road(k, length, p_curve_to_straight=...)`` instead.
    """
    _check_road_rule()
    return make_road(k, ROAD_LENGTH)


def _check_road_rule():
    if _roads.P_CURVE_TO_STRAIGHT != _BOOK_P_STRAIGHT:
        raise ValueError(f"roads.P_CURVE_TO_STRAIGHT was changed to {_roads.P_CURVE_TO_STRAIGHT!r}; the book's roads "
                         f"and every result cached for them use {_BOOK_P_STRAIGHT}. Put it back, and build a road "
                         "with another rule by make_road(k, length, p_curve_to_straight=...) (not cached)")


def check_road(road) -> int:
    """``road`` as the number of one of the book's roads, 1..5; a ValueError for anything else."""
    if isinstance(road, bool) or not isinstance(road, numbers.Integral) or road not in (1, 2, 3, 4, 5):
        raise ValueError(f"road must be an integer 1..5 (one of the book's roads), got {road!r}")
    return int(road)


def load_run(subject: str, road: int, trial: int = 0) -> Run:
    """Run X^(i,j) of virtual subject ``subject`` over road #``road`` (1..5).

    Deterministic: the run's noise seed is :func:`hcs_lib.plant.subjects.run_seed`
    ``(subject, road, trial)``.  Generated once and cached on disk.
    """
    if subject not in SUBJECTS:
        raise ValueError(f"unknown subject {subject!r}; choose one of {SUBJECT_NAMES}")
    road = check_road(road)
    if isinstance(trial, bool) or not isinstance(trial, numbers.Integral) or trial < 0:
        raise ValueError(f"trial must be a non-negative integer, got {trial!r}")
    _check_road_rule()          # a cached run was driven on the book's roads: refused as a new one would be
    trial = int(trial)
    seed = run_seed(subject, road, trial)
    params = {"subject": subject, "road": road, "trial": int(trial), "seed": seed,
              "length": ROAD_LENGTH, "version": SUBJECTS_VERSION}

    def compute():
        out = drive_subject(subject, book_road(road), seed)
        return {c: out[c] for c in COLUMNS} | {"finished": np.array(out.finished)}

    arrays = cached("run", params, compute, deps=__name__)
    cols = {c: arrays[c] for c in COLUMNS}
    prov = {"source": "virtual subject (hcs_lib.plant.subjects)", "subject": subject, "road": road,
            "trial": int(trial), "seed": seed, "subjects_version": SUBJECTS_VERSION,
            "finished": bool(arrays["finished"])}
    return Run(cols, {"provenance": prov})
