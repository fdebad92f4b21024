"""Drive the simulator yourself: the real-time recorder of thesis section 2.2.1 (Fig. 2-1).

A desktop window (pygame-ce) shows the road ahead in perspective, with the speed and the
pedal on screen.  The mouse is the thesis's interface:

- horizontal position steers: the window's centre is delta = 0, its edges +-delta_max
  (eq 2-18) times ``steer_span``;
- the **left** button brakes, the **right** button accelerates, the **middle** button
  eases off whichever pedal is active.  Each 1/50 s step with a button held moves the
  pedal by one increment (eqs 2-20/2-21, the actions A1..A8 of eqs 5-6..5-13): the right
  button presses the gas by dphi_g (A2) or, on the brake, switches to the gas (A8); the left
  button presses the brake by dphi_b (A6) or, on the gas, switches to the brake (A4); the
  middle button eases off (A3, A7).  With no button the pedal holds (A1, A5).  With both
  left and right held the brake wins.

The physics is :mod:`hcs_lib.plant.sim`: one RK4 step per 1/50 s of simulated time.  In
real time the loop waits for each step's moment on the wall clock; when it falls behind it
catches up step by step and skips drawing frames instead, so no step is ever skipped or
doubled.  The run is a :class:`~hcs_lib.plant.runs.Run` written to an ``.npz`` file in the
book's documented format every second (atomically: a crash or a killed process leaves the
last complete second, and the file always loads) and once more at the end.  A run ends at
the road's end, on Esc (or closing the window), or after ``seconds``.

:class:`FollowScript` is a built-in scripted driver.  It does not call the controls
directly: it posts real pygame mouse events to the event queue, which the recorder reads
exactly as it reads a person's mouse, so the recorder is tested headless with SDL's dummy
video driver (``SDL_VIDEODRIVER=dummy``).  It is a test driver, never a person.

Command line: ``hcs-drive --road N --name NAME --out FILE.npz`` (see :func:`main`).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from ._kernels import pedal_next as _pedal_next
from ._kernels import rk4_step as _rk4_step
from .roads import Road, make_road, s_curve
from .runs import COLUMNS, Run
from .sim import DT, VehicleParams

__all__ = ["MouseState", "pedal_action", "steering_from_x", "x_from_steering", "Recorder", "FollowScript",
           "RECORDER_VERSION", "main"]

#: Version of the recorder (in every recorded run's provenance).
RECORDER_VERSION = 1
#: Buttons of pygame's mouse events.
LEFT, MIDDLE, RIGHT = 1, 2, 3
#: Steps between two writes of the file (one second).
FLUSH_STEPS = int(round(1.0 / DT))


def _library_version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("hcs_lib")
    except PackageNotFoundError:     # pragma: no cover - a source tree that is not installed
        return "unknown"


def _pygame():
    try:
        os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
        import pygame
    except ImportError:    # pragma: no cover - depends on the environment
        raise ImportError("the recorder needs pygame-ce: pip install pygame-ce (environment.txt pins it)") from None
    return pygame


class MouseState:
    """What the recorder knows of the mouse: the last x position and the buttons held, from events only."""

    def __init__(self, x: float):
        self.x = float(x)
        self.buttons: set = set()

    def handle(self, event, pygame) -> None:
        if event.type == pygame.MOUSEMOTION:
            self.x = float(event.pos[0])
        elif event.type == pygame.MOUSEBUTTONDOWN and event.button in (LEFT, MIDDLE, RIGHT):
            self.buttons.add(event.button)
            self.x = float(event.pos[0])
        elif event.type == pygame.MOUSEBUTTONUP and event.button in (LEFT, MIDDLE, RIGHT):
            self.buttons.discard(event.button)
            self.x = float(event.pos[0])


def pedal_action(phi: float, buttons) -> int:
    """The action A1..A8 (eqs 5-6..5-13) that the held mouse ``buttons`` take from pedal ``phi``."""
    gas = phi >= 0
    if LEFT in buttons:                 # brake (it wins over the gas)
        return 4 if gas else 6
    if RIGHT in buttons:                # accelerator
        return 2 if gas else 8
    if MIDDLE in buttons:               # ease off the active pedal
        return 3 if gas else 7
    return 1 if gas else 5


def steering_from_x(x: float, width: int, delta_max: float, steer_span: float = 1.0) -> float:
    """delta for a mouse at ``x`` in a window ``width`` pixels wide: 0 at the centre, linear, clipped."""
    half = 0.5 * width
    return float(np.clip((x - half) / half / steer_span, -1.0, 1.0) * delta_max)


def x_from_steering(delta: float, width: int, delta_max: float, steer_span: float = 1.0) -> float:
    """The mouse x that :func:`steering_from_x` maps to ``delta`` (the scripted driver's inverse)."""
    half = 0.5 * width
    return float(half + np.clip(delta / delta_max, -1.0, 1.0) * steer_span * half)


def _road(spec) -> Road:
    if isinstance(spec, Road):
        return spec
    if isinstance(spec, str) and spec.startswith("s-curve"):
        _, _, r = spec.partition(":")
        return s_curve(float(r) if r else 150.0)
    if isinstance(spec, str) and spec.strip().isdigit():
        spec = int(spec)
    if isinstance(spec, bool) or not isinstance(spec, (int, np.integer)):
        raise ValueError(f"road must be 1..5 (a whole number), a Road or 's-curve[:RADIUS]', got {spec!r}")
    return make_road(int(spec))


class Recorder:
    """Record one drive of ``road`` by a person at the mouse (or by a scripted driver's events).

    Parameters
    ----------
    road : Road, int 1..5, or "s-curve[:RADIUS]"
    name : str
        Who drives (the run's provenance).
    out : path or None
        The ``.npz`` file, written every second and at the end; None keeps the run in memory only.
    dphi_g, dphi_b : float
        The driver's own pedal increments (N per step), eqs 2-20/2-21.
    seconds : float or None
        End the run after this much simulated time.
    realtime : bool
        Wait for each step's moment on the wall clock (False: as fast as possible, for scripts).
    size : (int, int)
        Window size in pixels.
    steer_span : float
        Fraction of the half-width that reaches delta_max (smaller: more sensitive steering).
    render : bool
        Draw frames (False: no drawing at all, e.g. to measure the simulation alone).
    params : VehicleParams or None
        The car (None: the book's).
    screenshot : path or None
        Save the window to this PNG at the run's end (the last frame drawn).
    progress : bool
        Show a progress bar (km driven, time left) on the terminal, e.g. for a scripted drive
        that runs faster than the wall clock.
    """

    def __init__(self, road=1, name: str = "reader", out=None, dphi_g: float = 300.0, dphi_b: float = 800.0,
                 seconds: float | None = None, realtime: bool = True, size=(960, 600), steer_span: float = 1.0,
                 render: bool = True, params: VehicleParams | None = None, screenshot=None, progress: bool = False):
        self.road = _road(road)
        if params is not None and not isinstance(params, VehicleParams):
            raise TypeError(f"params must be a VehicleParams (or None for the book's car), got {type(params).__name__}")
        self.params = params if params is not None else VehicleParams()
        p = self.params
        for nm, v, hi in (("dphi_g", dphi_g, p.phi_max), ("dphi_b", dphi_b, -p.phi_min)):
            if not (isinstance(v, (int, float)) and np.isfinite(v) and 0 < v <= hi):
                raise ValueError(f"{nm} must be a pedal increment in (0, {hi:g}] N, got {v!r}")
        if seconds is not None and not (np.isfinite(seconds) and seconds > 0):
            raise ValueError(f"seconds must be a positive number, got {seconds!r}")
        if not (np.isfinite(steer_span) and 0 < steer_span <= 1):
            raise ValueError(f"steer_span must lie in (0, 1], got {steer_span!r}")
        w, h = (int(v) for v in size)
        if w < 160 or h < 120:
            raise ValueError(f"size must be at least 160 x 120 pixels, got {size!r}")
        self.out = None if out is None else Path(out)
        if self.out is not None and self.out.suffix != ".npz":
            raise ValueError(f"out must name an .npz file, got {self.out.name!r}")
        if self.out is not None and (self.out.is_dir() or not self.out.parent.is_dir()):
            raise ValueError(f"out must name an .npz file in an existing folder, got {str(self.out)!r}"
                             + (" (a folder of that name exists)" if self.out.is_dir() else
                                f" (no folder {str(self.out.parent)!r}: create it first)"))
        self.screenshot_path = None if screenshot is None else Path(screenshot)
        if self.screenshot_path is not None and (self.screenshot_path.suffix.lower() != ".png"
                                                 or not self.screenshot_path.parent.is_dir()):
            raise ValueError(f"screenshot must name a .png file in an existing folder, got {str(screenshot)!r}")
        self.progress = bool(progress)
        self.name, self.dphi_g, self.dphi_b = str(name), float(dphi_g), float(dphi_b)
        self.seconds, self.realtime, self.size = seconds, bool(realtime), (w, h)
        self.steer_span, self.render = float(steer_span), bool(render)
        self.frames_drawn = 0
        self.flushes: list = []            # the step counts at which the file was written

    # ------------------------------------------------------------------ the loop
    def run(self, script=None) -> Run:
        """Drive until the road's end, Esc, or ``seconds``; returns the :class:`Run` (also in ``out``).

        ``script``: an object with ``post(recorder, step)``, called before each step's events are read
        (e.g. :class:`FollowScript`), which may post events to the queue.
        """
        self.source = "mouse" if script is None else f"scripted ({getattr(script, 'name', type(script).__name__)})"
        if script is None:
            check_display()
        pygame = _pygame()
        pygame.display.init()
        pygame.font.init()
        try:
            if script is None and pygame.display.get_driver() in HEADLESS_DRIVERS:
                raise RuntimeError(f"no display: SDL's {pygame.display.get_driver()!r} video driver shows nothing, "
                                   "so no one can drive with the mouse; run under a desktop, or use the scripted "
                                   "driver (hcs-drive --script follow)")
            screen = pygame.display.set_mode(self.size)
            pygame.display.set_caption(f"hcs-drive: {self.road.name} ({self.name})")
            font = pygame.font.Font(None, 26)
            run = self._loop(pygame, screen, font, script)
            if self.screenshot_path is not None and self.frames_drawn:
                self.screenshot(self.screenshot_path)
            return run
        finally:
            pygame.display.quit()

    def _loop(self, pygame, screen, font, script):
        p, road = self.params, self.road
        pa = p.as_array()
        w = self.size[0]
        self.mouse = MouseState(0.5 * w)
        self.state = np.array([0.0, 0.0, 0.0, road.x[0], road.y[0], road.psi[0]])
        self.s, self.phi, self.step = 0.0, 0.0, 0
        work = [np.empty(6) for _ in range(6)]
        rows = {c: [] for c in (*COLUMNS, "s")}
        max_steps = None if self.seconds is None else int(round(self.seconds / DT))
        self._started = datetime.now(UTC).isoformat(timespec="seconds")
        t0 = time.perf_counter()
        finished = quit_ = False
        bar = _progress_bar(road, self.seconds) if self.progress else None
        while True:
            if script is not None:
                script.post(self, self.step)
            for ev in pygame.event.get():
                if ev.type == pygame.QUIT or (ev.type == pygame.KEYDOWN and ev.key == pygame.K_ESCAPE):
                    quit_ = True
                self.mouse.handle(ev, pygame)
            delta = steering_from_x(self.mouse.x, w, p.delta_max, self.steer_span)
            if self.step > 0:          # the first row holds the car at rest with the pedal at 0
                # the action is always one of the active pedal's (pedal_action), so the kernel needs no checks
                self.phi = float(_pedal_next(self.phi, pedal_action(self.phi, self.mouse.buttons), self.dphi_g,
                                             self.dphi_b, p.phi_min, p.phi_max))
            d = road.project(self.state[3], self.state[4], s_hint=self.s)
            self.s = d[0]
            self._append(rows, delta, d[1])
            finished = self.s >= road.drive_length
            if finished or quit_ or (max_steps is not None and self.step >= max_steps):
                break
            _rk4_step(self.state, delta, self.phi, pa, DT, *work[:5], work[5])
            self.state = work[5].copy()
            if not np.all(np.isfinite(self.state)):
                raise FloatingPointError(f"the simulation left the finite range at step {self.step}")
            self.step += 1
            if self.out is not None and self.step % FLUSH_STEPS == 0:
                self._write(rows, finished=False)
            if bar is not None and self.step % FLUSH_STEPS == 0:
                bar.update(_bar_position(bar, self.s, self.step) - bar.n)
            due = t0 + self.step * DT
            now = time.perf_counter()
            if self.realtime and now < due:
                if self.render:
                    self._draw(pygame, screen, font, delta)
                time.sleep(max(0.0, due - time.perf_counter()))
            elif self.render and (not self.realtime or now - due < DT):
                self._draw(pygame, screen, font, delta)    # behind by more than a step: drop the frame
        self.wall_seconds = time.perf_counter() - t0
        if bar is not None:
            bar.update(_bar_position(bar, self.s, self.step) - bar.n)
            bar.close()
        run = self._as_run(rows, finished)
        if self.out is not None:
            self._write(rows, finished=finished)
        return run

    def _append(self, rows, delta, d_xi):
        st = self.state
        for c, v in (("t", self.step * DT), ("v_xi", st[0]), ("v_eta", st[1]), ("omega", st[2]), ("x", st[3]),
                     ("y", st[4]), ("theta", st[5]), ("delta", delta), ("phi", self.phi), ("d_xi", d_xi),
                     ("s", self.s)):
            rows[c].append(float(v))

    def _meta(self, finished):
        return {"provenance": {"source": f"hcs_lib.plant.recorder, {self.source}", "input": self.source,
                               "driver": self.name,
                               "road": self.road.name, "dphi_g": self.dphi_g, "dphi_b": self.dphi_b,
                               "steer_span": self.steer_span, "started": self._started,
                               "recorder_version": RECORDER_VERSION, "hcs_lib_version": _library_version(),
                               "simulator": "hcs_lib.plant.sim (RK4, 50 Hz)", "finished": bool(finished)}}

    def _as_run(self, rows, finished):
        return Run({c: np.asarray(v, dtype=np.float64) for c, v in rows.items()}, self._meta(finished))

    def _write(self, rows, finished):
        """Write the run so far to ``out`` atomically (a partial file is always a complete, loadable run)."""
        run = self._as_run(rows, finished)
        self.out.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=self.out.parent, prefix=self.out.stem + ".", suffix=".tmp.npz")
        os.close(fd)
        try:
            run.save(tmp)
            os.replace(tmp, self.out)
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
        self.flushes.append(len(rows["t"]))

    # ------------------------------------------------------------------ drawing
    def _draw(self, pygame, screen, font, delta):
        """The view of Fig. 2-1: sky, ground, the road ahead in perspective (edges, median), and the instruments."""
        w, h = self.size
        horizon = int(0.42 * h)
        screen.fill((150, 190, 230), (0, 0, w, horizon))
        screen.fill((70, 120, 60), (0, horizon, w, h - horizon))
        x, y, th = self.state[3], self.state[4], self.state[5]
        fwd = np.array([np.sin(th), np.cos(th)])
        right = np.array([np.cos(th), -np.sin(th)])
        s = self.s + np.linspace(1.0, 400.0, 120)
        P = self.road.position(np.minimum(s, self.road.length))
        psi = self.road.heading(np.minimum(s, self.road.length))
        n = np.stack([np.cos(psi), -np.sin(psi)], axis=1)            # the road's right-hand normal
        f = 0.5 * w / np.tan(np.deg2rad(30.0))                       # 60 degree field of view
        cam_h = 1.2

        def project(Q):
            rel = Q - np.array([x, y])
            z, lat = rel @ fwd, rel @ right
            ok = z > 0.5
            return np.stack([0.5 * w + f * lat / np.maximum(z, 0.5), horizon + f * cam_h / np.maximum(z, 0.5)],
                            axis=1), ok

        half = 0.5 * self.road.width
        L, okl = project(P - half * n)
        R, okr = project(P + half * n)
        M, okm = project(P)
        ok = okl & okr
        if ok.sum() >= 2:
            poly = np.concatenate([L[ok], R[ok][::-1]])
            pygame.draw.polygon(screen, (90, 90, 95), [tuple(q) for q in np.clip(poly, -4 * w, 4 * w)])
            for E in (L[ok], R[ok]):
                pygame.draw.lines(screen, (240, 240, 240), False, [tuple(q) for q in np.clip(E, -4 * w, 4 * w)], 2)
        dashes = np.flatnonzero(okm & ((np.arange(len(s)) // 3) % 2 == 0))
        for i in dashes[:-1]:
            if i + 1 < len(M) and okm[i + 1]:
                pygame.draw.line(screen, (250, 220, 60), tuple(np.clip(M[i], -4 * w, 4 * w)),
                                 tuple(np.clip(M[i + 1], -4 * w, 4 * w)), 2)
        v = float(np.hypot(self.state[0], self.state[1]))
        pedal = "gas" if self.phi >= 0 else "brake"
        lines = [f"{v * 2.23694:5.1f} mi/h", f"{pedal} {abs(self.phi) / 1000:4.2f} kN",
                 f"steer {np.rad2deg(delta):+5.1f} deg", f"{self.road.drive_length - self.s:7.0f} m to go"]
        for i, txt in enumerate(lines):
            screen.blit(font.render(txt, True, (10, 10, 10)), (12, 10 + 24 * i))
        bar = int((h - horizon - 40) * min(abs(self.phi) / (4000.0 if self.phi >= 0 else 8000.0), 1.0))
        colour = (40, 170, 40) if self.phi >= 0 else (200, 40, 40)
        screen.fill(colour, (w - 30, h - 20 - bar, 16, bar))
        pygame.draw.line(screen, (0, 0, 0), (int(x_from_steering(delta, w, self.params.delta_max, self.steer_span)),
                                             h - 12), (w // 2, h - 12), 3)
        pygame.display.flip()
        self.frames_drawn += 1

    def screenshot(self, path) -> Path:
        """Save the window as it is now (PNG), e.g. after :meth:`run` with ``seconds``; call inside a run's script."""
        pygame = _pygame()
        path = Path(path)
        pygame.image.save(pygame.display.get_surface(), str(path))
        return path


#: SDL video drivers that draw nowhere a person can see.
HEADLESS_DRIVERS = frozenset({"dummy", "offscreen"})


def check_display(environ=None, platform: str | None = None) -> None:
    """Refuse, with the fix, a mouse drive where there is no display to draw on (Linux: no ``DISPLAY``
    and no ``WAYLAND_DISPLAY``, and no ``SDL_VIDEODRIVER`` chosen)."""
    env = os.environ if environ is None else environ
    platform = sys.platform if platform is None else platform
    if platform.startswith("linux") and not (env.get("DISPLAY") or env.get("WAYLAND_DISPLAY")
                                             or env.get("SDL_VIDEODRIVER")):
        raise RuntimeError("no display: set SDL_VIDEODRIVER=dummy for a scripted run (hcs-drive --script follow), "
                           "or run under a desktop to drive with the mouse")
    if env.get("SDL_VIDEODRIVER", "").lower() in HEADLESS_DRIVERS:
        raise RuntimeError(f"no display: SDL_VIDEODRIVER={env['SDL_VIDEODRIVER']} draws nowhere, so no one can "
                           "drive with the mouse; unset it under a desktop, or use the scripted driver "
                           "(hcs-drive --script follow)")


def _progress_bar(road, seconds):
    """A tqdm bar in km along the road (or in simulated seconds when the run is cut at ``seconds``)."""
    from tqdm.auto import tqdm

    if seconds is not None and seconds * 40.0 < road.drive_length:    # cut before the end, even at 40 m/s
        return tqdm(total=round(float(seconds), 1), unit="s", desc=f"{road.name} (simulated)", leave=True)
    return tqdm(total=round(road.drive_length / 1000.0, 2), unit="km", desc=road.name, leave=True,
                bar_format="{l_bar}{bar}| {n:.2f}/{total:.2f} km [{elapsed}<{remaining}]")


def _bar_position(bar, s, step):
    return round(min(step * DT, bar.total), 1) if bar.unit == "s" else round(min(s / 1000.0, bar.total), 2)


class FollowScript:
    """A scripted driver that works the recorder through real pygame mouse events (a test driver).

    It steers by pure pursuit of the median ``lookahead`` seconds ahead and works the
    buttons toward a speed it reads off the curvature ahead (lateral acceleration
    ``a_lat``, at most ``v_max``): the right button below it, the left button well above
    it, the middle button slightly above it.  Each step it posts a MOUSEMOTION event for its
    steering and MOUSEBUTTONDOWN/UP events where its buttons change.
    ``screenshot_at``: (step, path) pairs at which it saves the window.
    """

    name = "follow"

    def __init__(self, lookahead: float = 1.0, a_lat: float = 3.0, v_max: float = 30.0, screenshot_at=()):
        self.lookahead, self.a_lat, self.v_max = float(lookahead), float(a_lat), float(v_max)
        self.screenshot_at = dict(screenshot_at)
        self._held: set = set()

    def post(self, rec: Recorder, step: int) -> None:
        pygame = _pygame()
        if step in self.screenshot_at and rec.frames_drawn:
            rec.screenshot(self.screenshot_at[step])
        road, st = rec.road, rec.state
        v = float(np.hypot(st[0], st[1]))
        ahead = min(rec.s + max(8.0, self.lookahead * v), road.length)
        px, py = road.position(ahead)
        th = st[5]
        dx, dy = px - st[3], py - st[4]
        z = dx * np.sin(th) + dy * np.cos(th)
        lat = dx * np.cos(th) - dy * np.sin(th)
        L = rec.params.wheelbase
        delta = float(np.arctan2(2.0 * L * lat, z * z + lat * lat))     # pure pursuit
        kap = np.abs(road.curvature(np.linspace(rec.s, min(rec.s + 4.0 * max(v, 5.0), road.length), 20))).max()
        target = min(self.v_max, np.sqrt(self.a_lat / max(kap, 1e-6)))
        want = {RIGHT} if v < target - 0.5 else {LEFT} if v > target + 2.0 else {MIDDLE} if v > target + 0.5 else set()
        w = rec.size[0]
        pos = (int(round(x_from_steering(delta, w, rec.params.delta_max, rec.steer_span))), rec.size[1] // 2)
        pygame.event.post(pygame.event.Event(pygame.MOUSEMOTION, pos=pos, rel=(0, 0), buttons=(0, 0, 0)))
        for b in self._held - want:
            pygame.event.post(pygame.event.Event(pygame.MOUSEBUTTONUP, button=b, pos=pos))
        for b in want - self._held:
            pygame.event.post(pygame.event.Event(pygame.MOUSEBUTTONDOWN, button=b, pos=pos))
        self._held = set(want)


def main(argv=None) -> int:
    """``hcs-drive``: record a drive with the mouse (or the built-in scripted driver) to an ``.npz`` run."""
    ap = argparse.ArgumentParser(prog="hcs-drive", description="Drive hcs_lib's simulator with the mouse and record "
                                 "the run (left button: brake, right: gas, middle: ease off; Esc ends).")
    ap.add_argument("--road", default="1", help="1..5 (the book's roads) or s-curve[:RADIUS] (default 1)")
    ap.add_argument("--name", default="reader", help="who drives (stored in the run)")
    ap.add_argument("--out", required=True, help="the .npz file to write")
    ap.add_argument("--seconds", type=float, default=None, help="end the run after this many seconds")
    ap.add_argument("--dphi-g", type=float, default=300.0, help="gas increment per 1/50 s step (N)")
    ap.add_argument("--dphi-b", type=float, default=800.0, help="brake increment per 1/50 s step (N)")
    ap.add_argument("--steer-span", type=float, default=1.0, help="fraction of the half-width giving full steer")
    ap.add_argument("--script", choices=["follow"], default=None, help="drive with the built-in scripted driver")
    ap.add_argument("--fast", action="store_true", help="do not wait for the wall clock (scripted drives)")
    ap.add_argument("--screenshot", default=None, help="save the window to this PNG at the run's end")
    args = ap.parse_args(argv)
    try:
        rec = Recorder(args.road, name=args.name, out=args.out, dphi_g=args.dphi_g, dphi_b=args.dphi_b,
                       seconds=args.seconds, realtime=not args.fast, steer_span=args.steer_span,
                       screenshot=args.screenshot, progress=args.fast)
    except ValueError as exc:
        print(f"hcs-drive: {exc}", file=sys.stderr)
        return 2
    script = FollowScript() if args.script == "follow" else None
    try:
        run = rec.run(script)
    except RuntimeError as exc:
        print(f"hcs-drive: {exc}", file=sys.stderr)
        return 2
    summary = {"out": str(rec.out), "steps": len(run.t), "finished": run.finished, "frames": rec.frames_drawn,
               "wall_s": round(rec.wall_seconds, 2)}
    print(json.dumps(summary))
    return 0


if __name__ == "__main__":      # pragma: no cover
    sys.exit(main())
