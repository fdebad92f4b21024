"""One estimator contract: parameters stored as given, clone, get/set_params, NotFittedError."""
import numpy as np
import pytest
from sklearn.base import clone

from hcs_lib.base import Estimator, NotFittedError, from_arrays
from hcs_lib.learning.hcs_model import HCSModel
from hcs_lib.learning.mlp import MLPRegressor
from hcs_lib.learning.networks import CascadeNetwork, FixedNetwork
from hcs_lib.plant.input_space import InputSpace, Normalizer
from hcs_lib.validation.hmm import DiscreteHMM
from hcs_lib.validation.similarity import GaussianBayes, SymbolEncoder
from hcs_lib.validation.vq import LBGQuantizer

rng = np.random.default_rng(0)
X = rng.normal(size=(120, 3))
y = X @ [0.5, -1.0, 0.2] + 0.1 * rng.normal(size=120)
SEQ = rng.integers(0, 4, size=50)

# (estimator with non-default parameters, fit, a call that needs fitting)
CASES = {
    "DiscreteHMM": (lambda: DiscreteHMM(np.int64(3), 4, random_state=7, max_iter=5, tol=-np.inf),
                    lambda m: m.fit([SEQ]), lambda m: m.score([np.array([0, 1, 2])])),
    "LBGQuantizer": (lambda: LBGQuantizer(8, tol=0.05), lambda m: m.fit(X), lambda m: m.predict(X)),
    "CascadeNetwork": (lambda: CascadeNetwork(max_hidden=2, epochs_per_unit=4, random_state=3),
                       lambda m: m.fit(X, y), lambda m: m.predict(X)),
    "FixedNetwork": (lambda: FixedNetwork(n_hidden=4, epochs=3, random_state=3),
                     lambda m: m.fit(X, y), lambda m: m.predict(X)),
    "MLPRegressor": (lambda: MLPRegressor(hidden=(8,), max_epochs=3, random_state=2),
                     lambda m: m.fit(X, y), lambda m: m.predict(X)),
    "Normalizer": (lambda: Normalizer(), lambda m: m.fit(X), lambda m: m.transform(X)),
    "GaussianBayes": (lambda: GaussianBayes(priors=[0.3, 0.7], reg=1e-6),
                      lambda m: m.fit([X[:60], X[60:] + 1]), lambda m: m.log_posteriors(X)),
    "SymbolEncoder": (lambda: SymbolEncoder(["F", "W", "G"], kappa1=8, kappa2=4, n_symbols=4),
                      lambda m: m.fit([X, X[::-1]]), lambda m: m.transform(X)),
    "HCSModel": (lambda: HCSModel(InputSpace.short(2, 2, 3), CascadeNetwork(max_hidden=1), 0.4, 5),
                 None, lambda m: m.predict(np.zeros((1, InputSpace.short(2, 2, 3).n_in)))),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_clone_and_params(name):
    make, fit, use = CASES[name]
    est = make()
    params = est.get_params(deep=False)
    twin = clone(est)
    assert type(twin) is type(est) and twin is not est
    for k, v in params.items():          # stored exactly as given, and cloned
        got = twin.get_params(deep=False)[k]
        if isinstance(v, (int, float, str, type(None))):
            assert got == v or (v != v and got != got)
    assert est.set_params(**params) is est
    with pytest.raises(NotFittedError):
        use(est)
    with pytest.raises(ValueError):      # NotFittedError is a ValueError and an AttributeError
        use(clone(est))
    if fit is not None:
        assert fit(est) is est
        use(est)
        # a clone is unfitted
        with pytest.raises(AttributeError):
            use(clone(est))


@pytest.mark.parametrize("name", sorted(CASES))
def test_init_stores_parameters_unvalidated(name):
    est = CASES[name][0]()
    for k, v in est.get_params(deep=False).items():
        assert getattr(est, k) is v


def test_clone_gives_identical_fits():
    a = CascadeNetwork(max_hidden=2, epochs_per_unit=4, random_state=3).fit(X, y)
    b = clone(a).fit(X, y)
    np.testing.assert_array_equal(a.predict(X), b.predict(X))


def test_bad_parameters_are_caught_at_fit():
    bad = CascadeNetwork(max_hidden=-1)          # no error until fit
    with pytest.raises(ValueError, match="max_hidden"):
        bad.fit(X, y)
    with pytest.raises(TypeError, match="n_states"):
        DiscreteHMM(2.5, 3).fit([np.array([0, 1])])
    with pytest.raises(ValueError, match="power of two"):
        LBGQuantizer(6).fit(X)
    with pytest.raises(ValueError, match="optimizer"):
        MLPRegressor(optimizer="sgd").fit(X, y)


def test_regressors_score_r2():
    for est in (CascadeNetwork(max_hidden=1, random_state=0), MLPRegressor(hidden=(8,), max_epochs=20)):
        est.fit(X, y)
        r2 = est.score(X, y)
        resid = y - est.predict(X)
        assert r2 == pytest.approx(1 - resid @ resid / ((y - y.mean()) @ (y - y.mean())))


def test_hcs_model_fits_a_clone_of_its_network():
    from hcs_lib.plant import roads, subjects
    road = roads.make_road(3, 1500.0)
    run = subjects.drive_subject("Larry", road, seed=1)
    net = CascadeNetwork(max_hidden=1, epochs_per_unit=2, random_state=0)
    m = HCSModel(InputSpace.short(2, 2, 3), net, random_state=0).fit([run], [road])
    assert not hasattr(net, "stages_")            # the caller's network is untouched
    assert hasattr(m.network_, "stages_") and m.network_ is not net


@pytest.mark.parametrize("name", sorted(n for n in CASES if CASES[n][1] is not None))
def test_fitted_estimator_round_trips_through_plain_arrays(name, tmp_path):
    make, fit, use = CASES[name]
    est = fit(make())
    arrays = est.to_arrays()
    assert all(isinstance(a, np.ndarray) and a.dtype != object for a in arrays.values())
    back = from_arrays(arrays)
    assert type(back) is type(est) and back.get_params(deep=False).keys() == est.get_params(deep=False).keys()
    np.testing.assert_array_equal(np.asarray(use(back)), np.asarray(use(est)))
    p = est.save(tmp_path / "m.npz")
    again = type(est).load(p)
    np.testing.assert_array_equal(np.asarray(use(again)), np.asarray(use(est)))
    with pytest.raises(TypeError, match="not a"):
        (LBGQuantizer if name != "LBGQuantizer" else Normalizer).load(p)


def test_hcs_model_round_trips_with_its_network(tmp_path):
    from hcs_lib.plant import roads, subjects
    road = roads.make_road(3, 1500.0)
    run = subjects.drive_subject("Larry", road, seed=1)
    m = HCSModel(InputSpace.short(2, 2, 3), CascadeNetwork(max_hidden=1, epochs_per_unit=2, random_state=0),
                 random_state=0).fit([run], [road])
    back = HCSModel.load(m.save(tmp_path / "h.npz"))
    X = np.random.default_rng(1).normal(size=(5, m.space.n_in))
    np.testing.assert_array_equal(back.predict(X), m.predict(X))
    assert back.space == m.space and back.network_.best_stage_ == m.network_.best_stage_


def test_loading_refuses_anything_but_hcs_lib_classes(tmp_path):
    import json
    arrays = Normalizer().fit(X).to_arrays()
    spec = json.loads(str(arrays["__estimator__"]))
    for bad in ("os:system", "subprocess:Popen", "hcs_lib.plant.roads:make_road", "builtins:eval"):
        spec["__class__"] = bad
        arrays["__estimator__"] = np.array(json.dumps(spec))
        with pytest.raises(ValueError, match="refusing"):
            from_arrays(arrays)
    with pytest.raises(ValueError, match="no '__estimator__'"):
        from_arrays({"a0": np.zeros(2)})
    (tmp_path / "junk.npz").write_bytes(b"PK\x03\x04 not a zip")
    with pytest.raises(ValueError, match="not a readable"):
        Estimator.load(tmp_path / "junk.npz")
