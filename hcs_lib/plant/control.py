"""Controllers in the loop (Fig. 2-4(b)): one interface for everything that drives the simulator.

At each 1/50 s step a *controller* sees the input vector zeta(k) of its
:class:`~hcs_lib.plant.input_space.InputSpace` (eq 2-26) — the car's recent states, its own
past controls and the road view of eq 2-24 — and returns the next controls
u(k+1) = (delta, phi) (eq 2-23).  A controller is any object with a ``space``
attribute and a vectorised ``act(zeta, k)``: ``zeta`` is an (n, n_in) array, one row
per car it drives, and the answer an (n, 2) array.  :class:`PolicyController` wraps a
plain function, :class:`ReplayController` replays a recorded run, and
:class:`hcs_lib.learning.hcs_model.HCSModel` (Chapter 4) is itself a controller.

:func:`drive` runs N cars at once — one vectorised controller for all of them or one
controller per car, each car on its own road — with the per-car work (assembling
zeta, the road view, the RK4 step, the projection onto the road) in compiled
kernels (:mod:`hcs_lib.plant._kernels`, on the drive's arrays as one
:class:`~hcs_lib.plant._kernels.DriveState`), so that the Python loop does one call of each
controller per step.  A controller that drives every car of a drive may take over the loop itself in compiled code
(:meth:`Controller.compiled_steps`, as the hybrid controller of Chapter 5 and an HCS model with a cascade
network do), with the same result.
Controls are clipped to eqs 2-18/2-19; as in the recorded runs, u(k) acts from k to
k+1 and the answer u(k+1) acts on the next step.  A car may start anywhere on its road
(``state0``): its arc length is found by a global search of the road, then tracked.  A
simulator blow-up (non-finite state) raises ``ValueError``.  :func:`stability_profile` is the
s-curve experiment of Figs 4-11..4-15 as one such batch.
"""
from __future__ import annotations

import numpy as np

from ..base import check_int, check_real
from . import subjects as _subjects
from ._kernels import DriveState, advance_drive, decide, decide_init, observe_drive, store_controls
from .input_space import InputSpace
from .roads import HORIZON, Road, s_curve
from .runs import MPH_TO_MPS, Run
from .sim import DT, VehicleParams, check_finite_states

__all__ = ["Controller", "PolicyController", "ReplayController", "SubjectController", "drive", "drive_policy",
           "stability_profile", "steps_to_drive"]

_SIGNALS = ("v_xi", "v_eta", "omega", "x", "y", "theta")


class Controller:
    """Base class of closed-loop controllers: ``act(zeta, k) -> (n, 2)`` for the rows of ``zeta``.

    Subclasses set ``space`` (an :class:`~hcs_lib.plant.input_space.InputSpace`) and implement
    :meth:`act`.  :meth:`reset` is called once before a drive with the roads of the cars
    the controller will drive (stateful controllers clear their state there).  A
    controller that perceives more than an input vector (a virtual subject looks along
    the road) sets ``sees_world = True`` and is called ``act(zeta, k, world)``, with
    ``world`` a dict of its cars' indices (``cars``), states (``state``), arc lengths
    (``s``) and road tables (``tables``, ``lengths``, ``ds``, ``road_index``).
    :meth:`initial_controls` may give the controls acting over the first step.
    """

    space: InputSpace
    sees_world: bool = False

    def reset(self, roads: list) -> None:
        """Prepare to drive ``len(roads)`` cars, car i on ``roads[i]`` (default: nothing to do)."""

    def initial_controls(self):
        """(n_cars, 2) controls over the first step, or None for the drive's default."""
        return None

    def compiled_steps(self):
        """None (the default), or a function ``steps(k0, k1, sim)`` that takes steps ``k0 .. k1 - 1`` of a
        drive in which this controller drives every car, in compiled code and with the same result as
        :func:`drive`'s loop; :func:`drive` asks for it after :meth:`reset` when the pedal is not held.

        ``sim`` is the drive's arrays, a :class:`~hcs_lib.plant._kernels.DriveState` (``tabs, lens, ds,
        road_index, s_end, states, u, s, d_xi, params, dt, active, stop_offroad, k_end, lo, hi, counts,
        horizon, n_in``: a NamedTuple the compiled code takes as it is), updated in place as the loop would;
        ``steps`` returns (the last step taken, the cars still driving after it, or ``_kernels.advance``'s
        ``-1 - car`` for a blow-up, and whether that step's controls came out non-finite)."""
        return None

    def act(self, zeta: np.ndarray, k: int) -> np.ndarray:   # pragma: no cover - interface
        raise NotImplementedError


class PolicyController(Controller):
    """A static policy ``u(k+1) = policy(zeta(k))`` as a controller.

    Parameters
    ----------
    policy : callable
        ``policy(zeta)``; with ``vectorised=False`` it gets one input vector (n_in,) and
        returns (delta, phi) (or delta alone when the drive holds phi fixed); with
        ``vectorised=True`` it gets the (n, n_in) block of all its cars and returns (n, 2)
        (or (n,) deltas).
    space : InputSpace
    vectorised : bool
    """

    def __init__(self, policy, space: InputSpace, vectorised: bool = False):
        if not callable(policy):
            raise TypeError("policy must be callable: policy(zeta) -> (delta, phi)")
        if not isinstance(space, InputSpace):
            raise TypeError(f"space must be an InputSpace, got {type(space).__name__}")
        self.policy = policy
        self.space = space
        self.vectorised = bool(vectorised)

    def act(self, zeta, k):
        n = len(zeta)
        if self.vectorised:
            out = _numbers(self.policy(zeta), k)
        else:
            rows = [_numbers(self.policy(z), k).reshape(-1) for z in zeta]
            if len({r.size for r in rows}) > 1:
                raise ValueError(f"the policy returned {[r.size for r in rows]} values for the {n} cars at step {k}: "
                                 "it must return (delta, phi) (or delta with a held pedal) for each")
            out = np.array(rows)
        if out.size == 0 or out.size % n:
            raise ValueError(f"the policy must return (delta, phi) per car (or delta with a held pedal): got "
                             f"{out.size} value(s) for {n} car(s) at step {k} (shape {out.shape})")
        return out.reshape(n, -1)


def _numbers(raw, k):
    """A policy's or controller's answer as a float array (TypeError if it is not numbers)."""
    if np.iscomplexobj(raw):
        raise TypeError(f"the controls must be real numbers, got complex values at step {k}: {raw!r}")
    try:
        return np.asarray(raw, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(f"the controls must be numbers, (delta, phi) or delta, at step {k}; got {raw!r}") from None


class ReplayController(Controller):
    """Replays recorded controls: at step k it answers the recorded u(k+1), whatever it sees.

    With the recorded initial state, a replay reproduces the recorded run (the
    test of the closed loop); past the end of the record it holds the last controls.
    """

    def __init__(self, delta, phi):
        d = np.asarray(delta, dtype=np.float64)
        p = np.asarray(phi, dtype=np.float64)
        if d.ndim != 1 or d.shape != p.shape or d.size < 2:
            raise ValueError("delta and phi must be 1-D arrays of the same length (at least 2)")
        if not (np.all(np.isfinite(d)) and np.all(np.isfinite(p))):
            raise ValueError("delta and phi must be finite")
        self.u = np.column_stack([d, p])
        self.space = InputSpace(n_delta=1)

    def act(self, zeta, k):
        return np.repeat(self.u[min(k + 1, len(self.u) - 1)][None], len(zeta), axis=0)


class SubjectController(Controller):
    """A virtual subject (:mod:`hcs_lib.plant.subjects`) as a controller: one car per seed.

    Driven by :func:`drive` from rest it reproduces
    :func:`hcs_lib.plant.subjects.drive_subject` with the same seed exactly (the same compiled
    decisions, called one step at a time), so subjects can share a batch with models.

    Parameters
    ----------
    subject : str or SubjectParams
    seeds : int or sequence of int
        The noise seed of each car (one int: one car).
    practice : float
    fixed_phi : float, optional
        Hold the pedal at this force (steering-only driving).
    max_time : float, optional
        The run's time limit, which also sizes its noise (default: as ``drive_subject``).
    params : VehicleParams, optional
    """

    sees_world = True

    def __init__(self, subject, seeds, practice: float = 1.0, fixed_phi: float | None = None,
                 max_time: float | None = None, params: VehicleParams | None = None):
        self.sp = _subjects.resolve(subject, practice)
        self.seeds = [int(x) for x in np.atleast_1d(seeds)]
        self.vp = params if params is not None else VehicleParams()
        if fixed_phi is not None and not (np.isfinite(fixed_phi) and self.vp.phi_min <= fixed_phi <= self.vp.phi_max):
            raise ValueError(f"fixed_phi must lie in [{self.vp.phi_min}, {self.vp.phi_max}] N, got {fixed_phi!r}")
        if max_time is not None and not (np.isfinite(max_time) and max_time > 0):
            raise ValueError(f"max_time must be a positive number of seconds, got {max_time!r}")
        n_tau = int(round(self.sp.tau / DT))
        if n_tau < 1:
            raise ValueError(f"a subject's delay tau must be at least one step ({DT} s) to act as a controller")
        self.fixed_phi = fixed_phi
        self.max_time = max_time
        self.space = InputSpace(n_delta=1)   # it perceives the world, not an input vector

    def reset(self, roads):
        n = len(roads)
        if len(self.seeds) not in (1, n):
            raise ValueError(f"give one seed per car: {len(self.seeds)} seeds for {n} cars")
        seeds = self.seeds * n if len(self.seeds) == 1 and n > 1 else self.seeds
        steps = [int(np.ceil((self.max_time or _subjects.default_max_time(r)) / DT)) for r in roads]
        self.noise = np.zeros((n, max(steps), 2))
        self.unif = np.zeros((n, max(steps), 2))
        for c, (seed, m) in enumerate(zip(seeds, steps)):
            self.noise[c, :m], self.unif[c, :m] = _subjects.noise_streams(seed, m)
        self.max_steps = max(steps)
        self.mem = np.zeros((n, 4))
        self.buf = np.zeros((n, int(round(self.sp.tau / DT)) + 1))
        self.phi0 = 0.0 if self.fixed_phi is None else float(self.fixed_phi)
        decide_init(self.sp.as_array(), self.vp.as_array(), DT, self.noise, self.phi0, self.mem)

    def initial_controls(self):
        return self.mem[:, :2].copy()

    def act(self, zeta, k, world):
        out = np.empty((len(world["cars"]), 2))
        decide(world["tables"], world["lengths"], world["ds"], world["road_index"], world["state"],
               world["s"], world["cars"], k, self.sp.as_array(), self.vp.as_array(), DT, self.noise,
               self.unif, self.mem, self.buf, self.fixed_phi is not None, self.phi0, out)
        return out


# ------------------------------------------------------------------ driving
def _as_list(x, name):
    if isinstance(x, (list, tuple)):
        if not x:
            raise ValueError(f"{name} must not be empty")
        return list(x)
    return [x]


def _per_car(a, name, n, m, what):
    """``a`` as an (n, m) float array: one row for all cars or one per car; finite."""
    try:
        arr = np.asarray(a, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be numbers {what}, got {a!r}") from None
    if arr.shape not in ((m,), (n, m)):
        raise ValueError(f"{name} must have shape ({m},) or ({n}, {m}) of {what}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    return np.broadcast_to(arr, (n, m))


def _controls(raw, n, steer_only, k):
    """A controller's answer as an (n, 2) array, or (n, 1) or (n, 2) with a held pedal."""
    want = "delta per car (or (delta, phi))" if steer_only else "(delta, phi) per car"
    out = _numbers(raw, k)
    if out.size == 0 or out.size % n:
        raise ValueError(f"the controller must return {want}: an array of shape ({n}, 2), got {out.size} "
                         f"value(s) for {n} car(s) at step {k} (shape {out.shape})")
    out = out.reshape(n, -1)
    if out.shape[1] != 2 and not (steer_only and out.shape[1] == 1):
        raise ValueError(f"the controller must return {want}, got shape {out.shape} at step {k}")
    return out


_FIRST_CAP = 4096


def _grown(a, n):
    """``a`` (N, T, ...) extended to T = n along its second axis.  The new steps are left unset: the loop
    writes a car's step before anything reads it, and a run keeps only the steps it drove, so a car that
    has stopped never touches (nor pays for) the memory of the steps it will not drive."""
    out = np.empty((a.shape[0], n) + a.shape[2:])
    out[:, :a.shape[1]] = a
    return out


def _raise_if_blown_up(n_now, states, k):
    """ValueError if ``_kernels.advance`` reported a car whose state went non-finite at step ``k`` (``n_now < 0``)."""
    if n_now < 0:
        c = -1 - n_now
        check_finite_states(states[c:c + 1, :k + 2], DT, what="the closed-loop drive", cars=[c])
        raise ValueError(f"the closed-loop drive blew up at step {k}: car {c}'s state is not finite")


def _check_cars(controllers, roads, v0, state0):
    """The controllers and roads as lists, ``v0`` as a 1-D array, and the number of cars N of a drive."""
    ctrls = _as_list(controllers, "controllers")
    rlist = _as_list(roads, "roads")
    for c in ctrls:
        if not (hasattr(c, "act") and isinstance(getattr(c, "space", None), InputSpace)):
            raise TypeError("each controller needs an InputSpace `space` and act(zeta, k); "
                            "wrap a plain function in PolicyController(policy, space)")
    for r in rlist:
        if not isinstance(r, Road):
            raise TypeError(f"roads must be hcs_lib.plant.roads.Road objects, got {type(r).__name__}")
    try:
        v0 = np.atleast_1d(np.asarray(v0, dtype=np.float64))
    except (TypeError, ValueError):
        raise TypeError(f"v0 must be a speed in m/s or one per car, got {v0!r}") from None
    if v0.ndim != 1 or v0.size == 0 or not np.all(np.isfinite(v0)):
        raise ValueError(f"v0 must be a finite speed in m/s or a 1-D array of one per car, got {v0!r}")
    sizes = {len(x) for x in (ctrls, rlist, v0) if len(x) > 1}
    if state0 is not None and np.ndim(state0) == 2:
        sizes.add(len(state0))
    if len(sizes) > 1:
        raise ValueError(f"controllers, roads, v0 and state0 give different numbers of cars: {sorted(sizes)}")
    return ctrls, rlist, v0, (sizes.pop() if sizes else 1)


def _road_tables(rlist, N):
    """One padded table per distinct road of the cars: (the distinct roads, each car's index among them, the
    tables (R, n_max, 4), their lengths, arc-length steps and drive lengths)."""
    uniq, ridx = [], np.empty(N, dtype=np.int64)
    for c in range(N):
        r = rlist[c if len(rlist) > 1 else 0]
        for i, q in enumerate(uniq):
            if q is r:
                ridx[c] = i
                break
        else:
            uniq.append(r)
            ridx[c] = len(uniq) - 1
    lens = np.array([r.table.shape[0] for r in uniq], dtype=np.int64)
    tabs = np.zeros((len(uniq), lens.max(), 4))
    for i, r in enumerate(uniq):
        tabs[i, :lens[i]] = r.table
    tabs.setflags(write=False)      # read-only as each road's own table: the kernels compile once for both
    ds = np.array([r.ds for r in uniq])
    s_end = np.array([r.drive_length for r in uniq])
    return uniq, ridx, tabs, lens, ds, s_end


def _histories(car_roads, v0, state0, u0, fixed_phi, vp, lo, hi, cap):
    """The histories of ``cap`` steps (states, u, s, d_xi), NaN but for each car's start: its state, the
    controls over its first step and its place on its road (the nearest point of the whole road)."""
    N = len(car_roads)
    states = np.full((N, cap + 1, 6), np.nan)
    u = np.full((N, cap + 1, 2), np.nan)
    if state0 is None:
        for c, r in enumerate(car_roads):
            states[c, 0] = [0.0, v0[c if len(v0) > 1 else 0], 0.0, r.x[0], r.y[0], r.psi[0]]
    else:
        states[:, 0] = _per_car(state0, "state0", N, 6, "(v_xi, v_eta, omega, x, y, theta)")
    if u0 is None:
        u[:, 0] = [0.0, 0.0 if fixed_phi is None else fixed_phi]
    else:
        u[:, 0] = _per_car(u0, "u0", N, 2, "(delta, phi)")
        if np.any(u[:, 0] < lo) or np.any(u[:, 0] > hi):
            raise ValueError(f"u0 must obey eqs 2-18/2-19: |delta| <= {vp.delta_max} rad and phi in "
                             f"[{vp.phi_min}, {vp.phi_max}] N, got {np.asarray(u0).tolist()}")
    s_arr = np.full((N, cap + 1), np.nan)
    d_arr = np.full((N, cap + 1), np.nan)
    for c, r in enumerate(car_roads):
        s_arr[c, 0], d_arr[c, 0] = r.project(states[c, 0, 3], states[c, 0, 4])
    return states, u, s_arr, d_arr


def _controller_groups(ctrls, car_roads, u, u0, lo, hi):
    """The controllers, reset for their cars, as groups (controller, its cars, the counts of its input space,
    a buffer of its input vectors); a controller's own initial controls (clipped) in ``u`` unless ``u0``."""
    N = len(car_roads)
    groups = [(ctrls[0], np.arange(N))] if len(ctrls) == 1 else [(c, np.array([i])) for i, c in enumerate(ctrls)]
    groups = [(c, cars, np.array(c.space.counts, dtype=np.int64), np.empty((len(cars), c.space.n_in)))
              for c, cars in groups]
    for i, c in enumerate(ctrls):
        c.reset(car_roads if len(ctrls) == 1 else [car_roads[i]])
    if u0 is None:
        for ctrl, cars, _, _ in groups:
            init = ctrl.initial_controls()
            if init is not None:
                init = _per_car(init, f"{type(ctrl).__name__}.initial_controls()", len(cars), 2, "(delta, phi)")
                u[cars, 0] = np.clip(init, lo, hi)   # as every control of a controller (eqs 2-18/2-19)
    return groups


def _prepare(controllers, roads, n_steps, v0, fixed_phi, params, stop_offroad, state0, u0):
    """A drive before its first step: (its :class:`~hcs_lib.plant._kernels.DriveState`, the controllers, their
    groups, each car's road, the checked fixed_phi, the histories' length)."""
    ctrls, rlist, v0, N = _check_cars(controllers, roads, v0, state0)
    if params is not None and not isinstance(params, VehicleParams):
        raise TypeError(f"params must be a VehicleParams or None, got {type(params).__name__}")
    vp = params if params is not None else VehicleParams()
    lo = np.array([-vp.delta_max, vp.phi_min])
    hi = np.array([vp.delta_max, vp.phi_max])
    if fixed_phi is not None:
        fixed_phi = check_real("fixed_phi", fixed_phi, low=vp.phi_min, high=vp.phi_max)
    uniq, ridx, tabs, lens, ds, s_end = _road_tables(rlist, N)
    car_roads = [uniq[ridx[c]] for c in range(N)]
    # the histories hold `cap` steps and double when a drive gets there: a step limit far beyond
    # what the cars drive (steps_to_drive assumes a crawl) costs no memory
    cap = min(n_steps, _FIRST_CAP)
    states, u, s_arr, d_arr = _histories(car_roads, v0, state0, u0, fixed_phi, vp, lo, hi, cap)
    groups = _controller_groups(ctrls, car_roads, u, u0, lo, hi)
    stop = -1.0 if stop_offroad is None else check_real("stop_offroad", stop_offroad, low=0.0, low_open=True)
    sim = DriveState(tabs, lens, ds, ridx, s_end, states, u, s_arr, d_arr, vp.as_array(), DT,
                     np.ones(N, dtype=np.bool_), stop, np.full(N, n_steps, dtype=np.int64), lo, hi, groups[0][2],
                     HORIZON, ctrls[0].space.n_in)
    return sim, ctrls, groups, car_roads, fixed_phi, cap


def _grow(sim, cap, n_steps):
    """``sim`` with histories twice as long (at most ``n_steps`` steps), and their new length."""
    cap = min(2 * cap, n_steps)
    states, u, s_arr, d_arr = (_grown(a, cap + 1) for a in (sim.states, sim.u, sim.s, sim.d_xi))
    return sim._replace(states=states, u=u, s=s_arr, d_xi=d_arr), cap


def _compiled_loop(steps, sim, n_steps, cap):
    """The drive's steps taken by its controller's compiled loop (:meth:`Controller.compiled_steps`), up to the
    histories' end each call; the drive's final DriveState."""
    k = 0
    while k < n_steps:
        if k + 1 > cap:
            sim, cap = _grow(sim, cap, n_steps)
        k, n_now, bad = steps(k, min(cap, n_steps), sim)
        if bad:
            raise ValueError(f"the controller returned a non-finite control at step {k}")
        _raise_if_blown_up(n_now, sim.states, k)
        if n_now == 0:
            break
        k += 1
    return sim


def _answer(ctrl, cars, zeta, k, sim, one_controller, fixed_phi):
    """u(k + 1) (n, 2) of a controller's ``cars`` from their input vectors ``zeta``, the held pedal's force
    with ``fixed_phi``."""
    if ctrl.sees_world:
        world = {"cars": cars if one_controller else np.zeros(1, dtype=np.int64), "state": sim.states[cars, k],
                 "s": sim.s[cars, k], "tables": sim.tabs, "lengths": sim.lens, "ds": sim.ds,
                 "road_index": sim.road_index[cars]}
        raw = ctrl.act(zeta, k, world)
    else:
        raw = ctrl.act(zeta, k)
    out = _controls(raw, len(cars), fixed_phi is not None, k)
    if fixed_phi is None:
        return out
    return np.column_stack([out[:, 0], np.full(len(cars), float(fixed_phi))])


def _still_driving(groups, active):
    """The groups reduced to their cars still driving (groups left without a car dropped)."""
    cur = []
    for ctrl, cars, counts, _ in groups:
        left = cars[active[cars]]
        if len(left):
            cur.append((ctrl, left, counts, np.empty((len(left), ctrl.space.n_in))))
    return cur


def _python_loop(groups, sim, n_steps, cap, one_controller, fixed_phi):
    """The drive's steps, each controller called once a step with the input vectors of its cars still driving;
    the drive's final DriveState."""
    cur = groups
    n_active = len(sim.active)
    for k in range(n_steps):
        if k + 1 > cap:
            sim, cap = _grow(sim, cap, n_steps)
        for ctrl, cars, counts, buf in cur:
            observe_drive(sim, k, cars, counts, buf)
            new = _answer(ctrl, cars, buf, k, sim, one_controller, fixed_phi)
            if not store_controls(sim.u, cars, k, new, sim.lo, sim.hi):
                raise ValueError(f"the controller returned a non-finite control at step {k}")
        n_now = advance_drive(sim, k)
        _raise_if_blown_up(n_now, sim.states, k)
        if n_now == 0:
            break
        if n_now != n_active:   # some cars finished: drop them from their groups
            n_active = n_now
            cur = _still_driving(groups, sim.active)
    return sim


def _collect(sim, ctrls, car_roads, fixed_phi, stop_offroad):
    """One :class:`~hcs_lib.plant.runs.Run` per car of the finished drive ``sim``, as long as the car drove."""
    runs = []
    for c, road in enumerate(car_roads):
        n = int(sim.k_end[c]) + 1
        cols = {"t": np.arange(n) * DT}
        for i, name in enumerate(_SIGNALS):
            cols[name] = sim.states[c, :n, i].copy()
        cols.update(delta=sim.u[c, :n, 0].copy(), phi=sim.u[c, :n, 1].copy(), s=sim.s[c, :n].copy(),
                    d_xi=sim.d_xi[c, :n].copy())
        ctrl = ctrls[c if len(ctrls) > 1 else 0]
        prov = {"source": "closed loop (hcs_lib.plant.control.drive)", "controller": type(ctrl).__name__,
                "road": road.name, "fixed_phi": None if fixed_phi is None else float(fixed_phi),
                "stop_offroad": None if stop_offroad is None else float(stop_offroad),
                "finished": bool(sim.s[c, n - 1] >= sim.s_end[sim.road_index[c]])}
        runs.append(Run(cols, {"provenance": prov}))
    return runs


def drive(controllers, roads, n_steps: int, v0=15.0, fixed_phi: float | None = None,
          params: VehicleParams | None = None, stop_offroad: float | None = None, state0=None, u0=None) -> list:
    """Drive N cars in closed loop, each from the start of its road, for at most ``n_steps`` steps.

    Parameters
    ----------
    controllers : Controller or list of Controller
        One controller for all cars (it gets all their input vectors in one call), or
        one per car.
    roads : Road or list of Road
        One road for all cars or one per car.
    n_steps : int
        Steps at most; a car stops early at the end of its road (``Road.drive_length``)
        or, with ``stop_offroad``, once |d_xi| exceeds that many metres.
    v0 : float or array_like (N,)
        Initial forward speed (m/s); histories before the start hold the initial values.
    fixed_phi : float, optional
        Hold phi at this force (in [phi_min, phi_max] of eq 2-19); the controllers then steer
        only (their first output is delta).
    params : VehicleParams, optional
    stop_offroad : float, optional
    state0 : array_like (6,) or (N, 6), optional
        Initial states (default: on the median at the road's start, heading along it, at ``v0``);
        anywhere on (or off) the road: the car's arc length is found by a global search.
    u0 : array_like (2,) or (N, 2), optional
        Controls acting over the first step (default: delta = 0, phi = ``fixed_phi`` or 0), within
        eqs 2-18/2-19 (a controller's own initial controls are clipped to them, as all its controls).

    Returns
    -------
    list of Run
        One :class:`~hcs_lib.plant.runs.Run` per car, as long as that car drove (columns
        ``t, v_xi, v_eta, omega, x, y, theta, delta, phi, d_xi`` and ``s``); ``run.finished``
        tells whether it reached the end of its road.
    """
    n_steps = check_int("n_steps", n_steps, low=1)
    sim, ctrls, groups, car_roads, fixed_phi, cap = _prepare(controllers, roads, n_steps, v0, fixed_phi, params,
                                                             stop_offroad, state0, u0)
    steps = ctrls[0].compiled_steps() if len(ctrls) == 1 and fixed_phi is None else None
    if steps is not None:
        sim = _compiled_loop(steps, sim, n_steps, cap)
    else:
        sim = _python_loop(groups, sim, n_steps, cap, len(ctrls) == 1, fixed_phi)
    return _collect(sim, ctrls, car_roads, fixed_phi, stop_offroad)


def steps_to_drive(road: Road, min_speed: float = 5.0) -> int:
    """Steps enough to drive all of ``road`` at ``min_speed`` (m/s): the step limit of a drive from rest
    (a car slower than that on average is cut off before the end of its road)."""
    if not isinstance(road, Road):
        raise TypeError(f"road must be a hcs_lib.plant.roads.Road, got {type(road).__name__}")
    min_speed = check_real("min_speed", min_speed, low=0.0, low_open=True)
    return int(np.ceil(road.drive_length / min_speed / DT))


def drive_policy(policy, road: Road, space: InputSpace, n_steps: int, v0: float = 15.0,
                 fixed_phi: float | None = None, params: VehicleParams | None = None,
                 stop_offroad: float | None = None, state0=None, u0=None) -> Run:
    """Drive one static ``policy(zeta) -> (delta, phi)`` over ``road``: one :class:`~hcs_lib.plant.runs.Run`.

    The single-car form of :func:`drive` (see there for the parameters); ``policy`` gets
    one raw input vector of ``space`` per step (or, with ``fixed_phi``, returns delta only).
    ``policy`` may also be a :class:`Controller`, which brings its own input space: pass
    ``space=None`` (or the controller's own space).
    """
    if isinstance(policy, Controller):
        if space is not None and space != policy.space:
            raise ValueError(f"this controller reads the input space {policy.space}, not {space}: "
                             "pass space=None for a Controller")
        ctrl = policy
    else:
        ctrl = PolicyController(policy, space)
    (run,) = drive(ctrl, road, n_steps, v0=v0, fixed_phi=fixed_phi, params=params, stop_offroad=stop_offroad,
                   state0=state0, u0=u0)
    return run


def stability_profile(controller, radii, speeds_mph, sweep_deg: float = 90.0, lost: float = 10.0,
                      min_speed: float = 2.0, params: VehicleParams | None = None) -> dict:
    """max |d_xi| of ``controller`` through the s-curve of Fig. 4-11 over a grid of radii and initial speeds.

    All ``len(radii) * len(speeds_mph)`` runs are one batch of :func:`drive`.  A run
    ends at the end of the s-curve or once the car is ``lost`` metres off the median
    (its value is then at least ``lost``); a run that crawls below ``min_speed`` m/s
    on average is given the steps to finish at that speed and no more.

    Returns
    -------
    dict with ``radii`` (R,), ``speeds_mph`` (V,), ``max_dxi`` (R, V) and ``finished`` (R, V).
    """
    radii = np.asarray(radii, dtype=np.float64).reshape(-1)
    speeds = np.asarray(speeds_mph, dtype=np.float64).reshape(-1)
    if radii.size == 0 or speeds.size == 0 or np.any(radii <= 0) or np.any(speeds <= 0):
        raise ValueError("radii and speeds_mph must be non-empty and positive")
    if not (lost > 0 and min_speed > 0):
        raise ValueError("lost and min_speed must be positive")
    curves = [s_curve(float(r), sweep_deg) for r in radii]
    R, V = radii.size, speeds.size
    road_list = [curves[i] for i in range(R) for _ in range(V)]
    v0 = np.tile(speeds * MPH_TO_MPS, R)
    n_steps = int(np.ceil(max(c.drive_length for c in curves) / min_speed / DT))
    runs = drive(controller, road_list, n_steps, v0=v0, params=params, stop_offroad=lost)
    mx = np.array([np.abs(r.d_xi).max() for r in runs])
    return {"radii": radii, "speeds_mph": speeds, "max_dxi": mx.reshape(R, V),
            "finished": np.array([r.finished for r in runs]).reshape(R, V)}
