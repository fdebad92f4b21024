"""Quickprop (Fahlman 1988), with the safeguards of Fahlman's C cascade-correlation code (v1.33).

Each weight takes a step from a parabola fitted through its current and previous
slopes, capped at ``mu`` times its previous step; while the slope keeps its sign
a gradient term ``-epsilon * slope`` is added; a weight whose previous step was
zero takes a plain gradient step.  ``slope`` is dE/dw of the error being
*minimised* (plus ``decay * w``).
"""
from __future__ import annotations

import numpy as np

from ..base import check_int, check_real
from ._kernels import quickprop_kernel

__all__ = ["QuickpropState", "quickprop_step", "minimize", "DivergenceError", "DivergenceWarning", "EXPLODE"]

#: The learners (:mod:`~hcs_lib.learning.networks`, :mod:`~hcs_lib.learning.mlp`) count a training
#: as diverged when it ends (a cascade's stage; the weights a fixed network or an MLP keeps) with an
#: RMS error above this multiple of the larger of the error where it started and the error of the
#: empty network (RMS of the targets): a model three times worse than predicting zero.
EXPLODE = 3.0


class DivergenceError(ValueError, FloatingPointError):
    """Training diverged: its error became non-finite or exploded.

    Raised by the trainers of :mod:`hcs_lib.learning` instead of returning weights that
    are NaN or worse than no fit at all.  Both a ``ValueError`` (the data or the
    parameters must change: the thesis's methods assume inputs scaled to about [-1, 1])
    and a ``FloatingPointError`` (what the trainers raised before).
    """


class DivergenceWarning(RuntimeWarning):
    """Part of a training diverged and was recovered from (a cascade's later stages: see
    :class:`~hcs_lib.learning.networks.CascadeNetwork`); the warning says what was kept."""


class QuickpropState:
    """Per-weight memory of quickprop: the previous step and the previous slope."""

    def __init__(self, shape):
        self.prev_step = np.zeros(shape)
        self.prev_slope = np.zeros(shape)


def quickprop_step(w, slope, state: QuickpropState, epsilon: float, mu: float = 1.75, decay: float = 0.0):
    """One quickprop update of the weight array ``w`` in place; returns the step taken.

    Parameters follow cascor: ``epsilon`` the gradient-step size, ``mu`` the
    maximum growth factor (shrink factor mu / (1 + mu)), ``decay`` a weight decay
    added to the slope.  Compiled weight by weight (:func:`~hcs_lib.learning._kernels.quickprop_kernel`): the step
    is the sum, in this order, of the linear term, the capped step and the parabola's step
    (NaN counting as 0, infinities as the largest float), each 0 where it does not apply.
    """
    if not (w.flags.c_contiguous and w.dtype == np.float64):
        raise ValueError("w must be a C-contiguous float64 array (it is updated in place)")
    slope = np.ascontiguousarray(np.broadcast_to(np.asarray(slope, dtype=np.float64), w.shape))
    if state.prev_step.shape != w.shape:
        raise ValueError(f"the quickprop state has shape {state.prev_step.shape}, the weights {w.shape}")
    state.prev_step = np.ascontiguousarray(state.prev_step, dtype=np.float64)
    state.prev_slope = np.ascontiguousarray(state.prev_slope, dtype=np.float64)
    quickprop_kernel(w, slope, state.prev_step, state.prev_slope, float(epsilon), float(mu), float(decay))
    return state.prev_step.copy()


def minimize(fun_grad, w0, epsilon: float = 0.01, mu: float = 1.75, decay: float = 0.0, max_epochs: int = 1000,
             tol: float = 0.0):
    """Minimise ``fun_grad(w) -> (f, grad)`` by quickprop from ``w0``; returns (w, history of f)."""
    epsilon = check_real("epsilon", epsilon, low=0, low_open=True)
    mu = check_real("mu", mu, low=0, low_open=True)
    decay = check_real("decay", decay, low=0)
    max_epochs = check_int("max_epochs", max_epochs, low=0)
    tol = check_real("tol", tol, low=0)
    w = np.array(w0, dtype=np.float64)
    if w.size == 0 or not np.all(np.isfinite(w)):
        raise ValueError(f"w0 must be a non-empty array of finite numbers, got {w0!r}")
    st = QuickpropState(w.shape)
    hist = []
    for _ in range(max_epochs):
        f, g = fun_grad(w)
        hist.append(float(f))
        if not np.isfinite(f):
            raise DivergenceError(f"the objective became non-finite ({f}) after {len(hist) - 1} epochs; "
                                  "lower epsilon or mu")
        g = np.asarray(g, dtype=np.float64)
        if g.shape != w.shape or not np.all(np.isfinite(g)):
            raise ValueError(f"fun_grad must return a finite gradient of w's shape {w.shape}, got "
                             f"{'shape ' + str(g.shape) if g.shape != w.shape else 'non-finite values'}")
        if np.max(np.abs(g)) <= tol:
            break
        quickprop_step(w, g, st, epsilon, mu, decay)
    return w, hist
