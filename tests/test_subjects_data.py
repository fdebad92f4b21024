"""Virtual subjects (determinism, calibration), runs (file format), input space, cache."""
import json
from dataclasses import replace

import numpy as np
import pytest

from hcs_lib import _cache, _config, thesis
from hcs_lib.base import NotFittedError
from hcs_lib.experiments import book_road, load_run
from hcs_lib.plant import input_space, roads, runs, subjects
from hcs_lib.plant.sim import DT, label_actions


@pytest.fixture(autouse=True)
def tmp_cache(tmp_path, monkeypatch):
    monkeypatch.setattr(_config, "CACHE_DIR", tmp_path / "cache")


SHORT = roads.make_road(3, 2000.0)


def test_subject_determinism_by_seed():
    a = subjects.drive_subject("Harpo", SHORT, seed=7)
    b = subjects.drive_subject("Harpo", SHORT, seed=7)
    c = subjects.drive_subject("Harpo", SHORT, seed=8)
    for k in ("v_eta", "delta", "phi", "d_xi"):
        np.testing.assert_array_equal(a[k], b[k])
    assert not np.array_equal(a["phi"], c["phi"])
    assert a.finished and isinstance(a, runs.Run)


@pytest.mark.parametrize("name", subjects.SUBJECT_NAMES)
def test_subject_pedal_obeys_constraint(name):
    sp = subjects.SUBJECTS[name]
    run = subjects.drive_subject(name, SHORT, seed=1)
    labels = label_actions(run["phi"], sp.dphi_g, sp.dphi_b)   # raises if any step is inadmissible
    assert set(np.unique(labels)) <= set(range(1, 9))
    assert np.all(np.abs(run["delta"]) <= 0.2)


def test_subject_run_consistent_with_simulator():
    from hcs_lib.plant.sim import integrate
    run = subjects.drive_subject("Larry", SHORT, seed=3)
    u = np.column_stack([run["delta"][:-1], run["phi"][:-1]])
    s0 = [run[c][0] for c in ("v_xi", "v_eta", "omega", "x", "y", "theta")]
    states = integrate(u, s0)
    np.testing.assert_allclose(states[:, 3], run["x"], atol=1e-9)
    np.testing.assert_allclose(states[:, 1], run["v_eta"], atol=1e-9)


@pytest.fixture(scope="module")
def full_stats():
    out = {}
    for n in subjects.SUBJECT_NAMES:
        rows = []
        for j in (1, 2, 3):
            run = subjects.drive_subject(n, roads.make_road(j, 20000.0), subjects.run_seed(n, j))
            rows.append(runs.run_statistics(run))
        out[n] = np.mean(rows, axis=0)
    return out


@pytest.mark.parametrize("name", subjects.SUBJECT_NAMES)
def test_table_a1_within_calibration_tolerance(full_stats, name):
    target = np.median(thesis.TABLE_A1[name], axis=0)
    err = np.abs(full_stats[name] - target)
    tol = np.asarray(subjects.CALIBRATION_TOLERANCE)
    bad = [f"{s}: {a:.3f} vs {b:.3f}" for s, a, b, e, t in
           zip(runs.STAT_NAMES, full_stats[name], target, err, tol) if e > t]
    assert not bad, f"{name} outside calibration tolerance: {bad}"


def test_subjects_are_ordered_like_the_thesis(full_stats):
    speed = {n: s[0] for n, s in full_stats.items()}
    assert min(speed, key=speed.get) == "Zeppo"
    assert max(full_stats, key=lambda n: full_stats[n][6]) == "Harpo"   # most off road


def test_drive_subject_bad_inputs():
    with pytest.raises(ValueError, match="unknown subject"):
        subjects.drive_subject("Chico", SHORT, 0)
    with pytest.raises(TypeError):
        subjects.drive_subject("Larry", "road #1", 0)
    with pytest.raises(ValueError):
        subjects.drive_subject("Larry", SHORT, 0, v0=-1.0)
    with pytest.raises(ValueError, match="positive"):
        replace(subjects.SUBJECTS["Larry"], k_v=0.0)


# ------------------------------------------------------------------ runs and files
def test_load_run_is_deterministic_and_cached(tmp_path):
    a = load_run("Moe", 2)
    files = list((tmp_path / "cache").glob("run-*.npz"))
    assert len(files) == 1
    mtime = files[0].stat().st_mtime_ns
    b = load_run("Moe", 2)
    assert files[0].stat().st_mtime_ns == mtime          # served from the cache
    np.testing.assert_array_equal(a.phi, b.phi)
    assert a.meta["provenance"]["subject"] == "Moe"
    np.testing.assert_allclose(np.diff(a.t), DT)
    assert len(a) == a.t.size and set(runs.COLUMNS) <= set(a.columns)


def test_save_load_roundtrip(tmp_path):
    run = load_run("Zeppo", 1)
    p = run.save(tmp_path / "z.npz")
    back = runs.Run.load(p)
    for c in runs.COLUMNS:
        np.testing.assert_array_equal(getattr(back, c), getattr(run, c))
    assert back.meta["units"] == runs.UNITS
    assert back.meta["provenance"]["seed"] == run.meta["provenance"]["seed"]


def _write(path, cols, meta):
    np.savez(path, meta=np.array(json.dumps(meta)), **cols)


def test_load_rejects_bad_files(tmp_path):
    run = load_run("Curly", 1)
    cols = dict(run.columns)
    meta = dict(run.meta)
    # missing column
    c2 = dict(cols)
    del c2["phi"]
    _write(tmp_path / "a.npz", c2, meta)
    with pytest.raises(ValueError, match="missing column"):
        runs.Run.load(tmp_path / "a.npz")
    # wrong units
    m2 = json.loads(json.dumps(meta))
    m2["units"]["v_eta"] = "mi/h"
    _write(tmp_path / "b.npz", cols, m2)
    with pytest.raises(ValueError, match="wrong units"):
        runs.Run.load(tmp_path / "b.npz")
    # wrong rate metadata
    m3 = dict(meta)
    m3["sample_rate_hz"] = 60
    _write(tmp_path / "c.npz", cols, m3)
    with pytest.raises(ValueError, match="50 Hz"):
        runs.Run.load(tmp_path / "c.npz")
    # time base not 50 Hz
    c4 = dict(cols)
    c4["t"] = cols["t"] * 1.2
    _write(tmp_path / "d.npz", c4, meta)
    with pytest.raises(ValueError, match="not 50 Hz"):
        runs.Run.load(tmp_path / "d.npz")
    with pytest.raises(ValueError, match="unknown subject"):
        load_run("Chico", 1)
    with pytest.raises(ValueError, match="road"):
        load_run("Larry", 7)


# ------------------------------------------------------------------ cache
def test_cache_rebuilds_corrupt_and_partial_files(tmp_path):
    calls = []

    def compute():
        calls.append(1)
        return {"a": np.arange(5.0)}

    out = _cache.cached("thing", {"n": 5}, compute)
    path = _cache.cache_path("thing", {"n": 5})
    assert path.exists() and len(calls) == 1
    _cache.cached("thing", {"n": 5}, compute)
    assert len(calls) == 1
    # truncated file
    path.write_bytes(path.read_bytes()[:40])
    with pytest.warns(UserWarning, match="rebuilding"):
        again = _cache.cached("thing", {"n": 5}, compute)
    assert len(calls) == 2
    np.testing.assert_array_equal(again["a"], out["a"])
    # a valid npz whose content was altered fails its checksum
    with np.load(path) as z:
        payload = {k: z[k] for k in z.files}
    payload["a"] = payload["a"] + 1
    np.savez(path, **payload)
    with pytest.warns(UserWarning, match="checksum"):
        _cache.cached("thing", {"n": 5}, compute)
    assert len(calls) == 3
    # other parameters, other file
    assert _cache.cache_path("thing", {"n": 6}) != path


def test_cache_key_includes_library_hash(monkeypatch):
    p1 = _cache.cache_path("thing", {"n": 1})
    monkeypatch.setattr(_cache, "library_hash", lambda: "different-source")
    assert _cache.cache_path("thing", {"n": 1}) != p1


# ------------------------------------------------------------------ features
def test_input_vectors_layout():
    run = load_run("Larry", 1)
    road = book_road(1)
    space = input_space.InputSpace.short(3, 2, 5)
    assert space.n_in == 3 * 3 + 2 * 2 + 2 * 5
    X, Y, k = input_space.input_vectors(run, road, space)
    assert X.shape == (len(run) - 3, space.n_in)
    i = 500
    kk = k[i]
    np.testing.assert_allclose(X[i, :3], run.v_xi[kk - 2:kk + 1])
    np.testing.assert_allclose(X[i, 9:11], run.delta[kk - 1:kk + 1])
    np.testing.assert_allclose(Y[i], [run.delta[kk + 1], run.phi[kk + 1]])
    st = [run.v_xi[kk], run.v_eta[kk], run.omega[kk], run.x[kk], run.y[kk], run.theta[kk]]
    s, _ = road.track(run.x, run.y)
    z = road.view(st, 5, s_hint=s[kk])
    np.testing.assert_allclose(X[i, 13:], z, atol=1e-9)
    assert len(space.labels()) == space.n_in


def test_normalizer_and_excision():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(200, 3)) * [1, 10, 100]
    nz = input_space.Normalizer().fit(X)
    Z = nz.transform(X)
    np.testing.assert_allclose(Z.min(axis=0), -1)
    np.testing.assert_allclose(Z.max(axis=0), 1)
    np.testing.assert_allclose(nz.inverse_transform(Z), X)
    d = np.zeros(500)
    d[300:320] = 6.0
    keep = input_space.offroad_keep_mask(d)
    assert not keep[250:320].any()        # the second before and the interval itself
    assert keep[:250].all() and keep[320:].all()
    with pytest.raises(ValueError):
        input_space.InputSpace()
    with pytest.raises(NotFittedError):
        input_space.Normalizer().transform(X)


def test_cache_dependencies_follow_imports(tmp_path, monkeypatch):
    closure = _cache.module_closure("hcs_lib.experiments.ch03")
    assert {"hcs_lib.learning.networks", "hcs_lib.learning.ndekf", "hcs_lib.learning.quickprop",
            "hcs_lib.learning.problems"} <= set(closure)
    assert "hcs_lib.thesis" not in closure and "hcs_lib.validation.hmm" not in closure
    p_dep = _cache.cache_path("thing", {"n": 1}, deps="hcs_lib.experiments.ch03")
    # an edit to a module outside the closure leaves the key alone; one inside changes it
    real = _cache._module_file
    fake = tmp_path / "thesis.py"
    fake.write_text(real("hcs_lib.thesis").read_text() + "\n_EDITED = 1\n")
    monkeypatch.setattr(_cache, "_module_file", lambda m: fake if m == "hcs_lib.thesis" else real(m))
    _cache._closure_hash.cache_clear()
    assert _cache.cache_path("thing", {"n": 1}, deps="hcs_lib.experiments.ch03") == p_dep
    fake_nn = tmp_path / "nn.py"
    fake_nn.write_text(real("hcs_lib.learning.networks").read_text() + "\n_EDITED = 1\n")
    monkeypatch.setattr(_cache, "_module_file", lambda m: fake_nn if m == "hcs_lib.learning.networks" else real(m))
    _cache._closure_hash.cache_clear()
    assert _cache.cache_path("thing", {"n": 1}, deps="hcs_lib.experiments.ch03") != p_dep
    _cache._closure_hash.cache_clear()
    with pytest.raises(ValueError, match="deps"):
        _cache.cache_path("thing", {}, deps="hcs_lib.nothing")
