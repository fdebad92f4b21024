"""The MLP baseline's Adam loop: torch's modules and optimizer against the library's NumPy loop.

One Chapter 3 Adam trial's work (problem C: 2,500 patterns, two tanh layers of 12 units; and
problem B: 968 patterns, two layers of 36), mini-batches of 64, learning rate 3e-3, trained for the
same epochs from the same initial weights and mini-batch order, two ways in the same process:

* baseline: ``torch.nn.Sequential`` called as a module, ``torch.optim.Adam(foreach=True)``;
* library: ``MLPRegressor``'s route, :func:`hcs_lib.learning.mlp._adam_numpy` (backpropagation and
  torch's Adam update in NumPy on one flat weight vector).

Both must end with the same weights to rounding (the products are summed in another order); the
ratio is the library's speed-up.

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
    views = mlp._layers(theta, sizes)
    state = {"m": np.zeros_like(theta), "v": np.zeros_like(theta), "t": 0}
    opt = torch.optim.Adam(params, lr=3e-3, foreach=True)
    gen = torch.Generator().manual_seed(0)
    t0 = time.perf_counter()
    for _ in range(epochs):
        perm = torch.randperm(len(X), generator=gen)
        if library:
            p = perm.numpy()
            mlp._adam_numpy(theta, views, X, Y, [p[i:i + 64] for i in range(0, len(X), 64)], 3e-3, state)
            continue
        for i in range(0, len(X), 64):
            idx = perm[i:i + 64]
            opt.zero_grad()
            torch.nn.functional.mse_loss(net(Xt[idx]), Yt[idx]).backward()
            opt.step()
    seconds = time.perf_counter() - t0
    return seconds, theta if library else mlp._flat(params)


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


if __name__ == "__main__":
    main()
