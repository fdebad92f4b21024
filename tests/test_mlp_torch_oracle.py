"""The MLP baseline's training loops against torch's own modules, autograd and optimizers.

``MLPRegressor`` trains by Adam in NumPy (forward pass, backpropagation and torch's Adam update on one
flat parameter vector), over torch's seeded initial weights and mini-batch order, or by
``learning.lbfgs.LBFGS`` (``torch.optim.LBFGS`` transcribed to NumPy) on the same gradient.
``MLPClassifier`` trains with a functional forward pass and ``mlp._Adam``, a transcription of
``torch.optim.Adam``'s foreach step.  These tests train the same network with ``torch.nn.Sequential``
and ``torch.optim.Adam`` / ``LBFGS``: the classifier must give equal weights, bit for bit; the
regressor the same checks, the same epoch kept and the same weights to rounding (its products are
summed in another order than torch's: 1e-12 for Adam; 1e-8 for L-BFGS, whose line searches amplify
it), and the L-BFGS transcription torch's iteration and evaluation counts.
"""
import numpy as np
import pytest
import torch

from hcs_lib.learning import mlp


def _sequential(sizes, seed):
    torch.manual_seed(seed)
    layers = []
    for a, b in zip(sizes[:-1], sizes[1:]):
        layers += [torch.nn.Linear(a, b), torch.nn.Tanh()]
    return torch.nn.Sequential(*layers[:-1]).double()


def _data(n=300, d=3, k=2, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, (n, d))
    Y = np.stack([np.sin(3 * X[:, 0]) * X[:, 1], X[:, 2] ** 2 - X[:, 0]], axis=1)[:, :k]
    return X, Y


@pytest.mark.parametrize("hidden", [(7,), (6, 5)])
def test_adam_step_is_torch_adam(hidden):
    X, Y = _data()
    sizes = (3, *hidden, 2)
    torch.set_num_threads(1)
    net = _sequential(sizes, 3)
    opt = torch.optim.Adam(net.parameters(), lr=3e-3, foreach=True)
    torch.manual_seed(3)
    params = mlp._tanh_net(sizes)
    mine = mlp._Adam(params, lr=3e-3)
    assert all(torch.equal(p, q) for p, q in zip(net.parameters(), params))   # torch's own initial weights
    Xt, Yt = torch.from_numpy(X), torch.from_numpy(Y)
    gen = torch.Generator().manual_seed(5)
    for _ in range(4):
        perm = torch.randperm(len(Xt), generator=gen)
        for i in range(0, len(Xt), 32):
            idx = perm[i:i + 32]
            opt.zero_grad()
            torch.nn.functional.mse_loss(net(Xt[idx]), Yt[idx]).backward()
            opt.step()
            mine.zero_grad()
            torch.nn.functional.mse_loss(mlp._forward(params, Xt[idx]), Yt[idx]).backward()
            mine.step()
    assert mine.t == 4 * 10
    for p, q in zip(net.parameters(), params):
        assert torch.equal(p, q)
    assert all(torch.equal(opt.state[p]["exp_avg_sq"], v) for p, v in zip(net.parameters(), mine.v))
    # and it moved: the weights are not the initial ones
    assert not torch.equal(next(iter(net.parameters())), _sequential(sizes, 3)[0].weight)


def _reference_fit(X, Y, Xv, Yv, hidden, optimizer, seed, max_epochs, patience, batch=64, lr=3e-3):
    """MLPRegressor.fit's loop as it was written with torch's modules and optimizers (the oracle)."""
    torch.set_num_threads(1)
    net = _sequential((X.shape[1], *hidden, Y.shape[1]), seed)
    lossf = torch.nn.MSELoss()
    Xt, Yt, Xvt, Yvt = (torch.from_numpy(np.ascontiguousarray(a)) for a in (X, Y, Xv, Yv))
    best, since, state, hist = np.inf, 0, None, []

    def check(pat):
        nonlocal best, since, state
        with torch.no_grad():
            va = float(torch.sqrt(lossf(net(Xvt), Yvt)))
        hist.append(va)
        if va < best:
            best, since, state = va, 0, [p.detach().numpy().copy() for p in net.parameters()]
        else:
            since += 1
        return since >= pat

    if optimizer == "adam":
        opt = torch.optim.Adam(net.parameters(), lr=lr, foreach=True)
        gen = torch.Generator().manual_seed(seed)
        for _ in range(max_epochs):
            perm = torch.randperm(len(Xt), generator=gen)
            for i in range(0, len(Xt), batch):
                idx = perm[i:i + batch]
                opt.zero_grad()
                lossf(net(Xt[idx]), Yt[idx]).backward()
                opt.step()
            if check(patience):
                break
    else:
        opt = torch.optim.LBFGS(net.parameters(), lr=1.0, max_iter=20, history_size=50, line_search_fn="strong_wolfe")

        def closure():
            opt.zero_grad()
            loss = lossf(net(Xt), Yt)
            loss.backward()
            return loss

        for _ in range(max(1, max_epochs // 10)):
            opt.step(closure)
            if check(max(1, patience // 10)):
                break
    return state, hist


@pytest.mark.parametrize("optimizer", ["adam", "lbfgs"])
def test_regressor_fit_is_the_torch_module_loop(optimizer):
    X, Y = _data(400, seed=1)
    Xv, Yv = _data(200, seed=2)
    m = mlp.MLPRegressor(hidden=(6, 6), optimizer=optimizer, lr=3e-3, batch_size=64, max_epochs=30, patience=5,
                         random_state=4).fit(X, Y, Xv, Yv)
    state, hist = _reference_fit(X, Y, Xv, Yv, (6, 6), optimizer, 4, 30, 5)
    assert len(m.history_["val_rms"]) == len(hist) and m.best_epoch_ == int(np.argmin(hist)) + 1
    # rounding alone: Adam's steps keep it near 1e-15; L-BFGS's line searches amplify it over 60 iterations
    tol = 1e-8 if optimizer == "lbfgs" else 1e-12
    np.testing.assert_allclose(m.history_["val_rms"], hist, rtol=tol, atol=0)
    flat = [a for wb in m.weights_ for a in wb]
    assert len(flat) == len(state)
    for a, b in zip(flat, state):
        assert a.shape == b.shape
        np.testing.assert_allclose(a, b, rtol=0, atol=tol)


@pytest.mark.parametrize("history", [50, 4])
def test_lbfgs_is_torch_lbfgs(history):
    """On a smooth convex objective (a quadratic of condition 50 plus sum log cosh, so rounding is not
    amplified), the NumPy transcription takes torch's iterations: the same iteration and evaluation
    counts and the same point to rounding, step after step, with a history of 50 (never full here) and
    one of 4 (which drops its oldest pairs)."""
    from hcs_lib.learning.lbfgs import LBFGS

    torch.set_num_threads(1)
    rng = np.random.default_rng(0)
    n = 30
    Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    A, b = Q @ np.diag(np.linspace(1, 50, n)) @ Q.T, rng.normal(size=n)

    def fun(x):
        return float(0.5 * x @ A @ x - b @ x + np.sum(np.log(np.cosh(x)))), A @ x - b + np.tanh(x)

    p = torch.zeros(n, dtype=torch.float64, requires_grad=True)
    At, bt = torch.from_numpy(A), torch.from_numpy(b)
    opt = torch.optim.LBFGS([p], lr=1, max_iter=5, history_size=history, line_search_fn="strong_wolfe")

    def closure():
        opt.zero_grad()
        loss = 0.5 * p @ At @ p - bt @ p + torch.sum(torch.log(torch.cosh(p)))
        loss.backward()
        return loss

    x = np.zeros(n)
    mine = LBFGS(lr=1, max_iter=5, history_size=history)
    for _ in range(6):
        opt.step(closure)
        mine.step(x, fun)
        st = opt.state[p]
        assert (mine.n_iter, mine.func_evals) == (st["n_iter"], st["func_evals"])
        assert len(mine.old_dirs) == len(st["old_dirs"]) <= history
        np.testing.assert_allclose(x, p.detach().numpy(), rtol=0, atol=1e-10)
    assert mine.n_iter > 20 and np.max(np.abs(fun(x)[1])) < 1e-3 * np.max(np.abs(b))      # it ran, and converged


_NONCONVEX = {"rosenbrock": lambda p: torch.sum(100 * (p[1:] - p[:-1] ** 2) ** 2 + (1 - p[:-1]) ** 2),
              "wavy": lambda p: torch.sum(torch.sin(3 * p) + 0.1 * p ** 2)}


@pytest.mark.parametrize("objective", sorted(_NONCONVEX))
@pytest.mark.parametrize("lr", [1e-3, 8.0])
@pytest.mark.parametrize("history", [3, 20])
def test_lbfgs_line_search_branches_are_torchs(objective, lr, history):
    """Non-convex objectives (Rosenbrock's valley and a wavy sum of sines) with a tiny and a large initial
    step, so that the line search extrapolates, zooms from both sides, runs out of evaluations and meets the
    stopping tests.  Both optimisers read the same objective (torch's values and gradients), so what is
    compared is the transcription alone: torch's iteration and evaluation counts and its points to rounding,
    step after step."""
    from hcs_lib.learning.lbfgs import LBFGS

    tfun = _NONCONVEX[objective]
    torch.set_num_threads(1)

    def fun(x):
        q = torch.tensor(x.copy(), requires_grad=True)
        loss = tfun(q)
        loss.backward()
        return loss.item(), q.grad.numpy().copy()

    x0 = np.random.default_rng(1).normal(size=8) * 1.5
    p = torch.tensor(x0.copy(), requires_grad=True)
    opt = torch.optim.LBFGS([p], lr=lr, max_iter=20, history_size=history, line_search_fn="strong_wolfe")

    def closure():
        opt.zero_grad()
        loss = tfun(p)
        loss.backward()
        return loss

    x, mine = x0.copy(), LBFGS(lr=lr, max_iter=20, history_size=history)
    for _ in range(6):
        opt.step(closure)
        mine.step(x, fun)
        st = opt.state[p]
        assert (mine.n_iter, mine.func_evals) == (st["n_iter"], st["func_evals"])
        np.testing.assert_allclose(x, p.detach().numpy(), rtol=0, atol=1e-9)


@pytest.mark.parametrize("sizes,batch", [((3, 7, 2), 64), ((3, 6, 5, 2), 37), ((3, 5, 4, 6, 1), 300)])
def test_numpy_loss_and_gradient_are_autograds(sizes, batch):
    X, Y = _data(300, k=sizes[-1], seed=3)
    X, Y = X[:batch], Y[:batch]
    torch.manual_seed(1)
    params = mlp._tanh_net(sizes)
    theta = mlp._flat(params)
    grad = np.full_like(theta, np.nan)
    layers = mlp._layers(theta, sizes)
    loss = mlp._loss_grad(layers, mlp._layers(grad, sizes), X, Y)
    ref = torch.nn.functional.mse_loss(mlp._forward(params, torch.from_numpy(X)), torch.from_numpy(Y))
    ref.backward()
    np.testing.assert_allclose(loss, ref.item(), rtol=1e-13)
    np.testing.assert_allclose(grad, np.concatenate([p.grad.numpy().ravel() for p in params]), rtol=1e-11,
                               atol=1e-15)
    assert mlp._mse(layers, X, Y) == loss
    # the flat vector's views are the parameters, layer by layer
    for (W, b), (p, q) in zip(layers, zip(params[::2], params[1::2])):
        assert np.array_equal(W, p.detach().numpy()) and np.array_equal(b, q.detach().numpy())


def test_numpy_adam_is_torch_adam():
    X, Y = _data()
    sizes = (3, 6, 5, 2)
    torch.set_num_threads(1)
    net = _sequential(sizes, 3)
    opt = torch.optim.Adam(net.parameters(), lr=3e-3, foreach=True)
    theta = mlp._flat(list(net.parameters()))
    mine = mlp._CompiledAdam(theta, sizes, 3e-3)
    Xt, Yt = torch.from_numpy(X), torch.from_numpy(Y)
    gen = torch.Generator().manual_seed(5)
    for _ in range(4):
        perm = torch.randperm(len(Xt), generator=gen)
        for i in range(0, len(Xt), 32):       # 300 rows: the last batch is short
            idx = perm[i:i + 32]
            opt.zero_grad()
            torch.nn.functional.mse_loss(net(Xt[idx]), Yt[idx]).backward()
            opt.step()
        mine.epoch(X, Y, perm.numpy(), 32)    # the same ten steps in one compiled call
    assert mine.t == 4 * 10
    ref = mlp._flat(list(net.parameters()))
    assert not np.allclose(ref, mlp._flat(list(_sequential(sizes, 3).parameters())))   # it moved
    np.testing.assert_allclose(theta, ref, rtol=0, atol=1e-13)
    np.testing.assert_allclose(mine.v, np.concatenate([opt.state[p]["exp_avg_sq"].numpy().ravel()
                                                       for p in net.parameters()]), rtol=1e-10)


def test_an_adam_epoch_is_its_steps_one_by_one():
    """The compiled epoch takes the steps of its mini-batches in order: the same as a step on each
    gathered batch, bit for bit; a step moves the weights as the NumPy gradient says (first step of Adam:
    lr times the sign of the gradient, up to eps)."""
    X, Y = _data()
    sizes = (3, 6, 5, 2)
    theta0 = mlp._flat(list(_sequential(sizes, 4).parameters()))
    perm = np.random.default_rng(1).permutation(len(X))
    a = mlp._CompiledAdam(theta0.copy(), sizes, 1e-3)
    a.epoch(X, Y, perm, 64)
    b = mlp._CompiledAdam(theta0.copy(), sizes, 1e-3)
    for i in range(0, len(X), 64):
        b.step(X[perm[i:i + 64]], Y[perm[i:i + 64]])
    assert a.t == b.t == 5 and np.array_equal(a.theta, b.theta) and np.array_equal(a.v, b.v)
    c = mlp._CompiledAdam(theta0.copy(), sizes, 1e-3)
    c.step(X, Y)
    grad = np.empty_like(theta0)
    mlp._loss_grad(mlp._layers(theta0.copy(), sizes), mlp._layers(grad, sizes), X, Y)
    np.testing.assert_allclose(c.m, 0.1 * grad, rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(theta0 - c.theta, 1e-3 * grad / (np.abs(grad) + 1e-8), rtol=1e-9, atol=1e-15)


def test_classifier_fit_is_the_torch_module_loop():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(300, 4))
    y = (X[:, 0] + X[:, 1] ** 2 > 0.5).astype(int) + (X[:, 2] > 0)
    c = mlp.MLPClassifier(hidden=(8,), lr=1e-2, batch_size=50, max_epochs=6, patience=3, random_state=2).fit(X, y)
    torch.set_num_threads(1)
    net = _sequential((4, 8, 3), 2)
    opt = torch.optim.Adam(net.parameters(), lr=1e-2, foreach=True)
    gen = torch.Generator().manual_seed(2)
    Xt, yt = torch.from_numpy(X), torch.from_numpy(y.astype(np.int64))
    A = torch.ones((300, 3), dtype=torch.bool)
    ce = []
    best, state = np.inf, None
    for _ in range(len(c.history_["val_ce"])):
        perm = torch.randperm(300, generator=gen)
        for i in range(0, 300, 50):
            idx = perm[i:i + 50]
            opt.zero_grad()
            torch.nn.functional.cross_entropy(net(Xt[idx]).masked_fill(~A[idx], -1e30), yt[idx]).backward()
            opt.step()
        with torch.no_grad():
            va = float(torch.nn.functional.cross_entropy(net(Xt).masked_fill(~A, -1e30), yt))
        ce.append(va)
        if va < best:
            best, state = va, [p.detach().numpy().copy() for p in net.parameters()]
    assert c.history_["val_ce"] == ce
    flat = [a for wb in c.weights_ for a in wb]
    assert all(np.array_equal(a, b) for a, b in zip(flat, state))
