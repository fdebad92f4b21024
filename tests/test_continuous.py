"""Chapter 4 pieces: the MLP baseline, the RLS view of linear Ck, convergence bookkeeping, pedal statistics."""
import numpy as np
import pytest

from hcs_lib.base import NotFittedError
from hcs_lib.experiments import ch04 as CL
from hcs_lib.learning import networks
from hcs_lib.learning.mlp import MLPRegressor
from hcs_lib.learning.ndekf import output_epochs
from hcs_lib.learning.networks import rms


def test_linear_ck_is_least_squares():
    """One pass of linear NDEKF with eta_Q = 0, eta_P = 1e-6 (eq 4-4) is recursive least squares:
    it lands on numpy.linalg.lstsq's solution (up to the 1e-6 ridge of P_0 = I / eta_P)."""
    rng = np.random.default_rng(3)
    X = rng.uniform(-1, 1, size=(3000, 12))
    X[:, 6:] = X[:, :6] + 0.05 * rng.normal(size=(3000, 6))     # strongly correlated inputs, as in Ch. 4
    Y = X @ rng.normal(size=(12, 2)) + 0.3 + 0.01 * rng.normal(size=(3000, 2))
    Z = np.column_stack([np.ones(len(X)), X])
    W = np.zeros((2, Z.shape[1]))
    output_epochs(Z, Y, W, rng.permutation(len(Z))[None].astype(np.int64), 0.0, 1e-6)
    ref = np.linalg.lstsq(Z, Y, rcond=None)[0].T
    np.testing.assert_allclose(W, ref, atol=2e-4)
    # and the network of Chapter 4 (five epochs) fits the same map
    net = networks.CascadeNetwork(max_hidden=0, random_state=0, **CL.CK).fit(X, Y)
    np.testing.assert_allclose(net.predict(X), Z @ ref.T, atol=1e-3)


def test_mlp_regressor_learns_and_validates():
    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, size=(600, 2))
    y = np.sin(2 * X[:, 0]) * X[:, 1]
    make = lambda: MLPRegressor(hidden=(16,), lr=1e-2, max_epochs=150, patience=30, random_state=1)
    m = make().fit(X[:400], y[:400], X[400:], y[400:])
    assert m.predict(X).shape == (600,)
    assert rms(m.predict(X[400:]), y[400:]) < 0.25 * y.std()
    again = make().fit(X[:400], y[:400], X[400:], y[400:])
    np.testing.assert_array_equal(m.predict(X), again.predict(X))   # deterministic by seed
    with pytest.raises(ValueError, match="features"):
        m.predict(np.zeros((3, 3)))
    with pytest.raises(NotFittedError):
        MLPRegressor().predict(X)
    with pytest.raises(ValueError):
        MLPRegressor(hidden=()).fit(X, y)
    with pytest.raises(ValueError, match="optimizer"):
        MLPRegressor(optimizer="sgd").fit(X, y)
    lb = MLPRegressor(hidden=(16,), optimizer="lbfgs", max_epochs=100, patience=30, random_state=1)
    lb.fit(X[:400], y[:400], X[400:], y[400:])
    assert rms(lb.predict(X[400:]), y[400:]) < 0.25 * y.std() and lb.epochs_ % 20 == 0


def test_cq_curve_bookkeeping():
    rng = np.random.default_rng(1)
    X = rng.uniform(-1, 1, size=(300, 3))
    Y = np.column_stack([np.sin(3 * X[:, 0]), X[:, 1] * X[:, 2]])
    net = networks.CascadeNetwork(trainer="quickprop", max_hidden=3, qp_max_epochs=40, random_state=0).fit(X, Y, X, Y)

    class M:
        network_ = net
    c = CL.cq_curve(M)
    h = net.history_["unit_epochs"]
    assert len(c["epoch"]) == sum(h[0::2]) == len(c["rms"])
    assert len(c["unit_at"]) == 3 and np.all(np.diff(c["unit_at"]) > 0)
    assert c["stage_epoch"][-1] == sum(h) == c["epoch"][-1]
    np.testing.assert_allclose(c["stage_test_rms"], net.history_["val_rms"])


def test_phi_statistics_counts_switches():
    t = np.arange(3000) * 0.02                       # one minute
    phi = np.where((t // 6) % 2 == 0, 500.0, -800.0)  # gas 6 s, brake 6 s: nine switches
    run = {"phi": phi, "v_xi": np.zeros_like(t), "v_eta": np.full_like(t, 20.0)}
    st = CL.phi_statistics(run)
    assert st[3] == pytest.approx(9.0 / (3000 * 0.02 / 60))
    assert st[2] == pytest.approx(100 * np.mean(phi < 0))
    assert st[0] == pytest.approx(20.0 * 3600 / 1609.344)


def test_chapter_four_inputs_are_checked():
    with pytest.raises(ValueError, match="runs of Chapter 4"):
        CL.fit_model("Zeppo", "Ck", 3)
    with pytest.raises(ValueError, match="kind"):
        CL.fit_model("Larry", "Fq", 3)
    with pytest.raises(ValueError, match="positive integer"):
        CL.fit_model("Larry", "Ck", 0)
    with pytest.raises(ValueError, match="two distinct"):
        CL.repeated_trainings("Larry", 1, seeds=(3, 3))
    with pytest.raises(ValueError, match="kind"):
        CL.repeated_trainings("Larry", 1, kinds=("Ck", "Fk"))


def test_repeated_trainings_are_the_seeded_fits():
    """Each seed's row is that seed's own model: its test RMS, its units and its profile share."""
    res = CL.repeated_trainings("Moe", 1, kinds=("Ck",), seeds=(0, 7))
    assert list(res["seeds"]) == [0, 7]
    for i, seed in enumerate((0, 7)):
        m = CL.fit_model("Moe", "Ck", 1, seed)
        assert res["Ck"]["test_rms"][i] == m.test_rms_
        assert res["Ck"]["n_hidden"][i] == 0
        share = np.mean(CL.profile(m)["max_dxi"] <= 5.0)
        assert res["Ck"]["share"][i] == pytest.approx(share)
    # a new seed is a new split: the two fits differ
    assert res["Ck"]["test_rms"][0] != res["Ck"]["test_rms"][1]


def test_drives_and_profiles_are_cached_by_the_models_content(tmp_path, monkeypatch):
    """The same model (even a fresh copy of it) reuses its drive and profile; another model does not;
    what comes back equals what a direct drive gives."""
    from hcs_lib import _cache
    from hcs_lib.plant.control import stability_profile

    monkeypatch.setattr(_cache._config, "CACHE_DIR", tmp_path)
    a, b = CL.fit_model("Moe", "Ck", 1, 0), CL.fit_model("Moe", "Ck", 1, 7)
    assert CL.model_key(a) == CL.model_key(CL.fit_model("Moe", "Ck", 1, 0)) != CL.model_key(b)
    run = CL.drive_test_road(a)
    direct = CL._drive_one(a, CL.book_road(5))
    for c in direct.columns:
        np.testing.assert_array_equal(run[c], direct[c])
    assert run.finished == direct.finished
    n_files = len(list(tmp_path.glob("ch04_drive-*.npz")))
    CL.drive_test_road(CL.fit_model("Moe", "Ck", 1, 0))
    assert len(list(tmp_path.glob("ch04_drive-*.npz"))) == n_files == 1
    CL.drive_test_road(b)
    assert len(list(tmp_path.glob("ch04_drive-*.npz"))) == 2
    prof = CL.profile(a)
    want = stability_profile(a, CL.RADII, CL.SPEEDS_MPH, lost=CL.LOST)
    np.testing.assert_array_equal(prof["max_dxi"], want["max_dxi"])
    assert len(list(tmp_path.glob("ch04_profile-*.npz"))) == 1


def test_drive_test_road_refuses_a_road_or_speed_it_cannot_drive():
    """The road and v0 are checked before they reach the cache key (2.7 is not road #2)."""
    for road, v0, match in ((2.7, 0.0, "road must"), ("5", 0.0, "road must"), (0, 0.0, "road must"),
                            (6, 0.0, "road must"), (True, 0.0, "road must"), (2.0, 0.0, "road must"),
                            (5, -1.0, "v0"), (5, float("nan"), "v0")):
        with pytest.raises(ValueError, match=match):
            CL.drive_test_road(None, road=road, v0=v0)


@pytest.mark.parametrize("road", [2.7, 2.0, "5", 0, 6, True, None])
def test_every_road_number_is_checked_alike(road):
    """load_run, Chapter 4's test drive and Chapter 8's drives share one check (data.check_road)."""
    from hcs_lib.experiments import ch08, data

    for call in (lambda: data.load_run("Moe", road), lambda: CL.drive_test_road(None, road=road),
                 lambda: ch08.drives("Moe", "Ck", road=road)):
        with pytest.raises(ValueError, match=r"road must be an integer 1\.\.5 \(one of the book's roads\), got"):
            call()
    assert data.check_road(np.int64(3)) == 3 and type(data.check_road(np.int64(3))) is int


def test_model_key_is_the_model_not_its_fit_time():
    """Two fits of the same model that took different times share their drives' and profiles' keys."""
    import copy

    a = CL.fit_model("Moe", "Ck", 1, 0)
    b = copy.deepcopy(a)
    b.fit_seconds_ = a.fit_seconds_ + 1.0
    assert CL.model_key(a) == CL.model_key(b)
    b.network_.stages_[0][0].flat[0] += 1e-12
    assert CL.model_key(a) != CL.model_key(b)


def test_ck_plus_one_keeps_its_unit_through_min_hidden():
    """Fig. 4-10's Ck+1 model uses its hidden unit whatever the test error says: CascadeNetwork(min_hidden=1),
    not a patch of best_stage_ from outside; its test RMS is that of the network with the unit."""
    from hcs_lib.experiments import ch04
    m = ch04.fit_model("Larry", "Ck+1", 2, 0)
    net = m.network_
    assert net.min_hidden == 1 and net.best_stage_ == 1 == net.n_hidden_
    assert m.test_rms_ == pytest.approx(net.history_["val_rms"][1], rel=1e-12)
