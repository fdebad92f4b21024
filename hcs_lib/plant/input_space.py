"""The HCS model input space {x^nx, u^nu, z^nr} of eqs 2-23..2-29, normalisation, excision.

At step k a static model sees time-delayed histories of the state
``x = (v_xi, v_eta, omega)`` and of the controls ``u = (delta, phi)`` and the
road view ``z`` (eq 2-24), and predicts the next controls ``u(k+1)`` (eq 2-23).
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..base import Estimator, check_fitted, check_int
from .roads import Road, road_views
from .runs import Run
from .sim import DT

__all__ = ["DEFAULT_SPACE", "InputSpace", "input_vectors", "Normalizer", "offroad_keep_mask"]

_HIST = ("v_xi", "v_eta", "omega", "delta", "phi")


@dataclass(frozen=True)
class InputSpace:
    """Input space of eq 2-25: history lengths ``n_vxi .. n_phi`` and view sizes ``n_rx, n_ry``."""

    n_vxi: int = 0
    n_veta: int = 0
    n_omega: int = 0
    n_delta: int = 0
    n_phi: int = 0
    n_rx: int = 0
    n_ry: int = 0

    def __post_init__(self):
        for name, v in list(self.__dict__.items()):
            # Python or NumPy integers (not floats, not bools), stored as int
            object.__setattr__(self, name, check_int(f"InputSpace.{name}", v, low=0))
        if self.n_rx != self.n_ry and min(self.n_rx, self.n_ry) > 0:
            raise ValueError("n_rx and n_ry must be equal when both are used (one view, eq 2-24)")
        if self.n_in == 0:
            raise ValueError("an input space needs at least one input")

    @classmethod
    def short(cls, n_x: int, n_u: int, n_r: int) -> InputSpace:
        """The shorthand {x^nx, u^nu, z^nr} of eq 2-28."""
        return cls(n_x, n_x, n_x, n_u, n_u, n_r, n_r)

    @property
    def counts(self) -> tuple:
        return (self.n_vxi, self.n_veta, self.n_omega, self.n_delta, self.n_phi, self.n_rx, self.n_ry)

    @property
    def n_in(self) -> int:
        """Number of inputs, eq 2-27 (eq 2-29 for the shorthand)."""
        return int(sum(self.counts))

    @property
    def history(self) -> int:
        """Samples of history the vector needs (max of the time-delay lengths)."""
        return max(max(self.counts[:5]), 1)

    def labels(self) -> list:
        """Names of the inputs in order, e.g. ``v_xi(k-2) ... phi(k) r_x(1) ... r_y(n_r)``."""
        out = []
        for name, n in zip(_HIST, self.counts[:5]):
            out += [f"{name}(k-{n - 1 - i})" if n - 1 - i else f"{name}(k)" for i in range(n)]
        out += [f"r_x({i + 1})" for i in range(self.n_rx)]
        out += [f"r_y({i + 1})" for i in range(self.n_ry)]
        return out

    def __str__(self):
        parts = [f"{n}^{c}" for n, c in zip(("v_xi", "v_eta", "omega", "delta", "phi", "r_x", "r_y"), self.counts) if c]
        return "{" + ", ".join(parts) + "}"


def input_vectors(run, road: Road, space: InputSpace):
    """Input vectors zeta(k) (eq 2-26) and targets u(k+1) (eq 2-23) from a run.

    ``run`` is a :class:`~hcs_lib.plant.runs.Run` or a mapping of its columns (1-D, finite,
    all of one length).  The road view follows the run's own track along ``road``
    (:meth:`Road.track`), found from its first sample by a global search, so a run may
    start anywhere on the road: the rows of a run cut from a longer one equal that run's rows.

    Returns
    -------
    X : ndarray, shape (K, n_in)
    Y : ndarray, shape (K, 2)  — ``[delta(k+1), phi(k+1)]``
    k : ndarray, shape (K,)   — the sample index k of each row
    """
    if not isinstance(space, InputSpace):
        raise TypeError(f"space must be an InputSpace, got {type(space).__name__}")
    if not isinstance(road, Road):
        raise TypeError(f"road must be a hcs_lib.plant.roads.Road, got {type(road).__name__}")
    need = _HIST + ("x", "y", "theta")
    if isinstance(run, Run):
        run = run.columns
    elif not isinstance(run, Mapping):
        raise TypeError(f"run must be a Run or a mapping of its columns, got {type(run).__name__}")
    missing = [c for c in need if c not in run]
    if missing:
        raise ValueError(f"run is missing column(s) {missing}; input vectors need {list(need)}")
    cols = {}
    for c in need:
        try:
            a = np.asarray(run[c], dtype=np.float64)
        except (TypeError, ValueError):
            raise TypeError(f"run column {c!r} must be numbers") from None
        if a.ndim != 1:
            raise ValueError(f"run column {c!r} must be 1-D, got shape {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"run column {c!r} contains NaN or infinite values")
        cols[c] = a
    lengths = {c: a.size for c, a in cols.items()}
    if len(set(lengths.values())) > 1:
        raise ValueError(f"run columns must all have one length, got {lengths}")
    T = cols["v_xi"].size
    h = space.history
    if T < h + 1:
        raise ValueError(f"run has {T} samples; the input space needs at least {h + 1}")
    k = np.arange(h - 1, T - 1)
    blocks = []
    for name, n in zip(_HIST, space.counts[:5]):
        for lag in range(n - 1, -1, -1):
            blocks.append(cols[name][k - lag])
    X = np.stack(blocks, axis=1) if blocks else np.empty((k.size, 0))
    n_r = max(space.n_rx, space.n_ry)
    if n_r:
        s, _ = road.track(cols["x"], cols["y"])
        z = road_views(road, cols["x"][k], cols["y"][k], cols["theta"][k], s[k], n_r)
        parts = [X]
        if space.n_rx:
            parts.append(z[:, :n_r])
        if space.n_ry:
            parts.append(z[:, n_r:])
        X = np.concatenate(parts, axis=1)
    Y = np.stack([cols["delta"][k + 1], cols["phi"][k + 1]], axis=1)
    return X, Y, k


#: The default input space of the book's models: {x^3, u^3, z^10} of eq 4-1 (k = 3, the shortest
#: history after which Chapter 4's claim 3 finds the closed loop settled; n_r = 10 road-view points).
DEFAULT_SPACE = InputSpace.short(3, 3, 10)


class Normalizer(Estimator):
    """Affine map of each column onto [-1, 1] (section 4.1.3), fitted on training data."""

    def fit(self, X):
        X = np.asarray(X, dtype=np.float64)
        if X.ndim != 2 or X.shape[0] < 1:
            raise ValueError(f"X must be 2-D with at least one row, got shape {X.shape}")
        if not np.all(np.isfinite(X)):
            raise ValueError("X contains NaN or infinite values")
        self.min_ = X.min(axis=0)
        self.max_ = X.max(axis=0)
        # (max - min) / 2 and (max + min) / 2, halved first where the sum or the difference would
        # overflow (data near the largest floats, 1e308; halving is exact there); a span too small
        # to halve exactly (below 2**-1021, subnormal) counts as a constant column
        with np.errstate(over="ignore", invalid="ignore"):
            span = self.max_ - self.min_
            mid = self.max_ + self.min_
        half = np.where(np.isfinite(span), span / 2.0, self.max_ / 2.0 - self.min_ / 2.0)
        self.scale_ = np.where(half >= 2.0 ** -1022, half, 1.0)
        self.center_ = np.where(np.isfinite(mid), mid / 2.0, self.max_ / 2.0 + self.min_ / 2.0)
        return self

    def _check(self, X):
        check_fitted(self, "scale_", "fit(X)")
        X = np.asarray(X, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != self.scale_.size:
            raise ValueError(f"X must have shape (n, {self.scale_.size}), got {X.shape}")
        return X

    def transform(self, X):
        return (self._check(X) - self.center_) / self.scale_

    def inverse_transform(self, Z):
        return self._check(Z) * self.scale_ + self.center_

    def fit_transform(self, X):
        return self.fit(X).transform(X)


def offroad_keep_mask(d_xi, limit: float = 5.0, before: float = 1.0) -> np.ndarray:
    """Samples to keep for training: off-road intervals [t, t+t_l] and the ``before`` s ahead of each cut.

    Section 4.1.3 excises [t - 1 s, t + t_l] for every interval in which
    |d_xi| > ``limit``.  Returns a boolean mask (True = keep).
    """
    d = np.asarray(d_xi, dtype=np.float64)
    if d.ndim != 1 or not np.all(np.isfinite(d)):
        raise ValueError("d_xi must be a finite 1-D array")
    if not (np.isfinite(limit) and limit > 0 and np.isfinite(before) and before >= 0):
        raise ValueError(f"limit must be positive and before non-negative, both finite (seconds for before); "
                         f"got limit={limit!r}, before={before!r}")
    off = np.abs(d) > limit
    keep = ~off
    nb = int(round(before / DT))
    starts = np.flatnonzero(off & ~np.concatenate([[False], off[:-1]]))
    for s0 in starts:
        keep[max(s0 - nb, 0):s0] = False
    return keep
