"""Hybrid controller (Chapter 5) in closed loop: real-time factor of one car on a 20 km road, and
car-steps per second for 100 cars in one batch.  In the same process, with equal actions: the drive's
compiled loop (``HybridModel.compiled_steps``) against the drive's Python loop calling the compiled act
step by step, and against a plain NumPy act (distance matrix to every code, one draw per car).

Targets (issue 10): one car >= 200x real time; 100 cars in one batch.

Run: .venv/bin/python benchmarks/bench_hybrid.py
"""
import time

import numpy as np

from hcs_lib.learning.hybrid import HybridModel
from hcs_lib.plant import control, roads, subjects
from hcs_lib.plant._kernels import pedal_next
from hcs_lib.plant.input_space import InputSpace


class StepHybrid(HybridModel):
    """The same model, driven by the drive's Python loop: its compiled act called at every step."""

    def compiled_steps(self):
        return None


class NumpyHybrid(StepHybrid):
    """The same model, its act in plain NumPy (the baseline)."""

    def act(self, zeta, k, world=None):
        zeta = np.asarray(zeta, dtype=np.float64)
        delta = self.steering_.predict(zeta)[:, 0]
        Z = self.norm_.transform(zeta)
        d2 = ((Z[:, None, :] - self.codebook_[None]) ** 2).sum(-1)
        P = self.posterior_table_[np.argmin(d2, axis=1)]
        phi = zeta[:, self._i_phi]
        v = zeta[:, self._i_v]
        u = self._rng.random(len(zeta))
        out = np.empty(len(zeta))
        for c in range(len(zeta)):
            gas = phi[c] >= 0
            p = P[c, :4].copy() if gas else P[c, 4:].copy()
            if v[c] < self.v_min_:
                if not gas:
                    p[:] = 0.0
                    p[3] = 1.0
                    self.vmin_count_[c] += 1
                else:
                    p[3] = 0.0
                    p = p / p.sum() if p.sum() > 0 else np.array([0.0, 1.0, 0.0, 0.0])
            a = int(np.searchsorted(np.cumsum(p), u[c], side="right"))
            out[c] = pedal_next(phi[c], (1 if gas else 5) + min(a, 3), self.dphi_g_, self.dphi_b_, -8000.0, 4000.0)
        return np.column_stack([delta, out])


def main():
    road = roads.make_road(1, 6000.0)
    run = subjects.drive_subject("Groucho", road, seed=1)
    space = InputSpace.short(3, 3, 10)
    m = HybridModel(space, n_codes=512, eps_s=0.0, random_state=0).fit([run], [road])
    base = NumpyHybrid(space, n_codes=512, eps_s=0.0, random_state=0)
    base.__dict__.update({k: v for k, v in vars(m).items() if k not in base.get_params()})
    step = StepHybrid(space, n_codes=512, eps_s=0.0, random_state=0)
    step.__dict__.update({k: v for k, v in vars(m).items() if k not in step.get_params()})
    test = roads.make_road(4, 20000.0)
    control.drive(m, test, 50, v0=20.0)                       # compile
    t0 = time.perf_counter()
    one = control.drive(m, test, control.steps_to_drive(test), v0=0.0)[0]   # all 20 km, on the road or not
    t_one = time.perf_counter() - t0
    n = 3000
    t0 = time.perf_counter()
    a = control.drive(m, test, n, v0=20.0)[0]
    t_k = time.perf_counter() - t0
    t0 = time.perf_counter()
    c = control.drive(step, test, n, v0=20.0)[0]
    t_step = time.perf_counter() - t0
    t0 = time.perf_counter()
    b = control.drive(base, test, n, v0=20.0)[0]
    t_np = time.perf_counter() - t0
    same = np.array_equal(a["phi"], b["phi"]) and all(np.array_equal(a[col], c[col]) for col in a.columns)
    t0 = time.perf_counter()
    many = control.drive(m, [test] * 100, 5000, v0=20.0, stop_offroad=20.0)
    t_many = time.perf_counter() - t0
    steps = sum(len(r["t"]) - 1 for r in many)
    print(f"hybrid controller: one car {one['t'][-1]:.0f} s of driving in {t_one:.1f} s = "
          f"{one['t'][-1] / t_one:.0f}x real time ({one['s'][-1] / 1000:.1f} km); {n} steps: compiled loop "
          f"{t_k:.2f} s, compiled act step by step {t_step:.2f} s ({t_step / t_k:.1f}x), NumPy act {t_np:.2f} s "
          f"({t_np / t_k:.1f}x), identical drives: {same}; "
          f"100 cars in one batch: {steps / t_many:,.0f} car-steps/s")


if __name__ == "__main__":
    main()
