"""What a reader's browser gets: the table helper's HTML and the offline check of built pages."""
import importlib.util
from pathlib import Path

import numpy as np
import pytest

from hcs_lib.plotting import Table, number_or

_spec = importlib.util.spec_from_file_location("check_html", Path(__file__).parents[1] / "scripts" / "check_html.py")
check_html = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(check_html)


def test_table_html_has_caption_header_cells_and_bold_highlights():
    t = Table(["run", "σ", "n"], [["X(1,2) <Cq>", 0.12345, 7], ["X(3,1)", np.float64(np.nan), 8]],
              caption="A & B", fmt=["s", ".3f", "d"], highlight={(0, 1)})
    html = t._repr_html_()
    assert html.startswith('<figure class="hcs-table"><figcaption>A &amp; B</figcaption><table><thead><tr>'
                           '<th>run</th><th class="num">σ</th><th class="num">n</th>')
    assert html.endswith("</table></figure>")
    # escaped, formatted, bold; words left-aligned, numbers marked for the right
    assert '<td>X(1,2) &lt;Cq&gt;</td><td class="num"><b>0.123</b></td><td class="num">7</td>' in html
    assert '<td class="num">—</td>' in html                                         # a missing value, never "nan"
    assert html.count("<tr>") == 3


def test_table_columns_of_numbers_and_of_words():
    t = Table(["claim", "outcome", "σ", "interval", "count"],
              [["Ck beats Fk", "holds: 3.1 [2.4, 3.9]", "0.43 ± 0.02", "9 [2, 17] %", "3 of 4"],
               ["hybrid ≈ human", "fails", "—", "-1.2e-3 [-2e-3, 0.5]", "12"]], fmt="s")
    assert [t._numeric(j) for j in range(5)] == [False, False, True, True, True]


def test_table_shows_the_thesis_beside_ours_in_the_same_cell():
    t = Table(["who", "σ", "n"], [["Larry", 0.51, 3], ["Moe", 0.2, 4]], fmt=["s", ".2f", "d"],
              thesis=[[None, 0.4, None], [None, float("nan"), 5]])
    html = t._repr_html_()
    assert '<td class="num">0.51 <span class="thesis">(0.40)</span></td>' in html      # the thesis's, same format
    assert '<td class="num">0.20</td>' in html                                       # the thesis has none here
    assert '<td class="num">4 <span class="thesis">(5)</span></td>' in html
    assert "0.51 (0.40)" in repr(t)
    with pytest.raises(ValueError, match="one value"):
        Table(["a"], [[1]], thesis=[[1], [2]])


def test_number_or_gives_words_for_what_is_not_a_number():
    assert number_or(2.345, ".1f", "never") == "2.3"
    assert number_or(float("nan"), ".1f", "never") == "never"
    assert number_or(None, ".1f", "no drive kept the road") == "no drive kept the road"
    assert number_or(np.inf, ".0f", "never") == "never"


@pytest.mark.parametrize("sentence, problem", [
    ("<p>lost after nan s</p>", "a formatted NaN"),
    ("<p>delays (s) [nan nan]</p>", "a formatted NaN"),
    ("<p>the best subject is None here</p>", "a formatted None"),
    ("<p>the spread, , of the runs</p>", "an empty glue"),
    ("<p>Here the claim not judged in quick mode.</p>", "a verdict glued into a clause"),
    ('<div class="admonition"><p class="admonition-title">Run time</p></div>', "an empty box"),
])
def test_prose_check_finds_what_a_reader_would_trip_on(sentence, problem):
    assert {name for name, _ in check_html.prose_problems(f"<main>{sentence}</main>")} == {problem}


def test_prose_check_leaves_good_sentences_code_and_math_alone():
    page = """<main><p>None of them changes the result. Our verdict: not judged in quick mode.</p>
      <p>The claim is not judged in quick mode; it holds — not judged in quick mode.</p>
      <p>Switch flooring off (<code>rho=None</code>) and compare; scores past the end are NaN.</p>
      <p>The speed, <span class="math">\\(v_{ch}\\)</span>, peaks.</p>
      <div class="cell_input"><pre>x = float("nan")</pre></div>
      <div class="admonition"><p class="admonition-title">Run time</p><p>12 s</p></div></main>"""
    assert check_html.prose_problems(page) == []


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


_ext_spec = importlib.util.spec_from_file_location("chapter_numbers",
                                                   Path(__file__).parents[1] / "_ext" / "chapter_numbers.py")
chapter_numbers = importlib.util.module_from_spec(_ext_spec)
_ext_spec.loader.exec_module(chapter_numbers)


def test_exercises_are_renumbered_within_each_chapter():
    table = {"chapters/ch08_human_to_model": {"exercise": {"b": (23,), "a": (22,), "c": (24,)}, "figure": {"f": (3,)}},
             "chapters/appA_human_control_data": {"exercise": {"x": (34,)}},
             "book/intro": {"exercise": {"y": (1,)}}}
    changed = chapter_numbers.renumber(table)
    assert table["chapters/ch08_human_to_model"]["exercise"] == {"a": (8, 1), "b": (8, 2), "c": (8, 3)}
    assert table["chapters/ch08_human_to_model"]["figure"] == {"f": (3,)}        # other kinds left alone
    assert table["chapters/appA_human_control_data"]["exercise"] == {"x": ("A", 1)}
    assert table["book/intro"]["exercise"] == {"y": (1,)}                        # front matter: no chapter
    assert sorted(changed) == ["chapters/appA_human_control_data", "chapters/ch08_human_to_model"]
    assert chapter_numbers.renumber(table) == []                                  # a second pass changes nothing


def test_the_page_check_finds_exercises_counted_across_the_book():
    assert check_html.exercise_numbering("ch08_human_to_model.html", "Exercise 8.1 and Exercise 8.2") == []
    assert check_html.exercise_numbering("ch08_human_to_model.html", "Exercise 22, Exercise 7.1") == ["22", "7.1"]
    assert check_html.exercise_numbering("appC_your_driving.html", "Exercise C.1") == []
    assert check_html.exercise_numbering("intro.html", "Exercise 22") == []


def test_a_number_in_a_column_of_text_is_formatted_not_refused():
    t = Table(["what", "σ"], [["Larry", 0.5123]], fmt="s", thesis=[[None, 0.25]])
    assert '<td class="num">0.512 <span class="thesis">(0.25)</span></td>' in t._repr_html_()
    assert "0.512 (0.25)" in repr(t)


def test_best_in_row_bolds_each_rows_best_and_sets_the_thesis_beneath():
    from hcs_lib.plotting import best_in_row

    v = np.array([[0.9, 0.1, 0.2], [0.3, 0.25, 0.8]])
    t = best_in_row(v, ["r1", "r2"], ["a", "b", "c"], fmt=".6f", thesis=[[0.5, 0.6, 0.7], [0.1, 0.2, 0.3]])
    h = t._repr_html_()
    assert "<b>0.900000</b>" in h and "<b>0.800000</b>" in h and h.count("<b>") == 2
    assert '<span class="thesis">(0.600)</span>' in h          # the thesis's three decimals, not ours
    low = best_in_row(v, ["r1", "r2"], ["a", "b", "c"], larger_is_better=False)._repr_html_()
    assert "<b>0.100</b>" in low and "<b>0.250</b>" in low
    with pytest.raises(ValueError, match=r"values must be \(2, 2\)"):
        best_in_row(v, ["r1", "r2"], ["a", "b"])
    with pytest.raises(ValueError, match="thesis must have the values' shape"):
        best_in_row(v, ["r1", "r2"], ["a", "b", "c"], thesis=[[1, 2, 3]])


def test_a_table_wider_than_the_text_is_marked_full_width():
    narrow = Table(["who", "σ"], [["Larry", 0.5], ["Moe", 0.25]])
    assert narrow.width_px() < 200 and 'class="hcs-table"' in narrow._repr_html_()
    words = "a verdict sentence of some length that wraps in its column"
    wide = Table(["claim", "outcome", "evidence", "more evidence"], [[words, words, words, words]])
    assert wide.width_px() > 680 and 'class="hcs-table full-width"' in wide._repr_html_()
