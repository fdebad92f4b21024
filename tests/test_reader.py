"""The reader's runs (hcs_lib.experiments.reader): bad files refused by name and reason, the rest used."""
import json

import numpy as np
import pytest

from hcs_lib.experiments import reader as RD
from hcs_lib.plant import roads
from hcs_lib.plant.runs import Run
from hcs_lib.plant.subjects import drive_subject


@pytest.fixture(scope="module")
def good():
    road = roads.make_road(1)
    run = drive_subject("Moe", road, seed=1, max_time=80.0)
    return Run(dict(run.columns), {"provenance": {"road": "road #1", "driver": "test"}})


def _write(path, run, **changes):
    cols = {c: np.array(v, dtype=np.float64) for c, v in run.columns.items()}
    meta = json.loads(json.dumps(run.meta))
    for k, v in changes.items():
        if k == "meta":
            meta = v(meta)
        elif v is None:
            cols.pop(k)
        else:
            cols[k] = v(cols[k])
    np.savez(path, meta=np.array(json.dumps(meta)), **cols)     # as any recorder might write it
    return path


def test_every_bad_file_is_refused_by_name_and_reason_and_the_good_one_kept(tmp_path, good):
    _write(tmp_path / "ok.npz", good)
    _write(tmp_path / "nan.npz", good, phi=lambda a: np.where(np.arange(len(a)) == 7, np.nan, a))
    _write(tmp_path / "short.npz", good, **{c: (lambda a: a[:500]) for c in good.columns})
    _write(tmp_path / "rate.npz", good, t=lambda a: a * 2.0)
    _write(tmp_path / "road.npz", good, meta=lambda m: {**m, "provenance": {"road": "my garden"}})
    np.savez(tmp_path / "nocol.npz", meta=np.array(json.dumps(good.meta)), t=good.t)
    (tmp_path / "notes.txt").write_text("not a run")
    (tmp_path / "broken.npz").write_bytes(b"PK\x03\x04 not a zip")
    runs, problems = RD.load_folder(tmp_path)
    assert list(runs) == ["ok.npz"]
    assert set(problems) == {"nan.npz", "short.npz", "rate.npz", "road.npz", "nocol.npz", "notes.txt", "broken.npz"}
    for name, msg in problems.items():
        assert msg.startswith(name)
    assert "NaN" in problems["nan.npz"] and "too short" in problems["short.npz"]
    assert "50 Hz" in problems["rate.npz"] and "my garden" in problems["road.npz"]
    assert "missing column" in problems["nocol.npz"] and "not an .npz" in problems["notes.txt"]


def test_roads_are_rebuilt_from_the_provenance(good):
    assert RD.road_of(good).name == "road #1"
    s = Run(dict(good.columns), {"provenance": {"road": "s-curve r=120 m"}})
    assert RD.road_of(s).name == "s-curve r=120 m"


def test_the_digest_follows_the_contents(good):
    other = Run({c: v.copy() for c, v in good.columns.items()}, good.meta)
    assert RD.digest({"a": good}) == RD.digest({"a": other})
    other.columns["phi"][10] += 1.0
    assert RD.digest({"a": good}) != RD.digest({"a": other})
    assert RD.digest({"a": good}) != RD.digest({"b": good})


def test_bad_arguments(tmp_path):
    with pytest.raises(ValueError, match="not a folder"):
        RD.load_folder(tmp_path / "missing")
    with pytest.raises(ValueError, match="non-empty dict"):
        RD.whom_like({})
    with pytest.raises(ValueError, match="k must be"):
        RD.reader_models({"x": good_run()}, k=0)
    with pytest.raises(ValueError, match="non-empty dict"):
        RD.reader_models({"x": "a run"})


def good_run():
    run = drive_subject("Moe", roads.make_road(1), seed=1, max_time=2.0)
    return Run(dict(run.columns), {"provenance": {"road": "road #1"}})
