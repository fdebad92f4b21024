"""Models of human control strategy (thesis Chapter 4): an input space plus a learned static map.

An :class:`HCSModel` joins an :class:`~hcs_lib.plant.input_space.InputSpace` {x^nx, u^nu, z^nr}
(eq 2-28) with a regressor (a :class:`~hcs_lib.learning.networks.CascadeNetwork`, a fixed network, or
anything with ``fit(X, y, X_val, y_val)`` and ``predict(X)``), keeps its own
normalisation, and drives the simulator in closed loop.

Training data are prepared as in section 4.1.3: the off-road stretches of each run
and the second before each are excised; every input and output is mapped onto
[-1, 1]; the patterns are shuffled and split, half for training and half for testing
(the network stops on the test half's error).
"""
from __future__ import annotations

import time
from typing import NamedTuple

import numpy as np
from sklearn.base import clone

from ..base import Estimator, check_fitted, check_real
from ..plant.control import Controller, drive_policy, stability_profile
from ..plant.input_space import DEFAULT_SPACE, InputSpace, Normalizer, input_vectors, offroad_keep_mask
from ..plant.roads import OFFROAD_DXI, Road
from ._kernels import cascade_controls, cascade_drive_steps
from .ndekf import ACTIVATIONS
from .networks import CascadeNetwork

__all__ = ["HCSModel", "CascadeArrays", "cascade_arrays", "cascade_act", "cascade_steps"]


class CascadeArrays(NamedTuple):
    """A cascade HCS model as the compiled controls read it (:func:`cascade_arrays`): the model's input
    normalisation, the network's input scaling, its hidden units (input weights zero-padded to the widest,
    activation codes, frequencies), its output layer per car or shared (n_w, n_o, nz) and the output scaling."""

    in_c: np.ndarray
    in_s: np.ndarray
    net_scaled: bool
    net_c: np.ndarray
    net_s: np.ndarray
    Hw: np.ndarray
    kinds: np.ndarray
    freqs: np.ndarray
    W: np.ndarray
    out_c: np.ndarray
    out_s: np.ndarray


def cascade_arrays(model: HCSModel, output_weights=None) -> CascadeArrays:
    """The compiled controls' arrays of a fitted ``model`` whose network is a
    :class:`~hcs_lib.learning.networks.CascadeNetwork`, at its selected stage (``best_stage_`` hidden units).

    ``output_weights`` (n_w, n_o, nz), if given, replace that stage's output layer: car c of a drive then
    uses ``output_weights[c]`` (n_w cars) or, with n_w = 1, every car the same.  The arrays are copies: a
    snapshot of the fitted model.
    """
    net = getattr(model, "network_", None)
    if not isinstance(net, CascadeNetwork):
        raise TypeError("cascade_arrays needs a fitted HCSModel whose network is a CascadeNetwork")
    f = np.float64
    stage = net.best_stage_
    units = net.hidden_[:stage]
    d = net.n_inputs_
    Hw = np.zeros((len(units), d + max(len(units), 1)))
    for i, u in enumerate(units):
        Hw[i, :1 + d + i] = u["w"]
    W = np.array(net.stages_[stage][None] if output_weights is None else output_weights, dtype=f)
    if W.ndim != 3 or W.shape[1:] != net.stages_[stage].shape or not np.all(np.isfinite(W)):
        raise ValueError(f"output_weights must be finite (n_w, {net.stages_[stage].shape[0]}, "
                         f"{net.stages_[stage].shape[1]}) layers, got shape {W.shape}")
    scaled = getattr(net, "input_center_", None) is not None
    def flat(a):
        return np.array(a, dtype=f)       # a copy, C-contiguous

    return CascadeArrays(flat(model.in_norm_.center_), flat(model.in_norm_.scale_), scaled,
                         flat(net.input_center_ if scaled else np.zeros(d)),
                         flat(net.input_scale_ if scaled else np.ones(d)), Hw,
                         np.array([ACTIVATIONS[u["kind"]] for u in units], dtype=np.int64),
                         np.array([float(u["freq"]) for u in units], dtype=f), W,
                         flat(model.out_norm_.center_), flat(model.out_norm_.scale_))


def cascade_act(arrays: CascadeArrays, zeta, cars=None) -> np.ndarray:
    """u(k+1) (n, n_o) of the rows of a drive's zeta(k) (finite, (n, n_in)) by the compiled cascade controls;
    ``cars`` (n,) names the car of each row, for output layers per car.  The kernel checks the shapes and the
    car indices (a ValueError)."""
    zeta = np.ascontiguousarray(zeta, dtype=np.float64)
    cars = np.zeros(len(zeta), dtype=np.int64) if cars is None else np.ascontiguousarray(cars, dtype=np.int64)
    return cascade_controls(zeta, cars, *arrays)


def cascade_steps(arrays: CascadeArrays):
    """The compiled drive loop of the cascade controls, as
    :meth:`~hcs_lib.plant.control.Controller.compiled_steps` hands it to :func:`~hcs_lib.plant.control.drive`."""
    return lambda k0, k1, sim: cascade_drive_steps(k0, k1, sim, *arrays)


class HCSModel(Estimator, Controller):
    """A learned HCS model Gamma: zeta(k) -> u(k+1) = (delta, phi).

    Parameters
    ----------
    space : InputSpace
    network : regressor
        Fitted on normalised inputs and outputs.
    test_fraction : float
        Share of the patterns held out to stop training (one half in the thesis).
    random_state : int, optional
        Seed of the shuffle.

    Attributes
    ----------
    network_ : regressor
        The fitted network: a clone of ``network`` (which is left untouched), trained by ``fit``.
    in_norm_, out_norm_ : Normalizer
    train_rms_, test_rms_ : float
        RMS errors on the normalised training and test halves.
    n_patterns_ : int

    ``score`` is not defined: an HCS model is judged in the loop (Chapters 4 and 8), not by R^2.
    """

    _transient = ("_compiled",)       # the compiled controls' arrays: derived from the fit, not stored

    def __init__(self, space: InputSpace = DEFAULT_SPACE, network=None, test_fraction: float = 0.5,
                 random_state=None):
        self.space = space
        self.network = network
        self.test_fraction = test_fraction
        self.random_state = random_state

    def _check_params(self):
        if not isinstance(self.space, InputSpace):
            raise TypeError(f"space must be an InputSpace, got {type(self.space).__name__}")
        if self.network is not None and not (hasattr(self.network, "fit") and hasattr(self.network, "predict")):
            raise TypeError("network must have fit(X, y, X_val, y_val) and predict(X)")
        check_real("test_fraction", self.test_fraction, low=0, high=1, low_open=True, high_open=True)

    def training_data(self, runs, roads):
        """Raw (X, Y) over the runs, off-road stretches and the second before them excised."""
        runs, roads = list(runs), list(roads)
        if len(runs) != len(roads) or not runs:
            raise ValueError("give one road per run (and at least one run)")
        Xs, Ys = [], []
        for run, road in zip(runs, roads):
            if not isinstance(road, Road):
                raise TypeError(f"roads must be hcs_lib.plant.roads.Road objects, got {type(road).__name__}")
            X, Y, k = input_vectors(run, road, self.space)
            d_xi = np.asarray(run["d_xi"])
            keep = offroad_keep_mask(d_xi, OFFROAD_DXI, 1.0)
            ok = keep[k] & keep[k + 1]
            Xs.append(X[ok])
            Ys.append(Y[ok])
        return np.concatenate(Xs), np.concatenate(Ys)

    def prepare(self, runs, roads):
        """Fit the normalisation and split: normalised (Z_train, T_train, Z_test, T_test).

        ``fit`` trains on exactly these arrays; they are returned for analyses of the
        training itself (e.g. the convergence curves of Figs 4-16 and 4-17).
        """
        self._check_params()
        X, Y = self.training_data(runs, roads)
        if len(X) < 4:
            raise ValueError("too few patterns left after excision to train and test")
        self.in_norm_ = Normalizer().fit(X)
        self.out_norm_ = Normalizer().fit(Y)
        Z, T = self.in_norm_.transform(X), self.out_norm_.transform(Y)
        perm = np.random.default_rng(self.random_state).permutation(len(Z))
        n_test = int(round(self.test_fraction * len(Z)))
        te, tr = perm[:n_test], perm[n_test:]
        self.n_patterns_ = len(Z)
        return Z[tr], T[tr], Z[te], T[te]

    def fit(self, runs, roads):
        """Fit on one or more runs (each with the road it was driven on); ``fit_seconds_`` is how long it took."""
        t0 = time.perf_counter()
        Ztr, Ttr, Zte, Tte = self.prepare(runs, roads)
        network = CascadeNetwork() if self.network is None else clone(self.network)
        self.network_ = network.fit(Ztr, Ttr, Zte, Tte)
        self.train_rms_ = float(np.sqrt(np.mean((self._predict_norm(Ztr) - Ttr) ** 2)))
        self.test_rms_ = float(np.sqrt(np.mean((self._predict_norm(Zte) - Tte) ** 2)))
        self.fit_seconds_ = time.perf_counter() - t0
        return self

    def _predict_norm(self, Z):
        out = np.asarray(self.network_.predict(Z), dtype=np.float64)
        return out.reshape(len(Z), -1)

    def predict(self, X):
        """u(k+1) = (delta, phi) for raw input vectors X (n, n_in) of this model's input space."""
        check_fitted(self, "network_", "fit(runs, roads)")
        X = np.asarray(X, dtype=np.float64)
        if X.ndim == 1:
            X = X[None]
        if X.ndim != 2 or X.shape[1] != self.space.n_in:
            raise ValueError(f"inputs must have {self.space.n_in} columns for the input space {self.space}, "
                             f"got shape {X.shape}; was the model fitted on another input space?")
        return self.out_norm_.inverse_transform(self._predict_norm(self.in_norm_.transform(X)))

    def _cascade(self):
        """The compiled controls' arrays (:func:`cascade_arrays`) when the network is a cascade, built once per
        fit (rebuilt when the network, its selected stage or a normaliser is another); None otherwise."""
        net = getattr(self, "network_", None)
        if type(net) is not CascadeNetwork:
            return None
        objects, stage = (net, self.in_norm_, self.out_norm_), (net.best_stage_, len(net.hidden_))
        got = self.__dict__.get("_compiled")
        if got is None or got[1] != stage or any(a is not b for a, b in zip(got[0], objects)):
            got = self._compiled = (objects, stage, cascade_arrays(self))
        return got[2]

    def act(self, zeta, k):
        """The controller interface of :mod:`hcs_lib.plant.control`: u(k+1) for each row of zeta(k).

        :func:`~hcs_lib.plant.control.drive` hands in its own finite (n, n_in) array, so a cascade
        network's outputs are computed here without :meth:`predict`'s input checks, by the compiled
        controls (:func:`cascade_act`: :meth:`predict`'s operations row by row, the same controls to
        rounding), in one call a step.
        """
        arrays = self._cascade()
        return self.predict(zeta) if arrays is None else cascade_act(arrays, zeta)

    def compiled_steps(self):
        """With a cascade network, the whole drive in compiled code (:func:`cascade_steps`: the controls of
        :meth:`act` in the drive's own loop, bit for bit); None otherwise."""
        arrays = self._cascade()
        return None if arrays is None else cascade_steps(arrays)

    def drive(self, road: Road, n_steps: int, **kw) -> dict:
        """Drive one car over ``road`` in closed loop (1-D arrays); see :func:`hcs_lib.plant.control.drive`.

        For many cars at once pass the model to :func:`hcs_lib.plant.control.drive` (it is a controller).

        The network's outputs are mapped back to physical units and clipped to eqs
        2-18/2-19 (|delta| <= delta_max, phi_min <= phi <= phi_max); the pedal-increment
        constraint of the human interface (eqs 2-20/2-21) does not bind a continuous model.
        """
        check_fitted(self, "network_", "fit(runs, roads)")
        return drive_policy(self, road, self.space, n_steps, **kw)

    def stability_profile(self, radii, speeds_mph, **kw) -> dict:
        """max |d_xi| through the s-curve of Fig. 4-11 over radii x initial speeds (one batch)."""
        check_fitted(self, "network_", "fit(runs, roads)")
        return stability_profile(self, radii, speeds_mph, **kw)
