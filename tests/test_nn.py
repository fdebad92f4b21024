"""Cascade networks, NDEKF and quickprop (Chapter 3)."""
import numpy as np
import pytest

from hcs_lib.base import NotFittedError
from hcs_lib.learning import ndekf as K
from hcs_lib.learning import networks, problems
from hcs_lib.learning.quickprop import minimize


def test_ndekf_linear_problem_converges_to_least_squares():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(400, 4))
    Z = np.column_stack([np.ones(400), X])
    Y = np.column_stack([Z @ [0.3, -1.0, 2.0, 0.5, 0.0], Z @ [1.0, 0.2, -0.4, 0.0, 1.5]])
    Y += 0.1 * rng.normal(size=(400, 2))
    W = np.zeros((2, 5))
    perms = np.array([rng.permutation(400) for _ in range(3)])
    K.output_epochs(Z, Y, W, perms, 0.0, 1e-8)          # eta_Q = 0, vague prior: recursive least squares
    ls, *_ = np.linalg.lstsq(Z, Y, rcond=None)
    np.testing.assert_allclose(W, ls.T, atol=1e-5)


def _fd_psi(f, net, eps=1e-6):
    return (f(net + eps) - f(net - eps)) / (2 * eps)


@pytest.mark.parametrize("kind", ["sigmoid", "gaussian", "sin", "bessel"])
def test_candidate_kernel_matches_reference_with_finite_difference_psi(kind):
    rng = np.random.default_rng(1)
    n_o, nz = 2, 4
    z = rng.normal(size=nz)
    y = rng.normal(size=n_o)
    wc = rng.normal(size=nz)
    wout = rng.normal(size=(n_o, nz + 1))
    freq = 2.0 if kind == "sin" else 1.0
    eta_q, eta_p = 1e-4, 1e-2

    def outputs(net):
        h = K.activation(kind, np.array(net), freq)[0]
        return wout @ np.append(z, h)

    net = float(z @ wc)
    psi0 = _fd_psi(outputs, net)                         # dO/dnet_H numerically
    h = K.activation(kind, np.array(net), freq)[0]
    zo = np.append(z, h)
    groups = [{"w": wc.copy(), "P": np.eye(nz) / eta_p, "zeta": z, "psi": psi0}]
    for o in range(n_o):
        groups.append({"w": wout[o].copy(), "P": np.eye(nz + 1) / eta_p, "zeta": zo, "psi": np.eye(n_o)[o]})
    K.ndekf_update(groups, y - wout @ zo, eta_q)
    Wc = wc[None].copy()
    Wout = wout[None].copy()
    K.candidate_epochs(z[None], y[None], Wc, np.array([K.ACTIVATIONS[kind]]), np.array([freq]), Wout,
                       np.zeros((1, 1), dtype=np.int64), eta_q, eta_p)
    np.testing.assert_allclose(Wc[0], groups[0]["w"], rtol=1e-6, atol=1e-9)
    for o in range(n_o):
        np.testing.assert_allclose(Wout[0, o], groups[1 + o]["w"], rtol=1e-6, atol=1e-9)


def test_fixed_kernel_matches_reference_with_finite_difference_psi():
    rng = np.random.default_rng(2)
    n_in, h, n_o = 3, 4, 2
    x = rng.normal(size=n_in)
    y = rng.normal(size=n_o)
    W1, W2, W3 = rng.normal(size=(h, n_in + 1)), rng.normal(size=(h, h + 1)), rng.normal(size=(n_o, h + 1))
    eta_q, eta_p = 1e-4, 1e-2
    act = lambda v: K.activation("sigmoid", v)[0]  # noqa: E731

    def forward(W1, W2, W3, d1=None, d2=None):
        n1 = W1 @ np.append(1, x)
        if d1 is not None:
            n1 = n1 + d1
        h1 = act(n1)
        n2 = W2 @ np.append(1, h1)
        if d2 is not None:
            n2 = n2 + d2
        h2 = act(n2)
        return W3 @ np.append(1, h2), np.append(1, h1), np.append(1, h2)

    out, z2, z3 = forward(W1, W2, W3)
    groups = []
    eps = 1e-6
    for i in range(h):
        e = np.zeros(h)
        e[i] = eps
        psi = (forward(W1, W2, W3, d1=e)[0] - forward(W1, W2, W3, d1=-e)[0]) / (2 * eps)
        groups.append({"w": W1[i].copy(), "P": np.eye(n_in + 1) / eta_p, "zeta": np.append(1, x), "psi": psi})
    for i in range(h):
        e = np.zeros(h)
        e[i] = eps
        psi = (forward(W1, W2, W3, d2=e)[0] - forward(W1, W2, W3, d2=-e)[0]) / (2 * eps)
        groups.append({"w": W2[i].copy(), "P": np.eye(h + 1) / eta_p, "zeta": z2, "psi": psi})
    for o in range(n_o):
        groups.append({"w": W3[o].copy(), "P": np.eye(h + 1) / eta_p, "zeta": z3, "psi": np.eye(n_o)[o]})
    K.ndekf_update(groups, y - out, eta_q)
    A, B, C = W1.copy(), W2.copy(), W3.copy()
    K.fixed_epochs(x[None], y[None], A, B, C, 0, 1.0, np.zeros((1, 1), dtype=np.int64), eta_q, eta_p)
    np.testing.assert_allclose(A, np.array([g["w"] for g in groups[:h]]), rtol=1e-5, atol=1e-8)
    np.testing.assert_allclose(B, np.array([g["w"] for g in groups[h:2 * h]]), rtol=1e-5, atol=1e-8)
    np.testing.assert_allclose(C, np.array([g["w"] for g in groups[2 * h:]]), rtol=1e-5, atol=1e-8)


def _fk_reference(X, Y, Ws, perms, eta_q, eta_p, kind="sigmoid", eps=1e-6):
    """Fk's NDEKF in plain NumPy (ndekf_update on full covariances), psi by central differences, P kept
    from pattern to pattern over the epochs of ``perms``."""
    W1, W2, W3 = (w.copy() for w in Ws)
    act = lambda v: K.activation(kind, v)[0]  # noqa: E731
    h1, h2, n_o = len(W1), len(W2), len(W3)
    P = [np.eye(W1.shape[1]) / eta_p for _ in range(h1)] + [np.eye(W2.shape[1]) / eta_p for _ in range(h2)]
    P += [np.eye(W3.shape[1]) / eta_p for _ in range(n_o)]
    for p in perms.ravel():
        x = X[p]

        def forward(d1=0.0, d2=0.0, x=x):
            z2 = np.append(1, act(W1 @ np.append(1, x) + d1))
            z3 = np.append(1, act(W2 @ z2 + d2))
            return W3 @ z3, z2, z3

        out, z2, z3 = forward()
        groups = []
        for layer, (W, zeta) in enumerate(((W1, np.append(1, x)), (W2, z2))):
            for i in range(len(W)):
                e = np.zeros(len(W))
                e[i] = eps
                kw = ("d1", "d2")[layer]
                psi = (forward(**{kw: e})[0] - forward(**{kw: -e})[0]) / (2 * eps)
                groups.append({"w": W[i], "zeta": zeta, "psi": psi})
        groups += [{"w": W3[o], "zeta": z3, "psi": np.eye(n_o)[o]} for o in range(n_o)]
        for g, Pg in zip(groups, P):
            g["P"] = Pg
        K.ndekf_update(groups, Y[p] - out, eta_q)        # w and P in place: rows of W1, W2, W3
    return W1, W2, W3


@pytest.mark.parametrize("h1, h2", [(3, 3), (8, 8), (12, 12), (3, 12)])
def test_fixed_kernel_over_many_patterns_matches_the_full_covariance_reference(h1, h2):
    """The packed, fused Fk epochs against eqs 3-3..3-6 on full matrices, pattern after pattern, over two
    epochs in one call (layers of 3 and 12 nodes are padded to whole vectors, 8 is not)."""
    rng = np.random.default_rng(5)
    N, n_in, n_o = 9, 3, 2
    X = rng.uniform(-1, 1, size=(N, n_in))
    Y = np.c_[np.sin(2 * X[:, 0]), X[:, 1] * X[:, 2]] * 0.4
    Ws = [rng.uniform(-1, 1, size=(h1, n_in + 1)), rng.uniform(-1, 1, size=(h2, h1 + 1)) / np.sqrt(h1),
          rng.uniform(-1, 1, size=(n_o, h2 + 1)) / np.sqrt(h2)]
    perms = np.array([rng.permutation(N), rng.permutation(N)])
    ref = _fk_reference(X, Y, Ws, perms, 1e-4, 1e-2)
    got = [w.copy() for w in Ws]
    K.fixed_epochs(X, Y, *got, 0, 1.0, perms, 1e-4, 1e-2)
    for g, r, w0 in zip(got, ref, Ws):
        assert np.max(np.abs(r - w0)) > 1e-3                    # the weights did move
        np.testing.assert_allclose(g, r, rtol=1e-5, atol=1e-8)


def test_quickprop_minimises_quadratic_and_rosenbrock():
    Q = np.diag([1.0, 10.0, 100.0])
    w, hist = minimize(lambda w: (0.5 * w @ Q @ w, Q @ w), [1.0, -2.0, 0.5], epsilon=0.005, max_epochs=500)
    assert np.max(np.abs(w)) < 1e-6
    assert hist[-1] < 1e-10 * hist[0]

    def rosen(w):
        x, y = w
        grad = np.array([-0.4 * x * (y - x * x) - 2 * (1 - x), 0.2 * (y - x * x)])
        return 0.1 * (y - x * x) ** 2 + (1 - x) ** 2, grad

    w, hist = minimize(rosen, [-1.0, 1.5], epsilon=0.02, max_epochs=5000)
    assert hist[-1] < 1e-6
    np.testing.assert_allclose(w, [1.0, 1.0], atol=1e-2)


@pytest.mark.parametrize("trainer", ["ndekf", "quickprop"])
def test_installed_units_are_frozen_and_seeded(trainer):
    d = problems.problem_a(0)
    Xtr, ytr = d["train"][0][:300], d["train"][1][:300]
    one = networks.CascadeNetwork(trainer=trainer, max_hidden=1, random_state=3, qp_max_epochs=60).fit(Xtr, ytr)
    three = networks.CascadeNetwork(trainer=trainer, max_hidden=3, random_state=3, qp_max_epochs=60).fit(Xtr, ytr)
    # the first unit, and the network with it, do not change when more units are trained later
    np.testing.assert_array_equal(one.hidden_[0]["w"], three.hidden_[0]["w"])
    np.testing.assert_array_equal(one.predict(Xtr, stage=1), three.predict(Xtr, stage=1))
    again = networks.CascadeNetwork(trainer=trainer, max_hidden=3, random_state=3, qp_max_epochs=60).fit(Xtr, ytr)
    np.testing.assert_array_equal(again.predict(Xtr), three.predict(Xtr))
    assert three.history_["train_rms"][-1] < three.history_["train_rms"][0]


def test_n_weights_is_eq_3_1():
    d = problems.problem_c(0)
    m = networks.CascadeNetwork(max_hidden=4, random_state=0).fit(d["train"][0][:200], d["train"][1][:200])
    actual = sum(u["w"].size for u in m.hidden_[:m.n_hidden_]) + m.stages_[m.n_hidden_].size
    assert m.n_weights_ == actual == networks.cascade_weights(5 + 1, m.n_hidden_, 1)
    f = networks.FixedNetwork(n_hidden=3, epochs=2, random_state=0).fit(d["train"][0][:50], d["train"][1][:50])
    assert f.n_weights_ == 3 * 6 + 3 * 4 + 1 * 4


def test_cost_ratio_claim_of_fig_3_2():
    n_h = np.arange(21, 101)
    for n_in in (1, 50, 100, 200, 300, 350):
        assert np.all(networks.cost_ratio(n_in, n_h) < 100)
    assert networks.cost_ratio(1, 10) < networks.cost_ratio(500, 10)


def test_bad_inputs():
    X = np.zeros((10, 2))
    y = np.zeros(10)
    with pytest.raises(ValueError, match="NaN"):
        networks.CascadeNetwork().fit(np.full((10, 2), np.nan), y)
    with pytest.raises(ValueError, match="n_samples"):
        networks.CascadeNetwork().fit(X, np.zeros(9))
    with pytest.raises(ValueError, match="non-empty"):
        networks.CascadeNetwork().fit(np.zeros((0, 2)), np.zeros(0))
    with pytest.raises(ValueError, match="n_samples"):
        networks.CascadeNetwork().fit(X, np.zeros((10, 2, 1)))
    with pytest.raises(ValueError):
        networks.CascadeNetwork(trainer="adam").fit(X, y)
    with pytest.raises(NotFittedError):
        networks.CascadeNetwork().predict(X)
    m = networks.CascadeNetwork(max_hidden=0).fit(X, y)
    with pytest.raises(ValueError, match="features"):
        m.predict(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="both"):
        networks.FixedNetwork().fit(X, y, X_val=X)


def test_problem_definitions():
    b = problems.problem_b(0)
    assert [len(v[0]) for v in b.values()] == [968, 968, 2064]
    allx = np.sort(np.concatenate([v[0][:, 0] for v in b.values()]))
    np.testing.assert_allclose(allx, np.arange(4000) * 0.005)
    assert -0.51 < problems.f_b(allx).min() and problems.f_b(allx).max() < 0.51
    c = problems.problem_c(0)
    X, y = c["train"]
    np.testing.assert_allclose(y[:-1, 0], X[1:, 0])               # u(k+1) becomes the next u(k)
    np.testing.assert_allclose(y[5, 0], problems.f_c(*X[5]))
    x = problems.mackey_glass(600.0)
    assert 0.2 < x.std() < 0.3 and x.min() > 0.2


def test_value_only_activations_are_the_values_of_act():
    """activation(..., derivative=False), act_columns and FixedNetwork._output give the very numbers of
    the value-and-derivative kernels (every kind, the sigmoid's +-50 clamps, +-inf and nan included)."""
    rng = np.random.default_rng(4)
    x = np.concatenate([rng.normal(scale=3, size=2000), rng.uniform(-60, 60, 500),
                        [-50.0, 50.0, -50.000001, 50.000001, 0.0, -0.0, np.inf, -np.inf, np.nan]])
    for kind in K.ACTIVATIONS:
        for freq in (1.0, 2.5):
            v, d = K.activation(kind, x, freq)
            np.testing.assert_array_equal(K.activation(kind, x, freq, derivative=False), v)
    kinds = np.array([K.ACTIVATIONS[k] for k in K.ACTIVATIONS] * 2, dtype=np.int64)
    freqs = rng.uniform(0.5, 2.0, kinds.size)
    net = rng.normal(scale=2, size=(300, kinds.size))
    V, D = K.act_columns(kinds, freqs, net)
    names = {v: k for k, v in K.ACTIVATIONS.items()}
    for c in range(kinds.size):
        v, d = K.activation(names[int(kinds[c])], net[:, c], freqs[c])
        np.testing.assert_array_equal(V[:, c], v)
        np.testing.assert_array_equal(D[:, c], d)
    X = rng.uniform(-1, 1, (200, 3))
    for act in ("sigmoid", "sin"):
        f = networks.FixedNetwork(trainer="ndekf", n_hidden=5, activation=act, epochs=2, random_state=0)
        f.fit(X, X[:, 0] * X[:, 1])
        np.testing.assert_array_equal(f._output(X, f.weights_), f._forward(X, f.weights_)[0])


def test_min_hidden_keeps_that_many_units_whatever_the_validation_error_says():
    """Fig. 4-10's Ck+1 is CascadeNetwork(max_hidden=1, min_hidden=1): the stage with its unit, scored as such
    (it replaced a patch that wrote best_stage_ from outside the estimator)."""
    from hcs_lib.learning.networks import CascadeNetwork
    rng = np.random.default_rng(1)
    X = rng.normal(size=(200, 3))
    y = X @ [0.4, -0.3, 0.2] + 0.5 * rng.normal(size=200)      # linear and noisy: stage 0 validates best
    kw = dict(trainer="ndekf", n_candidates=1, max_hidden=1, epochs_per_unit=4, random_state=0)
    free = CascadeNetwork(**kw).fit(X[:150], y[:150], X[150:], y[150:])
    kept = CascadeNetwork(min_hidden=1, **kw).fit(X[:150], y[:150], X[150:], y[150:])
    assert free.best_stage_ == int(np.argmin(free.history_["val_rms"])) == 0 and kept.best_stage_ == 1
    np.testing.assert_array_equal(kept.stages_[1], free.stages_[1])          # the same training, another choice
    np.testing.assert_array_equal(kept.predict(X), free.predict(X, stage=1))
    with pytest.raises(ValueError, match="min_hidden"):
        CascadeNetwork(max_hidden=1, min_hidden=2).fit(X, y)
