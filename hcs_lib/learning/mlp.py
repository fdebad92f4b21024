"""The modern baseline: a multilayer perceptron trained in PyTorch by Adam or L-BFGS.

:class:`MLPRegressor` has the estimator interface of :mod:`hcs_lib.learning.networks`
(``fit(X, y, X_val, y_val)``, ``predict``), so an :class:`~hcs_lib.learning.hcs_model.HCSModel`
can hold it in place of a cascade network (behavioural cloning, Chapter 4) and
Chapter 3 sets it beside the cascades.  Training: tanh hidden layers, mean squared
error, float64; Adam with mini-batches, or full-batch L-BFGS with a strong-Wolfe line
search; early stopping on the validation RMS (the best check's weights are kept).
After ``fit`` the weights are copied to NumPy, so prediction inside the driving loop
costs a few matrix products and no PyTorch call.
"""
from __future__ import annotations

import numpy as np

from .._estimator import Regressor, check_choice, check_fit_data, check_fitted, check_int, check_real, check_xy

__all__ = ["MLPRegressor"]


class MLPRegressor(Regressor):
    """Fully connected tanh network with linear outputs, trained by Adam or L-BFGS.

    Parameters
    ----------
    hidden : tuple of int
        Units per hidden layer.
    optimizer : {"adam", "lbfgs"}
    lr : float
        Learning rate (Adam; L-BFGS uses 1 with its line search).
    batch_size : int
        Adam's mini-batch size.
    max_epochs : int
        Adam: epochs at most.  L-BFGS: ``max_epochs // 10`` steps of 20 iterations each.
    patience : int
        Checks without a lower validation RMS that end training: one check per epoch
        (Adam), or per L-BFGS step with patience ``max(1, patience // 10)``.
    random_state : int
        Seeds the weights and the mini-batch order (torch runs single-threaded, so a
        seed gives the same network).

    Attributes
    ----------
    weights_ : list of (W, b) NumPy arrays, one per layer
    history_ : dict with ``train_rms`` and ``val_rms`` per epoch
    best_epoch_ : int, the check whose weights are kept
    epochs_ : int, epochs run (L-BFGS: iterations)
    """

    def __init__(self, hidden=(64, 64), optimizer: str = "adam", lr: float = 1e-3, batch_size: int = 64,
                 max_epochs: int = 200, patience: int = 20, random_state: int = 0):
        self.hidden = hidden
        self.optimizer = optimizer
        self.lr = lr
        self.batch_size = batch_size
        self.max_epochs = max_epochs
        self.patience = patience
        self.random_state = random_state

    def _check_params(self):
        try:
            hidden = tuple(self.hidden)
        except TypeError:
            raise TypeError(f"hidden must be a tuple of layer sizes, got {self.hidden!r}") from None
        if not hidden:
            raise ValueError("hidden must name at least one layer size")
        for h in hidden:
            check_int("each hidden layer size", h)
        for name in ("batch_size", "max_epochs", "patience"):
            check_int(name, getattr(self, name))
        check_int("random_state", self.random_state, low=0)
        check_real("lr", self.lr, low=0, low_open=True)
        check_choice("optimizer", self.optimizer, ("adam", "lbfgs"))

    def fit(self, X, y, X_val=None, y_val=None):
        import torch

        self._check_params()
        X, Y, X_val, Y_val = check_fit_data(X, y, X_val, y_val)
        self._y1d = np.ndim(y) == 1
        if X_val is None:
            X_val, Y_val = X, Y
        torch.set_num_threads(1)
        torch.manual_seed(int(self.random_state))
        sizes = (X.shape[1], *(int(h) for h in self.hidden), Y.shape[1])
        layers = []
        for a, b in zip(sizes[:-1], sizes[1:]):
            layers += [torch.nn.Linear(a, b), torch.nn.Tanh()]
        net = torch.nn.Sequential(*layers[:-1]).double()
        lossf = torch.nn.MSELoss()
        Xt, Yt = torch.from_numpy(X), torch.from_numpy(Y)
        Xv, Yv = torch.from_numpy(X_val), torch.from_numpy(Y_val)
        hist = {"train_rms": [], "val_rms": []}
        best = {"val": np.inf, "state": None, "since": 0}

        def check(patience):
            """Record the errors; keep the best weights; True once patience has run out."""
            with torch.no_grad():
                tr = float(torch.sqrt(lossf(net(Xt), Yt)))
                va = float(torch.sqrt(lossf(net(Xv), Yv)))
            if not np.isfinite(tr):
                raise FloatingPointError("training diverged (non-finite error); lower lr")
            hist["train_rms"].append(tr)
            hist["val_rms"].append(va)
            if va < best["val"]:
                best.update(val=va, since=0, state=[p.detach().numpy().copy() for p in net.parameters()])
                self.best_epoch_ = len(hist["val_rms"])
            else:
                best["since"] += 1
            return best["since"] >= patience

        if self.optimizer == "adam":
            opt = torch.optim.Adam(net.parameters(), lr=self.lr)
            gen = torch.Generator().manual_seed(int(self.random_state))
            for _ in range(self.max_epochs):
                perm = torch.randperm(len(Xt), generator=gen)
                for i in range(0, len(Xt), self.batch_size):
                    idx = perm[i:i + self.batch_size]
                    opt.zero_grad()
                    lossf(net(Xt[idx]), Yt[idx]).backward()
                    opt.step()
                if check(self.patience):
                    break
            self.epochs_ = len(hist["val_rms"])
        else:
            opt = torch.optim.LBFGS(net.parameters(), lr=1.0, max_iter=20, history_size=50,
                                    line_search_fn="strong_wolfe")

            def closure():
                opt.zero_grad()
                loss = lossf(net(Xt), Yt)
                loss.backward()
                return loss

            for _ in range(max(1, self.max_epochs // 10)):
                opt.step(closure)
                if check(max(1, self.patience // 10)):
                    break
            self.epochs_ = 20 * len(hist["val_rms"])
        best_state = best["state"]
        self.weights_ = [(best_state[i], best_state[i + 1]) for i in range(0, len(best_state), 2)]
        self.history_ = hist
        self.n_weights_ = int(sum(w.size + b.size for w, b in self.weights_))
        return self

    def predict(self, X):
        check_fitted(self, "weights_", "fit(X, y)")
        X, _ = check_xy(X, None)
        if X.shape[1] != self.weights_[0][0].shape[1]:
            raise ValueError(f"X must have {self.weights_[0][0].shape[1]} features, got {X.shape[1]}")
        h = X
        for i, (W, b) in enumerate(self.weights_):
            h = h @ W.T + b
            if i < len(self.weights_) - 1:
                h = np.tanh(h)
        return h[:, 0] if self._y1d else h
