"""The dynamic driving simulator of thesis section 2.2.1 (eqs 2-1..2-21).

State ``s = (v_xi, v_eta, omega, x, y, theta)`` in SI units and radians:

- ``v_xi``  lateral body velocity, positive to the car's right,
- ``v_eta`` longitudinal body velocity, positive forward,
- ``omega`` yaw rate, positive clockwise (a right turn),
- ``x, y``  world position, ``theta`` heading measured clockwise from world +y.

Controls ``u = (delta, phi)``: front steering angle (rad, positive right) and
longitudinal force on the front tyres ``phi = phi_f`` (N; positive gas, negative
brake), held constant over each 1/50 s step.  Integration is classical RK4.

Where the printed equations are read differently (tyre-law sign, friction
ellipse, brake fade at standstill, slip angles at very low speed) the reason is
given in ``book/deviations.md`` and in Chapter 2.

The pedal constraint of eqs 2-20/2-21 and the eight actions A1..A8 of eqs
5-6..5-13 are :func:`pedal_step`, :func:`admissible_phi` and
:func:`label_actions`.
"""
from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from ..base import check_real, real_array
from ._kernels import N_PARAMS as N_PARAMS
from ._kernels import VEHICLE_FIELDS, deriv, integrate_batch, pedal_next
from ._kernels import VP_INDEX as VP_INDEX
from ._kernels import rk4_step as rk4_step

__all__ = [
    "VehicleParams",
    "integrate",
    "derivatives",
    "pedal_step",
    "admissible_phi",
    "label_actions",
    "check_finite_states",
    "ACTIONS",
    "DT",
]

#: The simulator's time step (s): 50 Hz, as in the thesis.
DT = 0.02

#: Action names of eqs 5-6..5-13, indexed 1..8 (index 0 unused).
ACTIONS = {
    1: "gas: hold",
    2: "gas: press harder",
    3: "gas: ease off",
    4: "gas -> brake",
    5: "brake: hold",
    6: "brake: press harder",
    7: "brake: ease off",
    8: "brake -> gas",
}


@dataclass(frozen=True)
class VehicleParams:
    """Vehicle constants of eqs 2-12..2-17 and control limits of eqs 2-18/2-19.

    ``v_eps`` and ``v_fade`` are not in the thesis: ``v_eps`` (m/s) bounds the
    speed that divides the slip angles of eqs 2-7/2-8 away from zero, and
    ``v_fade`` (m/s) is the speed below which brake force fades linearly to
    zero so that a braked car stops instead of reversing.
    """

    c_f: float = 50000.0   # front cornering stiffness (N/rad), eq 2-12
    c_r: float = 64000.0   # rear cornering stiffness (N/rad), eq 2-12
    c_D: float = 0.0005    # lumped drag coefficient (1/m), eq 2-13
    mu: float = 1.0        # friction coefficient, eq 2-14
    m: float = 1500.0      # mass (kg), eq 2-17
    I: float = 2500.0      # yaw inertia (kg m^2), eq 2-17
    l_f: float = 1.25      # CG to front axle (m), eq 2-17
    l_r: float = 1.5       # CG to rear axle (m), eq 2-17
    h: float = 0.5         # CG height (m), eq 2-17
    g: float = 9.81        # gravity (m/s^2)
    k_b: float = 0.34      # rear/front brake split, eq 2-16
    v_eps: float = 1.0     # slip-angle speed floor (m/s); deviation
    v_fade: float = 0.5    # brake fade speed (m/s); deviation
    delta_max: float = 0.2   # |delta| limit (rad), eq 2-18
    phi_min: float = -8000.0  # full brake (N), eq 2-19
    phi_max: float = 4000.0   # full gas (N), eq 2-19

    def __post_init__(self):
        for f in fields(self):
            check_real(f"VehicleParams.{f.name}", getattr(self, f.name))   # a finite real number
        for name in ("c_f", "c_r", "mu", "m", "I", "l_f", "l_r", "g", "v_eps", "delta_max", "phi_max"):
            if getattr(self, name) <= 0:
                raise ValueError(f"VehicleParams.{name} must be positive, got {getattr(self, name)!r}")
        if self.phi_min >= 0:
            raise ValueError(f"VehicleParams.phi_min must be negative, got {self.phi_min!r}")
        if self.c_D < 0 or self.h < 0 or self.k_b < 0 or self.v_fade < 0:
            raise ValueError("VehicleParams.c_D, h, k_b and v_fade must be non-negative")

    def as_array(self) -> np.ndarray:
        """The constants packed for the compiled kernels (field order)."""
        return np.array([getattr(self, f.name) for f in fields(self)], dtype=np.float64)

    @property
    def wheelbase(self) -> float:
        return self.l_f + self.l_r

    @property
    def understeer_gradient(self) -> float:
        """K_us = m/L (l_r/c_f - l_f/c_r) in rad/(m/s^2) of the linear bicycle model."""
        return self.m / self.wheelbase * (self.l_r / self.c_f - self.l_f / self.c_r)

    @property
    def top_speed(self) -> float:
        """Speed at which full gas balances drag: sqrt(phi_max / (m c_D)) (m/s)."""
        return float(np.sqrt(self.phi_max / (self.m * self.c_D)))


_DEFAULT = VehicleParams()

# The compiled kernels (``_kernels``) read the packed constants by position: ``VP_INDEX`` (the position of
# each field in :meth:`VehicleParams.as_array`) and ``N_PARAMS`` are theirs, re-exported here.
if tuple(f.name for f in fields(VehicleParams)) != VEHICLE_FIELDS:
    raise ImportError("VehicleParams' fields are not _kernels.VEHICLE_FIELDS: the compiled kernels would read "
                      "the packed constants at the wrong positions")


def _params(params) -> VehicleParams:
    if params is None:
        return _DEFAULT
    if not isinstance(params, VehicleParams):
        raise TypeError(f"params must be a VehicleParams or None, got {type(params).__name__}")
    return params


def integrate(controls, state0, params: VehicleParams | None = None, dt: float = DT) -> np.ndarray:
    """Integrate the car(s) under a given control sequence (RK4, controls held per step).

    Parameters
    ----------
    controls : array_like, shape (T, 2) or (N, T, 2)
        ``[delta, phi]`` per step (rad, N). ``delta`` must lie in
        [-delta_max, delta_max] (eq 2-18) and ``phi`` in [phi_min, phi_max] (eq 2-19).
    state0 : array_like, shape (6,) or (N, 6)
        Initial ``(v_xi, v_eta, omega, x, y, theta)``.
    params : VehicleParams, optional
        Vehicle constants; the thesis's by default.
    dt : float
        Step (s); 1/50 s by default.

    Returns
    -------
    states : ndarray, shape (T+1, 6) or (N, T+1, 6)
        ``states[..., 0, :]`` is ``state0``; ``states[..., t+1, :]`` follows step t.
    """
    p = _params(params)
    u = real_array("controls", controls)
    s0 = real_array("state0", state0)
    single = u.ndim == 2
    if u.ndim not in (2, 3) or u.shape[-1] != 2:
        raise ValueError(f"controls must have shape (T, 2) or (N, T, 2) of [delta, phi], got {u.shape}")
    if single:
        if s0.shape != (6,):
            raise ValueError(f"with controls of shape (T, 2), state0 must have shape (6,), got {s0.shape}")
        u = u[None]
        s0 = s0[None]
    elif s0.shape != (u.shape[0], 6):
        raise ValueError(f"with controls of shape {u.shape}, state0 must have shape ({u.shape[0]}, 6), got {s0.shape}")
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be a positive finite number of seconds, got {dt!r}")
    if not np.all(np.isfinite(u)):
        raise ValueError("controls contain NaN or infinite values")
    if not np.all(np.isfinite(s0)):
        raise ValueError("state0 contains NaN or infinite values")
    tol = 1e-9
    if np.any(np.abs(u[..., 0]) > p.delta_max + tol):
        raise ValueError(f"steering delta outside [-{p.delta_max}, {p.delta_max}] rad (eq 2-18); clip it first")
    if np.any(u[..., 1] < p.phi_min - tol) or np.any(u[..., 1] > p.phi_max + tol):
        raise ValueError(f"force phi outside [{p.phi_min}, {p.phi_max}] N (eq 2-19); clip it first")
    out = integrate_batch(np.ascontiguousarray(u), np.ascontiguousarray(s0), p.as_array(), float(dt))
    check_finite_states(out, dt)
    return out[0] if single else out


def check_finite_states(states, dt: float = DT, what: str = "the simulation", cars=None) -> None:
    """Raise ``ValueError`` naming the first car and step at which ``states`` (N, T+1, 6) stop being finite.

    RK4 with a fixed step diverges once the state or the step is extreme (a speed of
    1e6 m/s, a yaw rate of 200 rad/s, dt = 2 s): the states then overflow to inf/NaN.
    That is reported, never returned.  ``cars`` names the cars of the rows (default 0..N-1).
    """
    bad = ~np.isfinite(states).all(axis=-1)
    if bad.any():
        c = int(np.flatnonzero(bad.any(axis=1))[0])
        t = int(np.argmax(bad[c]))
        prev = states[c, t - 1] if t > 0 else states[c, 0]
        name = c if cars is None else cars[c]
        raise ValueError(
            f"{what} blew up: car {name}'s state is not finite after {t} steps (t = {t * dt:.4g} s), the step from "
            f"(v_xi, v_eta, omega, x, y, theta) = {np.array2string(prev, precision=4, max_line_width=10**6)}; "
            f"the state0/v0, controls "
            f"or dt = {dt} s are too extreme for RK4 (physical speeds are tens of m/s, yaw rates a few rad/s, "
            f"dt = {DT} s)")


def derivatives(state, control, params: VehicleParams | None = None) -> np.ndarray:
    """Time derivative of one state under a control ``(delta, phi)`` (eqs 2-1..2-4)."""
    p = _params(params)
    s = np.asarray(state, dtype=np.float64)
    u = np.asarray(control, dtype=np.float64)
    if s.shape != (6,) or u.shape != (2,):
        raise ValueError(f"state must have shape (6,) and control shape (2,), got {s.shape}, {u.shape}")
    if not (np.all(np.isfinite(s)) and np.all(np.isfinite(u))):
        raise ValueError("state and control must be finite")
    out = np.empty(6)
    deriv(s, u[0], u[1], p.as_array(), out)
    return out


# --------------------------------------------------------------------------- pedal
def _check_increments(dphi_g, dphi_b, params):
    p = _params(params)
    for name, v, lim in (("dphi_g", dphi_g, p.phi_max), ("dphi_b", dphi_b, -p.phi_min)):
        if not (np.isfinite(v) and 0 < v <= lim):
            raise ValueError(f"{name} must be a pedal increment in (0, {lim}] N, got {v!r}")
    return p


def pedal_step(phi, action, dphi_g, dphi_b, params: VehicleParams | None = None):
    """The force after one pedal action (eqs 2-20/2-21, actions A1..A8 of eqs 5-6..5-13).

    Actions 1-4 apply while the gas is active (``phi >= 0``), 5-8 while the brake
    is (``phi < 0``); any other combination raises ``ValueError``.
    """
    p = _check_increments(dphi_g, dphi_b, params)
    phi_a = np.asarray(phi, dtype=np.float64)
    act = np.asarray(action)
    if not np.all(np.isfinite(phi_a)):
        raise ValueError("phi contains NaN or infinite values")
    if not np.issubdtype(act.dtype, np.integer):
        raise ValueError(f"action must be integers 1..8, got dtype {act.dtype}")
    phi_b, act_b = np.broadcast_arrays(phi_a, act)
    gas = phi_b >= 0
    ok = np.where(gas, (act_b >= 1) & (act_b <= 4), (act_b >= 5) & (act_b <= 8))
    if not np.all(ok):
        raise ValueError("inadmissible action: actions 1-4 need phi >= 0 (gas), actions 5-8 need phi < 0 (brake)")
    out = np.empty(phi_b.shape)
    flat_p, flat_a, flat_o = phi_b.ravel(), act_b.ravel(), out.ravel()
    for i in range(flat_p.size):
        flat_o[i] = pedal_next(flat_p[i], int(flat_a[i]), dphi_g, dphi_b, p.phi_min, p.phi_max)
    return out.reshape(phi_b.shape) if out.ndim else float(out)


def admissible_phi(phi, dphi_g, dphi_b, params: VehicleParams | None = None) -> np.ndarray:
    """The four forces reachable in one step from ``phi`` (the sets of eqs 2-20/2-21)."""
    acts = np.array([1, 2, 3, 4]) if phi >= 0 else np.array([5, 6, 7, 8])
    return np.array([pedal_step(float(phi), a, dphi_g, dphi_b, params) for a in acts])


def label_actions(phi, dphi_g, dphi_b, params: VehicleParams | None = None, atol: float = 1e-6) -> np.ndarray:
    """Label consecutive force values with the action A1..A8 that produced each change.

    Returns an int array of length ``len(phi) - 1``: ``labels[k]`` is the action
    taking ``phi[k]`` to ``phi[k+1]``.  Where two actions give the same force
    (at a limit, e.g. pressing harder at full gas) the hold action is reported,
    then press, then ease.  A transition that no action explains raises
    ``ValueError`` naming the first offending step.
    """
    p = _check_increments(dphi_g, dphi_b, params)
    f = np.asarray(phi, dtype=np.float64)
    if f.ndim != 1 or f.size < 2:
        raise ValueError(f"phi must be a 1-D sequence of at least two forces, got shape {f.shape}")
    if not np.all(np.isfinite(f)):
        raise ValueError("phi contains NaN or infinite values")
    labels = np.zeros(f.size - 1, dtype=np.int64)
    err = np.empty(4)
    for k in range(f.size - 1):
        base = 1 if f[k] >= 0 else 5
        for j in range(4):
            err[j] = abs(pedal_next(f[k], base + j, dphi_g, dphi_b, p.phi_min, p.phi_max) - f[k + 1])
        j = int(np.argmin(err))        # the closest action; among exact ties the first (hold, press, ease)
        labels[k] = base + j
        if err[j] > atol:
            raise ValueError(
                f"phi[{k}]={f[k]:.3f} -> phi[{k + 1}]={f[k + 1]:.3f} N is not reachable by any action of "
                f"eqs 2-20/2-21 with dphi_g={dphi_g}, dphi_b={dphi_b}"
            )
    return labels
