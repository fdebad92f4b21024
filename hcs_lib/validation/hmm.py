"""Discrete hidden Markov models: scaled forward-backward and Baum-Welch (thesis App. B).

``DiscreteHMM`` follows hmmlearn's naming (Rabiner's symbols):

- ``startprob_``    pi, shape (n_states,)
- ``transmat_``     A, shape (n_states, n_states), rows sum to one
- ``emissionprob_`` B transposed: shape (n_states, n_symbols), row j is b_j(.)

The mathematics lives in a few compiled kernels (:mod:`hcs_lib.validation._kernels`): the scaled
forward pass (eqs B-5..B-10), the scaled backward pass (B-11..B-14) and one fused E-step that
accumulates the re-estimation sums of the *corrected* multi-sequence equations
B-16/B-17 (each sequence's expected counts normalised by its own likelihood); :meth:`DiscreteHMM.fit`
runs the whole Baum-Welch loop (E-step, stopping rule, M-step) in one compiled call, ``baum_welch``.
The printed form that Appendix B shows to be wrong (Rabiner's eqs 110/111, thesis
eq B-23) is available as ``reestimation="printed"`` so that the book can show its
failure; it is never the default.
"""
from __future__ import annotations

import numpy as np

from ..base import Estimator, check_choice, check_fitted, check_int, check_real, check_size
from ._kernels import baum_welch, loglik_all, semicontinuous_loglik
from ._kernels import relative_change as _relative_change

__all__ = ["DiscreteHMM", "Sequences", "check_sequences", "ZeroProbabilityError", "relative_change", "stop_iteration"]


class ZeroProbabilityError(ValueError):
    """A sequence has probability zero under a model (a symbol it cannot emit)."""


# ------------------------------------------------------------------ input checks
class Sequences(tuple):
    """A set of symbol sequences that :func:`check_sequences` has validated: checked once, trusted below.

    A tuple of the sequences (read-only int64 views into ``obs``), with ``obs`` (every symbol,
    the sequences one after another), ``lengths`` and ``max_symbol``.  :func:`check_sequences`
    returns one as it is (checking only ``max_symbol`` against the model's ``n_symbols``), so a data
    set is validated at the outermost public call it enters, and every function it is passed on to
    trusts it.  Its arrays are read-only, so a checked set cannot be altered into an unchecked one.
    """

    def __new__(cls, obs: np.ndarray, lengths: np.ndarray):
        obs.setflags(write=False)
        lengths.setflags(write=False)
        self = super().__new__(cls, np.split(obs, np.cumsum(lengths)[:-1]))
        self.obs, self.lengths, self.max_symbol = obs, lengths, int(obs.max())
        return self


def check_sequences(sequences, n_symbols: int | None = None, name: str = "sequences") -> Sequences:
    """Validate a list of symbol sequences once; return them as :class:`Sequences`.

    A single 1-D sequence is accepted and treated as a list of one.  A :class:`Sequences` (already
    checked) is returned as it is, after checking its symbols against ``n_symbols``.
    """
    if isinstance(sequences, Sequences):
        if n_symbols is not None and sequences.max_symbol >= n_symbols:
            raise ValueError(f"{name} has symbols outside [0, {n_symbols}): its largest is {sequences.max_symbol}")
        return sequences
    if isinstance(sequences, np.ndarray) and sequences.ndim == 1:
        sequences = [sequences]
    if isinstance(sequences, (str, bytes)) or not hasattr(sequences, "__len__"):
        raise ValueError(f"{name} must be a list of 1-D integer symbol sequences")
    if len(sequences) == 0:
        raise ValueError(f"{name} is empty: give at least one observation sequence")
    arrs = []
    for k, s in enumerate(sequences):
        a = np.asarray(s)
        if a.ndim != 1:
            raise ValueError(f"{name}[{k}] must be 1-D, got shape {a.shape}")
        if a.size == 0:
            raise ValueError(f"{name}[{k}] is empty: every observation sequence needs at least one symbol")
        if a.dtype.kind == "f":
            if not np.all(np.isfinite(a)):
                raise ValueError(f"{name}[{k}] contains NaN or infinite values; symbols are integers")
            if not np.all(a == np.round(a)):
                raise ValueError(f"{name}[{k}] contains non-integer values; symbols are integers 0..L-1")
        elif a.dtype.kind not in "iu":
            raise ValueError(f"{name}[{k}] has dtype {a.dtype}; symbols must be integers 0..L-1")
        a = a.astype(np.int64)
        if a.min() < 0 or (n_symbols is not None and a.max() >= n_symbols):
            hi = "" if n_symbols is None else f" < {n_symbols}"
            raise ValueError(f"{name}[{k}] has symbols outside [0{hi}): found {a.min()}..{a.max()}")
        arrs.append(a)
    return Sequences(np.concatenate(arrs), np.array([a.size for a in arrs], dtype=np.int64))


def relative_change(prev: float, total: float, criterion: str = "loglik") -> float:
    """The quantity eq 6-89 compares with delta_HMM, between two successive log-likelihoods.

    ``"loglik"``: (L_k - L_k-1) / |L_k|.  ``"probability"``: (P_k - P_k-1) / P_k = 1 - exp(L_k-1 - L_k).
    """
    check_choice("criterion", criterion, ("loglik", "probability"))
    return float(_relative_change(float(prev), float(total), criterion == "probability"))   # the fit's own rule


def stop_iteration(history, tol: float = 1e-6, n_stall: int = 5, criterion: str = "loglik"):
    """Where the stopping rule of eq 6-89 would end a run with this log-likelihood history.

    Returns the number of iterations performed at the stop (as ``n_iter_`` of
    :meth:`DiscreteHMM.fit` reports it), or ``None`` if the rule never fires.
    """
    check_real("tol", tol, allow_inf=True)
    n_stall = check_int("n_stall", n_stall)
    check_choice("criterion", criterion, ("loglik", "probability"))
    probability = criterion == "probability"
    stall = 0
    for k in range(1, len(history)):
        change = _relative_change(float(history[k - 1]), float(history[k]), probability)
        stall = stall + 1 if change < tol else 0
        if stall >= n_stall:
            return k + 1
    return None


# ------------------------------------------------------------------ the estimator
_MODES = {"corrected": 0, "printed": 1, "printed-weights": 2}

class DiscreteHMM(Estimator):
    """A discrete-output hidden Markov model trained by Baum-Welch.

    Parameters
    ----------
    n_states : int
        Number of hidden states n_s.
    n_symbols : int
        Number of output symbols L (symbols are 0..L-1).
    random_state : int or numpy Generator, optional
        Seed of the random non-zero initialisation (section 6.2.8) and of ``sample``.
    max_iter : int
        Upper bound on Baum-Welch iterations.
    tol : float
        delta_HMM of the stopping rule (eq 6-89), 1e-6 in the thesis; ``-inf``
        runs exactly ``max_iter`` iterations.
    n_stall : int
        Consecutive iterations the rule must hold (five in eq 6-89).
    criterion : {"loglik", "probability"}
        ``"loglik"`` (default): the relative change of the log-likelihood,
        (L_k - L_k-1) / |L_k| < tol.  ``"probability"``: eq 6-89 literally on
        probabilities, 1 - P_k-1 / P_k < tol, which for long sequences is an
        absolute log-likelihood change of about ``tol`` (see book/deviations.md).
    reestimation : {"corrected", "printed", "printed-weights"}
        Eqs B-16/B-17 (default); the printed equations App. B shows to be wrong,
        literally (``"printed"``); or only their 1/P_k weighting of each sequence,
        with the corrected denominators and rows renormalised (``"printed-weights"``).

    Attributes
    ----------
    startprob_, transmat_, emissionprob_ : ndarray
    history_ : list of float
        Total log-likelihood of the training sequences before each re-estimation.
    n_iter_ : int
        Iterations performed.
    converged_ : bool
        Whether the stopping rule was met before ``max_iter``.
    """

    def __init__(self, n_states: int = 8, n_symbols: int = 128, random_state=None, max_iter: int = 1000,
                 tol: float = 1e-6, n_stall: int = 5, criterion: str = "loglik",
                 reestimation: str = "corrected"):
        self.n_states = n_states
        self.n_symbols = n_symbols
        self.random_state = random_state
        self.max_iter = max_iter
        self.tol = tol
        self.n_stall = n_stall
        self.criterion = criterion
        self.reestimation = reestimation

    def _check_params(self):
        for name in ("n_states", "n_symbols", "max_iter", "n_stall"):
            check_int(name, getattr(self, name))
        check_real("tol", self.tol, allow_inf=True)
        check_choice("criterion", self.criterion, ("loglik", "probability"))
        check_choice("reestimation", self.reestimation, _MODES)

    # ------------------------------------------------------------- parameters
    def _rng(self):
        if isinstance(self.random_state, np.random.Generator):
            return self.random_state
        return np.random.default_rng(self.random_state)

    def init_random(self, rng=None):
        """Random non-zero parameters obeying eqs 6-87/6-88 (section 6.2.8)."""
        self._check_params()
        rng = self._rng() if rng is None else rng
        n, L = self.n_states, self.n_symbols

        def rows(shape):
            x = rng.uniform(0.01, 1.0, size=shape)
            return x / x.sum(axis=-1, keepdims=True)

        self.startprob_ = rows(n)
        self.transmat_ = rows((n, n))
        self.emissionprob_ = rows((n, L))
        return self

    def set_probabilities(self, startprob, transmat, emissionprob):
        """Set the model's probabilities by hand (checked: shapes, non-negative, rows summing to one).

        (``set_params``, as in scikit-learn, sets the constructor's parameters.)
        """
        self._check_params()
        pi = np.array(startprob, dtype=np.float64)
        A = np.array(transmat, dtype=np.float64)
        B = np.array(emissionprob, dtype=np.float64)
        n, L = self.n_states, self.n_symbols
        for name, x, shape in (("startprob", pi, (n,)), ("transmat", A, (n, n)), ("emissionprob", B, (n, L))):
            if x.shape != shape:
                raise ValueError(f"{name} must have shape {shape}, got {x.shape}")
            if not np.all(np.isfinite(x)) or np.any(x < 0):
                raise ValueError(f"{name} must be finite and non-negative")
            if not np.allclose(x.sum(axis=-1), 1.0, atol=1e-8):
                raise ValueError(f"{name} rows must sum to one")
        self.startprob_, self.transmat_, self.emissionprob_ = pi, A, B
        return self

    def _check_fitted(self):
        check_fitted(self, "emissionprob_", "fit, init_random or set_probabilities")

    def _probabilities(self):
        """(pi, A, B) checked against n_states and n_symbols: what the compiled kernels may index."""
        self._check_fitted()
        self._check_params()
        n, L = self.n_states, self.n_symbols
        out = []
        for name, shape in (("startprob_", (n,)), ("transmat_", (n, n)), ("emissionprob_", (n, L))):
            x = np.ascontiguousarray(getattr(self, name), dtype=np.float64)
            if x.shape != shape:
                raise ValueError(f"{name} has shape {x.shape}, but n_states={n} and n_symbols={L} need {shape}; "
                                 "set the probabilities with set_probabilities() or refit")
            if not np.all(np.isfinite(x)) or np.any(x < 0):
                raise ValueError(f"{name} must be finite and non-negative")
            out.append(x)
        return tuple(out)

    def floor(self, rho: float = 1e-4):
        """Flooring (section 6.2.7): raise probabilities below ``rho`` to ``rho``, renormalise rows.

        With m zero entries in a row this moves rho m / (1 + rho m) of its mass onto them.
        Returns ``self``.
        """
        self._probabilities()
        check_real("rho", rho, low=0, high=1, low_open=True, high_open=True)
        for name in ("startprob_", "transmat_", "emissionprob_"):
            x = np.maximum(getattr(self, name), rho)
            setattr(self, name, x / x.sum(axis=-1, keepdims=True))
        return self

    # ------------------------------------------------------------- training
    def fit(self, sequences, init: bool = True):
        """Baum-Welch over one or several sequences of unequal length.

        With ``init=True`` (default) the model starts from random non-zero
        parameters; with ``init=False`` from its current parameters.
        """
        self._check_params()
        seqs = check_sequences(sequences, self.n_symbols)
        obs, lengths = seqs.obs, seqs.lengths
        if init or not hasattr(self, "emissionprob_"):
            self.init_random()
        self.startprob_, self.transmat_, self.emissionprob_ = self._probabilities()
        mode = _MODES[self.reestimation]
        self.history_, self.converged_ = [], False
        big = np.iinfo(np.int64).max             # any integer type the checks accepted, as the kernel's int64
        pi, A, B, history, converged, zero = baum_welch(
            self.startprob_, self.transmat_, self.emissionprob_, obs, lengths, mode, min(int(self.max_iter), big),
            float(self.tol), min(int(self.n_stall), big), self.criterion == "probability")
        self.startprob_, self.transmat_, self.emissionprob_ = pi, A, B
        self.history_ = history.tolist()
        self.converged_ = bool(converged)
        if zero >= 0:
            raise ZeroProbabilityError(
                f"sequence {zero} has probability zero under the current model during training; "
                "start from non-zero parameters (init=True) or floor() the model first")
        self.n_iter_ = len(self.history_)
        return self

    # ------------------------------------------------------------- evaluation
    def log_likelihood(self, sequences) -> np.ndarray:
        """log P(O_k | lambda) for each sequence (scaled forward algorithm, B-5..B-10).

        Raises ``ZeroProbabilityError`` (a ``ValueError``) where a sequence has
        probability zero — a symbol the model never emits — with the remedy:
        ``floor()`` the model, or use ``log_likelihood_semicontinuous``.
        """
        return self._log_likelihood(self._probabilities(), check_sequences(sequences, self.n_symbols))

    def _log_likelihood(self, probabilities, seqs: Sequences) -> np.ndarray:
        # log_likelihood on the checked (pi, A, B) of _probabilities() and checked sequences: a caller scoring
        # many sets with one model checks the model once
        lls = loglik_all(*probabilities, seqs.obs, seqs.lengths)
        if not np.all(np.isfinite(lls)):
            k = int(np.flatnonzero(~np.isfinite(lls))[0])
            raise ZeroProbabilityError(
                f"sequence {k} has probability zero under this model (it contains a symbol or transition "
                "the model gives probability 0); floor() the model (section 6.2.7) or use "
                "log_likelihood_semicontinuous")
        return lls

    def score(self, sequences) -> float:
        """Total log-likelihood of the sequences (higher is better, as in hmmlearn)."""
        return float(self.log_likelihood(sequences).sum())

    def log_likelihood_semicontinuous(self, vectors, codebook, sigma2: float) -> np.ndarray:
        """log P(V | lambda) under semicontinuous evaluation (eqs 6-80..6-84), per sequence of vectors.

        ``vectors``: one (T, K) array or a list of them; ``codebook``: (L, K) array.
        """
        pi, A, B = self._probabilities()
        Q = np.asarray(codebook, dtype=np.float64)
        if Q.ndim != 2 or Q.shape[0] != self.n_symbols or Q.shape[1] == 0:
            raise ValueError(f"codebook must have shape ({self.n_symbols}, K), got {Q.shape}")
        if not np.all(np.isfinite(Q)):
            raise ValueError("codebook contains NaN or infinite values")
        sigma2 = check_real("sigma2", sigma2, low=0, low_open=True)
        if isinstance(vectors, np.ndarray) and vectors.ndim == 2:
            vectors = [vectors]
        if isinstance(vectors, (str, bytes)) or not hasattr(vectors, "__len__") or len(vectors) == 0:
            raise ValueError("vectors must be a (T, K) array or a non-empty list of them")
        out = []
        for k, V in enumerate(vectors):
            V = np.asarray(V, dtype=np.float64)
            if V.ndim != 2 or V.shape[1] != Q.shape[1] or V.shape[0] == 0:
                raise ValueError(f"vectors[{k}] must have shape (T, {Q.shape[1]}) with T > 0, got {V.shape}")
            if not np.all(np.isfinite(V)):
                raise ValueError(f"vectors[{k}] contains NaN or infinite values")
            ll = semicontinuous_loglik(pi, A, B, np.ascontiguousarray(V), np.ascontiguousarray(Q), sigma2)
            if not np.isfinite(ll):
                raise ZeroProbabilityError(f"vectors[{k}] has probability zero: increase sigma2")
            out.append(ll)
        return np.array(out)

    def sample(self, T: int, random_state=None):
        """Draw ``T`` symbols (and the hidden states) from the model. Returns (symbols, states).

        ``T`` is a positive integer (Python or NumPy).
        """
        self._probabilities()
        T = check_int("T", T)
        check_size(f"{T} samples (two uniforms and a state per step)", (T, 3))
        rng = np.random.default_rng(random_state) if random_state is not None else self._rng()
        n, L = self.n_states, self.n_symbols
        cA = np.cumsum(self.transmat_, axis=1)
        cB = np.cumsum(self.emissionprob_, axis=1)
        u = rng.random((int(T), 2))
        states = np.empty(int(T), dtype=np.int64)
        s = min(int(np.searchsorted(np.cumsum(self.startprob_), rng.random(), side="right")), n - 1)
        for t in range(int(T)):
            if t:
                s = min(int(np.searchsorted(cA[s], u[t, 0], side="right")), n - 1)
            states[t] = s
        syms = np.array([min(int(np.searchsorted(cB[s], u[t, 1], side="right")), L - 1)
                         for t, s in enumerate(states)], dtype=np.int64)
        return syms, states
