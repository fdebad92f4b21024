"""Dynamic time warping, the rival of Chapter 7's classification experiments (section 7.1).

:func:`dtw_distance` is the DTW distance of two multivariate series (Euclidean local cost, unconstrained
warping path); the compiled recursion is :func:`hcs_lib.validation._kernels.dtw_cost`.
"""
from __future__ import annotations

import numpy as np

from ._kernels import dtw_cost

__all__ = ["dtw_distance"]


def dtw_distance(a, b) -> float:
    """Dynamic-time-warping distance (Euclidean local cost, unconstrained warping path)."""
    a = np.ascontiguousarray(a, dtype=np.float64)
    b = np.ascontiguousarray(b, dtype=np.float64)
    if a.ndim != 2 or b.ndim != 2 or a.shape[1] != b.shape[1] or min(len(a), len(b)) == 0:
        raise ValueError("a and b must be non-empty (T, D) arrays with the same D")
    return float(dtw_cost(a, b))
