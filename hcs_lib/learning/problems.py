"""The five learning problems of thesis section 3.4.1 (A-E), generated as described.

Each ``problem_X(seed)`` returns a dict with ``train``, ``val`` and ``test``, each a
pair (inputs (N, n_in), targets (N, n_o)).

Mackey-Glass (D, E): dx/dt = a x(t - tau) / (1 + x(t - tau)^10) - b x(t), a = 0.2, b = 0.1,
tau = 17 (eq 3-33), integrated by classical RK4 with step 0.01 from the constant history
x(t) = 1.2 for t <= 0; the delayed values at RK4's half steps are the mean of the two
neighbouring grid values.  The series is sampled at integer t.  It is chaotic: another
integrator gives another series after a few hundred time units, so results on the
t = 5000..5499 test window are comparable only statistically (NDEI = RMS / std).
"""
from __future__ import annotations

import numpy as np

from ._kernels import mackey_glass_rk4

__all__ = ["problem_a", "problem_b", "problem_c", "problem_d", "problem_e", "mackey_glass", "PROBLEMS",
           "f_b", "f_c"]


def problem_a(seed: int = 0):
    """(A) f1 = z sin(pi y) + x, f2 = z^2 + cos(pi x y) - y^2 on (-1, 1)^3 (eqs 3-28, 3-29); 1000/1000/2000."""
    rng = np.random.default_rng(seed)

    def make(n):
        P = rng.uniform(-1, 1, size=(n, 3))
        x, y, z = P.T
        return P, np.column_stack([z * np.sin(np.pi * y) + x, z**2 + np.cos(np.pi * x * y) - y**2])

    return {"train": make(1000), "val": make(1000), "test": make(2000)}


A_B, B_B = 1 / 34.55386, 0.027099


def f_b(x):
    """The non-smooth function of eq 3-30."""
    x = np.asarray(x, dtype=np.float64)
    return A_B * np.minimum(0.1 * x**2 * np.maximum(0.5 * np.sin(2 * x), np.sin(x)),
                            x * np.maximum(np.sin(x), np.cos(x) ** 2)) - B_B


def problem_b(seed: int = 0):
    """(B) eq 3-30 on 4000 evenly spaced x in [0, 20): 968 train, 968 validation, 2064 test, chosen at random."""
    rng = np.random.default_rng(seed)
    x = np.arange(4000) * 20.0 / 4000
    idx = rng.permutation(4000)
    sets = (idx[:968], idx[968:1936], idx[1936:])
    return {name: (x[s][:, None], f_b(x[s])[:, None]) for name, s in zip(("train", "val", "test"), sets)}


def f_c(x1, x2, x3, x4, x5):
    """The plant of eq 3-32."""
    return (x1 * x2 * x3 * x5 * (x3 - 1) + x4) / (1 + x3**2 + x2**2)


def problem_c(seed: int = 0):
    """(C) u(k+1) = f[u(k), u(k-1), u(k-2), x(k), x(k-1)] (eqs 3-31, 3-32), x(k) uniform in (-1, 1).

    Sequences of 2500 (train), 2500 (validation) and 5000 (test) steps, each from rest (u = 0).
    """
    rng = np.random.default_rng(seed)

    def make(n):
        x = rng.uniform(-1, 1, size=n + 1)
        u = np.zeros(n + 3)            # u[0..2] = u(-2), u(-1), u(0)
        for k in range(n):
            u[k + 3] = f_c(u[k + 2], u[k + 1], u[k], x[k + 1], x[k])
        inp = np.column_stack([u[2:n + 2], u[1:n + 1], u[0:n], x[1:n + 1], x[0:n]])
        return inp, u[3:n + 3, None]

    return {"train": make(2500), "val": make(2500), "test": make(5000)}


def mackey_glass(t_end: float = 5600.0, dt: float = 0.01, tau: float = 17.0, a: float = 0.2, b: float = 0.1,
                 x0: float = 1.2) -> np.ndarray:
    """x(t) at t = 0, 1, ..., t_end (eq 3-33); see the module docstring for the integrator."""
    step = int(round(1 / dt))
    if abs(step * dt - 1) > 1e-12:
        raise ValueError("dt must divide 1")
    return mackey_glass_rk4(float(t_end), float(dt), float(tau), float(a), float(b), float(x0))[::step]


_MG = {}


def _mg_problem(horizon):
    if "x" not in _MG:
        _MG["x"] = mackey_glass()
    x = _MG["x"]

    def make(t0, t1):
        t = np.arange(t0, t1 + 1)
        inp = np.column_stack([x[t - 18], x[t - 12], x[t - 6], x[t]])
        return inp, x[t + horizon][:, None]

    return {"train": make(200, 699), "val": make(1000, 1499), "test": make(5000, 5499)}


def problem_d(seed: int = 0):
    """(D) Mackey-Glass x(t+6) from {x(t-18), x(t-12), x(t-6), x(t)}; t = 200..699 / 1000..1499 / 5000..5499."""
    return _mg_problem(6)


def problem_e(seed: int = 0):
    """(E) As (D), predicting x(t+84)."""
    return _mg_problem(84)


PROBLEMS = {"A": problem_a, "B": problem_b, "C": problem_c, "D": problem_d, "E": problem_e}
