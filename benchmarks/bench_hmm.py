"""Similarity-table workload (shared/design/anchors.md) against hmmlearn's 'scaling', same process.

18 sequences x 3,750 symbols, L = 128, n_s = 8; one model per sequence fitted with
exactly 100 Baum-Welch iterations from the same initial model in both libraries,
then all 18 x 18 cross log-likelihoods (floored models, rho = 1e-4, as the
similarity measure uses them).  Reports the wall-time ratio and the largest
differences between the two libraries' results.

Run: .venv/bin/python benchmarks/bench_hmm.py
"""
import time
import warnings

import numpy as np
from hmmlearn.hmm import CategoricalHMM

from hcs_lib.validation.hmm import DiscreteHMM

N_SEQ, T, L, NS, N_IT = 18, 3750, 128, 8, 100


def make_sequences(seed=0):
    """Structured sequences: each from its own random 8-state HMM with peaked emissions."""
    rng = np.random.default_rng(seed)
    seqs = []
    for k in range(N_SEQ):
        g = DiscreteHMM(NS, L, random_state=rng.integers(2**31)).init_random()
        e = rng.dirichlet(np.full(L, 0.05), size=NS)
        g.emissionprob_ = e
        A = g.transmat_ + 4 * np.eye(NS)
        g.transmat_ = A / A.sum(1, keepdims=True)
        seqs.append(g.sample(T, random_state=k)[0])
    return seqs


def ours(seqs, inits):
    models = []
    for s, (pi, A, B) in zip(seqs, inits):
        m = DiscreteHMM(NS, L, max_iter=N_IT, tol=-np.inf).set_probabilities(pi, A, B)
        models.append(m.fit([s], init=False))
    hist = np.array([m.history_ for m in models])
    for m in models:
        m.floor(1e-4)
    table = np.array([[m.log_likelihood([s])[0] for m in models] for s in seqs])
    return hist, table, models


def theirs(seqs, inits):
    models, hist = [], []
    for s, (pi, A, B) in zip(seqs, inits):
        h = CategoricalHMM(n_components=NS, n_features=L, init_params="", params="ste", n_iter=N_IT,
                           tol=-np.inf, implementation="scaling")
        h.startprob_, h.transmat_, h.emissionprob_ = pi.copy(), A.copy(), B.copy()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            h.fit(s[:, None])
        hist.append(list(h.monitor_.history))
        for name in ("startprob_", "transmat_", "emissionprob_"):   # the same flooring, by hand
            x = np.maximum(getattr(h, name), 1e-4)
            setattr(h, name, x / x.sum(axis=-1, keepdims=True))
        models.append(h)
    table = np.array([[h.score(s[:, None]) for h in models] for s in seqs])
    return np.array(hist), table, models


def main():
    seqs = make_sequences()
    rng = np.random.default_rng(1)
    inits = []
    for _ in seqs:
        m = DiscreteHMM(NS, L, random_state=rng.integers(2**31)).init_random()
        inits.append((m.startprob_, m.transmat_, m.emissionprob_))
    ours(seqs[:1], inits[:1])  # compile
    t0 = time.perf_counter()
    h1, t1, m1 = ours(seqs, inits)
    t_ours = time.perf_counter() - t0
    t0 = time.perf_counter()
    h2, t2, m2 = theirs(seqs, inits)
    t_theirs = time.perf_counter() - t0
    rel_hist = np.max(np.abs(h1 - h2) / np.abs(h2))
    rel_table = np.max(np.abs(t1 - t2) / np.abs(t2))
    d_par = max(np.max(np.abs(a.emissionprob_ - b.emissionprob_)) for a, b in zip(m1, m2))
    print(f"similarity-table workload: {N_SEQ} x {T} symbols, L={L}, n_s={NS}, {N_IT} iterations per fit, "
          f"{N_SEQ * N_SEQ} cross-scores")
    print(f"  hcs_lib.hmm      {t_ours:7.3f} s")
    print(f"  hmmlearn scaling {t_theirs:7.3f} s")
    print(f"  speed-up         {t_theirs / t_ours:7.2f} x")
    print(f"  max relative difference: log-likelihood histories {rel_hist:.2e}, cross-score table {rel_table:.2e}; "
          f"emission probabilities {d_par:.2e}")
    # a million symbols do not underflow
    long = DiscreteHMM(NS, L, random_state=0).init_random().sample(1_000_000, random_state=3)[0]
    t0 = time.perf_counter()
    ll = m1[0].log_likelihood([long])[0]
    print(f"  1,000,000 symbols scored in {time.perf_counter() - t0:.2f} s: log P = {ll:.6g} (finite)")


if __name__ == "__main__":
    main()
