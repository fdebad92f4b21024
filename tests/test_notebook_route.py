"""The notebook route of the README: a chapter opens in JupyterLab as a notebook and its first cells run.

JupyterLab opens a chapter's ``.md`` through jupytext ("Open With -> Notebook"), so what must hold is
that every chapter converts to a valid notebook with a Python kernel, that the conversion's command
line works, that JupyterLab has jupytext's extension, and that a converted chapter executes.
"""
import os
import subprocess
import sys
from pathlib import Path

import jupytext
import nbclient
import nbformat
import pytest

ROOT = Path(__file__).resolve().parent.parent
CHAPTERS = sorted((ROOT / "chapters").glob("*.md"))


def test_there_are_chapters():
    assert len(CHAPTERS) >= 11, [p.name for p in CHAPTERS]


@pytest.mark.parametrize("path", CHAPTERS, ids=lambda p: p.stem)
def test_chapter_converts_to_a_valid_notebook_with_a_python_kernel(path):
    nb = jupytext.read(path)
    nb = nbformat.reads(jupytext.writes(nb, fmt="ipynb"), as_version=4)
    nbformat.validate(nb)                                    # raises ValidationError if invalid
    assert nb.metadata["kernelspec"]["name"] == "python3"
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code, f"{path.name} has no code cells"
    assert code[0].source.lstrip().startswith(("import", "from")), "the first code cell should hold the imports"
    # an exercise's solution is gated: its code cells lie between solution-start and solution-end markdown cells
    md = "\n".join(c.source for c in nb.cells if c.cell_type == "markdown")
    assert md.count("{solution-start}") == md.count("{solution-end}") >= 2, path.name
    assert "{exercise}" in md and "What you will learn" in md, path.name


def test_jupytext_command_line_writes_a_valid_ipynb(tmp_path):
    jt = Path(sys.executable).with_name("jupytext")
    out = tmp_path / "ch01.ipynb"
    subprocess.run([str(jt), "--to", "ipynb", "--output", str(out), str(ROOT / "chapters" / "ch01_introduction.md")],
                   check=True, capture_output=True)
    nbformat.validate(nbformat.read(out, as_version=4))


def test_jupyterlab_has_the_jupytext_extension():
    pytest.importorskip("jupyterlab")
    ext = Path(sys.prefix) / "share" / "jupyter" / "labextensions" / "jupyterlab-jupytext"
    assert (ext / "package.json").is_file(), f"no jupytext extension for JupyterLab under {ext.parent}"


def test_first_cells_of_a_converted_chapter_run(tmp_path):
    from hcs_lib.plant.subjects import SUBJECT_NAMES

    nb = jupytext.read(ROOT / "chapters" / "ch01_introduction.md")
    nb.cells = [c for c in nb.cells if c.cell_type == "code"][:4]      # imports, parameters, runs, Fig. 1-1
    nb.cells.append(nbformat.v4.new_code_cell("print(calm, busy)"))
    env_before = os.environ.get("HCS_QUICK")
    os.environ["HCS_QUICK"] = "1"                                       # the kernel inherits quick mode
    try:
        nbclient.NotebookClient(nb, timeout=600, kernel_name="python3",
                                resources={"metadata": {"path": str(ROOT / "chapters")}}).execute()
    finally:
        if env_before is None:
            os.environ.pop("HCS_QUICK", None)
        else:
            os.environ["HCS_QUICK"] = env_before
    errors = [o for c in nb.cells for o in c.outputs if o.output_type == "error"]
    assert not errors, errors
    printed = "".join(o.get("text", "") for o in nb.cells[-1].outputs).split()
    assert len(printed) == 2 and set(printed) <= set(SUBJECT_NAMES) and printed[0] != printed[1], printed
