"""Nearest-code search (LBG, L = 512, as Chapter 5's pedal model): Orchard's triangle-inequality search
against the plain searches, in the same process, with identical answers.

* LBG's Lloyd iterations: each search starting from the vector's code of the previous iteration
  (``_vq_kernels.assign_near``, what ``LBGQuantizer`` does) against the matrix-product search with exact
  refinement (``_vq_kernels.assign_many``, what it did before); the two codebooks must be equal bit for bit.
* The closed loop: one input vector per step, starting from the previous step's code
  (``_vq_kernels.assign_near``), against the plain partial-sum search over every codeword (``_vq_kernels.assign``).

The data: a virtual subject's run over road #1, on the input space {x^3, u^3, z^10} of Chapter 5,
normalised as the hybrid controller normalises it.

Run: .venv/bin/python benchmarks/bench_vq.py
"""
import time

import numpy as np

from hcs_lib.plant import roads, subjects
from hcs_lib.plant.input_space import InputSpace, Normalizer, input_vectors
from hcs_lib.validation import _vq_kernels, vq


class MatrixProductLBG(vq.LBGQuantizer):
    """The same quantiser, each Lloyd iteration's search by the matrix product (the baseline)."""

    def _lloyd(self, V, Q, tol, s, idx):
        near = vq.assign_near
        vq.assign_near = lambda V, Q, hint, order, D: _vq_kernels.assign_many(V, Q)
        try:
            return super()._lloyd(V, Q, tol, s, idx)
        finally:
            vq.assign_near = near


def main():
    road = roads.make_road(1, 20000.0)
    run = subjects.drive_subject("Groucho", road, seed=1)
    space = InputSpace.short(3, 3, 10)
    X = input_vectors(run, road, space)[0]
    Z = np.ascontiguousarray(Normalizer().fit(X).transform(X))
    vq.LBGQuantizer(8).fit(Z[:500])                                   # compile
    t0 = time.perf_counter()
    fast = vq.LBGQuantizer(512).fit(Z)
    t_fast = time.perf_counter() - t0
    t0 = time.perf_counter()
    base = MatrixProductLBG(512).fit(Z)
    t_base = time.perf_counter() - t0
    same_cb = np.array_equal(fast.codebook_, base.codebook_)

    Q = fast.codebook_
    rows = Z[:20000]
    codes, _ = _vq_kernels.assign(rows[:2], Q)
    t0 = time.perf_counter()
    plain, _ = _vq_kernels.assign(rows, Q)
    t_plain = time.perf_counter() - t0
    t0 = time.perf_counter()
    order, D = vq.code_neighbours(Q)
    t_lists = time.perf_counter() - t0
    hint = np.ascontiguousarray(np.concatenate([[0], plain[:-1]]))     # the previous step's code
    _vq_kernels.assign_near(rows[:2], Q, hint[:2], order, D)
    t0 = time.perf_counter()
    near, _ = _vq_kernels.assign_near(rows, Q, hint, order, D)
    t_near = time.perf_counter() - t0
    print(f"nearest code, {len(Z)} vectors of {Z.shape[1]} features, L = 512: LBG fit {t_fast:.2f} s with Orchard's "
          f"search, {t_base:.2f} s with the matrix product ({t_base / t_fast:.1f}x), identical codebooks: {same_cb}; "
          f"closed loop {t_near / len(rows) * 1e6:.2f} us per vector from the previous code, plain search "
          f"{t_plain / len(rows) * 1e6:.2f} us ({t_plain / t_near:.1f}x), identical codes: "
          f"{np.array_equal(near, plain)}; neighbour lists {t_lists * 1e3:.0f} ms")


if __name__ == "__main__":
    main()
