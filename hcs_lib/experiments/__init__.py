"""The book's experiments, one module per chapter, and the book's data.

- :mod:`.data`: roads #1..#5 at the book's length and the virtual subjects' runs over them;
- :mod:`.protocol`: what two or more chapters share (the four runs of Chapter 4, the signals and
  transforms of eqs 7-5/7-6), and :mod:`.encoding`, eq 8-1's encoding and ``compare`` (apart: they
  need the HMMs, which Chapter 4's results should not be keyed by);
- the chapters: :mod:`.ch03` (cascade/NDEKF against quickprop and fixed networks), :mod:`.ch04`
  (continuous HCS models), :mod:`.ch05` (the hybrid controller), :mod:`.ch07` (telling drivers
  apart), :mod:`.ch08` (the models against their humans), :mod:`.ch09` (SPSA and the monitor of
  section 9.2), :mod:`.appB` (Appendix B's Baum-Welch forms) and :mod:`.reader` (Appendix C, the
  reader's own driving); :mod:`.compare` compares two runs in one call;
- :mod:`.verdicts`: the judgement of each thesis claim, one module per chapter, and the scoreboard.

Chapters 1, 2 and 6 compute what they show in their own cells, from the library's modules.
A chapter module builds on another through its documented, cached functions; shared settings
come from :mod:`.protocol` and :mod:`.encoding` (CONTRIBUTING.md).

This is the only layer that reads the quick-mode flag (``HCS_QUICK=1``, set by the tests):
:data:`QUICK` and :func:`quick_or_full` are re-exported here for the chapters.
"""
from .._config import QUICK, quick_or_full
from .data import ROAD_LENGTH, book_road, load_run

__all__ = ["QUICK", "quick_or_full", "ROAD_LENGTH", "book_road", "load_run"]
