"""Let pytest (with nbval) collect the jupytext MyST chapters in chapters/ as notebooks.

Quick mode is switched on here, before anything imports hcs_lib.  The kernel runs
in chapters/, as in the book build.
"""
import os

os.environ.setdefault("HCS_QUICK", "1")
os.environ.setdefault("MPLBACKEND", "Agg")

import jupytext  # noqa: E402
import nbval.plugin as _nbval  # noqa: E402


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
