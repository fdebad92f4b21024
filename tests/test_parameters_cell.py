"""Every chapter opens with one parameters cell that the rest of the chapter reads (issue 17).

The cell is tagged ``parameters`` (the tag papermill and jupytext know), follows the imports cell
closely, holds only plain assignments, each with a one-line comment, and every name it sets is
read further down the chapter: a parameter nothing reads would pretend to change something.
"""
import ast
import io
import re
import tokenize
from pathlib import Path

import jupytext
import pytest

ROOT = Path(__file__).resolve().parent.parent
CHAPTERS = sorted((ROOT / "chapters").glob("*.md"))


def _cells(path):
    return jupytext.read(path).cells


def _parameters(cells):
    return [i for i, c in enumerate(cells) if c.cell_type == "code" and "parameters" in c.metadata.get("tags", [])]


@pytest.mark.parametrize("path", CHAPTERS, ids=lambda p: p.stem)
def test_one_parameters_cell_near_the_top(path):
    cells = _cells(path)
    found = _parameters(cells)
    assert len(found) == 1, f"{path.name}: {len(found)} cells tagged parameters"
    i = found[0]
    code = [j for j, c in enumerate(cells) if c.cell_type == "code"]
    assert code.index(i) in (1, 2), \
        f"{path.name}: the parameters cell is code cell {code.index(i)}, not next to the imports"
    assert cells[i - 1].cell_type == "markdown" and cells[i - 1].source.strip(), \
        f"{path.name}: no sentence above the parameters cell says what changing them does"


@pytest.mark.parametrize("path", CHAPTERS, ids=lambda p: p.stem)
def test_parameters_are_commented_assignments_that_the_chapter_reads(path):
    cells = _cells(path)
    i = _parameters(cells)[0]
    src = cells[i].source
    tree = ast.parse(src)
    assert tree.body, f"{path.name}: empty parameters cell"
    commented = {tok.start[0] for tok in tokenize.generate_tokens(io.StringIO(src).readline)
                 if tok.type == tokenize.COMMENT}
    names = []
    for stmt in tree.body:
        assert isinstance(stmt, ast.Assign), \
            f"{path.name}: line {stmt.lineno} of the parameters cell is not an assignment"
        assert set(range(stmt.lineno, stmt.end_lineno + 1)) & commented, \
            f"{path.name}: parameter on line {stmt.lineno} has no comment"
        for target in stmt.targets:
            names += [n.id for n in ast.walk(target) if isinstance(n, ast.Name)]
    rest = "\n".join(c.source for c in cells[i + 1:] if c.cell_type == "code")
    unread = [n for n in names if not re.search(rf"\b{re.escape(n)}\b", rest)]
    assert not unread, f"{path.name}: parameters that no later code cell reads: {unread}"
