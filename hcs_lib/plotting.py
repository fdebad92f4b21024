"""Plot styling and table formatting shared by the chapters (plumbing, not science)."""
from __future__ import annotations

import html

import matplotlib as mpl
import matplotlib.pyplot as plt
import numpy as np

__all__ = ["style", "Table", "subject_colors", "plot_run", "glue"]

SUBJECT_COLORS = {"Larry": "#1f77b4", "Curly": "#ff7f0e", "Moe": "#2ca02c",
                  "Groucho": "#d62728", "Harpo": "#9467bd", "Zeppo": "#8c564b"}


def subject_colors() -> dict:
    return dict(SUBJECT_COLORS)


def style() -> None:
    """The book's figure style."""
    mpl.rcParams.update({
        "figure.figsize": (7.5, 3.6), "figure.dpi": 100, "savefig.dpi": 120,
        "axes.grid": True, "grid.alpha": 0.3, "axes.spines.top": False, "axes.spines.right": False,
        "font.size": 10, "axes.titlesize": 10, "legend.fontsize": 8, "legend.frameon": False,
    })


class Table:
    """A small HTML table for notebooks: ``Table(columns, rows, caption)``.

    ``rows`` are sequences of cells; floats are formatted with ``fmt`` (a
    format spec or one per column); ``highlight`` is a set of (row, col)
    cells shown in bold.
    """

    def __init__(self, columns, rows, caption: str = "", fmt=".3g", highlight=()):
        self.columns = list(columns)
        self.rows = [list(r) for r in rows]
        if any(len(r) != len(self.columns) for r in self.rows):
            raise ValueError("every row must have one cell per column")
        self.caption = caption
        self.fmt = fmt if isinstance(fmt, (list, tuple)) else [fmt] * len(self.columns)
        if len(self.fmt) != len(self.columns):
            raise ValueError("fmt must be one format spec or one per column")
        self.highlight = set(highlight)

    def _cell(self, v, j):
        if isinstance(v, (float, np.floating)):
            return "—" if not np.isfinite(v) else format(float(v), self.fmt[j])
        return html.escape(str(v))

    def _repr_html_(self):
        head = "".join(f"<th>{html.escape(str(c))}</th>" for c in self.columns)
        body = []
        for i, r in enumerate(self.rows):
            cells = []
            for j, v in enumerate(r):
                txt = self._cell(v, j)
                cells.append(f"<td><b>{txt}</b></td>" if (i, j) in self.highlight else f"<td>{txt}</td>")
            body.append("<tr>" + "".join(cells) + "</tr>")
        cap = f"<caption>{html.escape(self.caption)}</caption>" if self.caption else ""
        return f"<table>{cap}<thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"

    def __repr__(self):
        w = [max(len(str(c)), 8) for c in self.columns]
        lines = ["  ".join(str(c).rjust(n) for c, n in zip(self.columns, w))]
        for r in self.rows:
            lines.append("  ".join(self._cell(v, j).rjust(n) for j, (v, n) in enumerate(zip(r, w))))
        return (self.caption + "\n" if self.caption else "") + "\n".join(lines)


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
