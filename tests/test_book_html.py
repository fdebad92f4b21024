"""What a reader's browser gets: the table helper's HTML and the offline check of built pages."""
import importlib.util
from pathlib import Path

import numpy as np

from hcs_lib.plotting import Table

_spec = importlib.util.spec_from_file_location("check_html", Path(__file__).parents[1] / "scripts" / "check_html.py")
check_html = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(check_html)


def test_table_html_has_caption_header_cells_and_bold_highlights():
    t = Table(["run", "σ", "n"], [["X(1,2) <Cq>", 0.12345, 7], ["X(3,1)", np.float64(np.nan), 8]],
              caption="A & B", fmt=["s", ".3f", "d"], highlight={(0, 1)})
    html = t._repr_html_()
    assert html.startswith("<table><caption>A &amp; B</caption><thead><tr><th>run</th><th>σ</th><th>n</th>")
    assert "<td>X(1,2) &lt;Cq&gt;</td><td><b>0.123</b></td><td>7</td>" in html     # escaped, formatted, bold
    assert "<td>—</td>" in html                                                    # a missing value, never "nan"
    assert html.count("<tr>") == 3


def test_remote_loads_finds_network_scripts_and_stylesheets_only():
    page = """<script src="https://cdn.example.org/mathjax.js"></script>
              <script src="../_static/local.js"></script>
              <link rel="stylesheet" href="//fonts.example.org/a.css">
              <link rel="canonical" href="https://example.org/page.html">
              <a href="https://example.org">a link loads nothing</a>"""
    found = check_html.remote_loads(page)
    assert len(found) == 2 and "mathjax" in found[0] and "a.css" in found[1]


def test_check_reports_pages_without_the_banner(tmp_path):
    (tmp_path / "a.html").write_text("<p>BANNER</p>")
    (tmp_path / "b.html").write_text('<script src="http://x.org/y.js"></script>')
    (tmp_path / "index.html").write_text('<meta http-equiv="Refresh" content="0; url=a.html" />')
    problems = check_html.check(tmp_path, banner="BANNER")
    assert problems == ['b.html: loads from the network: <script src="http://x.org/y.js">',
                        "b.html: no quick-build banner"]
    assert check_html.check(tmp_path / "empty") == [f"no HTML pages under {tmp_path / 'empty'}"]
