"""Reliability of the learners (issue 16, findings N1..N5, M1, M2): no NaN model from finite data,
no silent divergence, parameters checked at fit; property tests of the learners' invariants."""
import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from hcs_lib.base import NotFittedError, check_fit_data
from hcs_lib.learning import _kernels, networks
from hcs_lib.learning import ndekf as K
from hcs_lib.learning.mlp import MLPRegressor
from hcs_lib.learning.networks import EXPLODE, CascadeNetwork, DivergenceError, DivergenceWarning, FixedNetwork
from hcs_lib.learning.quickprop import minimize

FAST = settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow])


# ------------------------------------------------------------------ the findings
def test_N1_cascade_quickprop_unscaled_inputs_diverge_loudly():
    rng = np.random.default_rng(0)
    X = rng.uniform(-10, 10, (40, 3))
    y = np.sin(X @ [.1, -.2, .05])
    net = CascadeNetwork("quickprop", n_candidates=4, max_hidden=2, qp_max_epochs=50, random_state=0)
    with pytest.raises(ValueError, match=r"diverged.*scale X and y to about \[-1, 1\].*scale_inputs=True"):
        net.fit(X, y)
    with pytest.raises(FloatingPointError):          # DivergenceError is both
        net.fit(X, y)
    with pytest.raises(NotFittedError):              # a failed fit leaves no model behind
        net.predict(X)
    # the documented remedy: scale the inputs, inside the network or outside it
    scaled = CascadeNetwork("quickprop", n_candidates=4, max_hidden=2, qp_max_epochs=50, random_state=0,
                            scale_inputs=True).fit(X, y)
    rms_y = np.sqrt(np.mean(y ** 2))
    assert np.all(np.array(scaled.history_["train_rms"]) < rms_y)
    assert scaled.history_["train_rms"][-1] < 0.2 * rms_y
    lo, hi = X.min(axis=0), X.max(axis=0)
    outside = CascadeNetwork("quickprop", n_candidates=4, max_hidden=2, qp_max_epochs=50,
                             random_state=0).fit((X - (hi + lo) / 2) / ((hi - lo) / 2), y)
    np.testing.assert_array_equal(scaled.predict(X), outside.predict((X - (hi + lo) / 2) / ((hi - lo) / 2)))
    np.testing.assert_array_equal(scaled.stages_[-1], outside.stages_[-1])


def test_N1_later_stages_that_diverge_are_flagged_and_never_selected():
    """Inputs in [0, 20] (as Chapter 3's problem B): stage 0 is sound, then quickprop's output phases
    diverge, the training RMS growing to 700 times y's.  Training goes on as before (the book's
    results do not change), but the diverged stages are listed, warned about and never selected."""
    rng = np.random.default_rng(31)
    X = rng.uniform(0, 20, (120, 1))
    y = np.sin(X[:, 0] / 2) * 0.5 * np.cos(X[:, 0] / 7)
    with pytest.warns(DivergenceWarning, match=r"stages \[2, 3, 4, 5, 6, 7, 8\] diverged.*never selected"):
        net = CascadeNetwork("quickprop", n_candidates=4, max_hidden=8, random_state=31).fit(X, y)
    tr = np.array(net.history_["train_rms"])
    assert tr[-1] > 500 * np.sqrt(np.mean(y ** 2))                  # the divergence is real ...
    assert net.diverged_stages_ == [2, 3, 4, 5, 6, 7, 8]
    assert net.best_stage_ == 0 == int(np.argmin(tr))              # ... and never chosen
    assert len(net.stages_) == 9 and np.all(np.isfinite(net.predict(X)))
    # a stage that diverged may be followed by sound ones: they stay selectable
    rng = np.random.default_rng(12)
    X = rng.uniform(0, 20, (120, 1))
    y = np.sin(X[:, 0] / 2) * 0.5 * np.cos(X[:, 0] / 7)
    with pytest.warns(DivergenceWarning, match=r"stages \[1, 2\] diverged"):
        net = CascadeNetwork("quickprop", n_candidates=4, max_hidden=8, random_state=12).fit(X, y)
    assert net.best_stage_ == 8 and net.history_["train_rms"][8] < 0.05 * np.sqrt(np.mean(y ** 2))


def test_N2_best_stage_is_never_a_non_finite_stage(monkeypatch):
    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, (40, 3)) * 1e154
    y = np.sin(rng.uniform(-1, 1, 40))
    with pytest.raises(ValueError, match=r"X has values of magnitude up to .*scale X to about \[-1, 1\]"):
        CascadeNetwork("ndekf", n_candidates=4, max_hidden=2, epochs_per_unit=4, random_state=0).fit(X, y)
    # the selection itself: a candidate whose training went non-finite is never installed ...
    real = K.candidate_epochs

    def poisoned(Z, Y, Wc, kinds, freqs, Wout, perms, eta_q, eta_p):
        sse = real(Z, Y, Wc, kinds, freqs, Wout, perms, eta_q, eta_p)
        sse[0] = np.nan
        Wc[1, 0] = np.inf
        return sse

    X = rng.uniform(-1, 1, (40, 3))
    monkeypatch.setattr(_kernels, "candidate_epochs", poisoned)
    net = CascadeNetwork("ndekf", n_candidates=4, max_hidden=2, epochs_per_unit=4, random_state=0).fit(X, y, X, y)
    assert all(np.all(np.isfinite(u["w"])) for u in net.hidden_)
    assert np.all(np.isfinite(net.history_["val_rms"])) and np.all(np.isfinite(net.predict(X)))

    # ... and when every candidate diverged, fit says so instead of selecting a NaN stage
    def all_nan(Z, Y, Wc, kinds, freqs, Wout, perms, eta_q, eta_p):
        sse = real(Z, Y, Wc, kinds, freqs, Wout, perms, eta_q, eta_p)
        sse[:] = np.nan
        return sse

    monkeypatch.setattr(_kernels, "candidate_epochs", all_nan)
    with pytest.warns(DivergenceWarning, match="training stopped after stage 0 .*every candidate"):
        net = CascadeNetwork("ndekf", n_candidates=4, max_hidden=2, epochs_per_unit=4, random_state=0).fit(X, y)
    assert len(net.stages_) == 1 and net.hidden_ == [] and net.best_stage_ == 0
    assert len(net.history_["train_rms"]) == 1 and len(net.history_["unit_epochs"]) == 1
    assert np.all(np.isfinite(net.predict(X)))
    # stage 0 itself has nothing to fall back on: an error
    monkeypatch.setattr(_kernels, "output_epochs", lambda Z, Y, W, perms, eta_q, eta_p: np.full((1, 4, 4), np.nan))
    with pytest.raises(DivergenceError, match="output phase of stage 0"):
        CascadeNetwork("ndekf", max_hidden=2, random_state=0).fit(X, y)


@pytest.mark.filterwarnings("ignore:invalid value:RuntimeWarning")
def test_N2_quickprop_candidates_that_blow_up_are_skipped(monkeypatch):
    rng = np.random.default_rng(1)
    X = rng.uniform(-1, 1, (30, 2))
    y = np.sin(2 * X[:, 0])
    real = networks.quickprop_step

    def poison(w, slope, state, epsilon, mu=1.75, decay=0.0):
        step = real(w, slope, state, epsilon, mu, decay)
        if w.shape[0] == 3:          # the candidate pool: candidate 0 overflows
            w[0] = np.inf
        return step

    monkeypatch.setattr(networks, "quickprop_step", poison)
    net = CascadeNetwork("quickprop", n_candidates=3, max_hidden=1, qp_max_epochs=20, random_state=0).fit(X, y)
    assert np.all(np.isfinite(net.hidden_[0]["w"]))
    assert np.all(np.isfinite(net.predict(X, stage=1)))


def test_N3_fixed_ndekf_singular_A_matrix_is_a_clear_error():
    rng = np.random.default_rng(125741)
    X = rng.uniform(-1, 1, (23, 1))
    Y = np.sin(2 * X @ rng.normal(size=(1, 3))) * 1e50
    with pytest.raises(ValueError, match=r"A-matrix of eq 3-5 is singular.*scale X and y"):
        FixedNetwork("ndekf", n_hidden=1, epochs=3, activation="cos", eta_q=1.0, random_state=0).fit(X, Y)
    # the same class with two outputs: the 2 x 2 inverse divides by a determinant that cancels to 0
    # (the kernels raised ZeroDivisionError); in a cascade's candidate phase training stops there
    rng = np.random.default_rng(0)
    X, Y = rng.uniform(-1, 1, (24, 1)), rng.normal(size=(24, 2)) * 1e10
    with pytest.warns(DivergenceWarning, match=r"stopped after stage 0 .*hidden unit 1: the A-matrix of eq 3-5 is "
                                               r"singular.*scale X and y"):
        net = CascadeNetwork("ndekf", n_candidates=3, max_hidden=2, epochs_per_unit=4, random_state=0).fit(X, Y)
    assert len(net.stages_) == 1 and np.all(np.isfinite(net.predict(X)))


def test_N3_kernels_check_their_shapes_and_pattern_orders():
    """The compiled kernels read Z[perms[e, q]] unchecked: they now refuse orders and shapes that
    would read outside the arrays (hcs_lib.experiments.ch04 calls output_epochs directly)."""
    rng = np.random.default_rng(0)
    Z, Y = rng.uniform(-1, 1, (5, 3)), rng.uniform(-1, 1, (5, 1))
    good = np.arange(5, dtype=np.int64)[None]
    for perms in (good + 1, good - 5, good[:, :4], np.arange(6, dtype=np.int64)[None]):
        with pytest.raises(ValueError, match="perms"):
            K.output_epochs(Z, Y, np.zeros((1, 3)), perms, 0.0, 1e-2)
    with pytest.raises(ValueError, match="W"):
        K.output_epochs(Z, Y, np.zeros((1, 2)), good, 0.0, 1e-2)
    with pytest.raises(ValueError, match="Y"):
        K.output_epochs(Z, Y[:4], np.zeros((1, 3)), good, 0.0, 1e-2)
    kinds, freqs = np.zeros(2, dtype=np.int64), np.ones(2)
    with pytest.raises(ValueError, match="Wout"):
        K.candidate_epochs(Z, Y, np.zeros((2, 3)), kinds, freqs, np.zeros((2, 1, 3)), good, 0.0, 1e-2)
    with pytest.raises(ValueError, match="perms"):
        K.candidate_epochs(Z, Y, np.zeros((2, 3)), kinds, freqs, np.zeros((2, 1, 4)), good + 1, 0.0, 1e-2)
    W1, W2, W3 = np.zeros((2, 4)), np.zeros((2, 3)), np.zeros((1, 3))
    with pytest.raises(ValueError, match="W2"):
        K.fixed_epochs(Z, Y, W1, np.zeros((2, 2)), W3, 0, 1.0, good, 0.0, 1e-2)
    with pytest.raises(ValueError, match="perms"):
        K.fixed_epochs(Z, Y, W1, W2, W3, 0, 1.0, good * 2, 0.0, 1e-2)
    K.fixed_epochs(Z, Y, W1, W2, W3, 0, 1.0, good, 0.0, 1e-2)       # consistent: runs


def test_N4_y_missing_or_without_outputs():
    X = np.random.default_rng(0).normal(size=(20, 3))
    for net in (CascadeNetwork(max_hidden=1), CascadeNetwork("quickprop", max_hidden=1), FixedNetwork(epochs=1),
                MLPRegressor((2,), max_epochs=1)):
        with pytest.raises(ValueError, match="y is required"):
            net.fit(X, None)
        with pytest.raises(ValueError, match="y must have at least one output"):
            net.fit(X, np.zeros((20, 0)))
    with pytest.raises(ValueError, match="y_val contains NaN"):
        CascadeNetwork(max_hidden=0).fit(X, X[:, 0], X, np.full(20, np.nan))
    with pytest.raises(TypeError, match="real numbers"):
        CascadeNetwork(max_hidden=0).fit(X, X[:, 0] + 1j)


@pytest.mark.parametrize("param, value, error", [
    ("epsilon", np.nan, ValueError), ("epsilon", 0.0, ValueError), ("epsilon", -0.35, ValueError),
    ("plateau", -1, ValueError), ("plateau", 2.5, TypeError), ("eta_p", 0.0, ValueError),
    ("eta_p", 1e-320, ValueError), ("eta_q", np.inf, ValueError), ("mu", 0.0, ValueError),
    ("decay", -1e-4, ValueError), ("freq", np.nan, ValueError), ("epochs", 0, ValueError),
    ("n_hidden", 2.0, TypeError), ("scale_inputs", "yes", TypeError), ("activation", "relu", ValueError),
])
def test_N5_fixed_network_hyper_parameters_checked_at_fit(param, value, error):
    X = np.random.default_rng(0).normal(size=(20, 3))
    net = FixedNetwork(**{"epochs": 2, param: value})     # stored as given ...
    assert getattr(net, param) is value
    with pytest.raises(error, match=param):               # ... and refused by fit, naming it
        net.fit(X, X[:, 0])


@pytest.mark.parametrize("param, value, error", [
    ("eta_p", 0.0, ValueError), ("eta_p", 1e-320, ValueError), ("eta_q", np.nan, ValueError),
    ("activations", [("sin", np.nan)], ValueError), ("activations", "sigmoid", TypeError),
    ("activations", [("sin", 1.0, 2.0)], TypeError), ("activations", [("relu", 1.0)], ValueError),
    ("max_hidden", -1, ValueError), ("scale_inputs", 1, TypeError), ("n_candidates", 0, ValueError),
])
def test_N5_cascade_hyper_parameters_checked_at_fit(param, value, error):
    X = np.random.default_rng(0).normal(size=(20, 3))
    with pytest.raises(error, match=param):
        CascadeNetwork(**{"max_hidden": 1, param: value}).fit(X, X[:, 0])


def test_N5_predict_stage_must_be_an_integer():
    X = np.random.default_rng(0).uniform(-1, 1, size=(20, 2))
    net = CascadeNetwork(max_hidden=1, random_state=0).fit(X, X[:, 0])
    with pytest.raises(TypeError, match="stage"):
        net.predict(X, stage=1.5)
    np.testing.assert_array_equal(net.predict(X, stage=np.int64(1)), net.predict(X, stage=1))


def test_M1_mlp_huge_validation_targets():
    X = np.random.default_rng(0).normal(size=(20, 3))
    with pytest.raises(ValueError, match=r"y_val has values of magnitude .*scale y_val"):
        MLPRegressor((3,), max_epochs=5).fit(X, X[:, 0], X, np.full(20, 1e200))
    with pytest.raises(ValueError, match=r"y has values of magnitude"):
        MLPRegressor((3,), max_epochs=5).fit(X, np.full(20, 1e200))
    # an exploding optimiser stops with a clear error instead of returning garbage
    with pytest.raises(DivergenceError, match="lower lr"):
        MLPRegressor((8,), lr=1e8, batch_size=4, max_epochs=5).fit(X, X[:, 0])


def test_M2_mlp_hidden_sizes_must_be_integers():
    X = np.random.default_rng(0).normal(size=(20, 3))
    with pytest.raises(TypeError, match=r"hidden\[0\]"):
        MLPRegressor((2.5,), max_epochs=2).fit(X, X[:, 0])
    with pytest.raises(ValueError, match=r"hidden\[1\]"):
        MLPRegressor((2, 0), max_epochs=2).fit(X, X[:, 0])
    with pytest.raises(TypeError, match="hidden"):
        MLPRegressor(3, max_epochs=2).fit(X, X[:, 0])
    assert MLPRegressor((np.int64(2),), max_epochs=2).fit(X, X[:, 0]).weights_[0][0].shape == (2, 3)


def test_quickprop_minimize_checks_its_arguments():
    f = lambda w: (float(w @ w), 2 * w)
    for kw, name in (({"epsilon": 0.0}, "epsilon"), ({"epsilon": np.nan}, "epsilon"), ({"mu": -1.0}, "mu"),
                     ({"max_epochs": 2.5}, "max_epochs"), ({"tol": np.nan}, "tol")):
        with pytest.raises((ValueError, TypeError), match=name):
            minimize(f, [1.0], **kw)
    with pytest.raises(ValueError, match="w0"):
        minimize(f, [])
    with pytest.raises(ValueError, match="gradient"):
        minimize(lambda w: (1.0, np.ones(3)), [1.0])
    with pytest.raises(DivergenceError, match="non-finite"), np.errstate(over="ignore"):
        minimize(lambda w: (-float(w @ w), -2 * w), [1.0], max_epochs=5000)     # unbounded below


# ------------------------------------------------------------------ properties
@st.composite
def data(draw, max_outputs=2):
    """Small finite (X, y) of arbitrary scale (1e-300 .. 1e99); y 1-D or 2-D."""
    n = draw(st.integers(3, 24))
    d = draw(st.integers(1, 3))
    n_o = draw(st.integers(1, max_outputs))
    seed = draw(st.integers(0, 2**31))
    scales = st.one_of(st.integers(-3, 3).map(lambda e: 10.0 ** e), st.sampled_from([1e-300, 1e-10, 1e10, 1e50, 1e99]))
    x_scale = draw(scales)
    y_scale = draw(scales)
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, (n, d)) * x_scale
    kind = draw(st.sampled_from(["smooth", "noise", "zero", "constant"]))
    if kind == "smooth":
        Y = np.sin(X @ rng.normal(size=(d, n_o)) / x_scale * 2)
    elif kind == "noise":
        Y = rng.normal(size=(n, n_o))
    elif kind == "zero":
        Y = np.zeros((n, n_o))
    else:
        Y = np.ones((n, n_o))
    Y = Y * y_scale
    if n_o == 1 and draw(st.booleans()):
        Y = Y[:, 0]
    return X, Y


def _check_fitted_regressor(net, X, Y, stage_errors):
    """The learners' invariants after a successful fit."""
    pred = net.predict(X)
    assert pred.shape == np.shape(Y)
    assert np.all(np.isfinite(pred))
    assert np.all(np.isfinite(stage_errors))


def _fit_or_diverge(net, X, Y, *val):
    try:
        return net.fit(X, Y, *val)
    except DivergenceError as err:      # a clear, documented stop
        event("diverged: DivergenceError")
        assert "scale" in str(err)
        with pytest.raises(NotFittedError):
            net.predict(X)
        return None


@pytest.mark.filterwarnings("ignore::RuntimeWarning")   # overflow on the way to a DivergenceError
@FAST
@given(data(), st.sampled_from(["ndekf", "quickprop"]), st.integers(0, 2), st.booleans(), st.booleans())
def test_property_cascade_finite_or_clear_error(xy, trainer, max_hidden, use_val, scale_inputs):
    X, Y = xy
    net = CascadeNetwork(trainer, n_candidates=3, max_hidden=max_hidden, epochs_per_unit=4, qp_max_epochs=15,
                         patience=4, random_state=0, scale_inputs=scale_inputs)
    val = (X[::-1], Y[::-1]) if use_val else ()
    if _fit_or_diverge(net, X, Y, *val) is None:
        return
    h = net.history_
    _check_fitted_regressor(net, X, Y, h["train_rms"] + h["val_rms"] + h["epoch_rms"])
    assert 1 <= len(net.stages_) <= max_hidden + 1 and 0 <= net.best_stage_ < len(net.stages_)
    assert len(net.hidden_) == len(net.stages_) - 1 == len(h["train_rms"]) - 1
    assert all(np.all(np.isfinite(w)) for w in net.stages_)
    assert all(np.all(np.isfinite(u["w"])) for u in net.hidden_)
    scores = np.array(h["val_rms"] if use_val else h["train_rms"])
    scores[net.diverged_stages_] = np.inf
    assert net.best_stage_ == int(np.argmin(scores)) and net.best_stage_ not in net.diverged_stages_
    # stage 0 starts from the empty network: its error never explodes past EXPLODE x RMS(y)
    assert h["train_rms"][0] <= EXPLODE * np.sqrt(np.mean(np.square(Y))) + 1e-300
    for s in range(len(net.stages_)):
        assert net.predict(X, stage=s).shape == np.shape(Y)
        assert np.all(np.isfinite(net.predict(X, stage=s)))


@pytest.mark.filterwarnings("ignore::RuntimeWarning")   # overflow on the way to a DivergenceError
@FAST
@given(data(), st.sampled_from(["ndekf", "quickprop"]), st.sampled_from(["sigmoid", "sin", "gaussian"]),
       st.booleans(), st.booleans())
def test_property_fixed_network_finite_or_clear_error(xy, trainer, activation, use_val, scale_inputs):
    X, Y = xy
    net = FixedNetwork(trainer, n_hidden=2, activation=activation, epochs=6, eval_every=2, random_state=0,
                       scale_inputs=scale_inputs)
    val = (X[::-1], Y[::-1]) if use_val else ()
    if _fit_or_diverge(net, X, Y, *val) is None:
        return
    h = net.history_
    _check_fitted_regressor(net, X, Y, h["train_rms"] + h["val_rms"])
    assert all(np.all(np.isfinite(w)) for w in net.weights_)
    assert net.epochs_run_ == 6


@pytest.mark.filterwarnings("ignore::RuntimeWarning")   # overflow on the way to a DivergenceError
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data(), st.sampled_from(["adam", "lbfgs"]), st.booleans())
def test_property_mlp_finite_or_clear_error(xy, optimizer, use_val):
    X, Y = xy
    net = MLPRegressor((3,), optimizer=optimizer, batch_size=8, max_epochs=10, patience=3)
    val = (X[::-1], Y[::-1]) if use_val else ()
    try:
        net.fit(X, Y, *val)
    except DivergenceError as err:
        event("diverged: DivergenceError")
        assert "lr" in str(err) or "scale" in str(err)
        return
    h = net.history_
    _check_fitted_regressor(net, X, Y, h["train_rms"] + h["val_rms"])
    assert all(np.all(np.isfinite(w)) and np.all(np.isfinite(b)) for w, b in net.weights_)


_JUNK = st.one_of(st.none(), st.booleans(), st.text(max_size=3), st.integers(-3, 3),
                  st.floats(allow_nan=True, allow_infinity=True), st.just([1, 2]), st.just(np.float64(0.5)))


@FAST
@given(st.sampled_from(["trainer", "n_candidates", "max_hidden", "epochs_per_unit", "eta_q", "eta_p",
                        "activations", "random_state", "qp_max_epochs", "patience", "scale_inputs"]), _JUNK)
def test_property_cascade_parameters_validated_at_fit(name, value):
    X = np.random.default_rng(0).uniform(-1, 1, (12, 2))
    net = CascadeNetwork(max_hidden=1, n_candidates=2, epochs_per_unit=2, qp_max_epochs=5)
    net.set_params(**{name: value})
    try:
        net.fit(X, X[:, 0])
    except (ValueError, TypeError):
        event("refused")
        return                                   # refused, with a clear error
    assert np.all(np.isfinite(net.predict(X)))   # or accepted, and the fit is sound


@FAST
@given(st.sampled_from(["trainer", "n_hidden", "activation", "epochs", "eta_q", "eta_p", "epsilon", "mu",
                        "decay", "random_state", "eval_every", "freq", "plateau", "scale_inputs"]), _JUNK)
def test_property_fixed_parameters_validated_at_fit(name, value):
    X = np.random.default_rng(0).uniform(-1, 1, (12, 2))
    net = FixedNetwork(n_hidden=2, epochs=2)
    net.set_params(**{name: value})
    try:
        net.fit(X, X[:, 0])
    except (ValueError, TypeError):
        event("refused")
        return
    assert np.all(np.isfinite(net.predict(X)))


@FAST
@given(st.sampled_from(["sigmoid", "gaussian", "sin", "cos", "bessel"]),
       st.lists(st.floats(-1e12, 1e12), min_size=1, max_size=20), st.floats(0.1, 5.0))
def test_property_activations_finite_and_bounded(kind, x, freq):
    v, d = K.activation(kind, np.array(x), freq)
    assert v.shape == d.shape == (len(x),)
    assert np.all(np.isfinite(v)) and np.all(np.isfinite(d))
    assert np.all(np.abs(v) <= 1.0 + 1e-7)


@FAST
@given(st.integers(0, 3), st.integers(0, 3), st.integers(0, 3), st.integers(0, 3), st.booleans())
def test_property_fit_data_shapes(n, d, n_y, n_o, one_d):
    X = np.zeros((n, d))
    y = np.zeros(n_y) if one_d else np.zeros((n_y, n_o))
    try:
        Xc, Yc, _, _ = check_fit_data(X, y, None, None)
    except ValueError:
        assert n == 0 or d == 0 or n_y != n or (not one_d and n_o == 0)
        return
    assert Xc.shape == (n, d) and Yc.shape == (n, 1 if one_d else n_o) and Yc.shape[1] >= 1


@FAST
@given(st.lists(st.floats(0.01, 100.0), min_size=1, max_size=4), st.floats(1e-4, 1.0), st.integers(0, 2**31))
def test_property_quickprop_minimize_finite_or_clear_error(q, epsilon, seed):
    q = np.array(q)
    w0 = np.random.default_rng(seed).uniform(-2, 2, q.size)
    try:
        w, hist = minimize(lambda w: (0.5 * float(w @ (q * w)), q * w), w0, epsilon=epsilon, max_epochs=50)
    except DivergenceError:
        return
    assert np.all(np.isfinite(w)) and np.all(np.isfinite(hist))
