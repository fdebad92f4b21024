"""NDEKF throughput: pattern updates per second for one output unit with 50 input-side weights.

The compiled kernel (hcs_lib.ndekf.output_epochs) against the plain-NumPy reference
update (hcs_lib.ndekf.ndekf_update) in the same process, with equal results.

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


if __name__ == "__main__":
    main()
