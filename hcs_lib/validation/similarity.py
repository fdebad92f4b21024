"""The HMM-based stochastic similarity measure (thesis section 6.2) and its Chapter 7 rivals.

- :func:`similarity`        sigma(O1, O2) of eq 6-15 from the four normalised probabilities P_ij (eq 6-14),
                            with the distance d = -log sigma (eq 6-28) and the one-sided measures (eq 7-24)
- :func:`cross_probabilities`  the P_ij table for many sets of sequences against many models
- :class:`GaussianBayes`    the Bayes classification measure zeta of eqs 7-7..7-13
- :func:`spectral_similarity`  sigma_s of eqs 7-16..7-20

Each side of a comparison is a list of one or more observation sequences (a set O-bar).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import logsumexp

from .._estimator import Estimator, check_fitted, check_int, check_real
from .hmm import DiscreteHMM, check_sequences
from .spectral import feature_matrix, fourier_psd, normalize, scale_vector
from .vq import LBGQuantizer

__all__ = ["SymbolEncoder", "similarity", "SimilarityResult", "fit_hmm", "fit_hmms", "normalized_probability",
           "cross_probabilities",
           "sigma_from_p", "GaussianBayes", "spectral_similarity", "spectral_features"]


class SymbolEncoder(Estimator):
    """The signal-to-symbol conversion T_all of eq 6-70, fitted on a collection of data sets.

    ``fit(datasets)`` computes the shared scale vector s (eq 6-40), the feature
    matrices V^n (eq 6-65) and an LBG codebook Q_L over all of them;
    ``transform(X)`` maps one (t, D) data set to its symbol sequence O_n (eq 6-68).

    Parameters
    ----------
    transforms : sequence of {'F', 'HF', 'W', 'G'}
        One per column (phi-bar).
    kappa1, kappa2 : int
        Frame length and frame step (eq 6-63).
    n_symbols : int
        Codebook size L (a power of two).
    """

    def __init__(self, transforms, kappa1: int = 16, kappa2: int = 8, n_symbols: int = 128, vq_params=None):
        self.transforms = transforms
        self.kappa1 = kappa1
        self.kappa2 = kappa2
        self.n_symbols = n_symbols
        self.vq_params = vq_params

    def _check_params(self):
        check_int("kappa1", self.kappa1)
        check_int("kappa2", self.kappa2)
        check_int("n_symbols", self.n_symbols)
        if self.vq_params is not None and not isinstance(self.vq_params, dict):
            raise TypeError(f"vq_params must be a dict of LBGQuantizer parameters, got {self.vq_params!r}")

    def features(self, X) -> np.ndarray:
        check_fitted(self, "scale_", "fit(datasets)")
        return feature_matrix(normalize(X, self.scale_), list(self.transforms), self.kappa1, self.kappa2)

    def fit(self, datasets, scale=None):
        """Fit the scale vector (unless ``scale`` is given) and the codebook on ``datasets``."""
        self._check_params()
        self.scale_ = scale_vector(datasets) if scale is None else np.asarray(scale, dtype=np.float64)
        V = np.concatenate([self.features(X) for X in datasets])
        self.quantizer_ = LBGQuantizer(self.n_symbols, **(self.vq_params or {})).fit(V)
        return self

    def transform(self, X) -> np.ndarray:
        check_fitted(self, "quantizer_", "fit(datasets)")
        return self.quantizer_.predict(self.features(X))


def _as_set(O, name):
    if isinstance(O, np.ndarray) and O.ndim == 1:
        return [O]
    if isinstance(O, (list, tuple)) and len(O) and np.ndim(O[0]) == 0:
        return [np.asarray(O)]
    return list(O)


def fit_hmm(sequences, n_states: int = 8, n_symbols: int | None = None, rho: float | None = 1e-4,
            random_state=None, **kw) -> DiscreteHMM:
    """Train an HMM on a set of sequences (Baum-Welch from random non-zero values), then floor it."""
    seqs = _as_set(sequences, "sequences")
    obs, _ = check_sequences(seqs)
    L = int(obs.max()) + 1 if n_symbols is None else int(n_symbols)
    m = DiscreteHMM(n_states, L, random_state=random_state, **kw).fit(seqs)
    if rho is not None:
        m.floor(rho)
    return m


def fit_hmms(sets, n_states: int = 8, n_symbols: int | None = None, rho: float | None = 1e-4,
             random_state=None, n_jobs: int = 2, **kw) -> list:
    """Fit one HMM per set of sequences (as :func:`fit_hmm`), ``n_jobs`` at a time.

    The compiled Baum-Welch kernels release the GIL, so threads run fits in parallel.
    Each set gets its own seed drawn from ``random_state``: results do not depend on ``n_jobs``.
    """
    from concurrent.futures import ThreadPoolExecutor

    sets = [_as_set(S, "sets") for S in sets]
    if n_symbols is None:
        n_symbols = max(int(check_sequences(S)[0].max()) for S in sets) + 1
    seeds = np.random.default_rng(random_state).integers(2**31, size=len(sets))
    job = lambda a: fit_hmm(a[0], n_states, n_symbols, rho, int(a[1]), **kw)  # noqa: E731
    if n_jobs <= 1:
        return [job(a) for a in zip(sets, seeds)]
    with ThreadPoolExecutor(max_workers=int(n_jobs)) as ex:
        return list(ex.map(job, zip(sets, seeds)))


def normalized_probability(model: DiscreteHMM, sequences) -> float:
    """P(O-bar | lambda)^(1/T-bar) of eq 6-14, computed in logs (footnote 1 of section 6.2.2)."""
    seqs = _as_set(sequences, "sequences")
    lls = model.log_likelihood(seqs)
    T = sum(len(s) for s in seqs)
    return float(np.exp(lls.sum() / T))


def sigma_from_p(P) -> float:
    """sigma = sqrt(P21 P12 / (P11 P22)) (eq 6-15) from a 2 x 2 table P[i, j] = P_ij."""
    P = np.asarray(P, dtype=np.float64)
    if P.shape != (2, 2) or np.any(P <= 0) or not np.all(np.isfinite(P)):
        raise ValueError(f"P must be a 2 x 2 table of positive probabilities, got {P}")
    return float(np.sqrt(P[1, 0] * P[0, 1] / (P[0, 0] * P[1, 1])))


@dataclass
class SimilarityResult:
    """sigma with what it was made of: ``P[i, j]`` = P_ij (eq 6-14) and the two models."""

    sigma: float
    P: np.ndarray
    models: tuple

    @property
    def distance(self) -> float:
        """d = -log sigma (eq 6-28)."""
        return float(-np.log(self.sigma))

    @property
    def one_sided(self) -> tuple:
        """(sigma~(lambda_1, O_2), sigma~(lambda_2, O_1)) = (P21/P11, P12/P22), eq 7-24."""
        P = self.P
        return float(P[1, 0] / P[0, 0]), float(P[0, 1] / P[1, 1])

    def __float__(self):
        return self.sigma


def similarity(O1, O2, n_states: int = 8, n_symbols: int | None = None, rho: float | None = 1e-4,
               random_state=None, models=None, **hmm_kw) -> SimilarityResult:
    """The stochastic similarity sigma(O1, O2) of eq 6-15.

    Parameters
    ----------
    O1, O2 : sequence or list of sequences
        The two sets of observation sequences (symbols 0..L-1).
    n_states : int
        States of both HMMs (they must be equal, eq 6-16).
    n_symbols : int, optional
        L; by default one more than the largest symbol seen on either side.
    rho : float or None
        Flooring after training (section 6.2.7); ``None`` disables it (then a
        symbol seen on one side only makes the comparison fail with a clear error).
    random_state : int, optional
        Seed of both models' random initialisation.
    models : (DiscreteHMM, DiscreteHMM), optional
        Already trained lambda_1, lambda_2 (then no training happens).
    **hmm_kw
        Passed to :class:`hcs_lib.validation.hmm.DiscreteHMM` (``max_iter``, ``tol``, ...).
    """
    S1, S2 = _as_set(O1, "O1"), _as_set(O2, "O2")
    o1, _ = check_sequences(S1, name="O1")
    o2, _ = check_sequences(S2, name="O2")
    L = int(max(o1.max(), o2.max())) + 1 if n_symbols is None else int(n_symbols)
    if models is None:
        rng = np.random.default_rng(random_state)
        seeds = rng.integers(2**31, size=2)
        m1 = fit_hmm(S1, n_states, L, rho, int(seeds[0]), **hmm_kw)
        m2 = fit_hmm(S2, n_states, L, rho, int(seeds[1]), **hmm_kw)
    else:
        m1, m2 = models
        if m1.n_states != m2.n_states:
            raise ValueError("both HMMs must have the same number of states (eq 6-16)")
    P = np.array([[normalized_probability(m, S) for m in (m1, m2)] for S in (S1, S2)])
    return SimilarityResult(sigma_from_p(P), P, (m1, m2))


def cross_probabilities(sets, models) -> np.ndarray:
    """P[i, j] = P(O-bar_i | lambda_j)^(1/T-bar_i) for every set of sequences and every model."""
    return np.array([[normalized_probability(m, S) for m in models] for S in sets])


# ------------------------------------------------------------------ Bayes classifier
class GaussianBayes(Estimator):
    """The Bayes classification measure of eqs 7-7..7-13.

    ``fit(classes)`` takes a list of (T_c, D) arrays, one per class C, and keeps
    each class's mean and covariance (eq 7-7).  ``zeta(U)`` returns, for each
    class, the posterior P(C | u_t) (eqs 7-9..7-11, equal priors by default)
    averaged over the rows u_t of ``U`` (eq 7-12); ``fraction(U)`` the share of
    rows whose most probable class is C (the alternative criterion of section 7.1.3).
    """

    def __init__(self, priors=None, reg: float = 1e-9):
        self.priors = priors
        self.reg = reg

    def fit(self, classes):
        check_real("reg", self.reg, low=0)
        if len(classes) < 2:
            raise ValueError("need at least two classes")
        self.means_, self.covs_ = [], []
        D = None
        for c, U in enumerate(classes):
            U = np.asarray(U, dtype=np.float64)
            if U.ndim != 2 or U.shape[0] < 2:
                raise ValueError(f"class {c}: need a (T, D) array with T >= 2, got shape {U.shape}")
            if not np.all(np.isfinite(U)):
                raise ValueError(f"class {c} contains NaN or infinite values")
            D = U.shape[1] if D is None else D
            if U.shape[1] != D:
                raise ValueError("all classes must have the same dimension D")
            self.means_.append(U.mean(axis=0))
            cov = np.atleast_2d(np.cov(U, rowvar=False))
            self.covs_.append(cov + self.reg * np.trace(cov) / D * np.eye(D))
        n = len(classes)
        pri = np.full(n, 1.0 / n) if self.priors is None else np.asarray(self.priors, dtype=np.float64)
        if pri.shape != (n,) or np.any(pri <= 0):
            raise ValueError(f"priors must be {n} positive numbers")
        self.log_priors_ = np.log(pri / pri.sum())
        return self

    def log_posteriors(self, U) -> np.ndarray:
        """log P(C | u_t) for every row (T, n_classes)."""
        check_fitted(self, "means_", "fit(classes)")
        U = np.asarray(U, dtype=np.float64)
        if U.ndim != 2 or U.shape[1] != self.means_[0].size:
            raise ValueError(f"U must have shape (T, {self.means_[0].size}), got {U.shape}")
        if not np.all(np.isfinite(U)):
            raise ValueError("U contains NaN or infinite values")
        D = U.shape[1]
        logp = np.empty((U.shape[0], len(self.means_)))
        for c, (mu, S) in enumerate(zip(self.means_, self.covs_)):
            Lc = np.linalg.cholesky(S)
            z = np.linalg.solve(Lc, (U - mu).T)
            logdet = 2 * np.log(np.diag(Lc)).sum()
            logp[:, c] = -0.5 * (z ** 2).sum(axis=0) - 0.5 * logdet - 0.5 * D * np.log(2 * np.pi)
        logp += self.log_priors_
        return logp - logsumexp(logp, axis=1, keepdims=True)

    def zeta(self, U) -> np.ndarray:
        """zeta_C(U) = mean over t of P(C | u_t) (eq 7-12)."""
        return np.exp(self.log_posteriors(U)).mean(axis=0)

    def fraction(self, U) -> np.ndarray:
        """Share of rows of U classified into each class (maximum posterior)."""
        lp = self.log_posteriors(U)
        return np.bincount(lp.argmax(axis=1), minlength=lp.shape[1]) / lp.shape[0]


# ------------------------------------------------------------------ spectral similarity
def spectral_features(X, s, length: int = 2**16) -> np.ndarray:
    """v* of eqs 7-16..7-18: each normalised column zero-padded to ``length``, its Fourier PSD, concatenated."""
    U = normalize(X, s)
    if U.shape[0] > length:
        raise ValueError(f"a run of {U.shape[0]} samples does not fit a frame of {length}; raise length")
    pad = np.zeros((length, U.shape[1]))
    pad[: U.shape[0]] = U
    return np.concatenate([fourier_psd(pad[:, d][None, :], window=False)[0] for d in range(U.shape[1])])


def spectral_similarity(v1, v2, length: int = 2**16) -> float:
    """sigma_s = 10^(-d_s), d_s = sqrt(|v1 - v2|^2 / 2^16) (eqs 7-19/7-20)."""
    v1 = np.asarray(v1, dtype=np.float64)
    v2 = np.asarray(v2, dtype=np.float64)
    if v1.shape != v2.shape or v1.ndim != 1:
        raise ValueError("v1 and v2 must be 1-D feature vectors of equal length")
    d = np.sqrt(np.sum((v1 - v2) ** 2) / length)
    return float(10.0 ** (-d))
