"""Appendix B: the three forms of multi-sequence Baum-Welch run side by side.

:func:`reestimation_forms` draws several sequences of unequal length from one random source
HMM and trains the same starting model on them with each ``reestimation`` form of
:class:`~hcs_lib.validation.hmm.DiscreteHMM` ("corrected", eqs B-16/B-17; "printed", the
quoted eqs B-18..B-23; "printed-weights", only their extra 1/P_k weighting).  It takes
seconds, so it is not cached.
"""
from __future__ import annotations

import numpy as np

from .._config import quick_or_full
from ..validation.hmm import DiscreteHMM

__all__ = ["FORMS", "LENGTHS", "N_ITER", "reestimation_forms"]

#: The re-estimation forms compared.
FORMS = ("corrected", "printed-weights", "printed")
#: Lengths of the training sequences (unequal: the printed weighting's error bites there).
LENGTHS = (150, 300, 600, 1200, 2400)
#: Baum-Welch iterations of every form (no convergence test: all run this many).
N_ITER = quick_or_full(60, 200)


def reestimation_forms(lengths=LENGTHS, n_iter: int = N_ITER, n_states: int = 4,
                       n_symbols: int = 16, source_seed: int = 11) -> dict:
    """Train one start with each form of :data:`FORMS` for exactly ``n_iter`` iterations.

    The data: one sequence per entry of ``lengths`` from a random 6-state source with some
    temporal structure.  Returns ``models`` (form -> fitted DiscreteHMM), ``history`` (form ->
    (n_iter,) total log-likelihoods), ``drops`` (form -> iterations that lowered it),
    ``row_deviation`` (form -> max |row sum of A - 1|), ``T`` (symbols in all), and the ``source``
    HMM, its ``sequences`` and the common ``start`` model.
    """
    lengths = [int(T) for T in lengths]
    if not lengths or min(lengths) < 2:
        raise ValueError(f"lengths must be sequence lengths of at least 2, got {lengths!r}")
    source = DiscreteHMM(6, n_symbols, random_state=source_seed).init_random()
    source.transmat_ = 0.7 * np.eye(6) + 0.3 * source.transmat_        # some temporal structure
    seqs = [source.sample(T, random_state=i)[0] for i, T in enumerate(lengths)]
    start = DiscreteHMM(n_states, n_symbols, random_state=5).init_random()
    models, hist = {}, {}
    for form in FORMS:
        m = DiscreteHMM(n_states, n_symbols, max_iter=n_iter, tol=-np.inf, reestimation=form)
        m.set_probabilities(start.startprob_, start.transmat_, start.emissionprob_)
        models[form] = m.fit(seqs, init=False)
        hist[form] = np.array(m.history_)
    drops = {f: int(np.sum(np.diff(h) < -1e-9 * np.abs(h[1:]))) for f, h in hist.items()}
    rowdev = {f: float(np.max(np.abs(m.transmat_.sum(axis=1) - 1))) for f, m in models.items()}
    return {"models": models, "history": hist, "drops": drops, "row_deviation": rowdev, "T": sum(lengths),
            "source": source, "sequences": seqs, "start": start}
