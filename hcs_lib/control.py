"""Driving a static control policy in the loop (Fig. 2-4(b)).

A policy is a static map from the input vector zeta(k) of an
:class:`~hcs_lib.features.InputSpace` (eq 2-26) to the next controls u(k+1)
(eq 2-23).  :func:`drive_policy` runs it in closed loop on the simulator: at
each 1/50 s step it assembles zeta(k) from the car's recent states, its own past
controls and the road view, asks the policy for u(k+1) = (delta, phi), clips it to
eqs 2-18/2-19, and advances the car one RK4 step under u(k) — the convention of
the recorded runs, where the controls stored at sample k act from k to k+1.
"""
from __future__ import annotations

import numpy as np

from .features import InputSpace
from .roads import HORIZON, Road, _project, _view
from .sim import DT, VehicleParams, _integrate_batch

__all__ = ["drive_policy"]

_HIST = ("v_xi", "v_eta", "omega", "delta", "phi")


def drive_policy(policy, road: Road, space: InputSpace, n_steps: int, v0: float = 15.0,
                 fixed_phi: float | None = None, params: VehicleParams | None = None,
                 stop_offroad: float | None = None, state0=None, u0=None) -> dict:
    """Drive ``policy`` over ``road`` from its start for ``n_steps`` steps.

    Parameters
    ----------
    policy : callable
        ``policy(zeta) -> (delta, phi)`` (or a scalar delta when ``fixed_phi`` is given),
        with ``zeta`` the raw (un-normalised) input vector of ``space``.
    road, space : Road, InputSpace
    n_steps : int
    v0 : float
        Initial forward speed (m/s); the histories start at rest values (zeros, delta = 0,
        phi = ``fixed_phi`` or 0) on the median.
    fixed_phi : float, optional
        Hold phi at this force and let the policy steer only.
    stop_offroad : float, optional
        End the run early once |d_xi| exceeds this many metres.
    state0, u0 : array_like, optional
        Initial state (6,) and initial controls (delta, phi) acting over the first step;
        by default the car starts on the median at the road's start at ``v0`` with
        delta = 0 and phi = ``fixed_phi`` (or 0).

    Returns
    -------
    dict of arrays ``t, v_xi, v_eta, omega, x, y, theta, delta, phi, s, d_xi``.
    """
    if not callable(policy):
        raise TypeError("policy must be callable: policy(zeta) -> (delta, phi)")
    if not isinstance(space, InputSpace):
        raise TypeError(f"space must be an InputSpace, got {type(space).__name__}")
    if int(n_steps) != n_steps or n_steps < 1:
        raise ValueError(f"n_steps must be a positive integer, got {n_steps!r}")
    vp = params if params is not None else VehicleParams()
    p = vp.as_array()
    n_r = max(space.n_rx, space.n_ry)
    states = np.zeros((n_steps + 1, 6))
    states[0] = [0.0, v0, 0.0, road.x[0], road.y[0], road.psi[0]] if state0 is None else state0
    u = np.zeros((n_steps + 1, 2))
    if u0 is None:
        u[0, 1] = 0.0 if fixed_phi is None else fixed_phi
    else:
        u[0] = u0
    if not (np.all(np.isfinite(states[0])) and np.all(np.isfinite(u[0]))):
        raise ValueError("state0 and u0 must be finite")
    s_arr = np.zeros(n_steps + 1)
    d_arr = np.zeros(n_steps + 1)
    s_arr[0], d_arr[0] = road.project(states[0, 3], states[0, 4], 0.0)
    tab = road.table
    z = np.empty(2 * max(n_r, 1))
    cols = {"v_xi": states[:, 0], "v_eta": states[:, 1], "omega": states[:, 2], "delta": u[:, 0], "phi": u[:, 1]}
    k_end = n_steps
    for k in range(n_steps):
        parts = []
        for name, n in zip(_HIST, space.counts[:5]):
            if n:
                idx = np.arange(k - n + 1, k + 1)
                parts.append(cols[name][np.maximum(idx, 0)])   # before the start: the initial value
        if n_r:
            st = states[k]
            _view(tab, road.ds, s_arr[k], st[3], st[4], st[5], n_r, HORIZON, z)
            if space.n_rx:
                parts.append(z[:n_r].copy())
            if space.n_ry:
                parts.append(z[n_r:2 * n_r].copy())
        zeta = np.concatenate(parts)
        out = policy(zeta)
        if fixed_phi is None:
            delta, phi = np.asarray(out, dtype=np.float64).reshape(2)
        else:
            delta, phi = float(np.asarray(out).reshape(-1)[0]), fixed_phi
        if not (np.isfinite(delta) and np.isfinite(phi)):
            raise ValueError(f"the policy returned a non-finite control at step {k}: {(delta, phi)}")
        u[k + 1, 0] = np.clip(delta, -vp.delta_max, vp.delta_max)
        u[k + 1, 1] = np.clip(phi, vp.phi_min, vp.phi_max)
        # as in the recorded runs, u(k) acts from k to k+1; the answer u(k+1) acts on the next step
        states[k + 1] = _integrate_batch(u[k][None, None, :], states[k][None, :], p, DT)[0, 1]
        s_arr[k + 1], d_arr[k + 1] = _project(tab, road.ds, states[k + 1, 3], states[k + 1, 4], s_arr[k], 30.0)
        if stop_offroad is not None and abs(d_arr[k + 1]) > stop_offroad:
            k_end = k + 1
            break
        if s_arr[k + 1] >= road.drive_length:
            k_end = k + 1
            break
    sl = slice(0, k_end + 1)
    out = {"t": np.arange(k_end + 1) * DT}
    for i, name in enumerate(("v_xi", "v_eta", "omega", "x", "y", "theta")):
        out[name] = states[sl, i].copy()
    out.update(delta=u[sl, 0].copy(), phi=u[sl, 1].copy(), s=s_arr[sl].copy(), d_xi=d_arr[sl].copy())
    return out
