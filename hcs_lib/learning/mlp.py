"""The modern baseline: a multilayer perceptron trained by Adam or L-BFGS.

:class:`MLPRegressor` has the estimator interface of :mod:`hcs_lib.learning.networks`
(``fit(X, y, X_val, y_val)``, ``predict``), so an :class:`~hcs_lib.learning.hcs_model.HCSModel`
can hold it in place of a cascade network (behavioural cloning, Chapter 4) and
Chapter 3 sets it beside the cascades.  Training: tanh hidden layers, mean squared
error, float64; Adam with mini-batches, or full-batch L-BFGS with a strong-Wolfe line
search; early stopping on the validation RMS (the best check's weights are kept).

The initial weights are torch's (``torch.nn.Linear`` from the seeded generator), and so is the
mini-batch order (``torch.randperm``).  Adam's steps run compiled on one flat weight vector,
an epoch a call (:class:`_CompiledAdam`: backpropagation and torch's update): on networks of a few
dozen units a torch step, and a NumPy one, is mostly per-call overhead (``benchmarks/bench_mlp.py``
measures all three); the weights are torch's to rounding.  L-BFGS is
:class:`~hcs_lib.learning.lbfgs.LBFGS`, torch's optimizer and line search transcribed to NumPy, on
the same NumPy gradient.  The classifier trains in torch (:class:`_Adam`).  After ``fit`` the
weights are NumPy arrays, so prediction inside the driving loop costs a few matrix products and no
PyTorch call.
"""
from __future__ import annotations

import numpy as np

from ..base import (
    Estimator,
    Regressor,
    check_choice,
    check_fit_data,
    check_fitted,
    check_int,
    check_magnitude,
    check_real,
    check_xy,
)
from ._kernels import adam_epoch
from .lbfgs import LBFGS
from .quickprop import EXPLODE, DivergenceError

__all__ = ["MLPRegressor", "MLPClassifier"]


class _Adam:
    """Adam as ``torch.optim.Adam(params, lr, foreach=True)`` steps it, bit for bit, without its wrapper.

    The same ``torch._foreach_*`` kernels in the same order as torch's ``_multi_tensor_adam`` (betas
    0.9/0.999, eps 1e-8, no weight decay, amsgrad or maximize; bias corrections from the step count
    as a Python float, as torch's ``_get_value`` gives it), so the weights are those of the
    optimizer; what is skipped is the per-step bookkeeping (hooks, profiler records, state
    lookups), most of a small network's step.  ``tests/test_mlp_torch_oracle.py`` checks it against
    torch's own.
    """

    def __init__(self, params, lr, betas=(0.9, 0.999), eps=1e-8):
        import torch

        self.params = list(params)
        self.lr, self.beta1, self.beta2, self.eps = float(lr), float(betas[0]), float(betas[1]), float(eps)
        self.m = [torch.zeros_like(p, memory_format=torch.preserve_format) for p in self.params]
        self.v = [torch.zeros_like(p, memory_format=torch.preserve_format) for p in self.params]
        self.t = 0

    def zero_grad(self):
        for p in self.params:
            p.grad = None

    def step(self):
        import torch

        with torch.no_grad():
            grads = [p.grad for p in self.params]
            self.t += 1
            t = float(self.t)
            torch._foreach_lerp_(self.m, grads, 1 - self.beta1)
            torch._foreach_mul_(self.v, self.beta2)
            torch._foreach_addcmul_(self.v, grads, grads, 1 - self.beta2)
            n = len(self.params)
            step_size = [(self.lr / (1 - self.beta1 ** t)) * -1] * n
            bc2_sqrt = [(1 - self.beta2 ** t) ** 0.5] * n
            denom = torch._foreach_sqrt(self.v)
            torch._foreach_div_(denom, bc2_sqrt)
            torch._foreach_add_(denom, self.eps)
            torch._foreach_addcdiv_(self.params, self.m, denom, step_size)


def _tanh_net(sizes):
    """The parameters, in order, of torch's tanh MLP (Linear, Tanh, ..., Linear) in float64.

    Built as ``torch.nn.Sequential`` so that the initial weights are torch's own from the seeded
    global generator.  The regressor copies them into one flat NumPy vector (:func:`_flat`); the
    classifier trains them in torch, calling :func:`_forward` on the parameters (the modules'
    ``forward`` kernels without their call overhead).
    """
    import torch

    layers = []
    for a, b in zip(sizes[:-1], sizes[1:]):
        layers += [torch.nn.Linear(a, b), torch.nn.Tanh()]
    net = torch.nn.Sequential(*layers[:-1]).double()
    return list(net.parameters())


def _forward(params, x):
    """The forward pass of :func:`_tanh_net`'s network: ``F.linear`` and ``torch.tanh`` per layer."""
    import torch

    last = len(params) - 2
    for i in range(0, len(params), 2):
        x = torch.nn.functional.linear(x, params[i], params[i + 1])
        if i < last:
            x = torch.tanh(x)
    return x


def _activations(weights, X) -> list:
    """Every layer's outputs for the rows of X in NumPy, X first: ``weights`` the (W, b) of each layer,
    tanh between them, linear outputs."""
    acts = [X]
    for i, (W, b) in enumerate(weights):
        z = acts[-1] @ W.T
        z += b
        if i < len(weights) - 1:
            np.tanh(z, out=z)
        acts.append(z)
    return acts


def _forward_np(weights, X):
    """The network's outputs in NumPy (the last of :func:`_activations`)."""
    return _activations(weights, X)[-1]


def _flat(params) -> np.ndarray:
    """torch's parameters (W, b per layer) as one float64 vector, in their order."""
    return np.concatenate([p.detach().numpy().ravel() for p in params])


def _layers(theta, sizes) -> list:
    """(W, b) of each layer as views into the flat vector ``theta`` (the order of :func:`_flat`)."""
    out, k = [], 0
    for a, b in zip(sizes[:-1], sizes[1:]):
        out.append((theta[k:k + a * b].reshape(b, a), theta[k + a * b:k + a * b + b]))
        k += a * b + b
    return out


def _mse(layers, X, Y) -> float:
    """The network's mean squared error on (X, Y): torch's ``mse_loss``, the mean over every output."""
    e = _forward_np(layers, X) - Y
    return float(np.vdot(e, e)) / e.size


def _loss_grad(layers, grads, X, Y) -> float:
    """The mean squared error on (X, Y) and, into ``grads`` (views as :func:`_layers` gives), its gradient
    with respect to every W and b, by backpropagation through the tanh layers."""
    acts = _activations(layers, X)
    e = acts[-1] - Y
    delta = e * (2.0 / e.size)
    for i in range(len(layers) - 1, -1, -1):
        gW, gb = grads[i]
        np.matmul(delta.T, acts[i], out=gW)
        delta.sum(axis=0, out=gb)
        if i > 0:
            delta = delta @ layers[i][0]
            delta *= 1.0 - acts[i] * acts[i]
    return float(np.vdot(e, e)) / e.size


class _CompiledAdam:
    """Adam on the flat weights ``theta`` of a tanh MLP of ``sizes``: :class:`_Adam`'s update (torch's:
    bias-corrected moments, eps added to the corrected root of the second) on the gradient of
    :func:`_loss_grad`, one compiled call an epoch (:func:`~hcs_lib.learning._kernels.adam_epoch`).  On
    networks of a few dozen units a step in NumPy is mostly the overhead of its twenty-odd calls."""

    def __init__(self, theta, sizes, lr, betas=(0.9, 0.999), eps=1e-8):
        self.theta, self.sizes = theta, np.asarray(sizes, dtype=np.int64)
        self.lr, self.beta1, self.beta2, self.eps = float(lr), float(betas[0]), float(betas[1]), float(eps)
        self.m, self.v = np.zeros_like(theta), np.zeros_like(theta)
        self.t = 0

    def epoch(self, X, Y, perm, batch_size):
        """One step on each mini-batch ``perm[i:i + batch_size]`` of (X, Y), in order."""
        self.t = adam_epoch(self.theta, self.m, self.v, self.t, X, Y, np.ascontiguousarray(perm, dtype=np.int64),
                            int(batch_size), self.sizes, self.lr, self.beta1, self.beta2, self.eps)

    def step(self, X, Y):
        """One step on the batch (X, Y)."""
        self.epoch(X, Y, np.arange(len(X)), len(X))


def _adam_epochs(n, max_epochs, seed, epoch, end_of_epoch) -> int:
    """Epochs over a seeded torch permutation of the ``n`` samples each: ``epoch(perm)`` takes the
    optimiser's steps on the mini-batches of ``perm`` (a torch index tensor), ``end_of_epoch()`` runs
    after each epoch and returns True to stop.  Returns the epochs run."""
    import torch

    gen = torch.Generator().manual_seed(int(seed))
    for e in range(max_epochs):
        epoch(torch.randperm(n, generator=gen))
        if end_of_epoch():
            return e + 1
    return max_epochs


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
        Seeds torch's initial weights and its mini-batch order; the training's products run
        in NumPy, so a seed gives the same network on one machine (the book's results are
        computed on one BLAS thread).

    Raises
    ------
    DivergenceError
        From ``fit`` (a ``ValueError``), when at a check the training or validation error is
        non-finite, or when the weights kept have a training error past
        :data:`~hcs_lib.learning.quickprop.EXPLODE` times the larger of the initial network's
        and the RMS of the targets.  A training error that grows after the best check is
        recovered from, not raised: the weights kept are those of the check with the lowest
        validation error (training error without validation data).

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
        for i, h in enumerate(hidden):
            check_int(f"hidden[{i}] (units of hidden layer {i + 1})", h)
        for name in ("batch_size", "max_epochs", "patience"):
            check_int(name, getattr(self, name))
        check_int("random_state", self.random_state, low=0)
        check_real("lr", self.lr, low=0, low_open=True)
        check_choice("optimizer", self.optimizer, ("adam", "lbfgs"))

    def fit(self, X, y, X_val=None, y_val=None):
        import torch

        self._check_params()
        X, Y, X_val, Y_val = check_fit_data(X, y, X_val, y_val)
        for name, A in (("X", X), ("y", Y), ("X_val", X_val), ("y_val", Y_val)):
            if A is not None:
                check_magnitude(name, A)
        for name in ("weights_", "history_", "best_epoch_"):     # a failed refit leaves no stale model
            self.__dict__.pop(name, None)
        self._y1d = np.ndim(y) == 1
        val_names = "X_val and y_val" if X_val is not None else "X and y"
        if X_val is None:
            X_val, Y_val = X, Y
        torch.set_num_threads(1)
        torch.manual_seed(int(self.random_state))
        params = _tanh_net((X.shape[1], *(int(h) for h in self.hidden), Y.shape[1]))
        sizes = [X.shape[1], *(int(h) for h in self.hidden), Y.shape[1]]
        theta = _flat(params)
        layers = _layers(theta, sizes)
        hist = {"train_rms": [], "val_rms": []}
        best = {"val": np.inf, "state": None, "since": 0}
        start = max(float(np.sqrt(_mse(layers, X, Y))), float(np.sqrt(np.mean(Y ** 2))))

        def check(layers, patience):
            """Record the errors; keep the best weights; True once patience has run out."""
            tr = float(np.sqrt(_mse(layers, X, Y)))
            va = float(np.sqrt(_mse(layers, X_val, Y_val)))
            n = len(hist["train_rms"]) + 1
            if not np.isfinite(tr):
                raise DivergenceError(f"training diverged at check {n}: the training error is not finite ({tr}); "
                                      "lower lr, or scale X and y to about [-1, 1]")
            if not np.isfinite(va):
                raise DivergenceError(f"the validation error at check {n} is not finite ({va}): scale {val_names} "
                                      "as the training data (to about [-1, 1])")
            hist["train_rms"].append(tr)
            hist["val_rms"].append(va)
            if va < best["val"]:
                best.update(val=va, since=0, state=[a.copy() for wb in layers for a in wb])
                self.best_epoch_ = len(hist["val_rms"])
            else:
                best["since"] += 1
            return best["since"] >= patience

        if self.optimizer == "adam":
            # Adam compiled (torch's update), an epoch a call, over torch's seeded mini-batch order
            opt = _CompiledAdam(theta, sizes, self.lr)
            Xc, Yc, bs = np.ascontiguousarray(X), np.ascontiguousarray(Y), int(self.batch_size)
            _adam_epochs(len(X), int(self.max_epochs), self.random_state,
                         lambda perm: opt.epoch(Xc, Yc, perm.numpy(), bs), lambda: check(layers, self.patience))
            self.epochs_ = len(hist["val_rms"])
        else:
            # torch's L-BFGS and strong-Wolfe line search in NumPy (lbfgs.py), on the NumPy gradient
            opt = LBFGS(lr=1.0, max_iter=20, history_size=50)
            grad_sizes = sizes

            def loss_grad(w):
                grad = np.empty_like(w)
                return _loss_grad(_layers(w, grad_sizes), _layers(grad, grad_sizes), X, Y), grad

            for _ in range(max(1, self.max_epochs // 10)):
                opt.step(theta, loss_grad)
                if check(layers, max(1, self.patience // 10)):
                    break
            self.epochs_ = 20 * len(hist["val_rms"])
        best_state = best["state"]
        if best_state is None or not all(np.all(np.isfinite(w)) for w in best_state):
            raise DivergenceError("training kept no finite weights; lower lr, or scale X and y to about [-1, 1]")
        kept = hist["train_rms"][self.best_epoch_ - 1]
        if not kept <= EXPLODE * start:
            raise DivergenceError(f"training diverged: the best check's training RMS {kept:.3g} is past {EXPLODE:g} "
                                  f"times {start:.3g} at the start; lower lr, or scale X and y to about [-1, 1]")
        self.weights_ = [(best_state[i], best_state[i + 1]) for i in range(0, len(best_state), 2)]
        self.history_ = hist
        self.n_weights_ = int(sum(w.size + b.size for w, b in self.weights_))
        return self

    def predict(self, X):
        check_fitted(self, "weights_", "fit(X, y)")
        X, _ = check_xy(X, None)
        if X.shape[1] != self.weights_[0][0].shape[1]:
            raise ValueError(f"X must have {self.weights_[0][0].shape[1]} features, got {X.shape[1]}")
        h = _forward_np(self.weights_, X)
        return h[:, 0] if self._y1d else h


class MLPClassifier(Estimator):
    """Softmax classifier over classes 0..C-1 that may be restricted per sample (PyTorch, Adam).

    The modern baseline of Chapter 5: behaviour cloning of discrete actions.  Tanh hidden
    layers, one logit per class; ``allowed`` (n, C) marks the classes a sample may take
    (the active pedal's four actions), and the softmax and the cross-entropy run over
    those only.  Adam with mini-batches, early stopping on the validation cross-entropy
    (the best check's weights are kept); weights are copied to NumPy after ``fit``.

    Attributes
    ----------
    weights_ : list of (W, b); ``n_classes_``; ``history_`` (train/val cross-entropy per epoch);
    ``best_epoch_``
    """

    def __init__(self, hidden=(64, 64), lr: float = 1e-3, batch_size: int = 256, max_epochs: int = 100,
                 patience: int = 10, random_state: int = 0):
        self.hidden = hidden
        self.lr = lr
        self.batch_size = batch_size
        self.max_epochs = max_epochs
        self.patience = patience
        self.random_state = random_state

    def _check_params(self):
        MLPRegressor(hidden=self.hidden, lr=self.lr, batch_size=self.batch_size, max_epochs=self.max_epochs,
                     patience=self.patience, random_state=self.random_state)._check_params()

    @staticmethod
    def _checked(X, y, allowed, n_classes, name):
        X, _ = check_xy(X, None, name)
        y = np.asarray(y)
        if y.shape != (len(X),) or not np.issubdtype(y.dtype, np.integer):
            raise ValueError(f"the labels of {name} must be ({len(X)},) integers")
        if y.min() < 0 or y.max() >= n_classes:
            raise ValueError(f"labels must lie in 0..{n_classes - 1}")
        A = np.ones((len(X), n_classes), bool) if allowed is None else np.asarray(allowed, bool)
        if A.shape != (len(X), n_classes) or not A[np.arange(len(X)), y].all():
            raise ValueError(f"allowed for {name} must be ({len(X)}, {n_classes}) booleans admitting each label")
        return X, y, A

    def fit(self, X, y, X_val=None, y_val=None, allowed=None, allowed_val=None, n_classes: int | None = None):
        import torch

        self._check_params()
        C = int(np.max(y)) + 1 if n_classes is None else check_int("n_classes", n_classes, low=2)
        X, y, A = self._checked(X, y, allowed, C, "X")
        if (X_val is None) != (y_val is None):
            raise ValueError("give both X_val and y_val, or neither")
        if X_val is None:
            X_val, y_val, A_val = X, y, A
        else:
            X_val, y_val, A_val = self._checked(X_val, y_val, allowed_val, C, "X_val")
        torch.set_num_threads(1)
        torch.manual_seed(int(self.random_state))
        params = _tanh_net((X.shape[1], *(int(h) for h in self.hidden), C))
        T = {k: torch.from_numpy(np.ascontiguousarray(v)) for k, v in
             (("X", X), ("y", y.astype(np.int64)), ("A", A), ("Xv", X_val), ("yv", y_val.astype(np.int64)),
              ("Av", A_val))}

        def loss(Xb, yb, Ab):
            logits = _forward(params, Xb).masked_fill(~Ab, -1e30)
            return torch.nn.functional.cross_entropy(logits, yb)

        hist = {"train_ce": [], "val_ce": []}
        best = {"val": np.inf, "since": 0, "state": None}

        def end_of_epoch():
            """Record the cross-entropies; keep the best weights; True once patience has run out."""
            with torch.no_grad():
                tr, va = float(loss(T["X"], T["y"], T["A"])), float(loss(T["Xv"], T["yv"], T["Av"]))
            if not (np.isfinite(tr) and np.isfinite(va)):
                raise DivergenceError(f"training diverged at epoch {len(hist['train_ce']) + 1}: the cross-entropy "
                                      "is not finite; lower lr, or scale X to about [-1, 1]")
            hist["train_ce"].append(tr)
            hist["val_ce"].append(va)
            if va < best["val"]:
                best.update(val=va, since=0, state=[p.detach().numpy().copy() for p in params])
                self.best_epoch_ = len(hist["val_ce"])
                return False
            best["since"] += 1
            return best["since"] >= int(self.patience)

        opt = _Adam(params, lr=self.lr)

        bs = int(self.batch_size)

        def epoch(perm):
            for i in range(0, len(perm), bs):
                idx = perm[i:i + bs]
                opt.zero_grad()
                loss(T["X"][idx], T["y"][idx], T["A"][idx]).backward()
                opt.step()

        _adam_epochs(len(X), int(self.max_epochs), self.random_state, epoch, end_of_epoch)
        state = best["state"]
        self.weights_ = [(state[i], state[i + 1]) for i in range(0, len(state), 2)]
        self.n_classes_ = C
        self.history_ = hist
        return self

    def predict_proba(self, X, allowed=None) -> np.ndarray:
        """(n, C) class probabilities, zero outside ``allowed``, each row summing to one."""
        check_fitted(self, "weights_", "fit(X, y)")
        X, _ = check_xy(X, None)
        h = _forward_np(self.weights_, X)
        if allowed is not None:
            A = np.asarray(allowed, bool)
            if A.shape != h.shape or not A.any(axis=1).all():
                raise ValueError(f"allowed must be {h.shape} booleans with at least one class per row")
            h = np.where(A, h, -np.inf)
        h = h - h.max(axis=1, keepdims=True)
        e = np.exp(h)
        return e / e.sum(axis=1, keepdims=True)
