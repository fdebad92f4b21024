"""Eq 8-1's encoding and :func:`compare`: σ (eq 6-15) between data sets, as Chapters 8, 9 and App. C use it.

The signals' frames (:data:`KAPPA1`, :data:`KAPPA2`) are transformed (:data:`~.protocol.TRANSFORMS`),
vector-quantised into :data:`N_SYMBOLS` symbols and modelled by discrete HMMs of :data:`N_STATES`
states.  Apart from :mod:`.protocol` because it needs :mod:`hcs_lib.validation`'s HMMs: a result's cache
key holds every module its computation imports, so the chapters that never compare signals (Chapter 4's
models) are not re-keyed by a change to the HMMs.
"""
from __future__ import annotations

import numpy as np

from ..validation.hmm import check_sequences
from ..validation.similarity import SymbolEncoder, cross_log_probabilities, fit_hmms, sigma_table
from .protocol import SIGNALS, TRANSFORMS, check_columns

__all__ = ["KAPPA1", "KAPPA2", "N_SYMBOLS", "N_STATES", "compare"]

#: Eq 8-1: frame length kappa1, frame shift kappa2, codebook size L and HMM states n_s.
KAPPA1, KAPPA2, N_SYMBOLS, N_STATES = 16, 8, 128, 8


def compare(sets, columns=SIGNALS, seed=0, n_jobs: int = 2, vq_seed=None) -> np.ndarray:
    """sigma (eq 6-15) between every pair of data sets, under eq 8-2's encoding fitted on all of them.

    ``sets``: (T, len(columns)) arrays of the ``columns`` (names of :data:`SIGNALS`), or None for a
    drive that lost the road; a None takes no part in the encoding and scores 0 with everything
    (itself included).  ``seed`` seeds the HMMs, ``vq_seed`` the LBG codebook's splits (None: the
    thesis's unseeded LBG; :class:`~hcs_lib.validation.vq.LBGQuantizer`).  Returns the symmetric
    (n, n) table, ones on the diagonal of the data sets.  With fewer than two data sets left (every
    drive lost the road) there is nothing to encode: the table is that diagonal alone.
    """
    columns = check_columns(columns)
    sets = list(sets)
    if len(sets) < 2:
        raise ValueError(f"give at least two data sets (or None for a lost drive), got {len(sets)}: sigma compares two")
    real = [a for a, x in enumerate(sets) if x is not None]
    data = []
    for a in real:
        x = np.asarray(sets[a], dtype=np.float64)
        if x.ndim != 2 or x.shape[1] != len(columns):
            raise ValueError(f"data set {a} must be a (T, {len(columns)}) array, got shape {x.shape}")
        data.append(x)
    out = np.zeros((len(sets), len(sets)))
    if len(real) < 2:
        out[real, real] = 1.0
        return out
    vq = None if vq_seed is None else {"random_state": vq_seed}
    enc = SymbolEncoder([TRANSFORMS[c] for c in columns], KAPPA1, KAPPA2, N_SYMBOLS, vq_params=vq).fit(data)
    O = [check_sequences([enc.transform(x)], N_SYMBOLS) for x in data]      # checked here, once
    models = fit_hmms(O, N_STATES, N_SYMBOLS, random_state=seed, n_jobs=n_jobs)
    out[np.ix_(real, real)] = sigma_table(cross_log_probabilities(O, models))
    return out
