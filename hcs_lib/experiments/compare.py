"""Two drivers compared in one call: sigma between two runs under the book's default encoding.

:func:`run_similarity` applies the encoding of eq 8-1 that Chapters 7 and 8 use: each state
signal (v_xi, v_eta, omega) through the Hamming-windowed Fourier PSD and each command
(delta, phi) through the Walsh PSD, frames of kappa1 = 16 samples every kappa2 = 8, an LBG
codebook of L = 128 symbols fitted on both runs (eq 8-2), and one n_s = 8 state HMM per run.
It returns sigma of eq 6-15 (1 for statistically identical runs, towards 0 for different ones).

For the signal-level building blocks (symbol sequences, HMMs, the probabilities of eq 6-14)
use :mod:`hcs_lib.validation.similarity` directly.
"""
from __future__ import annotations

from ..plant.runs import Run
from .encoding import compare
from .protocol import SIGNALS, check_columns, run_signals

__all__ = ["run_similarity"]


def run_similarity(run_a: Run, run_b: Run, columns=SIGNALS, seed: int = 0) -> float:
    """sigma (eq 6-15) between two runs (:class:`~hcs_lib.plant.runs.Run`) on ``columns``.

    ``columns``: names among ``v_xi, v_eta, omega, delta, phi`` (default: all five, {x, u});
    ``seed``: the HMMs' random initialisation.
    """
    for name, r in (("run_a", run_a), ("run_b", run_b)):
        if not isinstance(r, Run):
            raise TypeError(f"{name} must be a hcs_lib.plant.runs.Run (e.g. load_run('Larry', 1)), "
                            f"got {type(r).__name__}")
    columns = check_columns(columns)
    return float(compare([run_signals(run_a, columns), run_signals(run_b, columns)], columns, seed)[0, 1])
