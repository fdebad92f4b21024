"""Verdicts of Appendix B (beside :mod:`hcs_lib.experiments.appB`)."""
from __future__ import annotations

from collections.abc import Mapping

from . import Verdict, verdict

__all__ = ["baum_welch_verdict", "record_claim"]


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


def record_claim(res: Mapping, n_iter: int) -> Verdict:
    """Judge Appendix B's claim from :func:`hcs_lib.experiments.appB.reestimation_forms`'s ``res`` and
    record it on the scoreboard (Appendix B and Chapter 9, which runs before it in the book, both call
    this with the same run).  Returns the verdict."""
    from . import scoreboard

    drops = res["drops"]
    v = baum_welch_verdict(drops, res["row_deviation"], n_iter)
    scoreboard.record("appB_hmm_training", {"appB.baum_welch": v},
                      {"appB.baum_welch": f"likelihood lowered in {drops['corrected']} / {drops['printed-weights']} / "
                                          f"{drops['printed']} of {n_iter} iterations (corrected / printed "
                                          "weighting / printed)"})
    return v
