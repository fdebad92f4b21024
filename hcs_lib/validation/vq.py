"""The LBG vector quantiser (Linde, Buzo & Gray 1980; thesis section 6.2.6, Fig. 6-10).

Starting from one codeword (the centroid of all data), each round splits every
codeword q into q(1 + eps) and q(1 - eps) and then runs Lloyd iterations
(assign each vector to its nearest codeword, move each codeword to its cell's
centroid) until the relative fall in total distortion (eq 6-67) is below
``tol``.  After the last split the tolerance is divided by ten (footnote 7).

Distances are computed safely: data whose magnitudes would overflow (or underflow)
a squared distance are first scaled by a power of two (exact, so the nearest
codeword is the same as in exact arithmetic), the codebook is found in the scaled
space and scaled back; data of ordinary magnitude take the unscaled path unchanged.
"""
from __future__ import annotations

import numpy as np

from ..base import Estimator, check_fitted, check_int, check_real, real_array
from ._vq_kernels import assign_many, assign_near, centroid_sums, code_distances

__all__ = ["LBGQuantizer", "distortion"]


#: Data whose largest magnitude lies in [_SAFE_LOW, _SAFE_HIGH] need no scaling: a
#: squared distance of any two such vectors (up to 2^16 features) neither overflows
#: nor loses its digits to underflow.
_SAFE_LOW, _SAFE_HIGH = 2.0 ** -400, 2.0 ** 500


def code_neighbours(Q):
    """What :func:`~hcs_lib.validation._vq_kernels.assign_near` needs of a codebook ``Q`` (L, K): the codewords in
    order of their distance from each codeword, ``order`` (L, L), and those distances, ``D`` (L, L)."""
    Q = np.ascontiguousarray(Q, dtype=np.float64)
    if Q.ndim != 2 or Q.shape[0] == 0 or not np.all(np.isfinite(Q)):
        raise ValueError(f"Q must be a non-empty finite (L, K) codebook, got shape {Q.shape}")
    D = code_distances(Q)
    return np.ascontiguousarray(np.argsort(D, axis=1)), D


def _check_data(V, name="data", n_features=None):
    V = real_array(name, V)
    if V.ndim != 2 or V.shape[0] == 0 or V.shape[1] == 0:
        raise ValueError(f"{name} must be a non-empty 2-D array (n_vectors, n_features), got shape {V.shape}")
    if n_features is not None and V.shape[1] != n_features:
        raise ValueError(f"{name} must have {n_features} features (columns), got {V.shape[1]}")
    if not np.all(np.isfinite(V)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return np.ascontiguousarray(V)


def _scale(*arrays) -> float:
    """1.0 for data of ordinary magnitude, else a power of two that brings the largest magnitude near 1."""
    m = max(float(np.max(np.abs(a))) for a in arrays)
    if m == 0.0 or _SAFE_LOW <= m <= _SAFE_HIGH:
        return 1.0
    return float(np.ldexp(1.0, int(np.frexp(m)[1]) - 1))


def _nearest(V, Q):
    """(index, squared distance) of the nearest codeword, safe from overflow and underflow."""
    s = _scale(V, Q)
    if s == 1.0:
        return assign_many(V, Q)
    idx, dist = assign_many(V / s, Q / s)
    return idx, _units(dist, s)


def _units(D, s):
    """A squared distance of data scaled by 1/s in the data's units (inf where it is not representable)."""
    if s == 1.0:
        return D
    with np.errstate(over="ignore"):
        return (D * s) * s


def distortion(V, codebook) -> float:
    """Total distortion D(V, Q_L) of eq 6-67: sum of squared distances to the nearest codeword.

    ``V`` is (n, K), ``codebook`` (L, K) with L >= 1, both finite.  The result is ``inf``
    only where the true distortion exceeds the largest float.
    """
    V = _check_data(V, "V")
    Q = _check_data(codebook, "codebook", V.shape[1])
    with np.errstate(over="ignore"):
        return float(_nearest(V, Q)[1].sum())


class LBGQuantizer(Estimator):
    """LBG vector quantiser with a codebook of ``n_codes`` = 2^m vectors.

    Parameters
    ----------
    n_codes : int
        Codebook size L, a power of two.
    split_offset : float
        eps of the centroid split (1e-4 in the thesis).
    tol : float
        delta_VQ, the relative distortion change that ends a round (0.01; divided
        by ten after the last split).
    max_iter : int
        Upper bound on Lloyd iterations per round.
    random_state : None, int or sequence of int
        None (the thesis's LBG): every centroid splits along itself, c (1 +- eps).  A seed: along a
        random sign vector r drawn afresh at each split, c (1 +- eps r), so that the codebook is one
        draw of LBG's outcomes (Lloyd's local optima) and its variation can be sampled; the book's
        similarity replicates seed it (Chapters 7-9).

    Attributes
    ----------
    codebook_ : ndarray, shape (L, K)
    history_ : list of (L, distortion) after every Lloyd iteration
    """

    def __init__(self, n_codes: int = 128, split_offset: float = 1e-4, tol: float = 0.01,
                 max_iter: int = 200, random_state=None):
        self.n_codes = n_codes
        self.split_offset = split_offset
        self.tol = tol
        self.max_iter = max_iter
        self.random_state = random_state

    def _check_params(self):
        L = check_int("n_codes", self.n_codes)
        if L & (L - 1):
            raise ValueError(f"n_codes must be a power of two (1, 2, 4, ...), got {self.n_codes!r}")
        check_real("split_offset", self.split_offset, low=0, high=1, low_open=True, high_open=True)
        check_real("tol", self.tol, low=0, low_open=True)
        check_int("max_iter", self.max_iter)
        r = self.random_state
        seq = isinstance(r, (list, tuple)) and all(isinstance(x, (int, np.integer)) and not isinstance(x, bool)
                                                   and x >= 0 for x in r)
        if not (r is None or seq or (isinstance(r, (int, np.integer)) and not isinstance(r, bool) and r >= 0)):
            raise TypeError(f"random_state must be None, a non-negative int or a sequence of them, got {r!r}")

    def fit(self, V):
        """Grow the codebook on the (n, K) data ``V``; n must be at least ``n_codes``."""
        self._check_params()
        V = _check_data(V)
        if V.shape[0] < self.n_codes:
            raise ValueError(f"n_codes={self.n_codes} needs at least as many data vectors, got "
                             f"{V.shape[0]}: lower n_codes or give more data")
        # work in a power-of-two scaled copy where the data's magnitude would make distances
        # overflow; s = 1 (no change at all) for data of ordinary magnitude
        s = _scale(V)
        if s != 1.0:
            V = V / s
            lo, hi = V.min(axis=0), V.max(axis=0)
        Q = V.mean(axis=0, keepdims=True)
        idx, dist = assign_many(V, Q)
        self.history_ = [(1, _units(float(dist.sum()), s))]
        rng = None if self.random_state is None else np.random.default_rng(self.random_state)
        while Q.shape[0] < self.n_codes:
            if rng is None:
                Q = np.concatenate([Q * (1 + self.split_offset), Q * (1 - self.split_offset)])
            else:
                e = self.split_offset * rng.choice(np.array([-1.0, 1.0]), size=Q.shape)
                Q = np.concatenate([Q * (1 + e), Q * (1 - e)])
            last = Q.shape[0] == self.n_codes
            Q, idx = self._lloyd(V, Q, self.tol / 10 if last else self.tol, s, idx)
        if s != 1.0:
            # centroids lie in the data's bounding box; keep rounding from leaving it before scaling back
            Q = np.clip(Q, lo, hi) * s
        self.codebook_ = Q
        return self

    def _lloyd(self, V, Q, tol, s, idx):
        """Lloyd iterations on the codebook ``Q``; ``idx``: each vector's code before them (after a split,
        codeword l's cell is the one of its first half), where each nearest-code search starts
        (:func:`~hcs_lib.validation._vq_kernels.assign_near`: the same codes as the plain search,
        :func:`~hcs_lib.validation._vq_kernels.assign`, fast when few vectors change cells)."""
        prev = None
        for _ in range(self.max_iter):
            idx, dist = assign_near(V, Q, idx, *code_neighbours(Q))
            D = float(dist.sum())
            self.history_.append((Q.shape[0], _units(D, s)))
            if prev is not None and (prev - D) <= tol * max(D, 1e-300):
                break
            prev = D
            counts = np.bincount(idx, minlength=Q.shape[0])
            sums = centroid_sums(V, idx, Q.shape[0])
            empty = counts == 0
            Q = np.where(empty[:, None], Q, sums / np.maximum(counts, 1)[:, None])
            if empty.any():
                # an empty cell takes the vector that is worst represented now
                far = np.argsort(dist)[::-1][: int(empty.sum())]
                Q[np.flatnonzero(empty)] = V[far]
        return Q, idx

    def predict(self, V) -> np.ndarray:
        """Symbols o_t = index of the nearest codeword (eq 6-69)."""
        check_fitted(self, "codebook_", "fit(V)")
        Q = _check_data(self.codebook_, "codebook_")
        V = _check_data(V, "data", Q.shape[1])
        return _nearest(V, Q)[0]

    def fit_predict(self, V):
        return self.fit(V).predict(V)
