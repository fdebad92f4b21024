"""Plot styling and table formatting shared by the chapters (plumbing, not science)."""
from __future__ import annotations

import html
import re

import matplotlib as mpl
import matplotlib.pyplot as plt
import numpy as np

__all__ = ["style", "Table", "best_in_row", "subject_colors", "plot_run", "glue", "number_or"]

SUBJECT_COLORS = {"Larry": "#1f77b4", "Curly": "#ff7f0e", "Moe": "#2ca02c",
                  "Groucho": "#d62728", "Harpo": "#9467bd", "Zeppo": "#8c564b"}


def subject_colors() -> dict:
    return dict(SUBJECT_COLORS)


def style() -> None:
    """The book's figure style."""
    mpl.rcParams.update({
        "figure.figsize": (7.5, 3.6), "figure.dpi": 100, "savefig.dpi": 120,
        "axes.grid": True, "grid.alpha": 0.3, "axes.spines.top": False, "axes.spines.right": False,
        "font.size": 10, "axes.titlesize": 10, "legend.fontsize": 9.5, "legend.frameon": False,
    })


class Table:
    """A small HTML table for notebooks: ``Table(columns, rows, caption)``.

    ``rows`` are sequences of cells; floats are formatted with ``fmt`` (a
    format spec or one per column); ``highlight`` is a set of (row, col)
    cells shown in bold.  ``thesis``: the thesis's printed value of each cell, rows of the
    same shape (None or NaN where the thesis has none), shown beside ours as "ours (thesis)"
    in the same cell.  A column of numbers is right-aligned with tabular figures, a column
    of words left-aligned and wrapped (the book's stylesheet, ``_static/hcs-tables.css``).
    """

    def __init__(self, columns, rows, caption: str = "", fmt=".3g", highlight=(), thesis=None, thesis_fmt=None):
        self.columns = list(columns)
        self.rows = [list(r) for r in rows]
        if any(len(r) != len(self.columns) for r in self.rows):
            raise ValueError("every row must have one cell per column")
        self.caption = caption
        self.fmt = fmt if isinstance(fmt, (list, tuple)) else [fmt] * len(self.columns)
        if len(self.fmt) != len(self.columns):
            raise ValueError("fmt must be one format spec or one per column")
        self.highlight = set(highlight)
        self.thesis = None if thesis is None else [list(r) for r in thesis]
        self.thesis_fmt = None if thesis_fmt is None else list(thesis_fmt) if isinstance(thesis_fmt, (list, tuple)) \
            else [thesis_fmt] * len(self.columns)
        if self.thesis_fmt is not None and len(self.thesis_fmt) != len(self.columns):
            raise ValueError("thesis_fmt must be one format spec or one per column")
        if self.thesis is not None and (len(self.thesis) != len(self.rows)
                                        or any(len(t) != len(r) for t, r in zip(self.thesis, self.rows))):
            raise ValueError("thesis must have one value (or None) per cell of rows")

    def _cell(self, v, j, escape: bool = True, fmt=None):
        if isinstance(v, (float, np.floating)):
            spec = (fmt or self.fmt)[j]
            spec = ".3g" if spec == "s" else spec                   # a number in a column of text
            return "—" if not np.isfinite(v) else format(float(v), spec)
        return html.escape(str(v)) if escape else str(v)

    def _thesis(self, i, j):
        """The thesis's value of cell (i, j) as text, or "" where it has none."""
        if self.thesis is None:
            return ""
        t = self.thesis[i][j]
        if t is None or (isinstance(t, (float, np.floating)) and not np.isfinite(t)):
            return ""
        return self._cell(t, j, fmt=self.thesis_fmt)

    def _numeric(self, j) -> bool:
        """Whether column ``j`` holds numbers (a number, or its text such as "0.43 ± 0.02")."""
        cells = [self._cell(r[j], j) for r in self.rows]
        return bool(cells) and all(_NUMBER.fullmatch(c) for c in cells if c not in ("", "—"))

    def _repr_html_(self):
        num = [self._numeric(j) for j in range(len(self.columns))]
        cls = [' class="num"' if n else "" for n in num]
        head = "".join(f"<th{cls[j]}>{html.escape(str(c))}</th>" for j, c in enumerate(self.columns))
        body = []
        for i, r in enumerate(self.rows):
            cells = []
            for j, v in enumerate(r):
                txt, th = self._cell(v, j), self._thesis(i, j)
                if (i, j) in self.highlight:
                    txt = f"<b>{txt}</b>"
                if th:
                    txt += f' <span class="thesis">({th})</span>'
                cells.append(f"<td{cls[j]}>{txt}</td>")
            body.append("<tr>" + "".join(cells) + "</tr>")
        # the caption above the table at the width of the text, not squeezed to a narrow table's; the
        # figure scrolls sideways when the table is wider than the page
        cap = f"<figcaption>{html.escape(self.caption)}</figcaption>" if self.caption else ""
        wide = " full-width" if self.width_px() > TEXT_COLUMN_PX else ""
        return (f'<figure class="hcs-table{wide}">{cap}<table><thead><tr>{head}</tr></thead>'
                f"<tbody>{''.join(body)}</tbody></table></figure>")

    def width_px(self) -> float:
        """About how wide the table renders (px, the book's stylesheet): a wider one is marked
        ``full-width`` and may use the margin, as the theme's full-width cells do."""
        num = [self._numeric(j) for j in range(len(self.columns))]
        total = 0.0
        for j, c in enumerate(self.columns):
            cells = [self._cell(r[j], j, escape=False) for r in self.rows]
            cells += [self._thesis(i, j) for i in range(len(self.rows))]
            longest = max([len(t) for t in cells] + [0])
            if not num[j]:                     # words wrap: at most 28em
                longest = min(longest, 52)
            # a header wraps between words, so its longest word is the column's least width (bold: a bit wider)
            longest = max(longest, 1.1 * max((len(w) for w in str(c).split()), default=0))
            total += longest * _CHAR_PX + _PAD_PX
        return total

    def __repr__(self):
        w = [max(len(str(c)), 8) for c in self.columns]
        lines = ["  ".join(str(c).rjust(n) for c, n in zip(self.columns, w))]
        for i, r in enumerate(self.rows):
            txt = []
            for j, v in enumerate(r):
                th = self._thesis(i, j)
                txt.append(self._cell(v, j, escape=False) + (f" ({th})" if th else ""))
            lines.append("  ".join(t.rjust(n) for t, n in zip(txt, w)))
        return (self.caption + "\n" if self.caption else "") + "\n".join(lines)


#: The text column's width (px) at 1280 px, the width of a character of a table (0.85 em) and a cell's
#: padding: the estimate of :meth:`Table.width_px`.
TEXT_COLUMN_PX, _CHAR_PX, _PAD_PX = 680, 7.4, 20

#: The text of a number as a table shows it: a value, a signed one, a percentage, a mean ± spread,
#: an interval, "n of m", with units of a few letters, and a count or label in brackets after it
#: ("0.000 (3)": the value and the subject or run it belongs to).
_NUMBER = re.compile(r"[-+−]?[\d.,]+(e[-+]?\d+)?\s*(%|[a-zA-Z/]{1,5})?"
                     r"(\s*(±|of|/|to|–)\s*[-+−]?[\d.,]+(e[-+]?\d+)?\s*(%|[a-zA-Z/]{1,5})?)*"
                     r"(\s*\[[-+−]?[\d.,]+(e[-+]?\d+)?,\s*[-+−]?[\d.,]+(e[-+]?\d+)?\]\s*(%|[a-zA-Z/]{1,5})?)?"
                     r"(\s*\(\w{1,8}\))?")


def best_in_row(values, rows, columns, caption: str = "", fmt: str = ".3f", larger_is_better: bool = True,
                thesis=None, corner: str = "", thesis_fmt: str = ".3f") -> Table:
    """A (rows x columns) table of numbers with each row's best cell in bold (Chapter 7's tables).

    ``rows``, ``columns``: the labels; ``thesis``: the thesis's value of each cell, the same shape as
    ``values`` (shown beside ours in the cell, as :class:`Table` does); ``corner``: the label of the
    label column; ``thesis_fmt``: how the thesis's values print (its tables have three decimals).
    """
    values = np.asarray(values, dtype=float)
    if values.shape != (len(rows), len(columns)):
        raise ValueError(f"values must be ({len(rows)}, {len(columns)}), one per row and column label, "
                         f"got shape {values.shape}")
    best = values.argmax(axis=1) if larger_is_better else values.argmin(axis=1)
    th = None
    if thesis is not None:
        thesis = np.asarray(thesis, dtype=float)
        if thesis.shape != values.shape:
            raise ValueError(f"thesis must have the values' shape {values.shape}, got {thesis.shape}")
        th = [[None] + list(r) for r in thesis]
    return Table([corner] + list(columns), [[lab] + list(v) for lab, v in zip(rows, values)], caption=caption,
                 fmt=["s"] + [fmt] * len(columns), highlight={(r, int(b) + 1) for r, b in enumerate(best)},
                 thesis=th, thesis_fmt=None if th is None else ["s"] + [thesis_fmt] * len(columns))


def number_or(value, fmt: str, words: str) -> str:
    """``value`` formatted with ``fmt``, or ``words`` (e.g. "never") where it is not a finite number:
    prose never shows "nan"."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        return words
    return format(x, fmt) if np.isfinite(x) else words


def plot_run(run, title: str = "", color: str = "C0"):
    """The four panels of Figs A-1..A-18: v (mi/h), d_xi (m), delta (rad), phi (kN) against time."""
    from .plant.runs import MPS_TO_MPH

    fig, axes = plt.subplots(4, 1, figsize=(7.5, 6.2), sharex=True)
    t = run.t
    panels = [(run.speed * MPS_TO_MPH, "v (mi/h)"), (run.d_xi, r"$d_\xi$ (m)"),
              (run.delta, r"$\delta$ (rad)"), (run.phi / 1000.0, r"$\phi$ (kN)")]
    for ax, (y, lab) in zip(axes, panels):
        ax.plot(t, y, lw=0.6, color=color)
        ax.set_ylabel(lab)
    axes[1].axhline(5, color="k", lw=0.5, ls=":")
    axes[1].axhline(-5, color="k", lw=0.5, ls=":")
    axes[-1].set_xlabel("time (s)")
    if title:
        axes[0].set_title(title)
    fig.tight_layout()
    return fig


def glue(name: str, value, display: bool = False):
    """``myst_nb.glue`` for numbers: NumPy scalars become Python numbers so that
    ``{glue:text}`name:.2f``` formats them."""
    from myst_nb import glue as _glue

    if isinstance(value, np.generic):
        value = value.item()
    return _glue(name, value, display=display)
