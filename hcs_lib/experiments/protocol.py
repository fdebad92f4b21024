"""What the chapters share: the settings and helpers that more than one chapter's experiments use.

The chapters' modules build on each other through their documented, cached results (Chapter 8
asks :func:`~hcs_lib.experiments.ch04.fit_model` for Chapter 4's models, Chapter 5 asks
:func:`~hcs_lib.experiments.ch04.profile` for a stability profile), never through each other's
private names or constants.  Whatever two chapters share as a setting or a helper lives here:

* **the continuous models' runs and settings** (Chapters 4, 5, 8, 9, App. C):
  :data:`RUNS` (the four runs X^(1,2), X^(3,1), X^(4,1), X^(5,2)) and :data:`NAMES`,
  :data:`N_R` and :func:`space_k` (the input space {x^k, u^k, z^n_r} of eq 4-1), :data:`KS` (the
  history sweep of section 4.2.1), :data:`TRAINING_SEEDS` (the repeated trainings' seeds),
  :data:`LOST` (the distance from the median at which a drive has lost the road), the stability
  grid :data:`RADII` x :data:`SPEEDS_MPH` (Figs 4-12..4-15) with :func:`profile` (a model's
  stability profile, cached by the model's content, :func:`model_key`) and :func:`kept_share`,
  :func:`check_subject`, :func:`phi_statistics` (how a run uses the pedal: :data:`PHI_STAT_NAMES`) and
  :func:`column` (a table's column by its name);
* **the signals σ compares** (Chapters 7, 8, 9, App. C): :data:`SIGNALS` (eq 7-5) with their
  transforms :data:`TRANSFORMS` (eq 7-6), :func:`run_signals` and :func:`check_columns`.

Eq 8-1's encoding and :func:`~hcs_lib.experiments.encoding.compare`, σ between data sets, which the
chapters also share, live in :mod:`hcs_lib.experiments.encoding`: they need the HMMs, and a result's
cache key holds every module its computation imports, so this module imports none of
:mod:`hcs_lib.validation` (a change to the HMMs does not re-key Chapter 4's models).
"""
from __future__ import annotations

import hashlib
import json

import numpy as np

from .._cache import cached
from .._config import quick_or_full
from ..plant.control import stability_profile
from ..plant.input_space import InputSpace
from ..plant.roads import OFFROAD_DXI
from ..plant.runs import MPS_TO_MPH
from ..plant.sim import DT

__all__ = ["RUNS", "NAMES", "N_R", "KS", "TRAINING_SEEDS", "LOST", "RADII", "SPEEDS_MPH", "space_k",
           "model_key", "profile", "kept_share", "check_subject", "PHI_STAT_NAMES", "phi_statistics", "column",
           "SIGNALS", "TRANSFORMS", "check_columns", "run_signals"]

# ------------------------------------------------------------------ the continuous models' runs
#: The four runs of Chapter 4 (and of Chapters 5, 8 and 9): subject -> road of the run.
RUNS = {"Larry": 2, "Moe": 1, "Groucho": 1, "Harpo": 2}
#: The four runs' subjects, in the thesis's order.
NAMES = tuple(RUNS)
#: Road-view points of every model (eq 4-1).
N_R = 10
#: History lengths k of the input-selection sweep (eq 4-1).
KS = quick_or_full((1, 2, 3, 5), tuple(range(1, 21)))
#: Seeds of Chapter 4's repeated trainings (claims 1 and 2, and the replicates of claim 3's sweeps):
#: each seed draws a new training/test split and new initial weights.  Six, the fewest with which
#: the exact two-sided sign test of the verdicts can decide at 5 % (2/64 = 0.031).  Chapter 8
#: drives the continuous models of these seeds, one per replicate.
TRAINING_SEEDS = quick_or_full((0, 1), (0, 1, 2, 3, 4, 5))
#: A drive is over once the car is this far (m) from the median: it has lost the road.
LOST = 20.0
#: Stability-profile grid (Figs 4-12..4-15): radii (m) and initial speeds (mi/h).
RADII = quick_or_full(np.array([90.0, 170.0, 250.0]), np.arange(90.0, 251.0, 10.0))
SPEEDS_MPH = quick_or_full(np.array([20.0, 60.0, 100.0]), np.arange(20.0, 101.0, 5.0))


def space_k(k: int, n_r: int = N_R) -> InputSpace:
    """{x^k, u^k, z^n_r} of eq 4-1."""
    return InputSpace.short(int(k), int(k), int(n_r))


def _without_times(obj):
    """A model's description (``to_arrays``' ``__estimator__``) less its recorded times (``*seconds_``)."""
    if isinstance(obj, dict):
        return {k: _without_times(v) for k, v in obj.items() if not (isinstance(k, str) and k.endswith("seconds_"))}
    if isinstance(obj, list):
        return [_without_times(v) for v in obj]
    return obj


def model_key(model) -> str:
    """A SHA-256 of a fitted model's stored arrays (:meth:`~hcs_lib.base.Estimator.to_arrays`):
    the cache key of what is computed from the model alone (its drives, its stability profile), so a
    result is reused exactly when the same model comes back, and recomputed for any other."""
    h = hashlib.sha256()
    arrays = model.to_arrays()
    # how long the fit took is not the model: a refit of the same model keeps its results' keys
    arrays["__estimator__"] = np.array(json.dumps(_without_times(json.loads(str(arrays["__estimator__"]))),
                                                  sort_keys=True))
    for name, a in sorted(arrays.items()):
        a = np.ascontiguousarray(a)
        h.update(f"{name}|{a.dtype.str}|{a.shape}|".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def profile(model) -> dict:
    """The stability profile of ``model`` over :data:`RADII` x :data:`SPEEDS_MPH` (one batch; cached by
    the model's content, :func:`model_key`)."""
    params = {"model": model_key(model), "radii": RADII.tolist(), "speeds_mph": SPEEDS_MPH.tolist(), "lost": LOST}
    return cached("ch04_profile", params, lambda: stability_profile(model, RADII, SPEEDS_MPH, lost=LOST),
                  deps=__name__)


def kept_share(prof: dict) -> float:
    """Fraction of a stability profile's cells in which the car stays within 5 m of the median."""
    return float(np.mean(prof["max_dxi"] <= OFFROAD_DXI))


def check_subject(subject) -> str:
    """``subject`` itself if it is one of :data:`NAMES` (the runs of Chapter 4); a ValueError otherwise."""
    if subject not in RUNS:
        raise ValueError(f"subject must be one of {sorted(RUNS)} (the runs of Chapter 4), got {subject!r}")
    return subject


#: The pedal statistics of :func:`phi_statistics`.
PHI_STAT_NAMES = ("v mean (mi/h)", "phi std (kN)", "braking (% of time)", "gas/brake switches per min",
                  "mean |dphi| per step (N)")


def phi_statistics(run) -> np.ndarray:
    """Claim (4) of Chapter 4 in numbers: speed and how a run uses the pedal (see :data:`PHI_STAT_NAMES`)."""
    phi = run["phi"]
    phi = phi[np.isfinite(phi)]
    v = np.hypot(run["v_xi"], run["v_eta"])
    v = v[np.isfinite(v)]
    minutes = len(phi) * DT / 60.0
    sgn = np.sign(phi[phi != 0])
    switches = int(np.sum(sgn[1:] != sgn[:-1]))
    return np.array([v.mean() * MPS_TO_MPH, phi.std() / 1000.0, 100.0 * np.mean(phi < 0), switches / minutes,
                     np.mean(np.abs(np.diff(phi)))])


def column(table, names, name: str) -> np.ndarray:
    """The column ``name`` of ``table`` (its last axis), whose columns are named by ``names``: statistics
    by name, never by position (``column(stats, PHI_STAT_NAMES, "braking (% of time)")``)."""
    names = tuple(names)
    if name not in names:
        raise ValueError(f"no column {name!r}: the columns are {list(names)}")
    return np.asarray(table)[..., names.index(name)]


# ------------------------------------------------------------------ the signals sigma compares
#: X^(i,j) of eq 7-5: the three states and the two commands.
SIGNALS = ("v_xi", "v_eta", "omega", "delta", "phi")
#: Transform per signal (eq 7-6): Hamming-Fourier PSD for states, Walsh PSD for commands.
TRANSFORMS = {"v_xi": "HF", "v_eta": "HF", "omega": "HF", "delta": "W", "phi": "W", "d_xi": "HF"}


def check_columns(columns) -> tuple:
    """``columns`` (one signal name or several) as a tuple of names of :data:`TRANSFORMS`; a ValueError otherwise."""
    columns = (columns,) if isinstance(columns, str) else tuple(columns)
    unknown = [c for c in columns if c not in TRANSFORMS]
    if not columns or unknown:
        raise ValueError(f"columns must be signal names among {list(TRANSFORMS)}; got {list(columns)!r} "
                         f"({', '.join(map(repr, unknown)) or 'none'} unknown)")
    return columns


def run_signals(run, columns=SIGNALS) -> np.ndarray:
    """The (t, D) data set X of a run with the given columns (names of :data:`TRANSFORMS`)."""
    return np.column_stack([getattr(run, c) for c in check_columns(columns)])
