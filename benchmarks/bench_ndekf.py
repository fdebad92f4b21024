"""NDEKF throughput: pattern updates per second, compiled kernels against the plain-NumPy reference.

- One output unit with 50 input-side weights: hcs_lib.learning.ndekf.output_epochs against
  hcs_lib.learning.ndekf.ndekf_update, in the same process, with equal results.
- Fk, the fixed two-hidden-layer network of problem (B)'s size (1 input, 36 + 36 sigmoid units,
  1 output; every node its own group): hcs_lib.learning.ndekf.fixed_epochs against ndekf_update on full
  covariances (psi by back-propagation), with the largest weight difference after the same patterns.

Run: .venv/bin/python benchmarks/bench_ndekf.py
"""
import time

import numpy as np

from hcs_lib.learning import ndekf as K


def main(nz=50, N=2000, epochs=5):
    rng = np.random.default_rng(0)
    Z = rng.normal(size=(N, nz))
    Y = rng.normal(size=(N, 1))
    perms = np.array([rng.permutation(N) for _ in range(epochs)])
    K.output_epochs(Z[:10], Y[:10], np.zeros((1, nz)), perms[:1, :10] % 10, 1e-4, 1e-2)   # compile
    W = np.zeros((1, nz))
    t0 = time.perf_counter()
    K.output_epochs(Z, Y, W, perms, 1e-4, 1e-2)
    t_k = time.perf_counter() - t0
    # reference: the first 2,000 updates in NumPy
    n_ref = min(N, 2000)
    g = {"w": np.zeros(nz), "P": np.eye(nz) / 1e-2, "zeta": None, "psi": np.ones(1)}
    Wk = np.zeros((1, nz))
    K.output_epochs(Z, Y, Wk, perms[:1, :n_ref], 1e-4, 1e-2)
    t0 = time.perf_counter()
    for p in perms[0, :n_ref]:
        g["zeta"] = Z[p]
        K.ndekf_update([g], Y[p] - g["w"] @ Z[p], 1e-4)
    t_np = time.perf_counter() - t0
    rate_k = N * epochs / t_k
    rate_np = n_ref / t_np
    print(f"NDEKF, one output unit, {nz} weights: kernel {rate_k:,.0f} pattern-updates/s, "
          f"NumPy reference {rate_np:,.0f}/s, ratio {rate_k / rate_np:.0f}x; "
          f"max |weight difference| {np.max(np.abs(Wk[0] - g['w'])):.1e}")


def fk(h=36, n_in=1, N=968, n_ref=100):
    rng = np.random.default_rng(1)
    X = rng.uniform(-1, 1, size=(N, n_in))
    Y = 0.4 * np.sin(3 * X[:, :1])
    W0 = [rng.uniform(-1, 1, size=(h, n_in + 1)), rng.uniform(-1, 1, size=(h, h + 1)) / np.sqrt(h),
          rng.uniform(-1, 1, size=(1, h + 1)) / np.sqrt(h)]
    perm = rng.permutation(N)[None]
    K.fixed_epochs(X[:5], Y[:5], *[w.copy() for w in W0], 0, 1.0, perm[:, :5] % 5, 1e-4, 1e-2)   # compile
    Ws = [w.copy() for w in W0]
    t0 = time.perf_counter()
    K.fixed_epochs(X, Y, *Ws, 0, 1.0, perm, 1e-4, 1e-2)
    t_k = time.perf_counter() - t0
    Wk = [w.copy() for w in W0]
    first = perm[0, :n_ref]                                      # the kernel on the reference's patterns
    K.fixed_epochs(X[first], Y[first], *Wk, 0, 1.0, np.arange(n_ref)[None], 1e-4, 1e-2)
    W1, W2, W3 = (w.copy() for w in W0)
    P = [np.eye(n_in + 1) / 1e-2 for _ in range(h)] + [np.eye(h + 1) / 1e-2 for _ in range(h)] + [np.eye(h + 1) / 1e-2]
    t0 = time.perf_counter()
    for p in first:
        z1 = np.append(1.0, X[p])
        v1, d1 = K.activation("sigmoid", W1 @ z1)
        z2 = np.append(1.0, v1)
        v2, d2 = K.activation("sigmoid", W2 @ z2)
        z3 = np.append(1.0, v2)
        psi2 = W3[:, 1:].T * d2[:, None]                          # (h, n_o)
        psi1 = (W2[:, 1:].T @ psi2) * d1[:, None]
        groups = [{"w": W1[i], "P": P[i], "zeta": z1, "psi": psi1[i]} for i in range(h)]
        groups += [{"w": W2[i], "P": P[h + i], "zeta": z2, "psi": psi2[i]} for i in range(h)]
        groups.append({"w": W3[0], "P": P[-1], "zeta": z3, "psi": np.ones(1)})
        K.ndekf_update(groups, Y[p] - W3 @ z3, 1e-4)
    t_np = time.perf_counter() - t0
    rate_k, rate_np = N / t_k, n_ref / t_np
    diff = max(np.max(np.abs(a - b)) for a, b in zip(Wk, (W1, W2, W3)))
    print(f"NDEKF, Fk {n_in}-{h}-{h}-1 ({sum(w.size for w in W0)} weights, {2 * h + 1} groups): kernel "
          f"{rate_k:,.0f} patterns/s, NumPy reference {rate_np:,.0f}/s, ratio {rate_k / rate_np:.0f}x; "
          f"max |weight difference| after {n_ref} patterns {diff:.1e}")


if __name__ == "__main__":
    main()
    fk()
