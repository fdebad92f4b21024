"""The package docstrings name every module, so that a reader finds each concept from the top
(``help(hcs_lib)``) and a new module cannot hide (issue 29)."""
from __future__ import annotations

import re
from pathlib import Path

import pytest

import hcs_lib
import hcs_lib.experiments

ROOT = Path(hcs_lib.__file__).resolve().parent


def _modules():
    out = []
    for p in sorted(ROOT.rglob("*.py")):
        rel = p.relative_to(ROOT).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        if parts:
            out.append(".".join(parts))
    return out


def _named(doc: str, dotted: str) -> bool:
    return re.search(r"hcs_lib\." + re.escape(dotted) + r"(?!\w)", doc) is not None


def test_modules_are_found():
    mods = _modules()
    assert {"plant.sim", "learning.hybrid", "validation.monitor", "experiments.ch09",
            "experiments.verdicts.scoreboard"} <= set(mods)


@pytest.mark.parametrize("dotted", _modules())
def test_the_package_docstring_names_every_module(dotted):
    assert _named(hcs_lib.__doc__, dotted), f"hcs_lib/__init__.py's docstring does not name hcs_lib.{dotted}"


@pytest.mark.parametrize("name", sorted(p.stem for p in (ROOT / "experiments").glob("*.py") if p.stem != "__init__"))
def test_the_experiments_docstring_names_every_chapter_module(name):
    doc = hcs_lib.experiments.__doc__
    assert re.search(r"(?<![\w])\.?" + re.escape(name) + r"(?!\w)", doc), \
        f"hcs_lib/experiments/__init__.py's docstring does not name {name}"
