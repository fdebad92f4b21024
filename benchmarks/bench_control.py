"""Closed-loop driving throughput: the batched ``hcs_lib.control.drive`` against its own one-car
form called once per car, and against a plain Python per-step loop, in the same process.

The workload is a stability profile (Figs 4-12..4-15): a linear HCS model
{x^3, u^3, z^10} (35 inputs) driving 17 x 17 s-curves.  Reports car-steps per second
for the batch, for the cars driven one at a time, and for the baseline loop (a
per-step Python loop that assembles zeta with NumPy and calls the simulator's RK4 and
the road kernels once per step; the form ``drive_policy`` took before it was batched),
and the real-time factor of one car on a 20 km road.

Run: .venv/bin/python benchmarks/bench_control.py
"""
import time

import numpy as np

from hcs_lib.plant import control, input_space, roads
from hcs_lib.plant.roads import HORIZON, project_point, view_into
from hcs_lib.plant.runs import MPH_TO_MPS
from hcs_lib.plant.sim import DT, VehicleParams, integrate_batch

SPACE = input_space.InputSpace.short(3, 3, 10)
rng = np.random.default_rng(0)
# a stable hand-made linear policy: steer toward the view, hold the speed near 25 m/s
W = np.zeros((SPACE.n_in, 2))
W[SPACE.labels().index("r_x(3)"), 0] = 0.02
W[SPACE.labels().index("v_eta(k)"), 1] = -150.0
B = np.array([0.0, 150.0 * 25.0])


def policy(Z):
    return Z @ W + B


def baseline_loop(road, n_steps, v0):
    """One car, per-step Python: NumPy zeta, one RK4 call, one projection per step."""
    vp = VehicleParams()
    p = vp.as_array()
    st = np.zeros((n_steps + 1, 6))
    st[0] = [0.0, v0, 0.0, road.x[0], road.y[0], road.psi[0]]
    u = np.zeros((n_steps + 1, 2))
    s = np.zeros(n_steps + 1)
    z = np.empty(20)
    for k in range(n_steps):
        idx = np.maximum(np.arange(k - 2, k + 1), 0)
        view_into(road.table, road.ds, s[k], st[k, 3], st[k, 4], st[k, 5], 10, HORIZON, z)
        zeta = np.concatenate([st[idx, 0], st[idx, 1], st[idx, 2], u[idx, 0], u[idx, 1], z])
        u[k + 1] = np.clip(policy(zeta[None])[0], [-vp.delta_max, vp.phi_min], [vp.delta_max, vp.phi_max])
        st[k + 1] = integrate_batch(u[k][None, None, :], st[k][None, :], p, DT)[0, 1]
        s[k + 1], d = project_point(road.table, road.ds, st[k + 1, 3], st[k + 1, 4], s[k], 30.0)
        if s[k + 1] >= road.drive_length or abs(d) > 20.0:
            return k + 1
    return n_steps


def main():
    ctrl = control.PolicyController(policy, SPACE, vectorised=True)
    radii = np.arange(90.0, 251.0, 10.0)
    speeds = np.arange(20.0, 101.0, 5.0)
    curves = [roads.s_curve(r) for r in radii]
    rl = [c for c in curves for _ in speeds]
    v0 = np.tile(speeds * MPH_TO_MPS, len(radii))
    n_steps = 12_000
    control.drive(ctrl, rl[:2], 10, v0=v0[:2])          # compile
    t = time.perf_counter()
    out = control.drive(ctrl, rl, n_steps, v0=v0, stop_offroad=20.0)
    t_batch = time.perf_counter() - t
    steps = sum(len(r) - 1 for r in out)
    t = time.perf_counter()
    one = 0
    for r, v in zip(rl[::17], v0[::17]):                 # every 17th cell, one car at a time
        one += len(control.drive(ctrl, r, n_steps, v0=v, stop_offroad=20.0)[0]) - 1
    t_one = time.perf_counter() - t
    t = time.perf_counter()
    base = sum(baseline_loop(r, n_steps, v) for r, v in zip(rl[::17], v0[::17]))
    t_base = time.perf_counter() - t
    road = roads.make_road(5)
    t = time.perf_counter()
    long = control.drive(ctrl, road, 200_000, v0=25.0, stop_offroad=20.0)
    t_long = time.perf_counter() - t
    n_long = len(long[0]) - 1
    rate = steps / t_batch
    print(f"stability profile, {len(rl)} cars: {steps:,} car-steps in {t_batch:.2f} s = {rate:,.0f} car-steps/s")
    print(f"one car at a time (drive):      {one / t_one:,.0f} car-steps/s  (batch is {rate / (one / t_one):.1f}x)")
    print(f"baseline per-step Python loop:  {base / t_base:,.0f} car-steps/s  (batch is {rate / (base / t_base):.1f}x)")
    print(f"one car over road #5: {n_long:,} steps in {t_long:.2f} s = {n_long * DT / t_long:,.0f}x real time")


if __name__ == "__main__":
    main()
