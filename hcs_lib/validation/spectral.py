"""Signal-to-symbol preprocessing of section 6.2.5: normalisation, framing, PSD features.

- :func:`scale_vector`, :func:`normalize`  the shared scale vector s (eq 6-40) and N^m (eq 6-38)
- :func:`hamming`                           the Hamming window (eq 6-47)
- :func:`fourier_psd`                       Hamming-Fourier PSD of a frame (eqs 6-44..6-56)
- :func:`walsh_matrix`, :func:`walsh_psd`   the Walsh transform in Walsh (sequency) order and its PSD (6-48..6-60)
- :func:`feature_matrix`                    T^mm of eqs 6-63..6-66: frames of every column, transform per column
"""
from __future__ import annotations

import numbers
from functools import lru_cache

import numpy as np

from ..base import check_int, check_size

__all__ = ["scale_vector", "normalize", "hamming", "fourier_psd", "walsh_matrix", "walsh_transform",
           "walsh_psd", "frames", "feature_matrix", "n_frames", "TRANSFORMS"]

#: Transforms of eq 6-63: Fourier PSD, Hamming-Fourier PSD, Walsh PSD, unity.
TRANSFORMS = ("F", "HF", "W", "G")


def _as_2d(X, name="X"):
    X = np.asarray(X, dtype=np.float64)
    if X.ndim == 1:
        X = X[:, None]
    if X.ndim != 2 or X.shape[0] == 0:
        raise ValueError(f"{name} must be a non-empty (t, D) array, got shape {X.shape}")
    if not np.all(np.isfinite(X)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return X


def _frames_2d(Y, name="Y"):
    """Frames in the rows of a finite (n, k) array (a 1-D array is one frame)."""
    Y = np.asarray(Y, dtype=np.float64)
    if Y.ndim not in (1, 2):
        raise ValueError(f"{name} must be one frame (k,) or frames in rows (n, k), got shape {Y.shape}")
    Y = np.atleast_2d(Y)
    if not np.all(np.isfinite(Y)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return Y


def _finite_result(out, what):
    if not np.all(np.isfinite(out)):
        raise ValueError(f"{what} overflows float64 for these data; scale them first (scale_vector, normalize)")
    return out


def scale_vector(datasets) -> np.ndarray:
    """s_d = max over all data sets and times of |x_td| (eq 6-40)."""
    if isinstance(datasets, np.ndarray):
        datasets = [datasets]
    if isinstance(datasets, (str, bytes)) or not hasattr(datasets, "__iter__"):
        raise TypeError(f"datasets must be a (t, D) array or a list of them, got {type(datasets).__name__}")
    datasets = list(datasets)
    if not datasets:
        raise ValueError("datasets is empty: give at least one (t, D) data set")
    arrs = [_as_2d(X, f"datasets[{k}]") for k, X in enumerate(datasets)]
    if len({a.shape[1] for a in arrs}) != 1:
        raise ValueError("all data sets must have the same number of columns D")
    s = np.max([np.abs(a).max(axis=0) for a in arrs], axis=0)
    if np.any(s == 0):
        raise ValueError(f"column(s) {np.flatnonzero(s == 0).tolist()} are zero in every data set: nothing to scale")
    return s


def normalize(X, s) -> np.ndarray:
    """N^m(X, s): each column divided by its scale (eq 6-38)."""
    X = _as_2d(X)
    s = np.asarray(s, dtype=np.float64)
    if s.shape != (X.shape[1],) or np.any(~np.isfinite(s)) or np.any(s <= 0):
        raise ValueError(f"s must be {X.shape[1]} positive finite scales, got {s}")
    with np.errstate(over="ignore"):
        U = X / s
    return _finite_result(U, "X / s")


def hamming(k: int) -> np.ndarray:
    """H_p = 0.54 - 0.46 cos(2 pi (p-1)/(k-1)), p = 1..k (eq 6-47); ``k`` an integer >= 2."""
    k = check_int("k", k, low=2)      # eq 6-47 divides by k - 1
    p = np.arange(k)
    return 0.54 - 0.46 * np.cos(2 * np.pi * p / (k - 1))


def _check_frame_length(k):
    if isinstance(k, bool) or not isinstance(k, numbers.Integral) or k < 2 or (int(k) & (int(k) - 1)):
        raise ValueError(f"frame length must be a power of two >= 2 (FFT/FWT), got {k!r}")
    return int(k)


def fourier_psd(Y, window: bool = True) -> np.ndarray:
    """PSD of eqs 6-52..6-56 for frames in the rows of ``Y`` (k/2 + 1 bins each).

    With ``window`` the frame is Hamming-windowed first (T_HF); without, plain T_F.
    H_ss = k sum_q H_q^2 (eq 6-56; k^2 for the unwindowed case).
    """
    Y = _frames_2d(Y)
    k = _check_frame_length(Y.shape[1])
    H = hamming(k) if window else np.ones(k)
    with np.errstate(over="ignore", invalid="ignore"):     # overflow is reported below
        f = np.fft.fft(Y * H, axis=1)     # |F_p| is the same for e^{+i} (eq 6-45) and e^{-i}
        p2 = np.abs(f) ** 2
        out = np.empty((Y.shape[0], k // 2 + 1))
        out[:, 0] = p2[:, 0]
        out[:, 1:k // 2] = p2[:, 1:k // 2] + p2[:, k - 1:k // 2:-1]
        out[:, k // 2] = p2[:, k // 2]
        out = out / (k * np.sum(H ** 2))
    return _finite_result(out, "the Fourier PSD")


@lru_cache(maxsize=16)
def walsh_matrix(k: int) -> np.ndarray:
    """The k x k Walsh matrix in Walsh (sequency) order: row p has p sign changes (eqs 6-49..6-51)."""
    k = _check_frame_length(k)
    check_size("the Walsh matrix", (k, k))
    H = np.array([[1.0]])
    while H.shape[0] < k:
        H = np.block([[H, H], [H, -H]])
    changes = np.sum(np.abs(np.diff(np.sign(H), axis=1)) > 0, axis=1)
    W = H[np.argsort(changes, kind="stable")]
    W.setflags(write=False)
    return W


def walsh_transform(Y) -> np.ndarray:
    """W_p(y) = sum_q y_q omega(q, p) in sequency order (eq 6-49), for frames in rows."""
    Y = _frames_2d(Y)
    with np.errstate(over="ignore", invalid="ignore"):     # overflow is reported below
        W = Y @ walsh_matrix(Y.shape[1]).T
    return _finite_result(W, "the Walsh transform")


def walsh_psd(Y) -> np.ndarray:
    """Walsh PSD (eqs 6-57..6-60): |w_0|^2, |w_2p-1|^2 + |w_2p|^2 (p = 1..k/2-1), |w_k-1|^2.

    The last bin pairs nothing: it is the single highest-sequency function w_{k-1}
    (the printed w_{k/2} repeats a coefficient already counted; book/deviations.md).
    """
    with np.errstate(over="ignore"):     # overflow is reported below
        w2 = walsh_transform(Y) ** 2
        k = w2.shape[1]
        out = np.empty((w2.shape[0], k // 2 + 1))
        out[:, 0] = w2[:, 0]
        out[:, 1:k // 2] = w2[:, 1:k - 1:2] + w2[:, 2:k - 1:2]
        out[:, k // 2] = w2[:, k - 1]
    return _finite_result(out, "the Walsh PSD")


def n_frames(t: int, k1: int, k2: int) -> int:
    """T_n = floor((t - k1)/k2 + 1) of eq 6-66: frames of ``k1`` samples every ``k2`` in ``t`` samples.

    Integers t >= 0, k1 >= 1, k2 >= 1; a sequence shorter than one frame holds 0 frames.
    """
    t = check_int("t", t, low=0)
    k1 = check_int("k1", k1)
    k2 = check_int("k2", k2)
    return max(0, (t - k1) // k2 + 1)


def frames(y, k1: int, k2: int) -> np.ndarray:
    """Frames y[tau : tau + k1] for tau = 0, k2, 2 k2, ... (eq 6-62), as rows."""
    y = np.asarray(y, dtype=np.float64)
    if y.ndim != 1:
        raise ValueError(f"y must be 1-D, got shape {y.shape}")
    k1 = check_int("k1", k1)
    k2 = check_int("k2", k2)
    if k2 > k1:
        raise ValueError(f"need integers kappa_1 >= kappa_2 > 0, got k1={k1!r}, k2={k2!r}")
    T = n_frames(y.size, k1, k2)
    if T < 1:
        raise ValueError(f"a sequence of {y.size} samples holds no frame of {k1}")
    idx = np.arange(T)[:, None] * k2 + np.arange(k1)[None, :]
    return y[idx]


def feature_matrix(U, transforms, k1: int, k2: int) -> np.ndarray:
    """T^mm_(phi, [k1, k2])(U) of eqs 6-63..6-66: a (T_n, K) feature matrix.

    ``transforms`` gives one of 'F', 'HF', 'W', 'G' per column of ``U``.
    """
    U = _as_2d(U, "U")
    transforms = list(transforms)
    if len(transforms) != U.shape[1]:
        raise ValueError(f"give one transform per column: {U.shape[1]} columns, {len(transforms)} transforms")
    bad = [t for t in transforms if t not in TRANSFORMS]
    if bad:
        raise ValueError(f"unknown transform(s) {bad}; choose from {TRANSFORMS}")
    if any(t != "G" for t in transforms):
        _check_frame_length(k1)
    blocks = []
    for d, tr in enumerate(transforms):
        Y = frames(U[:, d], k1, k2)
        if tr == "G":
            blocks.append(Y)
        elif tr == "W":
            blocks.append(walsh_psd(Y))
        else:
            blocks.append(fourier_psd(Y, window=(tr == "HF")))
    return np.concatenate(blocks, axis=1)
