"""The strict quick build of make test renders the chapters nbval executed (scripts/build_quick.py, conftest.py)."""
import importlib.util
from pathlib import Path

import nbformat
import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("build_quick", ROOT / "scripts" / "build_quick.py")
build_quick = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(build_quick)
_cspec = importlib.util.spec_from_file_location("book_conftest", ROOT / "conftest.py")


def test_the_quick_config_switches_execution_off_and_carries_the_banner():
    text = build_quick.quick_config("QUICK BANNER")
    assert 'execute_notebooks: "off"' in text and "execute_notebooks: force" not in text
    assert 'announcement: "QUICK BANNER"' in text
    assert "chapter_numbers: _ext" in text          # the copy keeps _ext beside its config


def test_a_chapter_without_its_executed_notebook_stops_the_build_with_its_name(tmp_path):
    chapters = sorted(p.stem for p in (ROOT / "chapters").glob("*.md"))
    for c in chapters[1:]:
        nbformat.write(nbformat.v4.new_notebook(), str(tmp_path / f"{c}.ipynb"))
    with pytest.raises(SystemExit, match=chapters[0]):
        build_quick.prepare(tmp_path, tmp_path / "src", None)


def test_prepare_puts_the_executed_chapters_in_a_copy_of_the_book(tmp_path):
    chapters = sorted(p.stem for p in (ROOT / "chapters").glob("*.md"))
    for c in chapters:
        nbformat.write(nbformat.v4.new_notebook(), str(tmp_path / f"{c}.ipynb"))
        (tmp_path / f"{c}.json").write_text('{"seconds": 1.5, "cells": 0}')
    times = build_quick.prepare(tmp_path, tmp_path / "src", None)
    assert [c for c, _ in times] == chapters and all(s == 1.5 for _, s in times)
    src = tmp_path / "src"
    assert sorted(p.stem for p in (src / "chapters").glob("*.ipynb")) == chapters
    assert not list((src / "chapters").glob("*.md"))
    assert (src / "_toc.yml").is_file() and (src / "book" / "references.bib").is_file()
    assert (src / "_ext" / "chapter_numbers.py").is_file()


@pytest.mark.parametrize("source, quiet", [("x = f()\nx", False), ("f();", True), ("f();  # a comment", True),
                                           ("a = 1\n\n", False), ("g(1);\n\n", True)])
def test_ipythons_semicolon_rule(source, quiet):
    conftest = importlib.util.module_from_spec(_cspec)
    _cspec.loader.exec_module(conftest)
    assert conftest._quiet(source) is quiet
