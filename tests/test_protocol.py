"""The chapters' modules build on each other through their results, not their insides (issue 29).

A chapter's experiment module may call an earlier chapter's documented functions (its cached
results, listed in that module's ``__all__``); every setting or helper two chapters share lives in
:mod:`hcs_lib.experiments.protocol`.  These tests walk the syntax tree of every chapter module and
fail on a borrowed constant or a private name.
"""
from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

import hcs_lib.experiments as E
from hcs_lib.experiments import encoding, protocol

ROOT = Path(E.__file__).resolve().parent
#: The modules that hold one chapter's experiments (or the reader's chapter's).
CHAPTERS = sorted(p.stem for p in ROOT.glob("*.py") if p.stem.startswith(("ch", "app")) or p.stem in ("reader",
                                                                                                       "compare"))


def _uses_of_other_chapters(name: str):
    """(other module, attribute, line) for every use of another chapter module's name in module ``name``."""
    tree = ast.parse((ROOT / f"{name}.py").read_text())
    aliases, uses = {}, []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            if node.module is None:                          # from . import ch04 [as C4]
                for a in node.names:
                    if a.name in CHAPTERS:
                        aliases[a.asname or a.name] = a.name
            elif node.module in CHAPTERS:                     # from .ch07 import SIGNALS
                uses += [(node.module, a.name, node.lineno) for a in node.names]
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in aliases:
            uses.append((aliases[node.value.id], node.attr, node.lineno))
    return uses


def test_the_chapter_modules_are_found():
    assert {"ch04", "ch05", "ch07", "ch08", "ch09", "reader"} <= set(CHAPTERS)


@pytest.mark.parametrize("name", CHAPTERS)
def test_a_chapter_uses_only_the_documented_functions_of_another(name):
    bad = []
    for other, attr, line in _uses_of_other_chapters(name):
        mod = importlib.import_module(f"hcs_lib.experiments.{other}")
        obj = getattr(mod, attr, None)
        documented = attr in getattr(mod, "__all__", ()) and not attr.startswith("_")
        if not documented or not callable(obj) or isinstance(obj, type):
            bad.append(f"{name}.py:{line} uses {other}.{attr}")
        elif getattr(obj, "__module__", "") == protocol.__name__:
            bad.append(f"{name}.py:{line} takes {other}.{attr} from {other}: import it from protocol")
    assert not bad, "a chapter reaches into another's insides or borrows its constants:\n" + "\n".join(bad)


def test_the_protocol_lists_what_it_holds():
    tree = ast.parse(Path(protocol.__file__).read_text())
    defined = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            defined.add(node.name)
        elif isinstance(node, ast.Assign):
            for t in node.targets:
                defined |= {e.id for e in (t.elts if isinstance(t, ast.Tuple) else [t]) if isinstance(e, ast.Name)}
    public = {n for n in defined if not n.startswith("_")}
    assert public == set(protocol.__all__), sorted(public ^ set(protocol.__all__))
    doc = protocol.__doc__
    missing = [n for n in protocol.__all__ if f"{n}`" not in doc]
    assert not missing, f"the protocol's docstring does not name {missing}"


def test_the_chapters_see_the_same_settings():
    from hcs_lib.experiments import ch04, ch07, ch08, ch09
    assert ch04.RUNS is protocol.RUNS and ch08.NAMES == tuple(protocol.RUNS) == ch09.NAMES
    assert ch04.SEEDS is protocol.TRAINING_SEEDS and ch08.N_REPS == len(protocol.TRAINING_SEEDS)
    assert ch07.SIGNALS is protocol.SIGNALS and ch08.compare is encoding.compare is ch09.compare


def test_the_protocol_needs_no_hmm():
    # a result's key holds every module its computation imports: Chapter 4's models must not hold the HMMs
    from hcs_lib._cache import module_closure
    hmm = {"hcs_lib.validation.hmm", "hcs_lib.validation.similarity", "hcs_lib.validation._kernels"}
    assert not [m for m in module_closure("hcs_lib.experiments.protocol") if m.startswith("hcs_lib.validation")]
    for name in ("hcs_lib.experiments.ch04", "hcs_lib.experiments.ch03", "hcs_lib.learning.hybrid"):
        assert not hmm & set(module_closure(name)), name
    assert hmm <= set(module_closure("hcs_lib.experiments.encoding"))     # the test can fail
