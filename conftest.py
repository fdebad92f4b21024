"""Let pytest (with nbval) collect the jupytext MyST chapters in chapters/ as notebooks.

Quick mode is switched on here, before anything imports hcs_lib.  The kernel runs
in chapters/, as in the book build.
"""
import os

os.environ.setdefault("HCS_QUICK", "1")
os.environ.setdefault("MPLBACKEND", "Agg")

import jupytext  # noqa: E402
import nbval.plugin as _nbval  # noqa: E402
from hypothesis import settings  # noqa: E402

# The property tests draw the same examples on every run ("derandomize"), so a test run's verdict is
# a function of the code, never of the draw; HYPOTHESIS_PROFILE=explore draws fresh examples each run
# (add any failure it finds as an @example).
settings.register_profile("book", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "book"))


class JupytextNotebook(_nbval.IPyNbFile):
    """An nbval notebook item read from a jupytext MyST markdown file."""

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
