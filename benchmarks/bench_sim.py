"""Simulator throughput: compiled kernel against a vectorised NumPy RK4 baseline, same process.

Reports car-steps per second for 1 car and for a batch of 1,000 cars, and the
closed-loop real-time factor of one virtual subject driving a 20 km road
(RK4 + road projection + driver model per 1/50 s step).  Targets (issue #2):
>= 1,000,000 car-steps/s for the 1,000-car batch; closed loop >= 50x real time.

Run: .venv/bin/python benchmarks/bench_sim.py
"""
import time

import numpy as np

from hcs_lib.plant import roads, sim, subjects

P = sim.VehicleParams()


def numpy_deriv(s, delta, phi):
    """Eqs 2-1..2-4 for a batch, vectorised over cars (the baseline)."""
    v_xi, v_eta, om, th = s[:, 0], s[:, 1], s[:, 2], s[:, 5]
    phi_f = np.where(phi < 0, np.where(v_eta <= 0, 0.0, phi * np.minimum(1.0, v_eta / P.v_fade)), phi)
    phi_r = np.where(phi_f < 0, P.k_b * phi_f, 0.0)
    L = P.wheelbase
    fz_f = (P.m * P.g * P.l_r - (phi_f + phi_r) * P.h) / L
    fz_r = (P.m * P.g * P.l_f + (phi_f + phi_r) * P.h) / L
    vb = np.maximum(np.abs(v_eta), P.v_eps)
    out = np.empty_like(s)
    forces = []
    for alpha, c, fz, ph in (((delta - (P.l_f * om + v_xi) / vb), P.c_f, fz_f, phi_f),
                             (((P.l_r * om - v_xi) / vb), P.c_r, fz_r, phi_r)):
        mfz = P.mu * fz
        a = np.clip(c * alpha / mfz, -3, 3)
        lat = mfz * (a - np.abs(a) * a / 3 + a**3 / 27)
        forces.append(lat * np.sqrt(np.maximum(0.0, 1 - (ph / mfz) ** 2)))
    f_f, f_r = forces
    out[:, 2] = (P.l_f * phi_f * delta + P.l_f * f_f - P.l_r * f_r) / P.I
    out[:, 0] = (phi_f * delta + f_f + f_r) / P.m - v_eta * om - np.sign(v_xi) * P.c_D * v_xi**2
    out[:, 1] = (phi_f + phi_r - f_f * delta) / P.m + v_xi * om - np.sign(v_eta) * P.c_D * v_eta**2
    out[:, 3] = np.cos(th) * v_xi + np.sin(th) * v_eta
    out[:, 4] = -np.sin(th) * v_xi + np.cos(th) * v_eta
    out[:, 5] = om
    return out


def numpy_integrate(u, s0, dt=sim.DT):
    n, T, _ = u.shape
    out = np.empty((n, T + 1, 6))
    out[:, 0] = s0
    for t in range(T):
        s = out[:, t]
        d, p = u[:, t, 0], u[:, t, 1]
        k1 = numpy_deriv(s, d, p)
        k2 = numpy_deriv(s + 0.5 * dt * k1, d, p)
        k3 = numpy_deriv(s + 0.5 * dt * k2, d, p)
        k4 = numpy_deriv(s + dt * k3, d, p)
        out[:, t + 1] = s + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return out


def best_of(fn, repeat=3):
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def controls(n, T, seed=0):
    rng = np.random.default_rng(seed)
    u = np.empty((n, T, 2))
    u[..., 0] = rng.uniform(-0.05, 0.05, (n, 1))
    u[..., 1] = rng.uniform(-2000, 3000, (n, 1))
    s0 = np.zeros((n, 6))
    s0[:, 1] = rng.uniform(10, 35, n)
    return u, s0


def main():
    sim.integrate(*controls(2, 10))  # compile
    rows = []
    for n, T, T_np in ((1, 50_000, 2_000), (1000, 1000, 200)):
        u, s0 = controls(n, T)
        t_k = best_of(lambda u=u, s0=s0: sim.integrate(u, s0))
        t_np = best_of(lambda u=u, s0=s0, T_np=T_np: numpy_integrate(u[:, :T_np], s0), repeat=1)
        # same numbers from both (the baseline is a check as well as a yardstick)
        err = np.max(np.abs(sim.integrate(u[:, :T_np], s0) - numpy_integrate(u[:, :T_np], s0)))
        rk, rn = n * T / t_k, n * T_np / t_np
        rows.append((n, rk, rn, rk / rn, err))
    print(f"{'cars':>6} {'kernel car-steps/s':>20} {'NumPy car-steps/s':>18} {'ratio':>8} {'max |diff|':>11}")
    for n, rk, rn, ratio, err in rows:
        print(f"{n:>6} {rk:>20,.0f} {rn:>18,.0f} {ratio:>8.1f} {err:>11.2e}")
    road = roads.make_road(1, 20000.0)
    subjects.drive_subject("Larry", roads.make_road(1, 1000.0), 0)  # compile
    t0 = time.perf_counter()
    run = subjects.drive_subject("Larry", road, 0)
    el = time.perf_counter() - t0
    sim_time = run["t"][-1]
    print(f"closed loop, Larry over 20 km: {run['t'].size:,} steps, {sim_time:.0f} s simulated in "
          f"{el:.3f} s wall: {sim_time / el:,.0f}x real time ({run['t'].size / el:,.0f} steps/s)")


if __name__ == "__main__":
    main()
