"""The book's experiments, one module per chapter (``ch03``, ``ch04``, ``ch07``), and the
book's data (:mod:`.data`: roads #1..#5 at the book's length, the virtual subjects' runs).

This is the only layer that reads the quick-mode flag (``HCS_QUICK=1``, set by the tests):
:data:`QUICK` and :func:`quick_or_full` are re-exported here for the chapters.
"""
from .._config import QUICK, quick_or_full
from .data import ROAD_LENGTH, book_road, load_run

__all__ = ["QUICK", "quick_or_full", "ROAD_LENGTH", "book_road", "load_run"]
