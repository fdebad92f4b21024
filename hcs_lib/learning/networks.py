"""Cascade neural networks (thesis section 3.2, Fig. 3-1) and fixed two-hidden-layer networks,
each trained by quickprop or by node-decoupled extended Kalman filtering (Table 3-1: Cq, Ck, Fq, Fk).

Estimators follow scikit-learn: parameters in ``__init__``, ``fit(X, y, X_val, y_val)``,
``predict(X)``, learned attributes ending in ``_``.

Cascade network: the bias and the inputs feed every unit; hidden unit i also sees
hidden units 1..i-1; the outputs (linear) see everything.  Training starts with no
hidden unit (direct input-output weights), then repeatedly trains a pool of
candidate units, installs the best, freezes its input-side weights and retrains the
output weights.  How candidates are trained depends on the trainer:

* ``trainer="quickprop"`` (Cq, as in Fahlman & Lebiere's cascade-correlation):
  candidates maximise the covariance S between their output and the network's
  residual error; output weights are then retrained by quickprop on the squared error.
* ``trainer="ndekf"`` (Ck): each candidate is trained *together with the output
  weights* (n_o + 1 node groups of NDEKF) to reduce the residual error directly, and
  the candidate that leaves the lowest training error is installed.  A covariance
  objective has no target to filter against; the Kalman filter needs an error signal,
  which the network's own output error provides (the same choice as Cascade-2).

The number of weights is eq 3-1 with the bias counted as one more input.

Both trainers are tuned for inputs of about unit size (Chapter 4 normalises its input
vectors to [-1, 1]; Chapter 3's problems lie in about [-1, 1], but for (B), x in [0, 20]):
quickprop's step size and NDEKF's initial covariance ``1 / eta_p`` are not invariant to the
scale of the inputs.  On inputs of magnitude ~10 quickprop's first, plain gradient step of an
output phase overshoots; its secant steps mostly recover at once, but can also diverge
(on problem (B) too: one of the book's full-size Cq trials ends its 50 units with training
RMS 5817, against 0.197 for y; selection on the test set picks its unit 26).  Training
therefore watches its own error:

* a non-finite error (checked after every epoch), a singular NDEKF A-matrix (eq 3-5) or no
  candidate with finite weights ends training: ``fit`` raises :class:`DivergenceError` (a
  ``ValueError`` that says to scale the inputs) if it happens in stage 0, and otherwise keeps
  the stages before it and warns (:class:`DivergenceWarning`);
* a stage whose training RMS ends past :data:`EXPLODE` times that of the empty network where
  training starts (W = 0: the RMS of y) has diverged: in stage 0 ``fit`` raises; a later
  stage is kept (training goes on as the thesis's procedure does), listed in
  ``diverged_stages_``, warned about, and never chosen as ``best_stage_``.

No stage or candidate with non-finite weights or error is ever selected.  Training data of
magnitude beyond :data:`hcs_lib.base.MAX_MAGNITUDE` (whose squares overflow) is
refused at once.  ``scale_inputs=True`` maps each input column onto [-1, 1] inside the
network (off by default, as in the thesis).  The fixed network keeps the weights of its
best check, so growth after it is recovered from; it raises only if even those are past
the limit.
"""
from __future__ import annotations

import warnings

import numpy as np

from ..base import (
    Regressor,
    check_choice,
    check_fit_data,
    check_fitted,
    check_int,
    check_magnitude,
    check_real,
    check_xy,
    rms,
)
from . import _kernels
from . import ndekf as K
from .quickprop import EXPLODE, DivergenceError, DivergenceWarning, QuickpropState, quickprop_step

__all__ = ["CascadeNetwork", "FixedNetwork", "DEFAULT_POOL", "rms", "cascade_weights", "fixed_weights",
           "equivalent_fixed_size", "cost_ratio", "DivergenceError", "DivergenceWarning", "EXPLODE"]

#: The default candidate pool: eight units of different activation functions (section 3.2).
DEFAULT_POOL = (("sigmoid", 1.0), ("gaussian", 1.0), ("sin", 1.0), ("cos", 1.0), ("sin", 2.0), ("cos", 2.0),
                ("sin", 3.0), ("bessel", 1.0))


def cascade_weights(n_in: int, n_h: int, n_o: int) -> int:
    """n_w of eq 3-1 (n_in counting the bias unit)."""
    return n_in * n_o + n_h * (n_in + n_o) + (n_h - 1) * n_h // 2


def fixed_weights(n_in: int, n_H: int, n_o: int) -> int:
    """Weights of the fixed network with two hidden layers of n_H/2 units (right side of eq 3-20)."""
    h = n_H / 2
    return int(round(n_in * h + h * h + n_o * h))


def equivalent_fixed_size(n_in: int, n_h: int, n_o: int) -> int:
    """n_H/2, the units per layer of the fixed network with about the weights of an n_h-unit cascade (eq 3-20)."""
    nw = cascade_weights(n_in, n_h, n_o)
    b = n_in + n_o
    return max(1, int(round((-b + np.sqrt(b * b + 4 * nw)) / 2)))


def cost_ratio(n_in, n_h, n_o: int = 1, n_c: int = 8):
    """rho = gamma_Ck / gamma_BP of eq 3-19 (costs per training pattern, eqs 3-12..3-18, 3-20).

    Multiplications and additions weigh 1, function evaluations 5; the Ck cost is
    averaged over hidden units i = 1..n_h and multiplied by the candidate pool n_c;
    the backpropagation network has the same number of weights (eq 3-20).  The
    n_o x n_o inversion of eq 3-12 is counted as n_o^3 operations.
    """
    n_in = np.asarray(n_in, dtype=np.float64)
    n_h = np.asarray(n_h, dtype=np.float64)
    n_in, n_h = np.broadcast_arrays(n_in, n_h)
    out = np.empty(n_in.shape)
    for idx in np.ndindex(n_in.shape):
        ni, nh = n_in[idx], int(n_h[idx])
        i = np.arange(1, nh + 1)
        nt = ni + i
        mult = 2 * nt**2 * (n_o + 1) + 4 * nt * n_o + n_o**3 + 4 * n_o**2 + 7 * n_o - 2
        add = (nt**2 * (n_o + 1) + nt * (9 * n_o + 7) + 2 * n_o**2 + 4 * n_o - 16) / 2
        fev = 3 * n_o + 1
        g_ck = n_c * np.mean(mult + add + 5 * fev + n_o**3)
        nw = ni * n_o + nh * (ni + n_o) + (nh - 1) * nh / 2
        hH = (-(ni + n_o) + np.sqrt((ni + n_o) ** 2 + 4 * nw)) / 2
        nH = 2 * hH
        g_bp = ((5 / 4) * nH**2 + nH * (2 * ni + 1) + n_o * (2.5 * nH + 1)
                + nH**2 + 1.5 * nH * ni + nH * (2 * n_o - 2) + 5 * 2 * (nH + n_o))
        out[idx] = g_ck / g_bp
    return out if out.ndim else float(out)


# ------------------------------------------------------------------ helpers
def _act_np(kind, freq, x):
    """Activation value and derivative for an array (the compiled kernel's formulas)."""
    return K.activation(kind, x, freq)


def _value_np(kind, freq, x):
    """Activation values alone for an array (the same numbers as ``_act_np(...)[0]``)."""
    return K.activation(kind, x, freq, derivative=False)


def _perms(rng, epochs, N):
    return np.array([rng.permutation(N) for _ in range(epochs)], dtype=np.int64).reshape(epochs, N)


#: What the compiled NDEKF kernels raise when the A-matrix of eq 3-5 (I + a positive semi-definite
#: matrix in exact arithmetic) has become singular in floating point: the filter has diverged.
_SINGULAR = (np.linalg.LinAlgError, ZeroDivisionError)


def _rms0(Y) -> float:
    """RMS of ``Y`` (the error of the empty network), computed without underflow or overflow."""
    big = float(np.max(np.abs(Y))) if Y.size else 0.0
    return big * float(np.sqrt(np.mean((Y / big) ** 2))) if big > 0 else 0.0


def _scale_hint(trainer: str, fixed: bool = False) -> str:
    """What to do about a diverged training (quickprop's step of a cascade is not a parameter)."""
    knob = {"quickprop": ", or lower epsilon" if fixed else "", "ndekf": ", or lower eta_q or raise eta_p"}[trainer]
    return ("the method assumes inputs (and targets) scaled to about [-1, 1], as Chapter 4 normalises them: "
            f"scale X and y to about [-1, 1] (or pass scale_inputs=True){knob}")


def _check_finite(trainer: str, r: float, where: str, fixed: bool = False) -> None:
    """Raise DivergenceError if the training RMS ``r`` (checked after every epoch) is not finite."""
    if not np.isfinite(r):
        raise DivergenceError(f"{trainer} training diverged in {where}: the training error is not finite ({r}); "
                              f"{_scale_hint(trainer, fixed)}")


def _check_growth(trainer: str, r: float, start: float, ref: float, where: str, fixed: bool = False) -> None:
    """Raise DivergenceError if a training ends with a training RMS ``r`` past EXPLODE x max(start, ref).

    Checked where a training ends, not after every epoch: quickprop's first, plain gradient
    step may overshoot by an order of magnitude on inputs of magnitude ~10 (Chapter 3's
    problem B, x in [0, 20]) and its next, secant step recover at once.
    """
    limit = EXPLODE * max(start, ref)
    if not (r <= limit):      # also true for NaN
        raise DivergenceError(f"{trainer} training diverged in {where}: it ended with training RMS {r:.3g}, "
                              f"against {max(start, ref):.3g} at its start (RMS of y: {ref:.3g}); "
                              f"{_scale_hint(trainer, fixed)}")


def _fit_input_scale(X):
    """Centre and half-range of each column of X (the affine map onto [-1, 1] of section 4.1.3)."""
    lo, hi = X.min(axis=0), X.max(axis=0)
    span = hi - lo
    return (hi + lo) / 2.0, np.where(span > 0, span / 2.0, 1.0)


def scaled_inputs(net, X):
    """X as the network sees it: mapped onto [-1, 1] when it was fitted with ``scale_inputs``."""
    center = getattr(net, "input_center_", None)
    return X if center is None else (X - center) / net.input_scale_


def _check_eta_p(eta_p):
    eta_p = check_real("eta_p", eta_p, low=0, low_open=True)
    if not np.isfinite(1.0 / eta_p):
        raise ValueError(f"eta_p must be at least {1 / np.finfo(float).max:.3g} (P_0 = I / eta_p), got {eta_p!r}")


def _check_bool(name, value):
    if not isinstance(value, bool | np.bool_):
        raise TypeError(f"{name} must be True or False, got {value!r} ({type(value).__name__})")


#: NDEKF is stable on inputs of about unit scale; a column past this magnitude (unscaled data) is warned
#: about at fit (the book's inputs are normalised, or at most 20 in Chapter 3's problem B).
NDEKF_INPUT_SCALE = 1e3


def _check_data_scale(X, Y, X_val, Y_val, trainer: str | None = None, scaled: bool = False):
    for name, A in (("X", X), ("y", Y), ("X_val", X_val), ("y_val", Y_val)):
        if A is not None:
            check_magnitude(name, A)
    top = float(np.max(np.abs(X))) if X.size else 0.0
    if trainer == "ndekf" and not scaled and top > NDEKF_INPUT_SCALE:
        warnings.warn(f"the inputs reach |x| = {top:.3g}, far from the unit scale NDEKF is stable at (its fit may "
                      "be worse than predicting zero): normalise them first (scale_inputs=True, or "
                      "hcs_lib.plant.input_space.Normalizer)", DivergenceWarning, stacklevel=3)


# ------------------------------------------------------------------ cascade network
class CascadeNetwork(Regressor):
    """A cascade network trained by NDEKF (Ck) or quickprop (Cq).

    Parameters
    ----------
    trainer : {"ndekf", "quickprop"}
    n_candidates : int
        Size of the candidate pool (8 in the thesis); candidates cycle through ``activations``.
    max_hidden : int
        Hidden units to install at most.
    epochs_per_unit : int
        NDEKF: epochs per hidden unit, split evenly between candidate and output training.
        (Quickprop phases instead run until ``patience`` or ``qp_max_epochs``.)
    eta_q, eta_p : float
        NDEKF process noise and initial covariance scale, P_0 = I / eta_p (eqs 3-6, 3-7, 3-35).
    activations : sequence of (name, frequency)
        Candidate activation functions (names from ``hcs_lib.learning.ndekf.ACTIVATIONS``).
    random_state : int, optional
    qp_max_epochs, patience : int
        Quickprop: maximum epochs per phase, and the epochs without ``threshold``
        relative improvement that end a phase (cascor's defaults: 8, 0.01 outputs / 0.03 candidates).
    scale_inputs : bool
        Map each input column affinely onto [-1, 1] (fitted on the training inputs) before
        training and prediction.  Off by default, as in the thesis (and the book).
    min_hidden : int
        The fewest hidden units the stage ``predict`` uses may have (at most ``max_hidden``):
        ``best_stage_`` is chosen among stages ``min_hidden``.. only.  0 (the default) lets the
        validation error choose freely; Fig. 4-10's "Ck+1" keeps its one unit with
        ``max_hidden=1, min_hidden=1``, whatever the validation error says.

    Raises
    ------
    DivergenceError
        From ``fit``, when stage 0's training error becomes non-finite or explodes (see the
        module's docstring); it says to scale the inputs to about [-1, 1].  A later stage's
        divergence is recovered from with a :class:`DivergenceWarning`.

    Attributes
    ----------
    n_hidden_ : int, n_weights_ : int
    hidden_ : list of dict (weights, activation, frequency), frozen once installed
    stages_ : list of output weight matrices, one per number of hidden units 0..n_hidden_
    history_ : dict with ``epoch_rms`` (training RMS after every epoch), ``unit_epochs``,
        ``train_rms`` and ``val_rms`` per stage, ``p_ratio`` (eq 3-37) per stage (NDEKF)
    best_stage_ : int, the stage with the lowest validation RMS (the one ``predict`` uses) among
        those that did not diverge; every stage's errors are finite
    diverged_stages_ : list of int, the stages whose training diverged (never ``best_stage_``)
    input_center_, input_scale_ : arrays, or None without ``scale_inputs``
    """

    def __init__(self, trainer: str = "ndekf", n_candidates: int = 8, max_hidden: int = 15,
                 epochs_per_unit: int = 10, eta_q: float = 1e-4, eta_p: float = 1e-2, activations=DEFAULT_POOL,
                 random_state=None, qp_max_epochs: int = 500, patience: int = 8, scale_inputs: bool = False,
                 min_hidden: int = 0):
        self.trainer = trainer
        self.n_candidates = n_candidates
        self.max_hidden = max_hidden
        self.epochs_per_unit = epochs_per_unit
        self.eta_q = eta_q
        self.eta_p = eta_p
        self.activations = activations
        self.random_state = random_state
        self.qp_max_epochs = qp_max_epochs
        self.patience = patience
        self.scale_inputs = scale_inputs
        self.min_hidden = min_hidden

    def _check_params(self):
        check_choice("trainer", self.trainer, ("ndekf", "quickprop"))
        for name in ("n_candidates", "epochs_per_unit", "qp_max_epochs", "patience"):
            check_int(name, getattr(self, name))
        check_int("max_hidden", self.max_hidden, low=0)
        check_int("min_hidden", self.min_hidden, low=0)
        if self.min_hidden > self.max_hidden:
            raise ValueError(f"min_hidden ({self.min_hidden}) must not exceed max_hidden ({self.max_hidden})")
        check_real("eta_q", self.eta_q, low=0)
        _check_eta_p(self.eta_p)
        _check_bool("scale_inputs", self.scale_inputs)
        self._activation_pool()

    def _activation_pool(self):
        """``activations`` as a list of (name, frequency)."""
        if isinstance(self.activations, str):
            raise TypeError(f"activations must be a sequence of names or (name, frequency) pairs, "
                            f"got the string {self.activations!r}")
        try:
            pool = list(self.activations)
        except TypeError:
            raise TypeError(f"activations must be a sequence of names or (name, frequency) pairs, "
                            f"got {self.activations!r}") from None
        acts = []
        for i, a in enumerate(pool):
            if isinstance(a, str):
                acts.append((a, 1.0))
            elif isinstance(a, tuple | list) and len(a) == 2:
                acts.append((a[0], check_real(f"activations[{i}]'s frequency", a[1])))
            else:
                raise TypeError(f"activations[{i}] must be a name or a (name, frequency) pair, got {a!r}")
        bad = [a for a, _ in acts if not isinstance(a, str) or a not in K.ACTIVATIONS]
        if not acts or bad:
            raise ValueError(f"activations must name functions from {sorted(K.ACTIVATIONS)}; got {bad or 'none'}")
        return acts

    # -------------------------------------------------------------- structure
    def _hidden_values(self, X, n=None):
        """Z = [1, x, h_1 .. h_n] for the first n installed units."""
        n = len(self.hidden_) if n is None else n
        Z = np.empty((X.shape[0], 1 + X.shape[1] + n))
        Z[:, 0] = 1.0
        Z[:, 1:1 + X.shape[1]] = X
        for i, u in enumerate(self.hidden_[:n]):
            net = Z[:, :1 + X.shape[1] + i] @ u["w"]     # 1-D and contiguous: the kernel takes it as it is
            Z[:, 1 + X.shape[1] + i] = _kernels.value_flat(K.ACTIVATIONS[u["kind"]], float(u["freq"]), net)
        return Z

    @property
    def n_hidden_(self) -> int:
        return self.best_stage_

    @property
    def n_weights_(self) -> int:
        return cascade_weights(self.n_inputs_ + 1, self.n_hidden_, self.n_outputs_)

    def predict(self, X, stage: int | None = None):
        """Network outputs, with the selected number of hidden units (or ``stage`` of them)."""
        check_fitted(self, "stages_", "fit(X, y)")
        X, _ = check_xy(X, None)
        if X.shape[1] != self.n_inputs_:
            raise ValueError(f"X must have {self.n_inputs_} features, got {X.shape[1]}")
        X = scaled_inputs(self, X)
        stage = self.best_stage_ if stage is None else check_int("stage", stage, low=0)
        if not 0 <= stage < len(self.stages_):
            raise ValueError(f"stage must be in 0..{len(self.stages_) - 1}")
        Z = self._hidden_values(X, stage)
        out = Z @ self.stages_[stage].T
        return out[:, 0] if self._y1d else out

    def staged_predict(self, X):
        """Predictions after each stage (0, 1, ..., all installed hidden units)."""
        for s in range(len(self.stages_)):
            yield self.predict(X, stage=s)

    # -------------------------------------------------------------- training
    def fit(self, X, y, X_val=None, y_val=None):
        """Train; with validation data the stage of lowest validation RMS is kept (section 3.4.1)."""
        self._check_params()
        X, Y, X_val, Y_val = check_fit_data(X, y, X_val, y_val)
        _check_data_scale(X, Y, X_val, Y_val, self.trainer, self.scale_inputs)
        for name in ("best_stage_", "stages_", "history_"):     # a failed refit leaves no stale model
            self.__dict__.pop(name, None)
        self._y1d = np.ndim(y) == 1
        self.input_center_ = self.input_scale_ = None
        if self.scale_inputs:
            self.input_center_, self.input_scale_ = _fit_input_scale(X)
            X = scaled_inputs(self, X)
            X_val = None if X_val is None else scaled_inputs(self, X_val)
        rng = np.random.default_rng(self.random_state)
        self.n_inputs_, self.n_outputs_ = X.shape[1], Y.shape[1]
        self._ref = _rms0(Y)
        hidden = []
        stages = []
        self.hidden_ = hidden
        self._stages = stages
        hist = {"epoch_rms": [], "unit_epochs": [], "train_rms": [], "val_rms": [], "p_ratio": []}
        W = np.zeros((Y.shape[1], 1 + X.shape[1]))
        Z = self._hidden_values(X)
        # stage 0 has nothing to fall back on: its divergence is an error
        W = self._train_outputs(Z, Y, W, rng, hist, "the output phase of stage 0")
        self._record_stage(W, Z, Y, X_val, Y_val, hist)
        _check_growth(self.trainer, hist["train_rms"][0], self._ref, self._ref, "the output phase of stage 0")
        diverged, stopped = [], None
        for i in range(self.max_hidden):
            kept = {k: len(v) for k, v in hist.items()}
            try:
                W = self._add_unit(Z, Y, W, rng, hist, f"the candidate phase of hidden unit {i + 1}")
                Z = self._hidden_values(X)
                W = self._train_outputs(Z, Y, W, rng, hist, f"the output phase of stage {i + 1}")
                self._record_stage(W, Z, Y, X_val, Y_val, hist)
            except DivergenceError as err:    # non-finite: nothing to train on; keep the stages so far
                stopped = str(err).split("; the method assumes")[0]
                del hidden[i:]
                for k, n in kept.items():
                    del hist[k][n:]
                break
            if hist["train_rms"][-1] > EXPLODE * self._ref > 0:
                diverged.append(i + 1)
        ref = self._ref
        del self._stages, self._ref     # fitting's scratch: not part of the model
        scores = np.asarray(hist["val_rms"] if X_val is not None else hist["train_rms"])
        if not np.all(np.isfinite(scores)):     # _record_stage lets no non-finite stage through
            raise DivergenceError(f"a stage's error is not finite ({scores}); {_scale_hint(self.trainer)}")
        self.stages_ = stages
        self.history_ = hist
        self.diverged_stages_ = diverged
        stage = np.arange(len(scores))
        scores = np.where(np.isin(stage, diverged) | (stage < self.min_hidden), np.inf, scores)
        if not np.isfinite(scores).any():     # every stage of min_hidden units or more diverged, or none exists
            self.best_stage_ = min(self.min_hidden, len(stages) - 1)
            warnings.warn(f"{type(self).__name__}: no stage with at least min_hidden={self.min_hidden} hidden "
                          f"units trained well; best_stage_ = {self.best_stage_}", DivergenceWarning, stacklevel=2)
        else:
            self.best_stage_ = int(np.argmin(scores))
        if diverged or stopped:
            what = []
            if diverged:
                what.append(f"stages {diverged} diverged (training RMS past {EXPLODE:g} times that of the empty "
                            f"network, the RMS of y, {ref:.3g}); they are kept in stages_ but never selected")
            if stopped:
                what.append(f"training stopped after stage {len(stages) - 1} ({stopped})")
            hint = _scale_hint(self.trainer)
            warnings.warn(f"{type(self).__name__}: {'; '.join(what)}; best_stage_ = {self.best_stage_}. "
                          f"{hint[0].upper()}{hint[1:]}.", DivergenceWarning, stacklevel=2)
        return self

    def _record_stage(self, W, Z, Y, X_val, Y_val, hist):
        stage = len(self._stages)
        tr = rms(Z @ W.T, Y)
        if not (np.isfinite(tr) and np.all(np.isfinite(W))):
            raise DivergenceError(f"{self.trainer} training diverged: stage {stage} has a non-finite training error "
                                  f"({tr}); {_scale_hint(self.trainer)}")
        if X_val is not None:
            Zv = self._hidden_values(X_val)
            va = rms(Zv @ W.T, Y_val)
            if not np.isfinite(va):
                raise DivergenceError(f"the validation error of stage {stage} is not finite ({va}): scale X_val and "
                                      "y_val as the training data (to about [-1, 1])")
            hist["val_rms"].append(va)
        self._stages.append(W.copy())
        hist["train_rms"].append(tr)
        if getattr(self, "_lastP", None) is not None:
            P = self._lastP
            off = np.abs(P).sum() - np.abs(np.diag(P)).sum()
            hist["p_ratio"].append(float(off / np.abs(np.diag(P)).sum()))

    def _train_outputs(self, Z, Y, W, rng, hist, where):
        if self.trainer == "ndekf":
            E = max(1, self.epochs_per_unit // 2)
            W = np.ascontiguousarray(W)
            for e in range(E):   # one epoch per call, to record the training error after each
                perm = _perms(rng, 1, Z.shape[0])
                try:
                    P = _kernels.output_epochs(Z, Y, W, perm, self.eta_q, self.eta_p)
                except _SINGULAR as err:
                    raise DivergenceError(f"ndekf training diverged in {where}, epoch {e + 1}: the A-matrix of "
                                          f"eq 3-5 is singular ({err}); {_scale_hint('ndekf')}") from err
                r = rms(Z @ W.T, Y)
                hist["epoch_rms"].append(r)
                if not np.all(np.isfinite(P)):
                    r = np.nan
                _check_finite("ndekf", r, f"{where}, epoch {e + 1}")
            self._lastP = P[0]
            hist["unit_epochs"].append(E)
            return W
        # quickprop on the squared error, cascor's output-phase settings
        N = Z.shape[0]
        st = QuickpropState(W.shape)
        eps = 0.35 / N
        best, since, n_ep = np.inf, 0, 0
        for _ in range(self.qp_max_epochs):
            R = Z @ W.T - Y
            err = float(np.sum(R * R))
            hist["epoch_rms"].append(np.sqrt(err / R.size))
            _check_finite("quickprop", hist["epoch_rms"][-1], f"{where}, epoch {n_ep + 1}")
            n_ep += 1
            if err < best * (1 - 0.01):
                best, since = err, 0
            else:
                since += 1
                if since >= self.patience:
                    break
            quickprop_step(W, R.T @ Z, st, eps, mu=2.0, decay=1e-4)
        hist["unit_epochs"].append(n_ep)
        self._lastP = None
        return W

    def _pool(self, rng, nz):
        n_c = self.n_candidates
        pool = self._activation_pool()
        kinds = np.array([K.ACTIVATIONS[pool[c % len(pool)][0]] for c in range(n_c)])
        freqs = np.array([pool[c % len(pool)][1] for c in range(n_c)])
        Wc = rng.uniform(-1.0, 1.0, size=(n_c, nz))
        return kinds, freqs, Wc

    def _add_unit(self, Z, Y, W, rng, hist, where):
        N, nz = Z.shape
        n_o = Y.shape[1]
        kinds, freqs, Wc = self._pool(rng, nz)
        names = {v: k for k, v in K.ACTIVATIONS.items()}
        if self.trainer == "ndekf":
            E = max(1, self.epochs_per_unit - self.epochs_per_unit // 2)
            Wout = np.concatenate([np.repeat(W[None], self.n_candidates, axis=0),
                                   rng.uniform(-0.1, 0.1, size=(self.n_candidates, n_o, 1))], axis=2)
            Wc = np.ascontiguousarray(Wc)
            Wout = np.ascontiguousarray(Wout)
            perms = _perms(rng, E, N)
            try:
                sse = _kernels.candidate_epochs(Z, Y, Wc, kinds, freqs, Wout, perms, self.eta_q, self.eta_p)
            except _SINGULAR as err:
                raise DivergenceError(f"ndekf training diverged in {where}: the A-matrix of eq 3-5 is singular "
                                      f"({err}); {_scale_hint('ndekf')}") from err
            # a candidate whose error or weights are not finite has diverged: never install it
            alive = (np.isfinite(sse) & np.all(np.isfinite(Wc), axis=1)
                     & np.all(np.isfinite(Wout.reshape(self.n_candidates, -1)), axis=1))
            if not alive.any():
                raise DivergenceError(f"ndekf training diverged in {where}: every candidate's error is non-finite; "
                                      f"{_scale_hint('ndekf')}")
            best = int(np.argmin(np.where(alive, sse, np.inf)))
            hist["epoch_rms"].extend([np.sqrt(sse[best] / Y.size)] * E)
            hist["unit_epochs"].append(E)
            self.hidden_.append({"w": Wc[best].copy(), "kind": names[int(kinds[best])], "freq": float(freqs[best])})
            return Wout[best].copy()
        # cascade-correlation candidates: maximise S = sum_o |sum_p (V - Vbar)(E - Ebar)|
        R = Z @ W.T - Y
        Rc = R - R.mean(axis=0)
        st = QuickpropState(Wc.shape)
        eps = 1.0 / (N * nz)
        best_S, since, n_ep = np.full(self.n_candidates, -np.inf), 0, 0
        for _ in range(self.qp_max_epochs):
            V, D = _kernels.act_columns(kinds, freqs, Z @ Wc.T)
            C = (V - V.mean(axis=0)).T @ Rc           # (n_c, n_o)
            S = np.abs(C).sum(axis=1)
            # a candidate whose weights (or its S) went non-finite has diverged: it counts as -inf
            S = np.where(np.isfinite(S) & np.all(np.isfinite(Wc), axis=1), S, -np.inf)
            if not np.isfinite(np.max(S)):
                raise DivergenceError(f"quickprop training diverged in {where}: every candidate's weights are "
                                      f"non-finite; {_scale_hint('quickprop')}")
            n_ep += 1
            if np.max(S) > np.max(best_S) * (1 + 0.03) or not np.isfinite(np.max(best_S)):
                since = 0
            else:
                since += 1
            best_S = np.maximum(best_S, S)
            if since >= self.patience:
                break
            G = (Rc @ np.sign(C).T) * D               # dS/dV_pc * f'(net_pc)
            quickprop_step(Wc, -(G.T @ Z), st, eps, mu=2.0, decay=0.0)
        net = Z @ Wc.T
        S = np.empty(self.n_candidates)
        for c in range(self.n_candidates):
            v = _value_np(names[int(kinds[c])], freqs[c], net[:, c])
            S[c] = np.abs((v - v.mean()) @ Rc).sum()
        S = np.where(np.isfinite(S) & np.all(np.isfinite(Wc), axis=1), S, -np.inf)
        if not np.isfinite(np.max(S)):
            raise DivergenceError(f"quickprop training diverged in {where}: every candidate's weights are non-finite; "
                                  f"{_scale_hint('quickprop')}")
        best = int(np.argmax(S))
        hist["unit_epochs"].append(n_ep)
        self.hidden_.append({"w": Wc[best].copy(), "kind": names[int(kinds[best])], "freq": float(freqs[best])})
        return np.concatenate([W, np.zeros((n_o, 1))], axis=1)


# ------------------------------------------------------------------ fixed network
class FixedNetwork(Regressor):
    """Two hidden layers of ``n_hidden`` units each, all weights trained at once (Fq, Fk).

    Parameters
    ----------
    trainer : {"ndekf", "quickprop"}
    n_hidden : int
        Units per hidden layer (n_H / 2).
    activation : {"sigmoid", "sin", ...}
    epochs : int
        Training epochs (the thesis: 150 for Fk, up to 60,000 for Fq).
    eta_q, eta_p : NDEKF parameters.
    epsilon, mu, decay : quickprop parameters (epsilon is divided by the number of patterns).
    random_state : int, optional
    eval_every : int
        Epochs between validation checks (the weights of the best check are kept).
    freq : float
        Frequency of the sine and cosine activations.
    plateau : int, optional
        End training once the best check has not improved by 1 % for this many epochs.
    scale_inputs : bool
        Map each input column affinely onto [-1, 1] (fitted on the training inputs) before
        training and prediction.  Off by default, as in the thesis (and the book).
    min_hidden : int
        The fewest hidden units the stage ``predict`` uses may have (at most ``max_hidden``):
        ``best_stage_`` is chosen among stages ``min_hidden``.. only.  0 (the default) lets the
        validation error choose freely; Fig. 4-10's "Ck+1" keeps its one unit with
        ``max_hidden=1, min_hidden=1``, whatever the validation error says.

    Raises
    ------
    DivergenceError
        From ``fit``, when at a check the training error is non-finite, or the NDEKF A-matrix
        (eq 3-5) is singular, or the weights kept (the best check's) have a training error past
        :data:`EXPLODE` times the larger of the initial network's and the RMS of the targets;
        it says to scale the inputs to about [-1, 1].
    """

    def __init__(self, trainer: str = "ndekf", n_hidden: int = 8, activation: str = "sigmoid", epochs: int = 150,
                 eta_q: float = 1e-4, eta_p: float = 1e-2, epsilon: float = 0.35, mu: float = 2.0,
                 decay: float = 1e-4, random_state=None, eval_every: int = 1, freq: float = 1.0,
                 plateau: int | None = None, scale_inputs: bool = False):
        self.trainer = trainer
        self.n_hidden = n_hidden
        self.activation = activation
        self.epochs = epochs
        self.eta_q, self.eta_p = eta_q, eta_p
        self.epsilon, self.mu, self.decay = epsilon, mu, decay
        self.random_state = random_state
        self.eval_every = eval_every
        self.freq = freq
        self.plateau = plateau
        self.scale_inputs = scale_inputs

    def _check_params(self):
        check_choice("trainer", self.trainer, ("ndekf", "quickprop"))
        check_choice("activation", self.activation, K.ACTIVATIONS)
        for name in ("n_hidden", "epochs", "eval_every"):
            check_int(name, getattr(self, name))
        check_real("eta_q", self.eta_q, low=0)
        _check_eta_p(self.eta_p)
        check_real("epsilon", self.epsilon, low=0, low_open=True)
        check_real("mu", self.mu, low=0, low_open=True)
        check_real("decay", self.decay, low=0)
        check_real("freq", self.freq)
        if self.plateau is not None:
            check_int("plateau", self.plateau)
        _check_bool("scale_inputs", self.scale_inputs)

    @property
    def n_weights_(self) -> int:
        return sum(w.size for w in self.weights_)

    def _forward(self, X, Ws):
        W1, W2, W3 = Ws
        n1 = X @ W1[:, 1:].T + W1[:, 0]
        h1, d1 = _act_np(self.activation, self.freq, n1)
        n2 = h1 @ W2[:, 1:].T + W2[:, 0]
        h2, d2 = _act_np(self.activation, self.freq, n2)
        out = h2 @ W3[:, 1:].T + W3[:, 0]
        return out, (h1, d1, h2, d2)

    def _output(self, X, Ws):
        """The network's output alone (``_forward(X, Ws)[0]``, the same numbers, no derivatives)."""
        W1, W2, W3 = Ws
        h1 = _value_np(self.activation, self.freq, X @ W1[:, 1:].T + W1[:, 0])
        h2 = _value_np(self.activation, self.freq, h1 @ W2[:, 1:].T + W2[:, 0])
        return h2 @ W3[:, 1:].T + W3[:, 0]

    def predict(self, X):
        check_fitted(self, "weights_", "fit(X, y)")
        X, _ = check_xy(X, None)
        if X.shape[1] != self.weights_[0].shape[1] - 1:
            raise ValueError(f"X must have {self.weights_[0].shape[1] - 1} features, got {X.shape[1]}")
        out = self._output(scaled_inputs(self, X), self.weights_)
        return out[:, 0] if self._y1d else out

    def fit(self, X, y, X_val=None, y_val=None):
        self._check_params()
        X, Y, X_val, Y_val = check_fit_data(X, y, X_val, y_val)
        _check_data_scale(X, Y, X_val, Y_val, self.trainer, self.scale_inputs)
        for name in ("weights_", "history_"):     # a failed refit leaves no stale model
            self.__dict__.pop(name, None)
        self._y1d = np.ndim(y) == 1
        self.input_center_ = self.input_scale_ = None
        if self.scale_inputs:
            self.input_center_, self.input_scale_ = _fit_input_scale(X)
            X = scaled_inputs(self, X)
            X_val = None if X_val is None else scaled_inputs(self, X_val)
        rng = np.random.default_rng(self.random_state)
        n_in, n_o, h = X.shape[1], Y.shape[1], self.n_hidden
        Ws = [rng.uniform(-1, 1, size=(h, n_in + 1)), rng.uniform(-1, 1, size=(h, h + 1)) / np.sqrt(h),
              rng.uniform(-1, 1, size=(n_o, h + 1)) / np.sqrt(h)]
        ref, start = _rms0(Y), rms(self._output(X, Ws), Y)
        best_tr = np.inf
        hist = {"train_rms": [], "val_rms": [], "epochs": []}
        self.epochs_run_ = 0
        best = (np.inf, [w.copy() for w in Ws])
        states = [QuickpropState(w.shape) for w in Ws]
        N = X.shape[0]
        last_gain = 0
        for e in range(self.epochs):
            if self.trainer == "ndekf":
                perm = _perms(rng, 1, N)
                try:
                    _kernels.fixed_epochs(X, Y, Ws[0], Ws[1], Ws[2], K.ACTIVATIONS[self.activation], self.freq,
                                   perm, self.eta_q, self.eta_p)
                except _SINGULAR as err:
                    raise DivergenceError(f"ndekf training diverged at epoch {e + 1}: the A-matrix of eq 3-5 is "
                                          f"singular ({err}); {_scale_hint('ndekf', True)}") from err
            else:
                out, (h1, d1, h2, d2) = self._forward(X, Ws)
                R = out - Y
                g3 = np.concatenate([R.sum(0)[:, None], R.T @ h2], axis=1)
                B2 = (R @ Ws[2][:, 1:]) * d2
                g2 = np.concatenate([B2.sum(0)[:, None], B2.T @ h1], axis=1)
                B1 = (B2 @ Ws[1][:, 1:]) * d1
                g1 = np.concatenate([B1.sum(0)[:, None], B1.T @ X], axis=1)
                for w, g, s in zip(Ws, (g1, g2, g3), states):
                    quickprop_step(w, g, s, self.epsilon / N, self.mu, self.decay)
            if (e + 1) % self.eval_every == 0 or e == self.epochs - 1:
                tr = rms(self._output(X, Ws), Y)
                if not all(np.all(np.isfinite(w)) for w in Ws):
                    tr = np.nan
                _check_finite(self.trainer, tr, f"epoch {e + 1}", fixed=True)
                hist["train_rms"].append(tr)
                hist["epochs"].append(e + 1)
                score = tr
                if X_val is not None:
                    score = rms(self._output(X_val, Ws), Y_val)
                    if not np.isfinite(score):
                        raise DivergenceError(f"the validation error at epoch {e + 1} is not finite ({score}): "
                                              "scale X_val and y_val as the training data (to about [-1, 1])")
                    hist["val_rms"].append(score)
                if score < best[0] * (1 - 0.01):
                    last_gain = e
                if score < best[0]:
                    best = (score, [w.copy() for w in Ws])
                    best_tr = tr
                if self.plateau is not None and e - last_gain >= self.plateau:
                    break
        if hist["epochs"]:    # the weights kept: the best check's (a documented recovery from later growth)
            _check_growth(self.trainer, best_tr, start, ref, f"the {hist['epochs'][-1]} epochs", fixed=True)
        self.weights_ = best[1]
        self.history_ = hist
        self.epochs_run_ = hist["epochs"][-1] if hist["epochs"] else 0
        return self
