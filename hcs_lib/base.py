"""The one estimator contract of hcs_lib (scikit-learn's), public so that a new model can follow it.

Every estimator of the library (HMMs, the quantiser, the networks, the MLPs, HCS models, the
hybrid controller, the Bayes rival, the monitor, ...) derives from :class:`Estimator`:

- ``__init__`` stores each parameter exactly as given, under its own name, and does nothing
  else; every parameter has a default; :meth:`Estimator._check_params` validates them when
  ``fit`` runs (so :func:`sklearn.base.clone`, ``get_params`` and ``set_params`` work);
- ``fit`` returns ``self``; what it learns ends in ``_``, and nothing outside the estimator
  writes those attributes (a choice such as "keep one hidden unit" is a parameter:
  ``CascadeNetwork(min_hidden=1)``);
- the data forms are the thesis's: ``fit(X, y)`` for a regressor (rows of input vectors and
  targets), ``fit(sequences)`` for a sequence model (a list of integer symbol sequences,
  :class:`~hcs_lib.validation.hmm.DiscreteHMM`), ``fit(V)`` / ``fit(datasets)`` for the
  quantiser and the signal encoder (vectors; a list of (T, D) signal sets), ``fit(classes)``
  for the Bayes rival, and ``fit(runs, roads)`` for a model of human control (recorded runs
  X^(i,j), each with the road it was driven on: :class:`~hcs_lib.learning.hcs_model.HCSModel`,
  :class:`~hcs_lib.learning.hybrid.HybridModel`);
- using an estimator before ``fit`` raises :class:`NotFittedError` (scikit-learn's: both a
  ``ValueError`` and an ``AttributeError``) through :func:`check_fitted`;
- ``score`` is one float, and "higher is better" everywhere: the coefficient of determination
  R^2 for regressors (as scikit-learn's ``RegressorMixin``), the total log-likelihood for a
  density model (as hmmlearn's), the mean sigma to the reference for the monitor; each class's
  docstring says which.  Errors in the thesis's units have their own names (``rms``).

Validation data: a network's is a ``fit`` argument (``fit(X, y, X_val, y_val)``), as in
scikit-learn's own early-stopping estimators (``HistGradientBoostingRegressor.fit(X, y, ...,
X_val=None, y_val=None)``), while how to split and when to stop are constructor parameters: an
HCS model splits its runs into training and test halves itself (``HCSModel(test_fraction=...)``)
and hands both halves to its network, whose stopping rule (``patience``, ``max_hidden``,
``epochs``) is its own parameter.  Per-sample masks and a class count (``MLPClassifier.fit(...,
allowed, allowed_val, n_classes)``) are data, like ``sample_weight`` and ``partial_fit``'s
``classes``.

``tests/test_contract.py`` runs scikit-learn's structural checks on every estimator and the
contract's own (``fit`` returns self, keeps its parameters, refits the same).

The checks below are the single validation layer for parameters: they accept Python and NumPy
numbers alike and name the parameter and what to fix.
"""
from __future__ import annotations

import dataclasses
import errno
import importlib
import json
import numbers
import os
from pathlib import Path

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.exceptions import NotFittedError

__all__ = ["Estimator", "Regressor", "NotFittedError", "from_arrays", "check_fitted", "check_int", "check_real",
           "check_choice", "check_xy", "check_fit_data", "rms", "real_array",
           "check_size", "MAX_ARRAY_BYTES"]


class Estimator(BaseEstimator):
    """Base of every hcs_lib estimator: scikit-learn's parameter handling, one validation hook,
    and storage as plain arrays (:meth:`to_arrays`, :meth:`save`; never a pickle)."""

    def _check_params(self) -> None:
        """Raise ValueError/TypeError for an invalid parameter (called at the start of ``fit``)."""

    def to_arrays(self) -> dict:
        """The estimator (its parameters and everything ``fit`` learned) as a dict of plain arrays.

        The inverse is :func:`from_arrays`; :meth:`save` writes the same dict to an ``.npz`` file.
        """
        arrays: dict = {}
        spec = _encode(self, arrays)
        arrays[_SPEC] = np.array(json.dumps(spec, allow_nan=True))
        return arrays

    def save(self, path) -> Path:
        """Write the estimator to ``path`` (``.npz``, plain arrays and a JSON description; no pickle)."""
        path = Path(path)
        if path.suffix != ".npz":
            raise ValueError(f"estimators are saved as .npz files, got {path.name!r}")
        np.savez(path, **self.to_arrays())
        return path

    @classmethod
    def load(cls, path):
        """Read an estimator written by :meth:`save` (it must be a ``cls``)."""
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(errno.ENOENT, "no such estimator file" if not path.exists() else
                                    "not a file (an estimator is one .npz file)", str(path))
        try:
            with np.load(path, allow_pickle=False) as z:
                arrays = {k: z[k] for k in z.files}
        except Exception as exc:
            raise ValueError(f"{path.name}: not a readable estimator file ({exc})") from None
        est = from_arrays(arrays)
        if not isinstance(est, cls):
            raise TypeError(f"{path.name} holds a {type(est).__name__}, not a {cls.__name__}")
        return est


# ------------------------------------------------------------------ storage as arrays
# An estimator is encoded as JSON (parameters, learned scalars, lists, dicts, the names of
# hcs_lib classes) with every NumPy array stored beside it under a key.  Decoding only
# instantiates classes defined in hcs_lib that are estimators or dataclasses, so a file can
# never run code.
_SPEC = "__estimator__"


def _qualname(obj) -> str:
    t = type(obj)
    return f"{t.__module__}:{t.__qualname__}"


def _encode(v, arrays: dict):
    if v is None or isinstance(v, (bool, str)):
        return v
    if isinstance(v, (np.bool_,)):
        return bool(v)
    if isinstance(v, numbers.Integral):
        return int(v)
    if isinstance(v, numbers.Real):
        return float(v)
    if isinstance(v, np.ndarray):
        if v.dtype == object:
            raise TypeError("object arrays cannot be stored; use plain numeric arrays")
        key = f"a{len(arrays)}"
        arrays[key] = v
        return {"__array__": key}
    if isinstance(v, (list, tuple)):
        return {"__list__" if isinstance(v, list) else "__tuple__": [_encode(x, arrays) for x in v]}
    if isinstance(v, dict):
        if not all(isinstance(k, str) for k in v):
            raise TypeError("only dicts with str keys can be stored")
        return {"__dict__": {k: _encode(x, arrays) for k, x in v.items()}}
    if isinstance(v, Estimator):
        params = v.get_params(deep=False)
        skip = getattr(v, "_transient", ())        # run-time state (a drive's random stream), not the model
        state = {k: x for k, x in vars(v).items() if k not in params and k not in skip}
        return {"__class__": _qualname(v), "params": _encode(params, arrays), "state": _encode(state, arrays)}
    if dataclasses.is_dataclass(v) and not isinstance(v, type):
        fields = {f.name: getattr(v, f.name) for f in dataclasses.fields(v)}
        return {"__dataclass__": _qualname(v), "fields": _encode(fields, arrays)}
    raise TypeError(f"cannot store a {type(v).__name__} as arrays")


def _hcs_class(name: str):
    module, _, qual = name.partition(":")
    if not (module == "hcs_lib" or module.startswith("hcs_lib.")):
        raise ValueError(f"refusing to load class {name!r}: only hcs_lib classes are stored")
    obj = importlib.import_module(module)
    for part in qual.split("."):
        obj = getattr(obj, part)
    if not (isinstance(obj, type) and (issubclass(obj, Estimator) or dataclasses.is_dataclass(obj))):
        raise ValueError(f"refusing to load {name!r}: not an hcs_lib estimator or dataclass")
    return obj


def _decode(v, arrays: dict):
    if not isinstance(v, dict):
        return v
    if "__array__" in v:
        return arrays[v["__array__"]]
    if "__list__" in v:
        return [_decode(x, arrays) for x in v["__list__"]]
    if "__tuple__" in v:
        return tuple(_decode(x, arrays) for x in v["__tuple__"])
    if "__dict__" in v:
        return {k: _decode(x, arrays) for k, x in v["__dict__"].items()}
    if "__class__" in v:
        est = _hcs_class(v["__class__"])(**_decode(v["params"], arrays))
        est.__dict__.update(_decode(v["state"], arrays))
        return est
    if "__dataclass__" in v:
        return _hcs_class(v["__dataclass__"])(**_decode(v["fields"], arrays))
    raise ValueError(f"malformed estimator description: {sorted(v)}")


def from_arrays(arrays: dict):
    """The estimator that :meth:`Estimator.to_arrays` turned into ``arrays``."""
    if _SPEC not in arrays:
        raise ValueError(f"no {_SPEC!r} entry: these arrays do not hold an estimator")
    try:
        spec = json.loads(str(arrays[_SPEC]))
        return _decode(spec, arrays)
    except (KeyError, TypeError, json.JSONDecodeError) as exc:
        raise ValueError(f"malformed estimator arrays ({exc!r})") from None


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


def _memory_bytes() -> int:
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):      # not a POSIX system: assume 16 GiB
        return 16 * 2**30


#: The largest array (bytes) a size argument may ask for: a quarter of this machine's memory.  A size
#: nobody checks (a road view of 10**9 points, 10**12 HMM samples) is refused before it is allocated.
MAX_ARRAY_BYTES: int = _memory_bytes() // 4


def check_size(what: str, shape, itemsize: int = 8) -> tuple:
    """``shape`` (ints) if an array of it would take at most :data:`MAX_ARRAY_BYTES`; else a ValueError with
    the size and the limit (Python integers: no overflow, whatever the shape says)."""
    shape = tuple(int(n) for n in shape)
    nbytes = itemsize
    for n in shape:
        nbytes *= n
    if nbytes > MAX_ARRAY_BYTES:
        raise ValueError(f"{what} would take {nbytes / 2**30:.3g} GiB (shape {shape}), more than the limit of "
                         f"{MAX_ARRAY_BYTES / 2**30:.3g} GiB (a quarter of this machine's memory, "
                         "hcs_lib.base.MAX_ARRAY_BYTES): ask for less")
    return shape


def real_array(name: str, a) -> np.ndarray:
    """``a`` as a float64 array; TypeError for complex values (NumPy would drop their imaginary part
    silently), naming ``name``."""
    arr = np.asarray(a)
    if np.iscomplexobj(arr):
        raise TypeError(f"{name} must be real numbers, got complex values (NumPy would silently drop the "
                        "imaginary part): pass the real part yourself if that is what you mean")
    return arr.astype(np.float64, copy=False)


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
        return np.ascontiguousarray(X), None
    y = np.asarray(y, dtype=np.float64)
    if y.ndim == 1:
        y = y[:, None]
    if y.ndim != 2 or y.shape[0] != X.shape[0]:
        raise ValueError(f"{y_name} must be (n_samples,) or (n_samples, n_outputs) with n_samples = {X.shape[0]}, "
                         f"got shape {y.shape}")
    if not np.all(np.isfinite(y)):
        raise ValueError(f"{y_name} contains NaN or infinite values")
    # C order: the compiled kernels are compiled (and cached) once for it, not again for every strided view
    return np.ascontiguousarray(X), np.ascontiguousarray(y)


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
