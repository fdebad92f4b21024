"""The MLP baseline's Adam and L-BFGS loops: torch's modules and optimizers against the library's NumPy.

One Chapter 3 Adam trial's work (problem C: 2,500 patterns, two tanh layers of 12 units; and
problem B: 968 patterns, two layers of 36), mini-batches of 64, learning rate 3e-3, trained for the
same epochs from the same initial weights and mini-batch order, two ways in the same process:

* baseline: ``torch.nn.Sequential`` called as a module, ``torch.optim.Adam(foreach=True)``;
* library: ``MLPRegressor``'s route, :class:`hcs_lib.learning.mlp._CompiledAdam` (backpropagation and
  torch's Adam update compiled, on one flat weight vector, an epoch a call).

Both must end with the same weights to rounding (the products are summed in another order); the
ratio is the library's speed-up.  Then L-BFGS (problem D: 500 patterns, two layers of 36): five
steps of 20 iterations of ``torch.optim.LBFGS`` (strong Wolfe, history 50) with torch's autograd,
against :class:`hcs_lib.learning.lbfgs.LBFGS` on :func:`hcs_lib.learning.mlp._loss_grad`; both must
take the same evaluations and end near the same weights (a line search amplifies rounding).

Run: .venv/bin/python benchmarks/bench_mlp.py
"""
import time

import numpy as np
import torch
from threadpoolctl import threadpool_limits

from hcs_lib.learning import mlp
from hcs_lib.learning.problems import PROBLEMS


def _train(X, Y, sizes, epochs, library: bool):
    torch.manual_seed(0)
    layers = []
    for a, b in zip(sizes[:-1], sizes[1:]):
        layers += [torch.nn.Linear(a, b), torch.nn.Tanh()]
    net = torch.nn.Sequential(*layers[:-1]).double()
    params = list(net.parameters())
    Xt, Yt = torch.from_numpy(X), torch.from_numpy(Y)
    theta = mlp._flat(params)
    mine = mlp._CompiledAdam(theta, sizes, 3e-3)
    opt = torch.optim.Adam(params, lr=3e-3, foreach=True)
    gen = torch.Generator().manual_seed(0)
    t0 = time.perf_counter()
    for _ in range(epochs):
        perm = torch.randperm(len(X), generator=gen)
        if library:
            mine.epoch(X, Y, perm.numpy(), 64)
            continue
        for i in range(0, len(X), 64):
            idx = perm[i:i + 64]
            opt.zero_grad()
            torch.nn.functional.mse_loss(net(Xt[idx]), Yt[idx]).backward()
            opt.step()
    seconds = time.perf_counter() - t0
    return seconds, theta if library else mlp._flat(params)


def _lbfgs(X, Y, sizes, steps, library: bool):
    from hcs_lib.learning.lbfgs import LBFGS

    torch.manual_seed(0)
    params = mlp._tanh_net(sizes)
    Xt, Yt = torch.from_numpy(X), torch.from_numpy(Y)
    theta = mlp._flat(params)
    t0 = time.perf_counter()
    if library:
        opt = LBFGS(lr=1.0, max_iter=20, history_size=50)

        def fun(w):
            grad = np.empty_like(w)
            return mlp._loss_grad(mlp._layers(w, sizes), mlp._layers(grad, sizes), X, Y), grad

        for _ in range(steps):
            opt.step(theta, fun)
        return time.perf_counter() - t0, theta, opt.func_evals
    opt = torch.optim.LBFGS(params, lr=1.0, max_iter=20, history_size=50, line_search_fn="strong_wolfe")

    def closure():
        opt.zero_grad()
        loss = torch.nn.functional.mse_loss(mlp._forward(params, Xt), Yt)
        loss.backward()
        return loss

    for _ in range(steps):
        opt.step(closure)
    return time.perf_counter() - t0, mlp._flat(params), opt.state[params[0]]["func_evals"]


def main(epochs=40):
    torch.set_num_threads(1)
    worst = 0.0
    for problem, h in (("C", 12), ("B", 36)):
        X, Y = PROBLEMS[problem](0)["train"]
        X, Y = (X - X.mean(0)) / X.std(0), (Y - Y.mean(0)) / Y.std(0)
        X, Y = np.ascontiguousarray(X), np.ascontiguousarray(Y)
        sizes = (X.shape[1], h, h, Y.shape[1])
        with threadpool_limits(1):
            _train(X, Y, sizes, 1, True)         # warm both paths
            _train(X, Y, sizes, 1, False)
            t_base, w_base = _train(X, Y, sizes, epochs, False)
            t_lib, w_lib = _train(X, Y, sizes, epochs, True)
        diff = float(np.max(np.abs(w_base - w_lib)))
        worst = max(worst, diff)
        steps = epochs * -(-len(X) // 64)
        print(f"Adam, problem {problem} ({h} units), {steps} steps: torch modules + optim "
              f"{t_base / steps * 1e6:.0f} us a step, library {t_lib / steps * 1e6:.0f} us a step, "
              f"ratio {t_base / t_lib:.2f}x; largest weight difference {diff:.1e}")
    if not worst < 1e-9:
        raise SystemExit("the library's Adam left other weights than torch's optimizer (beyond rounding)")
    X, Y = PROBLEMS["D"](0)["train"]
    X, Y = np.ascontiguousarray((X - X.mean(0)) / X.std(0)), np.ascontiguousarray((Y - Y.mean(0)) / Y.std(0))
    sizes = (X.shape[1], 36, 36, Y.shape[1])
    with threadpool_limits(1):
        _lbfgs(X, Y, sizes, 1, True)
        _lbfgs(X, Y, sizes, 1, False)
        t_base, w_base, ev_base = _lbfgs(X, Y, sizes, 5, False)
        t_lib, w_lib, ev_lib = _lbfgs(X, Y, sizes, 5, True)
    diff = float(np.max(np.abs(w_base - w_lib)))
    print(f"L-BFGS, problem D (36 units), 5 steps of 20 iterations: torch {t_base * 1e3:.0f} ms "
          f"({ev_base} evaluations), library {t_lib * 1e3:.0f} ms ({ev_lib}), ratio {t_base / t_lib:.2f}x; "
          f"largest weight difference {diff:.1e}")
    if ev_base != ev_lib or not diff < 1e-6:
        raise SystemExit("the library's L-BFGS took other steps than torch's optimizer")


if __name__ == "__main__":
    main()
