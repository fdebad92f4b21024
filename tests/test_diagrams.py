"""The schematics (hcs_lib.diagrams) draw what their objects hold: change a parameter, the picture changes."""
import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from hcs_lib import diagrams  # noqa: E402
from hcs_lib.learning.hybrid import HybridModel  # noqa: E402
from hcs_lib.learning.networks import CascadeNetwork  # noqa: E402
from hcs_lib.plant import roads, subjects  # noqa: E402
from hcs_lib.plant.input_space import InputSpace  # noqa: E402
from hcs_lib.validation.hmm import DiscreteHMM  # noqa: E402
from hcs_lib.validation.similarity import SymbolEncoder, similarity  # noqa: E402
from hcs_lib.validation.vq import LBGQuantizer  # noqa: E402

SPACE = InputSpace.short(2, 2, 6)


def _texts(fig):
    return " ".join(t.get_text() for ax in fig.axes for t in ax.texts + [ax.title]) + " " + (
        fig._suptitle.get_text() if fig._suptitle else "")


@pytest.fixture(scope="module")
def drive():
    road = roads.make_road(1, 5000.0)
    return road, subjects.drive_subject("Moe", road, seed=3)


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


def test_fig_2_4_shows_the_input_space_it_is_given():
    fig = diagrams.hcs_model(InputSpace.short(3, 3, 10))
    assert fig.schematic["n_in"] == 3 * 3 + 2 * 3 + 20 and fig.schematic["inputs"]["φ"] == 3
    assert "35 inputs" in _texts(fig) and "v_ξ(k−2)" in _texts(fig)
    other = diagrams.hcs_model(InputSpace(n_vxi=1, n_delta=4))
    assert "5 inputs" in _texts(other) and "road view" not in _texts(other)


def test_the_body_view_is_the_roads_own_view(drive):
    road, run = drive
    k = 400
    state = np.array([run[c][k] for c in ("v_xi", "v_eta", "omega", "x", "y", "theta")])
    fig = diagrams.body_view(road, state, 8)
    z = road.view(state, 8)
    np.testing.assert_array_equal(fig.schematic["r_x"], z[:8])
    np.testing.assert_array_equal(fig.schematic["r_y"], z[8:])
    assert len(fig.axes[1].lines[-2].get_xdata()) == 8


def test_fig_3_1_draws_each_stage_with_its_units_and_activations():
    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, (200, 2))
    y = np.sin(2 * X[:, 0]) * X[:, 1]
    net = CascadeNetwork(max_hidden=3, random_state=0).fit(X, y, X, y)
    fig = diagrams.cascade(net)
    assert fig.schematic["stages"] == [0, 1, net.n_hidden_]
    assert fig.schematic["activations"] == [u["kind"] for u in net.hidden_]
    assert len(fig.axes) == 3
    # one circle per hidden unit and one per output, in each panel
    for ax, h in zip(fig.axes, fig.schematic["stages"]):
        assert len(ax.patches) == h + 1
    assert f"{net.n_hidden_} hidden units" in _texts(fig)
    with pytest.raises(ValueError, match="stages"):
        diagrams.cascade(net, stages=[net.n_hidden_ + 1])


@pytest.mark.parametrize("pedal", ["vq", "switched"])
def test_fig_5_1_and_5_13_carry_the_fitted_controllers_numbers(drive, pedal):
    road, run = drive
    m = HybridModel(SPACE, n_codes=64, eps_s=0.0, pedal=pedal, random_state=0).fit([run], [road])
    fig = diagrams.hybrid_controller(m)
    text = _texts(fig)
    assert fig.schematic["n_codes"] == m.codebook_.shape[0] == 64 and "64 codes" in text
    assert f"{SPACE.n_in} inputs" in text
    if pedal == "switched":
        assert fig.schematic["pedal_models"] == 2 and "Fig. 5-13" in text and "least-squares" in text
    else:
        assert "Fig. 5-1" in text and f"{m.dphi_g_:.0f} N" in text and "ε_s = 0" in text


@pytest.mark.parametrize("n_states", [1, 3, 5])
def test_fig_6_3_draws_every_state_and_its_strongest_transitions(n_states):
    rng = np.random.default_rng(1)
    O = [rng.integers(0, 16, 300) for _ in range(3)]
    m = DiscreteHMM(n_states, 16, random_state=0, max_iter=20).fit(O)
    fig = diagrams.hmm(m, top=2)
    assert fig.schematic["n_states"] == n_states and fig.schematic["n_symbols"] == 16
    circles = [p for p in fig.axes[0].patches if isinstance(p, matplotlib.patches.Circle)]
    assert len(circles) == n_states
    for i, j, a in fig.schematic["edges"]:
        assert i != j and a == m.transmat_[i, j]
    assert len(fig.schematic["edges"]) <= n_states * min(2, n_states - 1)
    np.testing.assert_array_equal(fig.axes[1].images[0].get_array(), m.emissionprob_)


def test_fig_6_4_shows_the_comparisons_own_probabilities():
    rng = np.random.default_rng(2)
    a, b = [rng.integers(0, 8, 200)], [rng.integers(0, 8, 200)]
    res = similarity(a, b, n_states=2, n_symbols=8, random_state=0)
    fig = diagrams.similarity(res)
    np.testing.assert_array_equal(fig.schematic["P"], res.P)
    assert f"{res.sigma:.3g}" in _texts(fig)


def test_fig_6_7_runs_the_encoders_own_stages(drive):
    _, run = drive
    X = np.column_stack([run[c] for c in ("v_xi", "v_eta", "omega", "delta", "phi")])
    enc = SymbolEncoder(kappa1=16, kappa2=8, n_symbols=16).fit([X])
    fig = diagrams.symbol_conversion(enc, X, signals=["v_ξ", "v_η", "ω", "δ", "φ"])
    F = enc.features(X)
    assert fig.schematic["n_features"] == F.shape[1] and fig.schematic["n_frames"] == F.shape[0]
    np.testing.assert_allclose(fig.axes[2].images[0].get_array(), np.log10(F.T + 1e-6 * F.max()))
    assert sum(fig.schematic["widths"]) == F.shape[1] and len(fig.schematic["widths"]) == 5
    assert "L = 16" in _texts(fig) and "κ₁ = 16" in _texts(fig)


@pytest.mark.parametrize("k", [8, 16])
def test_fig_6_8_plots_the_walsh_functions_of_the_frame_length(k, drive):
    from hcs_lib.validation.spectral import walsh_matrix

    _, run = drive
    fig = diagrams.walsh(k, sample=run.phi[:400])
    np.testing.assert_array_equal(fig.schematic["rows"], walsh_matrix(k)[:8])
    assert len(fig.axes[0].lines) == 8 and f"k = {k}" in _texts(fig)
    assert 0 <= fig.schematic["frame_start"] <= 400 - k


def test_fig_6_10_follows_the_quantisers_codebook_sizes():
    V = np.random.default_rng(3).normal(size=(500, 2))
    q = LBGQuantizer(8, split_offset=1e-3, random_state=0).fit(V)
    fig = diagrams.lbg(q)
    assert fig.schematic["sizes"] == [1, 2, 4, 8]
    assert np.all(np.diff(fig.schematic["distortion"]) < 0)           # each doubling lowers the distortion
    assert "ε = 0.001" in _texts(fig) and "L = 1 … 8" in _texts(fig)


def test_no_cached_result_depends_on_the_pictures():
    from pathlib import Path

    from hcs_lib import _cache

    root = Path(_cache.__file__).resolve().parent / "experiments"
    for f in root.rglob("*.py"):
        name = "hcs_lib." + ".".join(f.relative_to(root.parent).with_suffix("").parts).removesuffix(".__init__")
        assert "hcs_lib.diagrams" not in _cache.module_closure(name), name


def test_unfitted_objects_and_wrong_data_are_refused_with_what_to_do():
    from hcs_lib.base import NotFittedError

    for draw, obj in ((diagrams.cascade, CascadeNetwork()), (diagrams.hmm, DiscreteHMM(3, 4)),
                      (diagrams.lbg, LBGQuantizer(4)), (diagrams.hybrid_controller, HybridModel(SPACE))):
        with pytest.raises(NotFittedError, match="call fit"):
            draw(obj)
    with pytest.raises(NotFittedError, match="fit"):
        diagrams.symbol_conversion(SymbolEncoder(), np.zeros((100, 5)))
    with pytest.raises(TypeError, match="SimilarityResult"):
        diagrams.similarity(0.5)
    enc = SymbolEncoder(n_symbols=4).fit([np.random.default_rng(0).normal(size=(400, 5))])
    with pytest.raises(ValueError, match="one column per transform"):
        diagrams.symbol_conversion(enc, np.zeros((100, 3)))


def test_fig_9_1_draws_the_tables_sigmas_for_the_chosen_expert_and_apprentice():
    names = ["Larry", "Moe", "Groucho", "Harpo"]
    S = np.array([[0.9, 0.2, 0.5, 0.1], [0.3, 0.8, 0.4, 0.2], [0.6, 0.1, 0.7, 0.3], [0.2, 0.4, 0.1, 0.95]])
    fig = diagrams.instructors(S, names, expert="Groucho", apprentice="Moe")
    assert fig.schematic["one_to_many"] == {"Larry": 0.6, "Moe": 0.1, "Harpo": 0.3}      # Groucho's row
    assert fig.schematic["many_to_one"] == {"Larry": 0.2, "Groucho": 0.1, "Harpo": 0.4}  # Moe's column
    text = _texts(fig)
    assert "σ = 0.60" in text and "Groucho's model" in text and "Moe\n(the apprentice)" in text
    other = diagrams.instructors(S, names, expert="Larry", apprentice="Harpo")
    assert other.schematic["one_to_many"]["Moe"] == 0.2 and other.schematic["many_to_one"]["Moe"] == 0.2
    with pytest.raises(ValueError, match="expert must be one of"):
        diagrams.instructors(S, names, expert="Zeppo", apprentice="Moe")
    with pytest.raises(ValueError, match=r"sigma must be \(4, 4\)"):
        diagrams.instructors(S[:3], names, expert="Larry", apprentice="Moe")


def test_fig_9_2_plots_the_experts_models_own_commands_along_the_apprentices_run(drive):
    from hcs_lib.learning.hybrid import linear_ck
    from hcs_lib.plant.input_space import input_vectors

    road, run = drive
    expert = linear_ck(SPACE, 0).fit([subjects.drive_subject("Larry", road, seed=4)], [road])
    fig = diagrams.advice(expert, run, road, seconds=30.0, expert="Larry", apprentice="Moe")
    X, Y, k = input_vectors(run, road, SPACE)
    on = k * 0.02 <= 30.0
    assert fig.schematic["n_steps"] == on.sum() and fig.schematic["n_in"] == SPACE.n_in
    np.testing.assert_array_equal(fig.schematic["own"], Y[on, 0])
    # the shadow: the first step is the model given the run's own inputs; later ones feed back its commands
    adv = fig.schematic["advice"]
    assert adv[0] == np.clip(expert.predict(X[:1])[0, 0], -0.2, 0.2)
    assert np.all(np.abs(adv) <= 0.2) and not np.allclose(adv[5:], expert.predict(X[on])[5:, 0])
    assert f"{SPACE.n_in} inputs" in _texts(fig)
    with pytest.raises(ValueError, match="no samples between"):
        diagrams.advice(expert, run, road, seconds=10.0, start=1e6)
