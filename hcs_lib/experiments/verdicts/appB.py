"""Verdicts of Appendix B (beside :mod:`hcs_lib.experiments.appB`)."""
from __future__ import annotations

from collections.abc import Mapping

from . import Verdict, need, verdict

__all__ = ["baum_welch_verdict", "judge", "evidence", "record_claim"]


def baum_welch_verdict(drops: Mapping[str, int], row_deviation: Mapping[str, float], n_iter: int,
                       tol: float = 1e-6, quick: bool | None = None) -> Verdict:
    """Appendix B: the corrected equations never lower the likelihood, and the printed ones go wrong.

    Holds when the "corrected" form lowered the likelihood in none of the ``n_iter`` iterations
    while the printed forms did in at least one, or left the rows of A off one by more than ``tol``.
    """
    for f in ("corrected", "printed", "printed-weights"):
        if f not in drops or f not in row_deviation:
            raise ValueError(f"drops and row_deviation need the forms corrected, printed and printed-weights; "
                             f"got {sorted(drops)} and {sorted(row_deviation)}")
    printed_wrong = (drops["printed"] > 0 or drops["printed-weights"] > 0
                     or row_deviation["printed"] > tol or row_deviation["printed-weights"] > tol)
    ok = drops["corrected"] == 0 and printed_wrong
    return verdict(ok, "holds: the corrected form never lowered the likelihood in {n_iter} iterations; the printed "
                     "weighting lowered it {pw} times",
                 "does not hold: the corrected form lowered the likelihood {c} times and the printed weighting "
                 "{pw} times in {n_iter} iterations",
                 quick=quick, n_iter=int(n_iter), c=int(drops["corrected"]), pw=int(drops["printed-weights"]),
                 p=int(drops["printed"]), row_dev=float(row_deviation["printed"]))


def judge(results: Mapping, quick: bool | None = None) -> dict[str, Verdict]:
    """The verdict of Appendix B's claim on the scoreboard, keyed as in :data:`~.scoreboard.CLAIMS`
    (``appB.baum_welch``, :func:`baum_welch_verdict`), from ``results``, a mapping with these keys (a
    missing one raises a :class:`KeyError`):

    * ``drops``, ``row_deviation``: per form of the re-estimation ("corrected", "printed",
      "printed-weights"), the iterations that lowered the likelihood and the largest deviation of A's
      rows from summing to one (:func:`hcs_lib.experiments.appB.reestimation_forms`'s result has both);
    * ``n_iter``: the iterations run.
    """
    drops, rowdev, n_iter = need(results, ("drops", "row_deviation", "n_iter"), "verdicts.appB.judge")
    return {"appB.baum_welch": baum_welch_verdict(drops, rowdev, n_iter, quick=quick)}


def evidence(res: Mapping, n_iter: int) -> dict[str, str]:
    """The scoreboard's line of numbers behind Appendix B's verdict."""
    drops = res["drops"]
    return {"appB.baum_welch": f"likelihood lowered in {drops['corrected']} / {drops['printed-weights']} / "
                               f"{drops['printed']} of {n_iter} iterations (corrected / printed weighting / printed)"}


def record_claim(res: Mapping, n_iter: int) -> Verdict:
    """Judge Appendix B's claim from :func:`hcs_lib.experiments.appB.reestimation_forms`'s ``res``
    (:func:`judge`) and record it on the scoreboard with its :func:`evidence`: Chapter 9 calls this,
    since it runs before Appendix B in the book, with the same run.  Returns the verdict."""
    from . import scoreboard

    verdicts = judge({**res, "n_iter": n_iter})
    scoreboard.record("appB_hmm_training", verdicts, evidence(res, n_iter))
    return verdicts["appB.baum_welch"]
