"""The MLP baseline's training loop: torch's modules and optimizer against the library's loop.

One Chapter 3 Adam trial's work (problem C: 2,500 patterns, two tanh layers of 12 units,
mini-batches of 64, learning rate 3e-3) trained for the same epochs two ways in the same process:

* baseline: ``torch.nn.Sequential`` called as a module, ``torch.optim.Adam(foreach=True)``;
* library: :func:`hcs_lib.learning.mlp._forward` on the parameters and ``mlp._Adam``, the same
  foreach kernels without the optimizer's wrapper.

Both must end with the same weights, bit for bit; the ratio is the library's speed-up.

Run: .venv/bin/python benchmarks/bench_mlp.py
"""
import time

import numpy as np
import torch

from hcs_lib.learning import mlp
from hcs_lib.learning.problems import PROBLEMS


def _train(X, Y, sizes, epochs, library: bool):
    torch.manual_seed(0)
    layers = []
    for a, b in zip(sizes[:-1], sizes[1:]):
        layers += [torch.nn.Linear(a, b), torch.nn.Tanh()]
    net = torch.nn.Sequential(*layers[:-1]).double()
    params = list(net.parameters())
    opt = mlp._Adam(params, lr=3e-3) if library else torch.optim.Adam(params, lr=3e-3, foreach=True)
    gen = torch.Generator().manual_seed(0)
    t0 = time.perf_counter()
    for _ in range(epochs):
        perm = torch.randperm(len(X), generator=gen)
        for i in range(0, len(X), 64):
            idx = perm[i:i + 64]
            opt.zero_grad()
            pred = mlp._forward(params, X[idx]) if library else net(X[idx])
            torch.nn.functional.mse_loss(pred, Y[idx]).backward()
            opt.step()
    return time.perf_counter() - t0, [p.detach().numpy().copy() for p in params]


def main(epochs=40):
    torch.set_num_threads(1)
    X, Y = PROBLEMS["C"](0)["train"]
    X, Y = (X - X.mean(0)) / X.std(0), (Y - Y.mean(0)) / Y.std(0)
    Xt, Yt = torch.from_numpy(np.ascontiguousarray(X)), torch.from_numpy(np.ascontiguousarray(Y))
    sizes = (X.shape[1], 12, 12, Y.shape[1])
    _train(Xt, Yt, sizes, 1, True)         # warm both paths
    _train(Xt, Yt, sizes, 1, False)
    t_base, w_base = _train(Xt, Yt, sizes, epochs, False)
    t_lib, w_lib = _train(Xt, Yt, sizes, epochs, True)
    same = all(np.array_equal(a, b) for a, b in zip(w_base, w_lib))
    steps = epochs * -(-len(X) // 64)
    print(f"Adam, problem C, {steps} steps: torch modules + optim {t_base / steps * 1e6:.0f} us a step, "
          f"library loop {t_lib / steps * 1e6:.0f} us a step, ratio {t_base / t_lib:.2f}x; "
          f"weights identical: {same}")
    if not same:
        raise SystemExit("the library's loop left other weights than torch's optimizer")


if __name__ == "__main__":
    main()
