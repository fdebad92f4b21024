"""The hybrid continuous/discontinuous controller of thesis Chapter 5 (Fig. 5-1).

Steering delta comes from a linear Ck model (Chapter 4's, eq 4-4).  The pedal phi is
discontinuous: at each step one of the eight actions A1..A8 of eqs 5-6..5-13 is drawn
at random (eq 5-5), with the posterior probability of eq 5-19,

    P(A_i | S_l) = b_i(l) P(A_i) / sum_j b_j(l) P(A_j),

where S_l is the LBG code (L = 512, eq 5-17) of the normalised input vector zeta(k) of
eq 5-14, b_i is the emission vector of the single-state, single-observable model of
action A_i (n_O = n_s = 1, eqs 5-1, 5-18: the frequencies of the codes among the steps
that took action A_i), and P(A_i) the action's prior (eqs 5-20/5-21: its frequency among
the gas-active or the brake-active steps).  Only the four actions of the active pedal
are admissible; the others have probability zero.

Two task-based modifications (section 5.1.5) stabilise the controller:

* eq 5-25, P(A3) += eps_s and P(A2) -= eps_s, or, when the data never eased off the gas
  (P(A3) = 0), eq 5-26, P(A4) += eps_s and P(A1) -= eps_s.  ``eps_s=None`` chooses eps_s
  on a validation road: the smallest value of ``eps_grid`` with which every one of
  ``n_check`` stochastic drives completes the road without losing it.
* eq 5-27: below v_min the brake is released (A8 with probability one).  The thesis
  leaves the gas-active case open; here, below v_min, the gas may not switch to the
  brake (A4 gets probability zero and the others are renormalised; A2 if nothing is
  left).  ``vmin_count_`` counts how often the rule released the brake during the last
  drive, per car.

Codes an action's data never visited get the floor ``rho`` (Chapter 6's flooring,
section 6.2.7), so that no code makes an observed action impossible (deviation 43).
"""
from __future__ import annotations

import numpy as np
from sklearn.base import clone

from ..base import Estimator, check_choice, check_fitted, check_int, check_real, real_array
from ..plant.control import Controller, drive, steps_to_drive
from ..plant.input_space import DEFAULT_SPACE, InputSpace, Normalizer
from ..plant.roads import Road
from ..plant.runs import MPH_TO_MPS
from ..plant.sim import VehicleParams
from ..validation._vq_kernels import assign_many
from ..validation.vq import LBGQuantizer, code_neighbours
from ._kernels import (
    PEDAL_MLP,
    PEDAL_SWITCHED,
    PEDAL_VQ,
    act_kernel,
    drive_steps,
    hybrid_step,
    label_transitions,
    mlp_probs,
    switched_force,
    table_probs,
)
from .hcs_model import HCSModel
from .mlp import MLPClassifier
from .networks import CascadeNetwork

__all__ = ["HybridModel", "N_ACTIONS", "EPS_GRID", "pedal_actions", "pedal_increments", "linear_ck",
           "action_statistics", "posterior_table"]

#: Actions A1..A8 (index 0 is A1).
N_ACTIONS = 8
#: The eps_s values tried on the validation road, smallest first (0 = no modification).
EPS_GRID = (0.0, 0.0025, 0.005, 0.0075, 0.01, 0.015, 0.02, 0.03, 0.05)
_GAS, _BRAKE = slice(0, 4), slice(4, 8)
_PHI_MIN, _PHI_MAX = VehicleParams().phi_min, VehicleParams().phi_max
#: The weakest brake force (N) a continuous brake model may give: the brake stays active until a switch.
_BRAKE_MIN = 1.0


def linear_ck(space: InputSpace, random_state=0) -> HCSModel:
    """An unfitted linear Ck model of ``space`` (section 4.2.2, eq 4-4: one candidate, 5 + 5 epochs,
    eta_Q = 0, eta_P = 1e-6, no hidden unit): the steering of the hybrid controller."""
    net = CascadeNetwork(trainer="ndekf", n_candidates=1, epochs_per_unit=10, eta_q=0.0, eta_p=1e-6, max_hidden=0,
                         random_state=random_state)
    return HCSModel(space, net, random_state=random_state)


def _active_pedal(phi) -> np.ndarray:
    """(n, 8) booleans: the four actions of the pedal active at each phi (A1..A4 for the gas, A5..A8 the brake)."""
    gas = np.asarray(phi) >= 0
    return np.concatenate([np.repeat(gas[:, None], 4, axis=1), np.repeat(~gas[:, None], 4, axis=1)], axis=1)


def pedal_actions(phi_k, phi_next, dphi_g: float, dphi_b: float, params: VehicleParams | None = None,
                  atol: float = 1e-6) -> np.ndarray:
    """The action (1..8) of each transition phi(k) -> phi(k+1) (eqs 5-6..5-13); ValueError if one fits none."""
    p = params if params is not None else VehicleParams()
    a = np.ascontiguousarray(phi_k, dtype=np.float64).ravel()
    b = np.ascontiguousarray(phi_next, dtype=np.float64).ravel()
    if a.shape != b.shape or not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise ValueError("phi_k and phi_next must be finite arrays of the same length")
    lab = label_transitions(a, b, float(dphi_g), float(dphi_b), p.phi_min, p.phi_max, atol)
    bad = np.flatnonzero(lab < 0)
    if bad.size:
        k = int(bad[0])
        raise ValueError(f"{bad.size} transition(s) fit no pedal action of eqs 2-20/2-21 with dphi_g={dphi_g}, "
                         f"dphi_b={dphi_b}; the first: phi {a[k]:.3f} -> {b[k]:.3f} N (give the run's own increments)")
    return lab + 1


def pedal_increments(phi_k, phi_next, params: VehicleParams | None = None, atol: float = 1e-6) -> tuple:
    """(dphi_g, dphi_b) read off recorded transitions: the median step of pressing harder on each pedal
    away from its limit (the subjects set their own, section 2.2.1 and Table 5-1).

    A change of phi by ``atol`` (N) or less is a held pedal, not a press, as in :func:`pedal_actions`:
    rounding-level noise on recorded data (the robustness check's perturbation) must not be read as
    an increment."""
    p = params if params is not None else VehicleParams()
    a, b = np.asarray(phi_k, dtype=np.float64), np.asarray(phi_next, dtype=np.float64)
    up = (a >= 0) & (b > a + atol) & (b < p.phi_max)
    down = (a < 0) & (b < a - atol) & (b > p.phi_min)
    if not up.any() or not down.any():
        raise ValueError("the data never press harder on both pedals away from their limits: give dphi_g and "
                         "dphi_b explicitly")
    return float(np.median(b[up] - a[up])), float(np.median(a[down] - b[down]))


def action_statistics(codes, actions, n_codes: int, rho: float | None = 1e-4):
    """The pedal model's statistics from training steps: each step's code S_l and action (1..8).

    Returns ``counts`` (8, n_codes), ``priors`` (8,) of eqs 5-20/5-21 (entries 0-3 the
    frequencies among gas-active steps, 4-7 among brake-active ones) and ``emission`` (8,
    n_codes): each action's code frequencies (the single-state model of eq 5-18), floored at
    ``rho`` and renormalised; an action never taken gets the uniform vector.
    """
    codes = np.asarray(codes)
    actions = np.asarray(actions)
    n_codes = check_int("n_codes", n_codes, low=1)
    if codes.shape != actions.shape or codes.ndim != 1 or codes.size == 0:
        raise ValueError("codes and actions must be 1-D arrays of the same, non-zero length")
    if not (np.issubdtype(codes.dtype, np.integer) and np.issubdtype(actions.dtype, np.integer)):
        raise TypeError("codes and actions must be integer arrays")
    if codes.min() < 0 or codes.max() >= n_codes:
        raise ValueError(f"codes must lie in 0..{n_codes - 1}")
    if actions.min() < 1 or actions.max() > N_ACTIONS:
        raise ValueError("actions must lie in 1..8 (A1..A8)")
    counts = np.zeros((N_ACTIONS, n_codes))
    np.add.at(counts, (actions - 1, codes), 1.0)
    n_i = counts.sum(axis=1)
    priors = np.zeros(N_ACTIONS)
    for part in (_GAS, _BRAKE):
        tot = n_i[part].sum()
        priors[part] = n_i[part] / tot if tot > 0 else 0.0
    emis = np.where(n_i[:, None] > 0, counts / np.maximum(n_i, 1)[:, None], 1.0 / n_codes)
    if rho is not None:
        check_real("rho", rho, low=0, high=1, low_open=True, high_open=True)
        emis = np.maximum(emis, rho)
        emis /= emis.sum(axis=1, keepdims=True)
    return counts, priors, emis


def posterior_table(emission, priors) -> np.ndarray:
    """P(A_i | S_l) of eq 5-19 for every code: (n_codes, 8), normalised separately over the gas
    actions (columns 0-3) and the brake actions (4-7); a pedal none of whose actions has
    probability gets zeros."""
    joint = np.asarray(emission, dtype=np.float64).T * np.asarray(priors, dtype=np.float64)[None, :]
    post = np.zeros_like(joint)
    for part in (_GAS, _BRAKE):
        tot = joint[:, part].sum(axis=1, keepdims=True)
        post[:, part] = np.where(tot > 0, joint[:, part] / np.where(tot > 0, tot, 1.0), 0.0)
    return post


#: The pedal models of the compiled step (:func:`~hcs_lib.learning._kernels.hybrid_step`), by name.
_KIND = {"vq": PEDAL_VQ, "mlp": PEDAL_MLP, "switched": PEDAL_SWITCHED}


class HybridModel(Estimator, Controller):
    """The hybrid controller of Fig. 5-1: linear Ck steering, HMM-based stochastic pedal (Chapter 5).

    Parameters
    ----------
    space : InputSpace
        The input space of eq 5-14 ({x^m, u^m, z^10} in the thesis): of both the steering
        model and the quantised pedal input; it must hold v_eta(k) (the forward speed) and phi(k).
    n_codes : int
        L, the LBG codebook size (512 in the thesis; a power of two).
    eps_s : float or None
        The prior modification of eqs 5-25/5-26; 0 for none, None to choose it on
        ``validation_road`` (see :meth:`fit`).
    v_min_mph : float or None
        v_min of eq 5-27 in mi/h; None: the 1st percentile of the training data's speed after
        the run first reaches its median speed (so the start from rest does not count).
    steering : HCSModel or None
        The steering model: a fitted one is used as it is, an unfitted one is cloned and
        fitted on the same runs; None fits :func:`linear_ck`.
    rho : float
        Floor of the emission vectors (Chapter 6's rho).
    dphi_g, dphi_b : float or None
        The pedal increments of eqs 2-20/2-21 (N); None reads them off the runs.
    eps_grid : tuple of float
        The eps_s tried when ``eps_s`` is None, smallest first.
    n_check : int
        Stochastic drives per eps_s on the validation road (one batch).
    lost : float
        A validation drive fails once |d_xi| exceeds this many metres.
    pedal : {"vq", "mlp", "switched"}
        "vq": the thesis's pedal model (codes, single-state action models, eq 5-19); "switched":
        the alternative architecture of Fig. 5-13: two continuous (linear least-squares) pedal
        models, one for phi >= 0 and one for phi < 0, fitted on the steps that do not switch,
        and four single-state switch/no-switch models on the same codes (stored as A1/A4 for the
        gas and A5/A8 for the brake) that decide when to switch, to -dphi_b or +dphi_g; "mlp": the
        modern baseline, behaviour cloning of the actions: a softmax classifier over the active
        pedal's four actions on the same normalised zeta (trained on one half of the steps,
        stopped on the other), sampled the same way, with the same rules 5-25..5-27 (a modified
        prior reweights its posterior by P'(A_i) / P(A_i)).
    classifier : MLPClassifier or None
        The classifier of ``pedal="mlp"`` (cloned; None: ``MLPClassifier()``).
    random_state : int or None
        Seeds the drives' random action draws: the stream restarts at every drive, so a
        seeded drive repeats exactly and another seed gives another drive.

    Attributes
    ----------
    steering_ : HCSModel
    norm_ : Normalizer, of the pedal input vectors
    codebook_ : (n_codes, n_in) in normalised units; ``quantizer_`` the fitted LBGQuantizer (``pedal="vq"``)
    counts_ : (8, n_codes) training steps per action and code (``pedal="vq"``)
    classifier_ : the fitted MLPClassifier (``pedal="mlp"``)
    pedal_models_ : [gas, brake] coefficients of the continuous pedal models on (normalised zeta, 1)
        (``pedal="switched"``)
    priors_ : (8,) P(A_i) as used (modified by eps_s); ``priors_data_`` as counted (eqs 5-20/5-21)
    emission_ : (8, n_codes) the emission vectors b_i, rows summing to one (floored; ``pedal="vq"``)
    eps_s_ : float, the eps_s used; ``modification_`` "5-25", "5-26" or "none"
    eps_trials_ : dict of the validation search (``eps``, ``n_finished``) when eps_s was chosen
    v_min_ : float, m/s
    dphi_g_, dphi_b_ : float
    vmin_count_ : (n_cars,) how often rule 5-27 released the brake in the last drive
    """

    _transient = ("_rng", "vmin_count_", "_fast", "_pedal", "_codes", "_neighbours")
    sees_world = True     # for the car indices: the rows of zeta are the cars still driving

    def __init__(self, space: InputSpace = DEFAULT_SPACE, n_codes: int = 512, eps_s=None, v_min_mph=None, steering=None,
                 rho: float = 1e-4, dphi_g=None, dphi_b=None, eps_grid=EPS_GRID, n_check: int = 4,
                 lost: float = 20.0, pedal: str = "vq", classifier=None, random_state=None):
        self.space = space
        self.n_codes = n_codes
        self.eps_s = eps_s
        self.v_min_mph = v_min_mph
        self.steering = steering
        self.rho = rho
        self.dphi_g = dphi_g
        self.dphi_b = dphi_b
        self.eps_grid = eps_grid
        self.n_check = n_check
        self.lost = lost
        self.pedal = pedal
        self.classifier = classifier
        self.random_state = random_state

    # ------------------------------------------------------------- validation
    def _check_params(self):
        if not isinstance(self.space, InputSpace):
            raise TypeError(f"space must be an InputSpace, got {type(self.space).__name__}")
        labels = self.space.labels()
        for need in ("v_eta(k)", "phi(k)"):
            if need not in labels:
                raise ValueError(f"the input space {self.space} must hold {need} (n_veta >= 1 and n_phi >= 1): "
                                 "the pedal model needs the speed and the current pedal")
        L = check_int("n_codes", self.n_codes, low=1)
        if L & (L - 1):
            raise ValueError(f"n_codes must be a power of two (LBG splits the codebook), got {L}")
        if self.eps_s is not None:
            check_real("eps_s", self.eps_s, low=0, high=1, high_open=True)
        if self.v_min_mph is not None:
            check_real("v_min_mph", self.v_min_mph, low=0)
        check_real("rho", self.rho, low=0, high=1, low_open=True, high_open=True)
        for name in ("dphi_g", "dphi_b"):
            if getattr(self, name) is not None:
                check_real(name, getattr(self, name), low=0, low_open=True)
        grid = np.asarray(self.eps_grid, dtype=np.float64) if np.ndim(self.eps_grid) == 1 else None
        if grid is None or grid.size == 0 or not np.all(np.isfinite(grid)) or np.any(grid < 0) \
                or np.any(np.diff(grid) <= 0):
            raise ValueError(f"eps_grid must be non-empty, non-negative and increasing, got {self.eps_grid!r}")
        check_int("n_check", self.n_check, low=1)
        check_real("lost", self.lost, low=0, low_open=True)
        check_choice("pedal", self.pedal, ("vq", "mlp", "switched"))
        if self.classifier is not None and not isinstance(self.classifier, MLPClassifier):
            raise TypeError(f"classifier must be an MLPClassifier, got {type(self.classifier).__name__}")
        if self.steering is not None:
            if not isinstance(self.steering, HCSModel):
                raise TypeError(f"steering must be an HCSModel (a linear Ck model), got {type(self.steering).__name__}")
            if self.steering.space != self.space:
                raise ValueError(f"the steering model's input space {self.steering.space} is not {self.space}")

    # ------------------------------------------------------------- training
    def fit(self, runs, roads, validation_road: Road | None = None):
        """Fit on runs (each with its road); ``validation_road`` chooses eps_s when ``eps_s`` is None."""
        self._check_params()
        runs, roads = list(runs), list(roads)
        if self.eps_s is None and not isinstance(validation_road, Road):
            raise ValueError("eps_s=None chooses eps_s on a validation road: give validation_road (a Road), "
                             "or set eps_s (0 for no modification)")
        for name in list(vars(self)):
            if name.endswith("_") and not name.startswith("_"):
                delattr(self, name)                     # a failed refit leaves no stale model
        self.__dict__.pop("_neighbours", None)          # the old codebook's neighbour lists
        st = self.steering
        if st is None:
            st = linear_ck(self.space, 0 if self.random_state is None else self.random_state)
        if not hasattr(st, "network_"):
            st = clone(st).fit(runs, roads)
        X, Y = st.training_data(runs, roads)
        labels = self.space.labels()
        i_phi, i_v = labels.index("phi(k)"), labels.index("v_eta(k)")
        phi0, phi1 = X[:, i_phi], Y[:, 1]
        if self.dphi_g is None or self.dphi_b is None:
            g, b = pedal_increments(phi0, phi1)
        dg = float(self.dphi_g) if self.dphi_g is not None else g
        db = float(self.dphi_b) if self.dphi_b is not None else b
        if self.pedal == "switched":      # Fig. 5-13: only whether the pedal switches is discrete
            gas = phi0 >= 0
            actions = np.where(gas, np.where(phi1 < 0, 3, 0), np.where(phi1 >= 0, 7, 4))
        else:
            actions = pedal_actions(phi0, phi1, dg, db) - 1
        if self.pedal != "mlp" and len(X) < self.n_codes:
            raise ValueError(f"{len(X)} training vectors are too few for {self.n_codes} codes; lower n_codes")
        norm = Normalizer().fit(X)
        Z = norm.transform(X)
        if self.pedal in ("vq", "switched"):
            vq = LBGQuantizer(n_codes=int(self.n_codes)).fit(Z)
            codes = vq.predict(Z)
            counts, priors, emis = action_statistics(codes, actions + 1, int(self.n_codes), self.rho)
            self.quantizer_, self.codebook_ = vq, np.ascontiguousarray(vq.codebook_)
            self.counts_, self.emission_ = counts, emis
            if self.pedal == "switched":  # the two continuous pedal models, fitted on the steps that do not switch
                self.pedal_models_ = []
                for part in (actions == 0, actions == 4):
                    if part.sum() <= Z.shape[1]:
                        raise ValueError("too few steps on one pedal to fit its continuous model")
                    A = np.column_stack([Z[part], np.ones(int(part.sum()))])
                    self.pedal_models_.append(np.linalg.lstsq(A, phi1[part], rcond=None)[0])
        else:
            priors = action_statistics(np.zeros_like(actions), actions + 1, 1, None)[1]
            allowed = _active_pedal(phi0)
            perm = np.random.default_rng(0 if self.random_state is None else self.random_state).permutation(len(Z))
            va, tr = perm[:len(Z) // 2], perm[len(Z) // 2:]
            clf = MLPClassifier() if self.classifier is None else clone(self.classifier)
            self.classifier_ = clf.fit(Z[tr], actions[tr], Z[va], actions[va], allowed[tr], allowed[va],
                                       n_classes=N_ACTIONS)
        self.steering_, self.norm_, self.priors_data_ = st, norm, priors
        self.dphi_g_, self.dphi_b_ = dg, db
        self._i_phi, self._i_v = i_phi, i_v
        self.modification_ = "5-26" if priors[2] == 0 else "5-25"
        if self.v_min_mph is not None:
            self.v_min_ = float(self.v_min_mph) * MPH_TO_MPS
        else:
            v = X[:, i_v]
            after = np.flatnonzero(v >= np.median(v))
            self.v_min_ = float(np.percentile(v[after[0]:], 1.0))
        if self.eps_s is not None:
            self._set_eps(float(self.eps_s))
        else:
            self._choose_eps(validation_road)
        return self

    def _modified_priors(self, eps):
        P = self.priors_data_.copy()
        up, down = (2, 1) if self.modification_ == "5-25" else (3, 0)
        if eps > P[down]:
            raise ValueError(f"eps_s={eps} exceeds P(A{down + 1})={P[down]:.4g}: the modified priors of eq "
                             f"{self.modification_} would be negative; choose a smaller eps_s")
        P[up] += eps
        P[down] -= eps
        return P

    def set_eps(self, eps_s: float):
        """Re-derive the priors and the posterior of a fitted model for another eps_s (0: none), as
        ``fit`` would with that eps_s and the same data (the codebook and emissions stay); returns self.

        The modification (5-25 or 5-26) is the one the data call for (section 5.1.5).
        """
        check_fitted(self, "priors_data_", "fit(runs, roads)")
        eps = check_real("eps_s", eps_s, low=0, high=1, high_open=True)
        self.modification_ = "5-26" if self.priors_data_[2] == 0 else "5-25"
        self._set_eps(eps)
        return self

    def _set_eps(self, eps):
        self.__dict__.pop("_pedal", None)    # the compiled pedal's arrays hold the posterior: rebuilt by reset
        self.priors_ = self._modified_priors(eps) if eps > 0 else self.priors_data_.copy()
        self.eps_s_ = float(eps)
        if eps == 0:
            self.modification_ = "none"
        if self.pedal != "mlp":
            self.posterior_table_ = posterior_table(self.emission_, self.priors_)     # P(A_i | S_l), eq 5-19
        else:   # the classifier's posterior holds the data's priors: reweight by the modified ones (Bayes)
            self._ratio = np.where(self.priors_data_ > 0, self.priors_ / np.where(self.priors_data_ > 0,
                                                                                 self.priors_data_, 1.0), 0.0)
            self.posterior_table_ = None

    def _choose_eps(self, road):
        kind = self.modification_
        tried, finished = [], []
        chosen = None
        for eps in self.eps_grid:
            self.modification_ = kind
            if eps > 0 and eps > self.priors_data_[1 if kind == "5-25" else 0]:
                break
            self._set_eps(float(eps))
            out = drive(self, [road] * int(self.n_check), steps_to_drive(road), v0=0.0, stop_offroad=float(self.lost))
            ok = sum(bool(r.finished) for r in out)
            tried.append(float(eps))
            finished.append(ok)
            if ok == self.n_check:
                chosen = float(eps)
                break
        self.eps_trials_ = {"eps": np.array(tried), "n_finished": np.array(finished)}
        self.stable_on_validation_ = chosen is not None
        self.modification_ = kind
        self._set_eps(chosen if chosen is not None else tried[-1] if tried else 0.0)

    # ------------------------------------------------------------- the controller
    def posterior(self, zeta, phi) -> np.ndarray:
        """P(A_i | S_l) of eq 5-19 for raw input vectors ``zeta`` (n, n_in) and pedals ``phi`` (n,):
        (n, 8), each row summing to one over the active pedal's four actions, zero elsewhere."""
        check_fitted(self, "priors_", "fit(runs, roads)")
        Z = self.norm_.transform(np.atleast_2d(np.asarray(zeta, dtype=np.float64)))
        phi = np.ascontiguousarray(np.broadcast_to(np.asarray(phi, dtype=np.float64), (len(Z),)))
        if not (np.all(np.isfinite(Z)) and np.all(np.isfinite(phi))):
            raise ValueError("zeta and phi must be finite")
        return self._probs(np.ascontiguousarray(Z), phi)[0]

    def _probs(self, Z, phi, args=None, hint=None):
        """(n, 8) action probabilities for normalised inputs ``Z`` and pedals ``phi`` (contiguous float
        arrays), zero off the active pedal (compiled, row by row: a car's row does not depend on the batch),
        and the codes (None for the classifier's pedal).  ``args``: :meth:`_pedal_arrays`, as ``reset``
        stored them for a drive (default: derived now); ``hint``: each row's code at the previous step
        (the nearest-code search starts there; the result is the same)."""
        kind, Q, table, order, D, Ws, bs, ratio, width, _, _ = self._pedal_arrays() if args is None else args
        if kind == PEDAL_MLP:
            return mlp_probs(Z, phi, Ws, bs, ratio, width), None
        return table_probs(Z, phi, Q, table, np.zeros(len(Z), dtype=np.int64) if hint is None else hint, order, D)

    def _pedal_arrays(self):
        """The pedal's arrays for the compiled kernels: (kind, codebook, eq 5-19's table, the codebook's
        neighbour lists, the classifier's layers and prior ratio, its widest layer, the switched pedal's two
        continuous models), with one-element placeholders for what this pedal does not have."""
        f = np.float64
        kind = _KIND[self.pedal]
        n_in = self.space.n_in
        if kind == PEDAL_MLP:
            Q, table = np.zeros((1, n_in)), np.zeros((1, N_ACTIONS))
            order, D = np.zeros((1, 1), dtype=np.int64), np.zeros((1, 1))
            Ws = tuple(np.ascontiguousarray(W, dtype=f) for W, _ in self.classifier_.weights_)
            bs = tuple(np.ascontiguousarray(b, dtype=f) for _, b in self.classifier_.weights_)
            ratio = np.ascontiguousarray(self._ratio, dtype=f)
            width = max([n_in] + [W.shape[0] for W in Ws])
        else:
            Q, table = self.codebook_, np.ascontiguousarray(self.posterior_table_, dtype=f)
            if getattr(self, "_neighbours", None) is None:     # of the codebook, which eps_s does not change
                self._neighbours = code_neighbours(Q)
            order, D = self._neighbours
            Ws, bs, ratio, width = (np.zeros((1, 1)),), (np.zeros(1),), np.zeros(N_ACTIONS), 1
        if kind == PEDAL_SWITCHED:
            gas, brake = (np.ascontiguousarray(c, dtype=f) for c in self.pedal_models_)
        else:
            gas = brake = np.zeros(1)
        return kind, Q, table, order, D, Ws, bs, ratio, width, gas, brake

    def _rules(self):
        """The arguments of the draw and of rule 5-27 in the compiled step."""
        return (self._i_phi, self._i_v, float(self.v_min_), float(self.dphi_g_), float(self.dphi_b_), _PHI_MIN,
                _PHI_MAX, _BRAKE_MIN)

    def codes(self, zeta) -> np.ndarray:
        """The LBG code S_l (eq 5-17) of each raw input vector."""
        check_fitted(self, "codebook_", "fit(runs, roads)")
        zeta = np.atleast_2d(real_array("zeta", zeta))
        if zeta.ndim != 2 or zeta.shape[1] != self.space.n_in or not np.all(np.isfinite(zeta)):
            raise ValueError(f"zeta must be finite input vectors of shape (n, {self.space.n_in}), got shape "
                             f"{zeta.shape}{'' if np.all(np.isfinite(zeta)) else ' with NaN or infinite values'}")
        Z = self.norm_.transform(zeta)
        return assign_many(np.ascontiguousarray(Z), self.codebook_)[0]

    def reset(self, roads) -> None:
        check_fitted(self, "priors_", "fit(runs, roads)")
        self._rng = np.random.default_rng(self.random_state)
        self.vmin_count_ = np.zeros(len(roads), dtype=np.int64)
        self._fast = self._compiled_step()
        self._pedal = self._pedal_arrays()
        self._codes = np.zeros(len(roads), dtype=np.int64)     # each car's last code: where its next search starts

    def _compiled_step(self):
        """The arrays :func:`~hcs_lib.learning._kernels.linear_steer` needs, when the steering is a linear cascade
        (no hidden unit installed, as :func:`linear_ck`); None otherwise (the steering model's own ``act``)."""
        st = self.steering_
        net = getattr(st, "network_", None)
        if not isinstance(net, CascadeNetwork) or net.best_stage_ != 0:
            return None
        scaled = getattr(net, "input_center_", None) is not None
        n_in = self.space.n_in
        f = np.float64
        return (np.ascontiguousarray(st.in_norm_.center_, f), np.ascontiguousarray(st.in_norm_.scale_, f), scaled,
                np.ascontiguousarray(net.input_center_ if scaled else np.zeros(n_in), f),
                np.ascontiguousarray(net.input_scale_ if scaled else np.ones(n_in), f),
                np.ascontiguousarray(net.stages_[0][0], f), float(st.out_norm_.center_[0]),
                float(st.out_norm_.scale_[0]), np.ascontiguousarray(self.norm_.center_, f),
                np.ascontiguousarray(self.norm_.scale_, f))

    def _current_pedal(self):
        """The compiled pedal's arrays of :meth:`reset`, rebuilt when :meth:`set_eps` has dropped them."""
        pedal = self.__dict__.get("_pedal")
        if pedal is None:
            pedal = self._pedal = self._pedal_arrays()
        return pedal

    def compiled_steps(self):
        """The whole drive in compiled code (:func:`~hcs_lib.learning._kernels.drive_steps`) when the steering is a
        linear cascade; None otherwise (the drive then calls :meth:`act` step by step, with the same result)."""
        fast = getattr(self, "_fast", None)
        if fast is None:
            return None
        pedal, rules, codes, fired, rng = self._current_pedal(), self._rules(), self._codes, self.vmin_count_, self._rng
        return lambda k0, k1, sim: drive_steps(k0, k1, sim, fast, pedal, rules, codes, fired, rng)

    def act(self, zeta, k, world=None):
        """u(k+1) for each car: delta from the Ck model, phi(k+1) by the drawn pedal action.

        ``world`` (from :func:`~hcs_lib.plant.control.drive`) names the cars the rows belong to, so
        that rule 5-27's firings are counted for the right car when some cars have stopped.
        """
        if not hasattr(self, "_rng"):
            raise RuntimeError("call reset(roads) before act (control.drive does)")
        zeta = np.ascontiguousarray(zeta, dtype=np.float64)
        n = len(zeta)
        cars = np.arange(n) if world is None else np.asarray(world["cars"])
        if len(cars) != n:
            raise ValueError(f"world['cars'] names {len(cars)} cars for {n} rows of zeta")
        u = self._rng.random(n)
        fired = np.zeros(n, dtype=np.int64)
        fast = getattr(self, "_fast", None)
        pedal = self._current_pedal()
        if fast is not None:          # linear Ck steering: the whole step in one compiled call
            out, codes = hybrid_step(zeta, fast, pedal, self._rules(), self._codes[cars], u, fired)
            self._codes[cars] = codes
            self.vmin_count_[cars] += fired
            return out
        delta = self.steering_.act(zeta, k)[:, 0]
        Z = np.ascontiguousarray(self.norm_.transform(zeta))
        phi_k = np.ascontiguousarray(zeta[:, self._i_phi])
        P, codes = self._probs(Z, phi_k, pedal, self._codes[cars])
        if codes is not None:
            self._codes[cars] = codes
        phi = act_kernel(P, phi_k, np.ascontiguousarray(zeta[:, self._i_v]), self.v_min_, u, self.dphi_g_,
                          self.dphi_b_, _PHI_MIN, _PHI_MAX, fired)
        self.vmin_count_[cars] += fired
        if self.pedal == "switched":       # no switch: the active pedal's continuous model sets the force
            switched_force(Z, phi_k, phi, self.pedal_models_[0], self.pedal_models_[1], _PHI_MIN, _PHI_MAX,
                            _BRAKE_MIN)
        return np.column_stack([delta, phi])

    def initial_controls(self):
        return None
