"""Parameters a reader may change reach the computation as arguments; wrong calls say what to fix."""

import numpy as np
import pytest

from hcs_lib.experiments import book_road, ch04, ch07, load_run
from hcs_lib.plant import roads
from hcs_lib.plant.control import steps_to_drive
from hcs_lib.validation.similarity import similarity


def test_the_road_rule_is_an_argument_and_the_book_refuses_a_changed_constant(monkeypatch):
    rng = lambda: np.random.default_rng(3)     # noqa: E731
    a = roads.generate_segments(20000.0, rng())
    b = roads.generate_segments(20000.0, rng(), p_curve_to_straight=0.4)
    c = roads.generate_segments(20000.0, rng(), p_curve_to_straight=0.9)
    assert [s.kind for s in a] == [s.kind for s in b]
    share = lambda segs: np.mean([y.kind == "S" for x, y in zip(segs[:-1], segs[1:]) if x.kind == "C"])  # noqa: E731
    assert share(c) > share(a) + 0.2
    assert roads.make_road(2, 2000.0, p_curve_to_straight=0.9) is not roads.make_road(2, 2000.0)
    monkeypatch.setattr(roads, "P_CURVE_TO_STRAIGHT", 0.7)
    with pytest.raises(ValueError, match="p_curve_to_straight"):
        book_road(2)
    with pytest.raises(ValueError, match="P_CURVE_TO_STRAIGHT"):
        load_run("Larry", 3)
    with pytest.raises(ValueError, match="p_curve_to_straight"):
        roads.generate_segments(100.0, rng(), p_curve_to_straight=1.5)


def test_runs_given_to_the_symbol_level_similarity_get_a_pointer_to_the_run_level_one():
    run = load_run("Larry", 1)
    with pytest.raises(TypeError, match="run_similarity"):
        similarity(run, run)


def test_unknown_signal_names_are_listed():
    with pytest.raises(ValueError, match="'speed' unknown"):
        ch07.similarity_tables(columns=("delta", "speed"))
    with pytest.raises(ValueError, match="signal names among"):
        ch07.run_signals(load_run("Larry", 1), ("nope",))


def test_k_and_step_limits_are_checked():
    with pytest.raises(ValueError, match="positive integer"):
        ch04.resolve_k("Larry", "a")
    with pytest.raises(ValueError, match="positive integer"):
        ch04.fit_model("Larry", "Ck", 0)
    assert ch04.resolve_k("Larry", 4) == 4
    road = roads.s_curve(100.0)
    assert steps_to_drive(road) == int(np.ceil(road.drive_length / 5.0 / 0.02))
    with pytest.raises(TypeError, match="Road"):
        steps_to_drive("road #5")
