"""The one estimator contract of hcs_lib (scikit-learn's).

Every estimator of the library (HMMs, the quantiser, the networks, the MLP, HCS
models, the Bayes rival, ...) derives from :class:`Estimator`:

- ``__init__`` stores each parameter exactly as given, under its own name, and
  does nothing else; :meth:`Estimator._check_params` validates them when ``fit``
  runs (so :func:`sklearn.base.clone`, ``get_params`` and ``set_params`` work);
- ``fit`` returns ``self``; what it learns ends in ``_``;
- using an estimator before ``fit`` raises :class:`NotFittedError` (scikit-learn's:
  both a ``ValueError`` and an ``AttributeError``) through :func:`check_fitted`;
- ``score`` means "higher is better" everywhere: the coefficient of determination
  R^2 for regressors (as scikit-learn's ``RegressorMixin``), the total
  log-likelihood for a density model (as hmmlearn's); each class's docstring says
  which.  Errors in the thesis's units have their own names (``rms``).

The checks below are the single validation layer for parameters: they accept
Python and NumPy numbers alike and name the parameter and what to fix.
"""
from __future__ import annotations

import numbers

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.exceptions import NotFittedError

__all__ = ["Estimator", "Regressor", "NotFittedError", "check_fitted", "check_int", "check_real", "check_choice",
           "check_xy", "check_fit_data", "rms"]


class Estimator(BaseEstimator):
    """Base of every hcs_lib estimator: scikit-learn's parameter handling, one validation hook."""

    def _check_params(self) -> None:
        """Raise ValueError/TypeError for an invalid parameter (called at the start of ``fit``)."""


class Regressor(RegressorMixin, Estimator):
    """Base of the regressors (networks, MLP): ``score(X, y)`` is R^2, higher is better."""


def check_fitted(estimator, attribute: str, how: str = "fit") -> None:
    """Raise :class:`NotFittedError` unless ``estimator`` has ``attribute`` (set by ``fit``)."""
    if not hasattr(estimator, attribute):
        raise NotFittedError(f"this {type(estimator).__name__} is not fitted yet; call {how} first")


def check_int(name: str, value, low: int = 1) -> int:
    """``value`` as an int; it must be an integer (Python or NumPy, not bool) >= ``low``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer, got {value!r} ({type(value).__name__})")
    if value < low:
        raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
    return int(value)


def check_real(name: str, value, low: float | None = None, high: float | None = None,
               low_open: bool = False, high_open: bool = False, allow_inf: bool = False) -> float:
    """``value`` as a float, a finite real number (infinities only with ``allow_inf``) in the given range."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {value!r} ({type(value).__name__})")
    v = float(value)
    if np.isnan(v) or (np.isinf(v) and not allow_inf):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    if low is not None and (v <= low if low_open else v < low):
        raise ValueError(f"{name} must be {'>' if low_open else '>='} {low}, got {value!r}")
    if high is not None and (v >= high if high_open else v > high):
        raise ValueError(f"{name} must be {'<' if high_open else '<='} {high}, got {value!r}")
    return v


def check_choice(name: str, value, choices) -> str:
    """``value``, which must be one of ``choices``."""
    if not isinstance(value, str) or value not in choices:
        raise ValueError(f"{name} must be one of {sorted(choices)}, got {value!r}")
    return value


def rms(pred, y) -> float:
    """Root-mean-square error over all patterns and outputs."""
    return float(np.sqrt(np.mean((np.asarray(pred) - np.asarray(y)) ** 2)))


def check_xy(X, y, name="X", y_name="y"):
    """``X`` (n_samples, n_features) and ``y`` (n_samples, n_outputs) as float arrays, checked (``y`` may be None)."""
    if np.iscomplexobj(X) or np.iscomplexobj(y):
        raise TypeError(f"{name} and {y_name} must be real numbers, got complex values")
    X = np.asarray(X, dtype=np.float64)
    if X.ndim == 1:
        X = X[:, None]
    if X.ndim != 2 or X.shape[0] == 0 or X.shape[1] == 0:
        raise ValueError(f"{name} must be a non-empty 2-D array (n_samples, n_features), got shape {X.shape}")
    if not np.all(np.isfinite(X)):
        raise ValueError(f"{name} contains NaN or infinite values")
    if y is None:
        return X, None
    y = np.asarray(y, dtype=np.float64)
    if y.ndim == 1:
        y = y[:, None]
    if y.ndim != 2 or y.shape[0] != X.shape[0]:
        raise ValueError(f"{y_name} must be (n_samples,) or (n_samples, n_outputs) with n_samples = {X.shape[0]}, "
                         f"got shape {y.shape}")
    if not np.all(np.isfinite(y)):
        raise ValueError(f"{y_name} contains NaN or infinite values")
    return X, y


def check_fit_data(X, y, X_val, y_val):
    """Validated (X, Y, X_val, Y_val) for ``fit``; the validation pair is optional but all or nothing.

    ``y`` is required and must have at least one output.
    """
    if y is None:
        raise ValueError("y is required: give the targets, (n_samples,) or (n_samples, n_outputs)")
    X, Y = check_xy(X, y)
    if Y.shape[1] == 0:
        raise ValueError(f"y must have at least one output column, got shape {np.shape(y)}")
    if (X_val is None) != (y_val is None):
        raise ValueError("give both X_val and y_val, or neither")
    Y_val = None
    if X_val is not None:
        X_val, Y_val = check_xy(X_val, y_val, "X_val", "y_val")
        if X_val.shape[1] != X.shape[1] or Y_val.shape[1] != Y.shape[1]:
            raise ValueError("validation data must have the training data's numbers of features and outputs")
    return X, Y, X_val, Y_val


__all__ += ["MAX_MAGNITUDE", "check_magnitude"]

#: The largest magnitude :func:`check_magnitude` accepts in training data.  Every error
#: measure squares the data and sums the squares; beyond about 1e154 a square is infinite,
#: so such values can only be fitted after scaling (the thesis's methods assume data
#: scaled to about [-1, 1]).  1e100 leaves room for sums over any number of samples.
MAX_MAGNITUDE = 1e100


def check_magnitude(name: str, A, limit: float = MAX_MAGNITUDE) -> None:
    """Raise ValueError if the finite array ``A`` has a value of magnitude above ``limit``."""
    A = np.asarray(A)
    if A.size:
        big = float(np.max(np.abs(A)))
        if big > limit:
            raise ValueError(f"{name} has values of magnitude up to {big:.3g}, beyond {limit:.0e}: its squares "
                             f"overflow in the training error; scale {name} to about [-1, 1]")
