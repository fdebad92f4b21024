"""make test's scheduler (conftest.py): chapters spread over the workers, Chapter 9 after all of them (beside
the test files), the slowest test files first.

The scheduler is driven here as pytest-xdist drives it, with stand-in workers that behave as xdist's
do: each runs the items it is sent in order, and its last item only once it is sent more or told to
stop (a worker needs the next item to finish the last one's teardown).
"""
from __future__ import annotations

import types

import pytest
import xdist.scheduler.loadscope as loadscope

import conftest


class _Config:
    option = types.SimpleNamespace(loadscopereorder=False)

    def getoption(self, name, default=None):
        return {"dist": "loadfile"}.get(name, default)


class _Worker:
    def __init__(self, i):
        self.gateway = types.SimpleNamespace(id=f"gw{i}")
        self.sent, self.shutting_down = [], False

    def send_runtest_some(self, indices):
        self.sent += list(indices)

    def shutdown(self):
        self.shutting_down = True


def _run(collection, monkeypatch, n_workers=2, slow=()):
    """Every item's (worker, position in the global order) as the scheduler has them run."""
    monkeypatch.setattr(loadscope, "parse_tx_spec_config", lambda config: ["popen"] * n_workers)
    sched = conftest.pytest_xdist_make_scheduler(_Config(), None)
    workers = [_Worker(i) for i in range(n_workers)]
    for w in workers:
        sched.add_node(w)
    for w in workers:
        sched.add_node_collection(w, collection)
    sched.schedule()
    done, ran, tick = {w: 0 for w in workers}, {}, 0
    while True:
        moved = False
        for w in workers:
            if w.gateway.id in slow and tick % 3:          # a slower worker: one item every third tick
                continue
            if len(w.sent) - done[w] - (0 if w.shutting_down else 1) > 0:
                i = w.sent[done[w]]
                done[w] += 1
                ran[collection[i]] = (w.gateway.id, len(ran))
                sched.mark_test_complete(w, i)
                moved = True
        tick += 1
        if not moved and not any(len(w.sent) - done[w] - (0 if w.shutting_down else 1) > 0 for w in workers):
            if tick > 3 * len(collection) + 10:
                break
    return ran, workers


def _cells(page, n):
    return [f"chapters/{page}.md::Cell {i}" for i in range(n)]


@pytest.mark.parametrize("slow", [(), ("gw0",), ("gw1",)])
def test_chapter_9_runs_after_every_other_chapter_and_nothing_hangs(monkeypatch, slow):
    collection = (_cells("appA_human_control_data", 4) + _cells("ch03_cascade_ndekf", 9)
                  + _cells("ch04_continuous_hcs", 6) + _cells("ch05_discontinuous_hcs", 3)
                  + _cells("ch08_human_to_model", 3) + _cells("ch09_conclusion", 5)
                  + [f"tests/test_{x}.py::t{i}" for x in "abc" for i in range(4)])
    ran, workers = _run(collection, monkeypatch, slow=slow)
    assert set(ran) == set(collection), "every item runs"
    assert all(w.shutting_down for w in workers), "every worker is stopped at the end"
    first_9 = min(pos for item, (_, pos) in ran.items() if "ch09" in item)
    assert all(pos < first_9 for item, (_, pos) in ran.items() if item.startswith("chapters/") and "ch09" not in item)
    chain = [ran[i] for i in collection if any(c in i for c in ("ch04", "ch05", "ch08"))]
    assert len({w for w, _ in chain}) == 1 and [p for _, p in chain] == sorted(p for _, p in chain), \
        "Chapters 4, 5 and 8 run in order on one worker"
    assert len({w for item, (w, _) in ran.items() if item.startswith("chapters/")}) == 2, "both workers run chapters"


def test_chapter_9_runs_beside_the_test_files_not_after_them(monkeypatch):
    collection = (_cells("ch02_experimental_design", 3) + _cells("ch03_cascade_ndekf", 3) + _cells("ch09_conclusion", 3)
                  + [f"tests/test_{x}.py::t{i}" for x in "abcdef" for i in range(4)])
    ran, _ = _run(collection, monkeypatch)
    first_9 = min(pos for item, (_, pos) in ran.items() if "ch09" in item)
    after = sum(pos > first_9 for item, (_, pos) in ran.items() if item.startswith("tests/"))
    # each worker holds one test file it was sent while the chapters ran; the other four come after Chapter 9
    assert after >= 12, f"Chapter 9 starts once the other chapters are done: {after} of 24 test items after it"


def test_the_slow_test_files_are_handed_out_first(monkeypatch):
    slow = [f"{conftest.SLOW_TESTS[k]}::t{i}" for k in (2, 0) for i in range(3)]
    collection = _cells("ch01_introduction", 2) + [f"tests/test_a.py::t{i}" for i in range(3)] + slow
    ran, _ = _run(collection, monkeypatch, n_workers=1)
    order = [item.split("::")[0] for item in sorted(ran, key=lambda item: ran[item][1])]
    files = list(dict.fromkeys(order))
    assert files == ["chapters/ch01_introduction.md", conftest.SLOW_TESTS[0], conftest.SLOW_TESTS[2],
                     "tests/test_a.py"]


def test_chapter_9_alone_with_tests_runs_and_stops(monkeypatch):
    collection = _cells("ch09_conclusion", 3) + ["tests/test_a.py::t0", "tests/test_a.py::t1"]
    ran, workers = _run(collection, monkeypatch)
    assert set(ran) == set(collection) and all(w.shutting_down for w in workers)
