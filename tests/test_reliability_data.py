"""Reliability findings of the cache and the run files (C1, C2, D1..D5), and properties of both."""
import io
import json
import os
import pickle
import struct
import zipfile

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hcs_lib import _cache, _config
from hcs_lib.experiments import ch04 as CL
from hcs_lib.experiments import load_run
from hcs_lib.plant.runs import COLUMNS, UNITS, Run, read_npz


@pytest.fixture(autouse=True)
def tmp_cache(tmp_path, monkeypatch):
    monkeypatch.setattr(_config, "CACHE_DIR", tmp_path / "cache")


def _cols(n=10):
    c = {k: np.zeros(n) for k in COLUMNS}
    c["t"] = np.arange(n) * 0.02
    return c


def _flip(path, offset_in_central_dir, value=None, bit=None):
    b = bytearray(path.read_bytes())
    i = b.find(b"PK\x01\x02")
    if bit is not None:
        b[i + offset_in_central_dir] |= bit
    else:
        b[i + offset_in_central_dir] = value
    path.write_bytes(bytes(b))


def test_C1_damaged_cache_file_is_rebuilt_not_crashed():
    calls = []
    compute = lambda: calls.append(1) or {"a": np.arange(3.0)}
    _cache.cached("k", {}, compute)
    p = _cache.cache_path("k", {})
    _flip(p, 10, value=99)                      # an unknown compression method
    with pytest.warns(UserWarning, match="rebuilding"):
        out = _cache.cached("k", {}, compute)
    np.testing.assert_array_equal(out["a"], np.arange(3.0))
    assert len(calls) == 2
    _flip(p, 8, bit=1)                          # the encrypted flag
    with pytest.warns(UserWarning, match="rebuilding"):
        _cache.cached("k", {}, compute)
    assert len(calls) == 3


def test_C2_a_planted_pickle_in_the_cache_is_never_run(tmp_path, monkeypatch):
    marker = tmp_path / "C2_marker"

    class Evil:
        def __reduce__(self):
            return (os.system, (f"echo PICKLE RAN > {marker}",))

    real = CL.cached

    def planted(kind, params, compute, deps=None):
        _cache._write(_cache.cache_path(kind, params, deps),
                      {"model": np.frombuffer(pickle.dumps(Evil()), np.uint8)}, {"kind": kind})
        return real(kind, params, compute, deps)

    monkeypatch.setattr(CL, "cached", planted)
    with pytest.raises(ValueError):
        CL.fit_model("Larry", "Ck", 2)
    assert not marker.exists()


def test_C2_fitted_models_are_cached_as_plain_arrays():
    m = CL.fit_model("Larry", "Ck", 2)
    files = list((_config.CACHE_DIR).glob("ch04_model-*.npz"))
    assert len(files) == 1
    with np.load(files[0], allow_pickle=False) as z:     # would raise on an object array
        assert all(z[k].dtype != object for k in z.files)
    again = CL.fit_model("Larry", "Ck", 2)                # served from the cache
    X = np.zeros((3, m.space.n_in))
    np.testing.assert_array_equal(again.predict(X), m.predict(X))


def test_D1_numpy_integers_are_accepted_and_share_the_cache():
    a = load_run("Larry", np.int64(1))
    b = load_run("Larry", 1, trial=np.int32(0))
    np.testing.assert_array_equal(a.phi, b.phi)
    assert len(list(_config.CACHE_DIR.glob("run-*.npz"))) == 1
    with pytest.raises(ValueError, match="integer 1..5"):
        load_run("Larry", 1.0)
    assert _cache.cache_path("k", {"n": np.int64(3)}) == _cache.cache_path("k", {"n": 3})


def test_D2_damaged_run_file_gives_a_clear_error(tmp_path):
    p = Run(_cols()).save(tmp_path / "r.npz")
    _flip(p, 8, bit=1)
    with pytest.raises(ValueError, match="not a readable run file"):
        Run.load(p)
    p.write_bytes(p.read_bytes()[:50])
    with pytest.raises(ValueError, match="not a readable run file"):
        Run.load(p)


def test_D3_meta_that_is_not_an_object(tmp_path):
    np.savez(tmp_path / "m.npz", meta=np.array("[1, 2]"), **_cols())
    with pytest.raises(ValueError, match="JSON object"):
        Run.load(tmp_path / "m.npz")
    np.savez(tmp_path / "n.npz", meta=np.array("{not json"), **_cols())
    with pytest.raises(ValueError, match="not JSON"):
        Run.load(tmp_path / "n.npz")


def test_D4_declared_shape_larger_than_the_file_is_refused(tmp_path):
    h = "{'descr': '<f8', 'fortran_order': False, 'shape': (1000000000,), }"
    h += " " * (118 - len(h)) + "\n"
    meta = {"format": "hcs-run", "version": 1, "sample_rate_hz": 50, "units": UNITS}
    with zipfile.ZipFile(tmp_path / "b.npz", "w") as z:
        for c in COLUMNS:
            z.writestr(c + ".npy", b"\x93NUMPY\x01\x00" + struct.pack("<H", len(h)) + h.encode())
        b = io.BytesIO()
        np.save(b, np.array(json.dumps(meta)))
        z.writestr("meta.npy", b.getvalue())
    with pytest.raises(ValueError, match="declares shape"):
        Run.load(tmp_path / "b.npz")


def test_D5_unknown_format_version_is_refused(tmp_path):
    meta = {"format": "hcs-run", "version": 99, "sample_rate_hz": 50, "units": UNITS}
    np.savez(tmp_path / "v.npz", meta=np.array(json.dumps(meta)), **_cols())
    with pytest.raises(ValueError, match="version 99"):
        Run.load(tmp_path / "v.npz")


# ------------------------------------------------------------------ properties
@settings(max_examples=60, deadline=None)
@given(n=st.integers(2, 300), seed=st.integers(0, 2**32 - 1), with_s=st.booleans())
def test_run_files_round_trip_exactly(tmp_path_factory, n, seed, with_s):
    rng = np.random.default_rng(seed)
    cols = {c: rng.normal(size=n) * 100 for c in COLUMNS}
    cols["t"] = np.arange(n) * 0.02
    if with_s:
        cols["s"] = np.cumsum(rng.uniform(0, 1, size=n))
    run = Run(cols, {"provenance": {"seed": seed, "finished": bool(seed % 2)}})
    p = run.save(tmp_path_factory.mktemp("r") / "r.npz")
    back = Run.load(p)
    assert set(back.columns) == set(cols)
    for c in cols:
        np.testing.assert_array_equal(back[c], run[c])
    assert back.meta == run.meta and back.finished == bool(seed % 2)


@settings(max_examples=60, deadline=None)
@given(data=st.binary(min_size=0, max_size=400), cut=st.integers(0, 4000), byte=st.integers(0, 255))
def test_any_damaged_file_is_refused_cleanly(tmp_path_factory, data, cut, byte):
    d = tmp_path_factory.mktemp("d")
    good = Run(_cols(20)).save(d / "g.npz").read_bytes()
    for blob in (data, good[:cut], good[:cut] + bytes([byte]) + good[cut + 1:]):
        p = d / "x.npz"
        p.write_bytes(blob)
        try:
            Run.load(p)
        except ValueError:
            pass                            # the only acceptable failure
        try:
            read_npz(p)
        except (ValueError, OSError):
            pass


@settings(max_examples=40, deadline=None)
@given(n=st.integers(0, 50), key=st.integers(-5, 5), blob=st.binary(max_size=200))
def test_cache_never_serves_a_damaged_entry(tmp_path_factory, n, key, blob):
    d = tmp_path_factory.mktemp("c")
    _config.CACHE_DIR = d
    compute = lambda: {"a": np.arange(float(n))}
    _cache.cached("prop", {"key": key}, compute)
    p = _cache.cache_path("prop", {"key": key})
    p.write_bytes(p.read_bytes()[: len(blob)] + blob)
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out = _cache.cached("prop", {"key": key}, compute)
    np.testing.assert_array_equal(out["a"], np.arange(float(n)))
