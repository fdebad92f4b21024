"""Chapter 7 machinery: protocol bookkeeping, DTW, maneuvers, practice."""
import numpy as np
import pytest

from hcs_lib import _config
from hcs_lib.experiments import ch07 as C
from hcs_lib.plant import roads, subjects
from hcs_lib.plant.roads import Road, Segment


@pytest.fixture(autouse=True)
def tmp_cache(tmp_path, monkeypatch):
    monkeypatch.setattr(_config, "CACHE_DIR", tmp_path / "cache")


def test_row_index_order_matches_thesis_tables():
    rows = C.row_index(1)
    assert rows[:4] == [(0, 2), (0, 3), (1, 2), (1, 3)]
    assert len(rows) == 12 and all(j != 1 for _, j in rows)


def test_count_correct_and_discrimination():
    t = np.full((3, 12, 6), 0.1)
    for kk, k in enumerate((1, 2, 3)):
        for r, (i, _) in enumerate(C.row_index(k)):
            t[kk, r, i] = 0.9
    assert C.count_correct(t) == 36
    t[0, 0, 1] = 0.95                              # one row now prefers subject 2
    assert C.count_correct(t) == 35
    assert C.count_correct(-t, larger_is_better=False) == 35
    delta, D = C.discrimination(t)
    assert delta[0, 0] == pytest.approx(0.95 / 0.9)
    assert delta[1, 0] == pytest.approx(0.1 / 0.9)
    assert D == pytest.approx(-np.log10(delta.mean()))              # eq 7-36, base 10 (deviation 24)


def brute_dtw(a, b):
    n, m = len(a), len(b)
    D = np.full((n + 1, m + 1), np.inf)
    D[0, 0] = 0
    for i in range(1, n + 1):
        for j in range(1, m + 1):
            D[i, j] = np.linalg.norm(a[i - 1] - b[j - 1]) + min(D[i - 1, j], D[i, j - 1], D[i - 1, j - 1])
    return D[n, m]


def test_dtw_against_brute_force():
    rng = np.random.default_rng(0)
    for n, m in ((5, 7), (12, 9), (1, 4)):
        a, b = rng.normal(size=(n, 3)), rng.normal(size=(m, 3))
        assert C.dtw_distance(a, b) == pytest.approx(brute_dtw(a, b), rel=1e-12)
    x = rng.normal(size=(20, 2))
    assert C.dtw_distance(x, x) == 0.0
    assert C.dtw_distance(x, np.repeat(x, 2, axis=0)) == pytest.approx(0.0)   # warping absorbs repetition
    with pytest.raises(ValueError):
        C.dtw_distance(np.zeros((3, 2)), np.zeros((3, 3)))


def test_maneuver_segments_follow_curvature():
    road = Road([Segment("S", 100.0), Segment("C", 100.0, 100.0, -1.0), Segment("S", 100.0),
                 Segment("C", 150.0, 150.0, 1.0), Segment("S", 200.0)])
    s = np.arange(0, 640, 0.5)
    p = road.position(s)

    class R:
        x, y = p[:, 0], p[:, 1]

    left, right = C.maneuver_segments(R, road)
    assert len(left) == 1 and len(right) == 1
    (a, b), (c, d) = left[0], right[0]
    assert s[a] == pytest.approx(100, abs=1) and s[b - 1] == pytest.approx(200, abs=1)
    assert s[c] == pytest.approx(300, abs=1) and s[d - 1] == pytest.approx(450, abs=1)


def test_practice_slows_groucho_and_defaults_to_appendix_a():
    road = roads.make_road(1, 3000.0)
    seed = subjects.run_seed("Groucho", 1, 5)
    full = subjects.drive_subject("Groucho", road, seed)
    same = subjects.drive_subject("Groucho", road, seed, practice=1.0)
    novice = subjects.drive_subject("Groucho", road, seed, practice=0.0)
    np.testing.assert_array_equal(full["phi"], same["phi"])
    assert novice["t"][-1] > full["t"][-1]                 # slower over the same road
    assert subjects.SUBJECTS["Larry"].at_practice(0.0) == subjects.SUBJECTS["Larry"]   # no gap, no drift
    with pytest.raises(ValueError):
        subjects.drive_subject("Groucho", road, seed, practice=1.5)


def test_similarity_tables_shape_and_cache():
    t = C.similarity_tables(trial=0, seed=0, columns=("phi",), n_symbols=8, n_states=2)
    assert t["sigma"].shape == (3, 12, 6) and t["one_sided"].shape == (3, 12, 6)
    # sigma <= 1 holds only for globally optimal models (eq 6-19), so only positivity is certain
    assert np.all(np.isfinite(t["sigma"])) and np.all(t["sigma"] > 0)
    again = C.similarity_tables(trial=0, seed=0, columns=("phi",), n_symbols=8, n_states=2)
    np.testing.assert_array_equal(again["sigma"], t["sigma"])


def test_the_transcribed_chapter_7_tables_give_the_counts_the_thesis_states():
    """Tables 7-1..7-9 and 7-17..7-19 as transcribed into hcs_lib.thesis classify as many runs
    correctly as the thesis's text says they do, and span its stated sigma_s range; their
    Delta_sigma (eq 7-36, base-10 log) is the thesis's 0.345 to the three digits printed."""
    from hcs_lib import thesis
    from hcs_lib.experiments import ch07

    tables = {m: np.array([thesis.CH7_TABLES[m][k] for k in (1, 2, 3)]) for m in thesis.CH7_TABLES}
    assert all(t.shape == (3, 12, 6) for t in tables.values())
    counts = {"sigma": "sigma (Tables 7-1..7-3)", "zeta": "Bayes, zeta (Tables 7-4..7-6)",
              "sigma_s": "spectral (Tables 7-7..7-9)", "one_sided": "one-sided (Tables 7-17..7-19)"}
    for m, key in counts.items():
        assert ch07.count_correct(tables[m]) == thesis.CH7_COUNTS[key][0], m
    assert (tables["sigma_s"].min(), tables["sigma_s"].max()) == thesis.CH7_SIGMA_S_RANGE
    ds = ch07.discrimination(tables["sigma"])[1]
    assert abs(ds - thesis.CH7_DELTA_SIGMA["preprocessed (7-6)"]) < 0.005, ds
