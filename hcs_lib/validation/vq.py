"""The LBG vector quantiser (Linde, Buzo & Gray 1980; thesis section 6.2.6, Fig. 6-10).

Starting from one codeword (the centroid of all data), each round splits every
codeword q into q(1 + eps) and q(1 - eps) and then runs Lloyd iterations
(assign each vector to its nearest codeword, move each codeword to its cell's
centroid) until the relative fall in total distortion (eq 6-67) is below
``tol``.  After the last split the tolerance is divided by ten (footnote 7).
"""
from __future__ import annotations

import numba as nb
import numpy as np

from .._estimator import Estimator, check_fitted, check_int, check_real

__all__ = ["LBGQuantizer", "distortion"]


@nb.njit(cache=True)
def _assign(V, Q):
    n, K = V.shape
    L = Q.shape[0]
    idx = np.empty(n, dtype=np.int64)
    dist = np.empty(n)
    for t in range(n):
        best = 1e300
        bi = 0
        for l in range(L):
            d = 0.0
            for m in range(K):
                e = Q[l, m] - V[t, m]
                d += e * e
                if d >= best:
                    break
            if d < best:
                best = d
                bi = l
        idx[t] = bi
        dist[t] = best
    return idx, dist


def distortion(V, codebook) -> float:
    """Total distortion D(V, Q_L) of eq 6-67: sum of squared distances to the nearest codeword."""
    V = np.ascontiguousarray(V, dtype=np.float64)
    Q = np.ascontiguousarray(codebook, dtype=np.float64)
    return float(_assign(V, Q)[1].sum())


class LBGQuantizer(Estimator):
    """LBG vector quantiser with a codebook of ``n_codewords`` = 2^m vectors.

    Parameters
    ----------
    n_codewords : int
        Codebook size L, a power of two.
    split_offset : float
        eps of the centroid split (1e-4 in the thesis).
    tol : float
        delta_VQ, the relative distortion change that ends a round (0.01; divided
        by ten after the last split).
    max_iter : int
        Upper bound on Lloyd iterations per round.

    Attributes
    ----------
    codebook_ : ndarray, shape (L, K)
    history_ : list of (L, distortion) after every Lloyd iteration
    """

    def __init__(self, n_codewords: int = 128, split_offset: float = 1e-4, tol: float = 0.01,
                 max_iter: int = 200):
        self.n_codewords = n_codewords
        self.split_offset = split_offset
        self.tol = tol
        self.max_iter = max_iter

    def _check_params(self):
        L = check_int("n_codewords", self.n_codewords)
        if L & (L - 1):
            raise ValueError(f"n_codewords must be a power of two (1, 2, 4, ...), got {self.n_codewords!r}")
        check_real("split_offset", self.split_offset, low=0, low_open=True)
        check_real("tol", self.tol, low=0, low_open=True)
        check_int("max_iter", self.max_iter)

    @staticmethod
    def _check(V):
        V = np.asarray(V, dtype=np.float64)
        if V.ndim != 2 or V.shape[0] == 0:
            raise ValueError(f"data must be a non-empty 2-D array (n_vectors, n_features), got shape {V.shape}")
        if not np.all(np.isfinite(V)):
            raise ValueError("data contains NaN or infinite values")
        return np.ascontiguousarray(V)

    def fit(self, V):
        self._check_params()
        V = self._check(V)
        Q = V.mean(axis=0, keepdims=True)
        self.history_ = [(1, distortion(V, Q))]
        while Q.shape[0] < self.n_codewords:
            Q = np.concatenate([Q * (1 + self.split_offset), Q * (1 - self.split_offset)])
            last = Q.shape[0] == self.n_codewords
            Q = self._lloyd(V, Q, self.tol / 10 if last else self.tol)
        self.codebook_ = Q
        return self

    def _lloyd(self, V, Q, tol):
        prev = None
        for _ in range(self.max_iter):
            idx, dist = _assign(V, Q)
            D = float(dist.sum())
            self.history_.append((Q.shape[0], D))
            if prev is not None and (prev - D) <= tol * max(D, 1e-300):
                break
            prev = D
            counts = np.bincount(idx, minlength=Q.shape[0])
            sums = np.zeros_like(Q)
            np.add.at(sums, idx, V)
            empty = counts == 0
            Q = np.where(empty[:, None], Q, sums / np.maximum(counts, 1)[:, None])
            if empty.any():
                # an empty cell takes the vector that is worst represented now
                far = np.argsort(dist)[::-1][: int(empty.sum())]
                Q[np.flatnonzero(empty)] = V[far]
        return Q

    def predict(self, V) -> np.ndarray:
        """Symbols o_t = index of the nearest codeword (eq 6-69)."""
        check_fitted(self, "codebook_", "fit(V)")
        V = self._check(V)
        if V.shape[1] != self.codebook_.shape[1]:
            raise ValueError(f"data must have {self.codebook_.shape[1]} features, got {V.shape[1]}")
        return _assign(V, self.codebook_)[0]

    def fit_predict(self, V):
        return self.fit(V).predict(V)
