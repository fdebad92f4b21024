"""The real-time recorder (hcs_lib.plant.recorder), headless: SDL's dummy video driver, scripted mouse events."""
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
pytest.importorskip("pygame")

from hcs_lib.plant import recorder as R  # noqa: E402
from hcs_lib.plant import sim  # noqa: E402
from hcs_lib.plant.runs import Run  # noqa: E402

STATE = ("v_xi", "v_eta", "omega", "x", "y", "theta")


def _states(run):
    return np.column_stack([run[c] for c in STATE])


@pytest.fixture(scope="module")
def scripted(tmp_path_factory):
    out = tmp_path_factory.mktemp("rec") / "follow.npz"
    rec = R.Recorder(1, name="script", out=out, seconds=24.0, realtime=False, render=False, dphi_g=250.0,
                     dphi_b=700.0)
    run = rec.run(R.FollowScript())
    return rec, run, out


def test_the_buttons_do_what_the_thesis_says():
    # right: accelerator; left: brake; middle: ease off the active pedal; none: hold (eqs 5-6..5-13)
    assert [R.pedal_action(500.0, b) for b in ({R.RIGHT}, {R.LEFT}, {R.MIDDLE}, set())] == [2, 4, 3, 1]
    assert [R.pedal_action(-500.0, b) for b in ({R.RIGHT}, {R.LEFT}, {R.MIDDLE}, set())] == [8, 6, 7, 5]
    assert R.pedal_action(0.0, {R.LEFT, R.RIGHT}) == 4 and R.pedal_action(-1.0, {R.LEFT, R.RIGHT}) == 6


def test_horizontal_position_steers_linearly_and_clips():
    dmax = sim.VehicleParams().delta_max
    assert R.steering_from_x(480, 960, dmax) == 0.0
    assert R.steering_from_x(960, 960, dmax) == pytest.approx(dmax)
    assert R.steering_from_x(-50, 960, dmax) == pytest.approx(-dmax)
    assert R.steering_from_x(720, 960, dmax, steer_span=0.5) == pytest.approx(dmax)
    for d in np.linspace(-dmax, dmax, 7):
        assert R.steering_from_x(R.x_from_steering(d, 960, dmax, 0.7), 960, dmax, 0.7) == pytest.approx(d)


def test_scripted_events_record_a_run_that_loads_and_replays_exactly(scripted):
    rec, run, out = scripted
    loaded = Run.load(out)
    assert len(loaded.t) == len(run.t) == int(round(24.0 / sim.DT)) + 1
    np.testing.assert_array_equal(loaded.phi, run.phi)
    prov = loaded.meta["provenance"]
    assert prov["driver"] == "script" and prov["finished"] is False and prov["road"] == "road #1"
    assert prov["dphi_g"] == 250.0 and prov["dphi_b"] == 700.0 and prov["started"] and prov["hcs_lib_version"]
    # the car moved and stayed on the road, steered and used both pedals: the events reached the controls
    assert run.speed[-1] > 10 and np.abs(run.d_xi).max() < 5 and np.ptp(run.delta) > 0.01
    assert run.phi.max() > 0
    # replaying the recorded controls through the simulator gives the recorded states
    S = sim.integrate(np.column_stack([run.delta, run.phi])[:-1], _states(run)[0])
    np.testing.assert_allclose(S, _states(run), rtol=0, atol=1e-9)


def test_the_pedal_moves_by_at_most_one_increment_per_step(scripted):
    _, run, _ = scripted
    labels = sim.label_actions(run.phi, 250.0, 700.0)
    assert np.all((labels >= 1) & (labels <= 8))          # every step one admissible action A1..A8
    step = np.abs(np.diff(run.phi))
    switch = np.sign(run.phi[1:]) != np.sign(run.phi[:-1])
    assert np.all(step[~switch] <= 700.0 + 1e-9)


def test_the_window_is_drawn_and_a_screenshot_saved(tmp_path):
    shot = tmp_path / "view.png"
    rec = R.Recorder("s-curve:120", seconds=1.0, realtime=False, size=(320, 200))
    run = rec.run(R.FollowScript(screenshot_at=[(40, shot)]))
    assert rec.frames_drawn == len(run.t) - 1 and shot.stat().st_size > 1000
    assert run.meta["provenance"]["road"].startswith("s-curve")


def test_killing_the_recorder_leaves_a_loadable_file_missing_at_most_a_second(tmp_path, scripted):
    out = tmp_path / "killed.npz"
    env = dict(os.environ, SDL_VIDEODRIVER="dummy")
    cmd = [sys.executable, "-m", "hcs_lib.plant.recorder", "--road", "1", "--out", str(out), "--script", "follow",
           "--seconds", "60", "--dphi-g", "250", "--dphi-b", "700"]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        deadline = time.time() + 60
        while time.time() < deadline:
            if out.exists() and os.path.getsize(out) > 0:
                try:
                    if len(Run.load(out).t) >= 2 * R.FLUSH_STEPS:
                        break
                except ValueError:
                    pass
            time.sleep(0.1)
        else:
            pytest.fail("the recorder wrote no file within a minute")
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    part = Run.load(out)
    n = len(part.t)
    assert n % R.FLUSH_STEPS == 0            # written every second: a kill loses at most the unwritten second
    _, full, _ = scripted
    np.testing.assert_array_equal(part.phi, full.phi[:n])             # the same drive, cut
    np.testing.assert_array_equal(_states(part), _states(full)[:n])
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp.npz")]


def test_the_command_line(tmp_path, capsys):
    out = tmp_path / "cli.npz"
    assert R.main(["--road", "2", "--out", str(out), "--script", "follow", "--fast", "--seconds", "2"]) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["steps"] == 101 and Run.load(out).meta["provenance"]["road"] == "road #2"
    assert R.main(["--road", "9", "--out", str(out)]) == 2
    assert "road number must be one of" in capsys.readouterr().err


def test_bad_settings_are_refused():
    with pytest.raises(ValueError, match="dphi_b"):
        R.Recorder(1, dphi_b=0.0)
    with pytest.raises(ValueError, match="npz"):
        R.Recorder(1, out="run.csv")
    with pytest.raises(ValueError, match="seconds"):
        R.Recorder(1, seconds=-1)
    with pytest.raises(ValueError, match="road"):
        R.Recorder("seven")


def test_the_provenance_says_how_the_run_was_driven(scripted):
    _, run, _ = scripted
    prov = run.meta["provenance"]
    assert prov["input"] == "scripted (follow)" and prov["source"] == "hcs_lib.plant.recorder, scripted (follow)"


@pytest.mark.parametrize("env, fix", [
    ({}, "set SDL_VIDEODRIVER=dummy for a scripted run"),                  # no display at all
    ({"SDL_VIDEODRIVER": "dummy"}, "draws nowhere"),                        # a display no one sees
    ({"DISPLAY": ":0", "SDL_VIDEODRIVER": "offscreen"}, "draws nowhere"),
])
def test_a_mouse_drive_without_a_display_is_refused_with_the_fix(env, fix):
    with pytest.raises(RuntimeError, match=fix):
        R.check_display(env, platform="linux")


def test_a_mouse_drive_with_a_display_is_allowed():
    R.check_display({"DISPLAY": ":0"}, platform="linux")
    R.check_display({"WAYLAND_DISPLAY": "wayland-0"}, platform="linux")
    R.check_display({}, platform="darwin")


def test_a_mouse_drive_under_the_dummy_driver_stops_at_once(tmp_path, capsys):
    with pytest.raises(RuntimeError, match="no display"):
        R.Recorder(1, seconds=1.0).run()                 # under the tests' SDL_VIDEODRIVER=dummy
    assert R.main(["--road", "1", "--out", str(tmp_path / "me.npz"), "--seconds", "1"]) == 2
    assert "no display" in capsys.readouterr().err
    assert not (tmp_path / "me.npz").exists()


def test_the_command_line_screenshot_alone_and_progress(tmp_path, capsys):
    out, shot = tmp_path / "s.npz", tmp_path / "end.png"
    argv = ["--road", "s-curve", "--out", str(out), "--script", "follow", "--fast", "--screenshot", str(shot)]
    assert R.main(argv) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out.strip().splitlines()[-1])["finished"] is True
    assert shot.stat().st_size > 1000 and shot.read_bytes()[:4] == b"\x89PNG"     # saved without --seconds
    assert "km" in captured.err and "s-curve" in captured.err                        # the progress bar
    with pytest.raises(ValueError, match="png"):
        R.Recorder(1, screenshot=tmp_path / "x.jpg")
