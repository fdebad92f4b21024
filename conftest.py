"""Let pytest (with nbval) collect the jupytext MyST chapters in chapters/ as notebooks.

Quick mode is switched on here, before anything imports hcs_lib.  The kernel runs
in chapters/, as in the book build.
"""
import os
from pathlib import Path

os.environ.setdefault("HCS_QUICK", "1")

import matplotlib  # noqa: E402

# Agg in this process only: the chapters' kernels keep ipykernel's inline backend, so that nbval
# records their figures (the quick build renders the notebooks nbval executed)
matplotlib.use("Agg")

import jupytext  # noqa: E402
import nbval.plugin as _nbval  # noqa: E402
import pytest  # noqa: E402
from hypothesis import settings  # noqa: E402

# The property tests draw the same examples on every run ("derandomize"), so a test run's verdict is
# a function of the code, never of the draw; HYPOTHESIS_PROFILE=explore draws fresh examples each run
# (add any failure it finds as an @example).
settings.register_profile("book", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "book"))


class JupytextNotebook(_nbval.IPyNbFile):
    """An nbval notebook item read from a jupytext MyST markdown file.

    Its kernel computes in its own process (``HCS_JOBS=1``, unless the caller set HCS_JOBS): the test
    workers already run two chapters at once, and a pool of two processes inside each chapter made
    Chapter 4's quick run cost 109 CPU-s against 74 on a fresh clone (every pool process compiles the
    kernels again, and starts).  Only the kernel gets it: the test files' own calls keep their pools.
    """

    def setup(self):
        had = os.environ.get("HCS_JOBS")
        os.environ.setdefault("HCS_JOBS", "1")
        try:
            super().setup()                  # starts the kernel, which copies this environment
        finally:
            if had is None:
                del os.environ["HCS_JOBS"]

    def collect(self):
        original = _nbval.nbformat.read
        _nbval.nbformat.read = lambda fp, as_version=4: jupytext.read(str(fp))
        try:
            yield from super().collect()
        finally:
            _nbval.nbformat.read = original


def pytest_collect_file(file_path, parent):
    if file_path.suffix == ".md" and file_path.parent.name == "chapters":
        return JupytextNotebook.from_parent(parent, path=file_path)
    return None


# --- Each chapter executed once in make test ----------------------------------------------------
# With HCS_EXECUTED_DIR set (make test), every chapter whose cells all passed nbval is written there
# as an executed notebook (.ipynb, outputs and all), and the strict quick build renders those
# instead of executing every chapter a second time (scripts/build_quick.py).  nbval keeps each
# cell's outputs on its test item (``test_outputs``); nothing here changes what nbval checks.
_EXECUTED: dict = {}


def _notebook_record(item):
    return _EXECUTED.setdefault(item.parent.nodeid, {"file": item.parent, "cells": 0, "failed": False, "seconds": 0.0})


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    if not os.environ.get("HCS_EXECUTED_DIR") or not isinstance(item, _nbval.IPyNbCell):
        return
    report = outcome.get_result()
    rec = _notebook_record(item)
    if report.when == "call":
        rec["seconds"] += call.duration
        if report.passed:
            rec["cells"] += 1
            outs = list(getattr(item, "test_outputs", []) or [])
            if _quiet(item.cell.source):
                outs = [o for o in outs if o.get("output_type") != "execute_result"]
            item.cell.outputs = outs
            item.cell.execution_count = rec["cells"]
        else:
            rec["failed"] = True
    elif report.failed:                 # setup or teardown
        rec["failed"] = True


#: Chapters that read each other's cached results run in this order, on one worker (each would
#: otherwise compute the others' results itself); every other chapter runs alone, on whichever worker
#: is free, before the test files; Chapter 9, whose scoreboard reads the records every other chapter
#: writes as it runs, waits until all of them have run.
CHAIN = ("chapters/ch04_continuous_hcs.md", "chapters/ch05_discontinuous_hcs.md", "chapters/ch08_human_to_model.md")
LAST = "chapters/ch09_conclusion.md"
#: The test files that take longest (5-40 s each in a fresh-clone make test on 2 cores, slowest first), handed
#: out before the others, so that the last units either worker takes are short.
SLOW_TESTS = ("tests/test_executor.py", "tests/test_build_survives.py", "tests/test_cache.py",
              "tests/test_parameters_and_errors.py", "tests/test_recorder.py", "tests/test_notebook_route.py",
              "tests/test_mlp_torch_oracle.py", "tests/test_compare_builds.py", "tests/test_cache_keys.py",
              "tests/test_baum_welch_kernel.py", "tests/test_hybrid.py", "tests/test_variables.py", "tests/test_hmm.py")


def _quick_seconds() -> dict:
    """Each chapter's cell time in the last quick run (book/timings.json), for the order of the chapters."""
    import json

    try:
        timings = json.loads((Path(__file__).parent / "book" / "timings.json").read_text())
        return dict(timings["builds"]["quick"]["pages"])
    except (OSError, ValueError, KeyError):
        return {}


def pytest_xdist_make_scheduler(config, log):
    """With pytest-xdist (``make test`` runs ``pytest -n 2 --dist loadfile``): each test file on one
    worker (its module fixtures are built once), the chapters spread over the workers as :data:`CHAIN`
    and :data:`LAST` say, the chapters first (the longest work), then the test files, :data:`SLOW_TESTS` first."""
    from xdist.scheduler import LoadFileScheduling

    class ChaptersFirst(LoadFileScheduling):
        def _split_scope(self, nodeid):
            path = nodeid.split("::", 1)[0]
            return "chapters/chain" if path in CHAIN else path

        def _chapters_done(self, node) -> bool:
            """Whether Chapter 9 may go to ``node``: every other chapter has run, or runs on ``node`` before
            it (a worker runs what it is sent in order; it runs its last item only once it is sent more
            work or told to stop, so a chapter pending on ``node`` itself must not hold Chapter 9 back)."""
            if any(k.startswith("chapters/") and k != LAST for k in self.workqueue):
                return False
            return all(all(unit.values()) for other, work in self.assigned_work.items() if other is not node
                       for scope, unit in work.items() if scope.startswith("chapters/"))

        def _assign_work_unit(self, node):
            for scope in self.workqueue:
                if scope != LAST or self._chapters_done(node):
                    break
            else:
                return                           # only Chapter 9 is left, and a chapter still runs
            work_unit = self.workqueue.pop(scope)
            self.assigned_work.setdefault(node, {})[scope] = work_unit
            collection = self.registered_collections[node]
            node.send_runtest_some([collection.index(n) for n, done in work_unit.items() if not done])

        def _reschedule(self, node):
            if node.shutting_down:
                return
            if not self.workqueue:
                node.shutdown()
                return
            if self._pending_of(self.assigned_work[node]) <= 2:
                self._assign_work_unit(node)

        def mark_test_complete(self, node, item_index, duration=0):
            super().mark_test_complete(node, item_index, duration)
            for other in self.nodes:              # a worker left waiting for Chapter 9 may go on now
                if other is not node:
                    self._reschedule(other)

        def schedule(self):
            if self.collection is None and self._check_nodes_have_same_collection():
                order = list(next(iter(self.registered_collections.values())))
                scopes = {}
                for nodeid in order:
                    scopes.setdefault(self._split_scope(nodeid), {})[nodeid] = False
                cost = _quick_seconds()

                def rank(sc):
                    # the chain, the other chapters (longest first), Chapter 9 (as soon as the others have run,
                    # beside the tests, not after them), the slow test files, the other test files: the last
                    # units handed out are short ones, so that neither worker waits long for the other
                    if sc == "chapters/chain":
                        return (0, 0.0)
                    if sc == LAST:
                        return (2, 0.0)
                    if sc.startswith("chapters/"):
                        return (1, -cost.get(Path(sc).stem, 0.0))
                    return (3, SLOW_TESTS.index(sc) if sc in SLOW_TESTS else len(SLOW_TESTS))

                for sc in sorted(scopes, key=rank):   # sorted is stable: the collection's order within a rank
                    self.workqueue[sc] = scopes[sc]
                self.collection = order
                for node in self.nodes:
                    self._assign_work_unit(node)
                for node in self.nodes:
                    self._reschedule(node)
                return
            super().schedule()

    if config.getoption("dist") == "loadfile":
        return ChaptersFirst(config, log)
    return None


def _quiet(source: str) -> bool:
    """IPython's rule for a cell whose result is not displayed: its last line ends with ";" (nbval runs
    cells without storing history, so IPython cannot apply it there)."""
    lines = [ln.split("#")[0].rstrip() for ln in source.rstrip().splitlines()]
    lines = [ln for ln in lines if ln]
    return bool(lines) and lines[-1].endswith(";")


def pytest_sessionfinish(session, exitstatus):
    out = os.environ.get("HCS_EXECUTED_DIR")
    if not out:
        return
    import json
    from pathlib import Path

    import nbformat

    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    for rec in _EXECUTED.values():
        nbfile = rec["file"]
        name = Path(str(nbfile.fspath)).stem
        n_code = sum(c.cell_type == "code" for c in nbfile.nb.cells)
        target = folder / f"{name}.ipynb"
        if rec["failed"] or rec["cells"] != n_code:
            target.unlink(missing_ok=True)      # a chapter that did not pass is not rendered
            continue
        nbformat.write(nbfile.nb, str(target))
        (folder / f"{name}.json").write_text(json.dumps({"seconds": round(rec["seconds"], 2), "cells": n_code}))
