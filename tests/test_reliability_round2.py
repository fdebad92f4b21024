"""Reproducers of ../shared/reliability/fuzz-findings-2.md (issue 31), each now a clear error or the right answer.
(NEW-C3, C5 and D8 are in tests/test_cache.py and tests/test_variables.py.)"""
from __future__ import annotations

import os

import numpy as np
import pytest

from hcs_lib.plant.control import PolicyController, drive
from hcs_lib.plant.input_space import InputSpace, offroad_keep_mask
from hcs_lib.plant.roads import s_curve
from hcs_lib.plant.runs import COLUMNS, Run
from hcs_lib.plant.sim import integrate
from hcs_lib.validation.vq import LBGQuantizer


def test_S3_complex_controls_are_refused():
    with pytest.raises(TypeError, match="controls must be real numbers"):
        integrate(np.zeros((10, 2)) + 0.01j, [0, 10, 0, 0, 0, 0])
    assert integrate(np.zeros((10, 2)), [0, 10, 0, 0, 0, 0]).shape == (11, 6)


def test_CO6_a_policy_returning_complex_controls_is_refused():
    with pytest.raises(TypeError, match="real numbers, got complex values at step 0"):
        drive(PolicyController(lambda z: np.array([0.1 + 1j, 0.0]), InputSpace(n_delta=1)), s_curve(100.0), 20,
              v0=10.0)


def test_V4_complex_data_into_the_quantiser_is_refused():
    with pytest.raises(TypeError, match="data must be real numbers"):
        LBGQuantizer(2).fit(np.arange(8.0).reshape(4, 2) + 1j)


def test_D7_run_meta_must_be_a_dict():
    cols = {c: np.arange(5) * 0.02 for c in COLUMNS}
    with pytest.raises(TypeError, match="meta must be a dict"):
        Run(cols, None)
    with pytest.raises(TypeError, match="real numbers"):
        Run({**cols, "phi": cols["phi"] + 1j})
    assert Run(cols).meta["format"]


def test_F5_offroad_keep_mask_refuses_an_infinite_window():
    with pytest.raises(ValueError, match="both finite"):
        offroad_keep_mask([0.0, 9.0], 5.0, np.inf)
    assert offroad_keep_mask([0.0, 0.0, 9.0, 0.0], 5.0, 0.02).tolist() == [True, False, False, True]    # 0.02 s before


def test_HY1_hybrid_codes_refuse_nan_inputs():
    from hcs_lib.experiments.data import book_road, load_run
    from hcs_lib.learning.hybrid import HybridModel
    sp = InputSpace(1, 1, 1, 1, 1, 3, 3)
    m = HybridModel(sp, n_codes=8, eps_s=0.0).fit([load_run("Larry", 1)], [book_road(1)])
    with pytest.raises(ValueError, match="NaN or infinite"):
        m.codes(np.full((2, sp.n_in), np.nan))
    assert m.codes(np.zeros((2, sp.n_in))).shape == (2,)


def test_RC1_RC2_RC3_recorder_arguments(tmp_path):
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    from hcs_lib.plant.recorder import Recorder
    with pytest.raises(TypeError, match="params must be a VehicleParams"):
        Recorder("s-curve:150", params="x")
    with pytest.raises(ValueError, match="road must be 1..5"):
        Recorder(2.5)
    assert Recorder("2").road.name == Recorder(2).road.name == "road #2"
    folder = tmp_path / "d.npz"
    folder.mkdir()
    with pytest.raises(ValueError, match="a folder of that name exists"):
        Recorder("s-curve:150", out=folder, seconds=2, realtime=False, render=False)
    with pytest.raises(ValueError, match="create it first"):
        Recorder("s-curve:150", out=tmp_path / "no" / "r.npz", seconds=2, realtime=False, render=False)


def test_size_arguments_are_bounded_before_allocation():
    """NEW-R10, R6b, SP4, H2: a size nobody checked; each now refused, with the size and the limit."""
    from hcs_lib.base import MAX_ARRAY_BYTES, check_size
    from hcs_lib.plant.roads import make_road
    from hcs_lib.validation.hmm import DiscreteHMM
    from hcs_lib.validation.spectral import walsh_matrix
    road = make_road(1, 3000.0)
    with pytest.raises(ValueError, match=r"road view .* GiB .* more than the limit"):
        road.view([0, 20, 0, 0, 0, 0], 10**12)
    with pytest.raises(ValueError, match="horizon"):
        road.view([0, 20, 0, 0, 0, 0], 3, horizon=1e19)
    assert road.view([0, 20, 0, 0, 0, 0], 3).shape == (6,)
    with pytest.raises(ValueError, match="Walsh matrix"):
        walsh_matrix(2**40)
    with pytest.raises(ValueError, match="samples"):
        DiscreteHMM(2, 3, random_state=0).init_random().sample(10**12)
    assert check_size("x", (10, 10)) == (10, 10) and MAX_ARRAY_BYTES > 2**20
    with pytest.raises(ValueError, match="a quarter of this machine's memory"):
        check_size("x", (2**64,))


def test_D6_a_header_declaring_two_to_the_64_elements_is_a_clear_error(tmp_path):
    import io
    import json
    import zipfile

    from hcs_lib.plant.runs import UNITS
    h = "{'descr': '<f8', 'fortran_order': False, 'shape': (18446744073709551616,), }"
    h += " " * (118 - len(h)) + "\n"
    meta = {"format": "hcs-run", "version": 1, "sample_rate_hz": 50, "units": UNITS}
    path = tmp_path / "o.npz"
    with zipfile.ZipFile(path, "w") as z:
        for c in COLUMNS:
            z.writestr(c + ".npy", b"\x93NUMPY\x01\x00" + bytes([len(h), 0]) + h.encode())
        b = io.BytesIO()
        np.save(b, np.array(json.dumps(meta)))
        z.writestr("meta.npy", b.getvalue())
    with pytest.raises(ValueError, match="declares shape"):
        Run.load(path)


def test_N6_ndekf_warns_on_unscaled_inputs_and_says_to_normalise():
    import warnings

    from hcs_lib.learning.networks import CascadeNetwork, DivergenceWarning
    rng = np.random.default_rng(9304952)
    X = rng.uniform(-1, 1, (28, 4))
    y = np.sin(2 * X @ rng.normal(size=(4, 2)))[:, 0] + 0.1 * rng.normal(size=(28, 2))[:, 0]
    kw = dict(n_candidates=2, max_hidden=0, epochs_per_unit=3, eta_q=1.0, random_state=9304952)
    with pytest.warns(DivergenceWarning, match="normalise them first"):
        CascadeNetwork("ndekf", **kw).fit(X * 1e6, y)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        CascadeNetwork("ndekf", **kw).fit(X, y)                          # unit scale: no warning
        CascadeNetwork("ndekf", scale_inputs=True, **kw).fit(X * 1e6, y)  # scaled by the network itself
