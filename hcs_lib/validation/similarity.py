"""The HMM-based stochastic similarity measure (thesis section 6.2) and its Chapter 7 rivals.

- :func:`similarity`        sigma(O1, O2) of eq 6-15 from the four normalised probabilities P_ij (eq 6-14),
                            with the distance d = -log sigma (eq 6-28) and the one-sided measures (eq 7-24)
- :func:`cross_probabilities`  the P_ij table for many sets of sequences against many models
- :class:`GaussianBayes`    the Bayes classification measure zeta of eqs 7-7..7-13
- :func:`spectral_similarity`  sigma_s of eqs 7-16..7-20

Each side of a comparison is a list of one or more observation sequences (a set O-bar).
"""
from __future__ import annotations

import copy
import hashlib
from dataclasses import dataclass

import numpy as np
from scipy.special import logsumexp

from ..base import Estimator, check_fitted, check_int, check_real
from .hmm import DiscreteHMM, Sequences, ZeroProbabilityError, check_sequences
from .spectral import feature_matrix, fourier_psd, normalize, scale_vector
from .vq import LBGQuantizer

__all__ = ["EQ_7_6", "SymbolEncoder", "similarity", "SimilarityResult", "fit_hmm", "fit_hmms", "normalized_probability",
           "cross_probabilities", "cross_log_probabilities", "cross_initialise", "data_seed",
           "sigma_from_p", "sigma_from_log_p", "sigma_table", "GaussianBayes", "spectral_similarity",
           "spectral_features"]


#: The transforms of eq 7-6 for the five signals of eq 7-5 (v_xi, v_eta, omega: Hamming-Fourier;
#: delta, phi: Walsh): the default of :class:`SymbolEncoder` and of the monitor.
EQ_7_6 = ("HF", "HF", "HF", "W", "W")

class SymbolEncoder(Estimator):
    """The signal-to-symbol conversion T_all of eq 6-70, fitted on a collection of data sets.

    ``fit(datasets)`` computes the shared scale vector s (eq 6-40), the feature
    matrices V^n (eq 6-65) and an LBG codebook Q_L over all of them;
    ``transform(X)`` maps one (t, D) data set to its symbol sequence O_n (eq 6-68).

    Parameters
    ----------
    transforms : sequence of {'F', 'HF', 'W', 'G'}
        One per column (phi-bar).
    kappa1, kappa2 : int
        Frame length and frame step (eq 6-63).
    n_symbols : int
        Codebook size L (a power of two).
    """

    def __init__(self, transforms=EQ_7_6, kappa1: int = 16, kappa2: int = 8, n_symbols: int = 128, vq_params=None):
        self.transforms = transforms
        self.kappa1 = kappa1
        self.kappa2 = kappa2
        self.n_symbols = n_symbols
        self.vq_params = vq_params

    def _check_params(self):
        check_int("kappa1", self.kappa1)
        check_int("kappa2", self.kappa2)
        check_int("n_symbols", self.n_symbols)
        if self.vq_params is not None and not isinstance(self.vq_params, dict):
            raise TypeError(f"vq_params must be a dict of LBGQuantizer parameters, got {self.vq_params!r}")

    def features(self, X) -> np.ndarray:
        check_fitted(self, "scale_", "fit(datasets)")
        return feature_matrix(normalize(X, self.scale_), list(self.transforms), self.kappa1, self.kappa2)

    def fit(self, datasets, scale=None):
        """Fit the scale vector (unless ``scale`` is given) and the codebook on ``datasets``."""
        self._check_params()
        self.scale_ = scale_vector(datasets) if scale is None else np.asarray(scale, dtype=np.float64)
        V = np.concatenate([self.features(X) for X in datasets])
        self.quantizer_ = LBGQuantizer(self.n_symbols, **(self.vq_params or {})).fit(V)
        return self

    def transform(self, X) -> np.ndarray:
        check_fitted(self, "quantizer_", "fit(datasets)")
        return self.quantizer_.predict(self.features(X))


def _as_set(O, name):
    if isinstance(O, Sequences):                             # checked already: trusted
        return O
    if hasattr(O, "columns") and hasattr(O, "finished"):     # a Run: the data, not yet its symbols
        raise TypeError(f"{name} is a run, not a symbol sequence: compare two runs with "
                        "hcs_lib.experiments.compare.run_similarity(run_a, run_b) (the book's encoding), "
                        "or encode them first with SymbolEncoder")
    if isinstance(O, np.ndarray) and O.ndim == 1:
        return [O]
    if isinstance(O, (list, tuple)) and len(O) and np.ndim(O[0]) == 0:
        return [np.asarray(O)]
    if isinstance(O, (str, bytes)) or not hasattr(O, "__iter__"):
        raise ValueError(f"{name} must be a sequence of symbols or a list of such sequences, "
                         f"got {type(O).__name__}")
    return list(O)


def _check_rho(rho):
    if rho is not None:
        check_real("rho", rho, low=0, high=1, low_open=True, high_open=True)
    return rho


def _checked(O, name) -> Sequences:
    """One side of a comparison, validated once (a :class:`~hcs_lib.validation.hmm.Sequences` passes as it is)."""
    return check_sequences(_as_set(O, name), name=name)


def data_seed(sequences) -> int:
    """A seed that is a function of a set of sequences alone (their symbols and lengths).

    Used for a model's random initialisation wherever no ``random_state`` is given, so
    that a fitted HMM, and every sigma computed from it, is a deterministic function
    of the data: the same on every call, and the same whichever argument the set is.
    """
    seqs = _checked(sequences, "sequences")
    h = hashlib.blake2b(digest_size=8, person=b"hcs-hmm-seed")
    h.update(seqs.lengths.astype("<i8").tobytes())
    h.update(seqs.obs.astype("<i8").tobytes())
    return int.from_bytes(h.digest(), "little") >> 1


def fit_hmm(sequences, n_states: int = 8, n_symbols: int | None = None, rho: float | None = 1e-4,
            random_state=None, **kw) -> DiscreteHMM:
    """Train an HMM on a set of sequences (Baum-Welch from random non-zero values), then floor it.

    Without ``random_state`` the initialisation is seeded by :func:`data_seed` of the set, so the
    model is a deterministic function of the data.
    """
    seqs = _checked(sequences, "sequences")
    _check_rho(rho)
    L = seqs.max_symbol + 1 if n_symbols is None else check_int("n_symbols", n_symbols)
    return _fit_hmm(seqs, n_states, L, rho, random_state, kw)


def _fit_hmm(seqs: Sequences, n_states, n_symbols, rho, random_state, kw) -> DiscreteHMM:
    # fit_hmm on checked arguments
    if random_state is None:
        random_state = data_seed(seqs)
    m = DiscreteHMM(n_states, n_symbols, random_state=random_state, **kw).fit(seqs)
    if rho is not None:
        m.floor(rho)
    return m


def _map(job, items, n_jobs):
    from concurrent.futures import ThreadPoolExecutor

    if n_jobs <= 1 or len(items) <= 1:
        return [job(a) for a in items]
    with ThreadPoolExecutor(max_workers=int(n_jobs)) as ex:
        return list(ex.map(job, items))


def fit_hmms(sets, n_states: int = 8, n_symbols: int | None = None, rho: float | None = 1e-4,
             random_state=None, n_jobs: int = 2, cross_init: bool = True, **kw) -> list:
    """Fit one HMM per set of sequences (as :func:`fit_hmm`), ``n_jobs`` at a time.

    The compiled Baum-Welch kernels release the GIL, so threads run fits in parallel.
    With ``random_state`` each set gets its own seed drawn from it; without, each set's
    seed is :func:`data_seed` of its own data.  Results do not depend on ``n_jobs``.

    With ``cross_init`` (default) the models are then exchanged by :func:`cross_initialise`
    until each set's own model fits it at least as well as every other model does, the
    premise of sigma <= 1 (eqs 6-20..6-22; a documented deviation: the thesis trains each
    model from one random start).  It changes nothing where that already holds.
    """
    sets = [_checked(S, f"sets[{i}]") for i, S in enumerate(sets)]
    if not sets:
        raise ValueError("sets is empty: give at least one set of sequences")
    n_jobs = check_int("n_jobs", n_jobs)
    _check_rho(rho)
    if n_symbols is None:
        n_symbols = max(S.max_symbol for S in sets) + 1
    n_symbols = check_int("n_symbols", n_symbols)
    if random_state is None:
        seeds = [data_seed(S) for S in sets]
    else:
        seeds = np.random.default_rng(random_state).integers(2**31, size=len(sets))
    job = lambda a: _fit_hmm(a[0], n_states, n_symbols, rho, int(a[1]), kw)  # noqa: E731
    models = _map(job, list(zip(sets, seeds)), n_jobs)
    if cross_init and len(sets) > 1:
        models = _cross_initialise(sets, models, rho, n_jobs, _MAX_ROUNDS, kw)
    return models


def _check_models(models):
    models = list(models)
    if not models or not all(isinstance(m, DiscreteHMM) for m in models):
        raise TypeError("models must be a non-empty list of DiscreteHMM instances")
    return models


def cross_log_probabilities(sets, models, zero_ok: bool = False) -> np.ndarray:
    """logP[i, j] = log P(O-bar_i | lambda_j) / T-bar_i, the logarithm of :func:`cross_probabilities`.

    A set of probability zero under a model raises :class:`ZeroProbabilityError`, or gives
    ``-inf`` with ``zero_ok``.
    """
    return _cross_log_probabilities([_checked(S, f"sets[{i}]") for i, S in enumerate(sets)],
                                    _check_models(models), zero_ok)


def _cross_log_probabilities(sets, models, zero_ok):
    # cross_log_probabilities on checked sets and models
    out = np.empty((len(sets), len(models)))
    probabilities = [m._probabilities() for m in models]      # each model checked once, not once a set
    for i, S in enumerate(sets):
        T = sum(len(x) for x in S)
        for j, m in enumerate(models):
            try:
                out[i, j] = m._log_likelihood(probabilities[j], check_sequences(S, m.n_symbols)).sum() / T
            except ZeroProbabilityError:
                if not zero_ok:
                    raise
                out[i, j] = -np.inf
    return out


def _param_key(m) -> bytes:
    """An order-free tie-break between models: a hash of their parameters."""
    h = hashlib.blake2b(digest_size=8)
    for x in (m.startprob_, m.transmat_, m.emissionprob_):
        h.update(np.ascontiguousarray(x, dtype=np.float64).tobytes())
    return h.digest()


#: The rounds of :func:`cross_initialise`'s repair at most.
_MAX_ROUNDS = 10


def cross_initialise(sets, models, rho: float | None = 1e-4, n_jobs: int = 2, max_rounds: int = _MAX_ROUNDS,
                     **hmm_kw) -> list:
    """Give each data set the model that fits it best among its own and continuations from the others.

    sigma <= 1 (eqs 6-20..6-22) rests on P(O_i | lambda_i) >= P(O_i | lambda_j) for every j:
    each model fits its own data best.  Baum-Welch from one random start (section 6.2.8)
    only finds a local optimum, and where model j fits set i better than model i does,
    sigma between them can exceed one.

    The repair works on a *pool* of models, at first the given ones.  Every set i whose
    best model in the pool was trained on other data gets a new one: Baum-Welch on set i
    continued from that best model (then floored with ``rho``), added to the pool.  This
    is repeated while some set's best pool model was trained on other data, at most
    ``max_rounds`` times (sets holding identical data count as one).  Finally every set
    takes the pool model that fits it best (ties: its own model first).  As every set's
    final model is in the common pool, no final model fits set i better than set i's
    own: P_ii >= P_ij for all i, j, hence sigma <= 1, after any number of rounds.  Where
    that already held for the given models, nothing is trained and every set keeps its
    own model.  All sets of a round are treated alike, so the result does not depend on
    the order of the sets.

    Returns a new list of models: a set's own model where it is kept (the same object);
    otherwise the pool model it takes (a copy where another set takes the same one):
    usually a continued run, with ``init_from_`` (the set whose model it started from)
    and ``trained_on_`` (the set whose data it was continued on), whose ``history_`` and
    ``n_iter_`` are those of the continued Baum-Welch run; rarely another set's model
    as it stands (identical data, or flooring costing more than the continued run gained).
    """
    sets = [_checked(S, f"sets[{i}]") for i, S in enumerate(sets)]
    models = _check_models(models)
    if len(models) != len(sets):
        raise ValueError(f"give one model per set: {len(sets)} sets, {len(models)} models")
    if len({(m.n_states, m.n_symbols) for m in models}) > 1:
        raise ValueError("all models must have the same n_states and n_symbols (eq 6-16)")
    _check_rho(rho)
    n_jobs = check_int("n_jobs", n_jobs)
    max_rounds = check_int("max_rounds", max_rounds, low=0)
    return _cross_initialise(sets, models, rho, n_jobs, max_rounds, hmm_kw)


def _cross_initialise(sets, models, rho, n_jobs, max_rounds, hmm_kw):
    # cross_initialise on checked arguments
    n = len(sets)
    n_states, n_symbols = models[0].n_states, models[0].n_symbols
    # sets with identical data count as one: a model trained on either is trained on both
    keys = [(S.lengths.tobytes(), S.obs.tobytes()) for S in sets]
    group = [keys.index(k) for k in keys]
    pool = list(models)
    trained_on = list(group)                    # the data each pool model's last Baum-Welch run used
    LL = _cross_log_probabilities(sets, pool, True)         # LL[i, p] = log P(O_i | pool[p]) / T_i

    def best(i):
        # highest likelihood on set i; ties: the set's own model, then one trained on it, then by parameters
        return max(range(len(pool)),
                   key=lambda p: (LL[i, p], p == i, trained_on[p] == group[i], _param_key(pool[p])))

    def continued(a):
        i, src, origin = a
        m = DiscreteHMM(n_states, n_symbols, **hmm_kw)
        m.startprob_, m.transmat_, m.emissionprob_ = (src.startprob_.copy(), src.transmat_.copy(),
                                                      src.emissionprob_.copy())
        m.fit(sets[i], init=False)
        if rho is not None:
            m.floor(rho)
        m.init_from_, m.trained_on_ = origin, i
        return m

    for _ in range(max_rounds):
        todo = [(i, best(i)) for i in range(n)]
        todo = [(i, pool[p], trained_on[p]) for i, p in todo if trained_on[p] != group[i]]
        if not todo:
            break
        new = _map(continued, todo, n_jobs)
        pool += new
        trained_on += [group[a[0]] for a in todo]
        LL = np.concatenate([LL, _cross_log_probabilities(sets, new, True)], axis=1)
    choice = [best(i) for i in range(n)]
    out, used = [], set()
    for p in choice:
        out.append(copy.deepcopy(pool[p]) if p in used else pool[p])
        used.add(p)
    final = LL[:, choice]
    assert np.all(final.diagonal()[:, None] >= final), "each set's model must fit it at least as well as the others"
    return out


def normalized_probability(model: DiscreteHMM, sequences) -> float:
    """P(O-bar | lambda)^(1/T-bar) of eq 6-14, computed in logs (footnote 1 of section 6.2.2)."""
    seqs = _checked(sequences, "sequences")
    lls = model.log_likelihood(seqs)
    T = sum(len(s) for s in seqs)
    return float(np.exp(lls.sum() / T))


#: Probabilities at least this large take the direct products of eq 6-15 (no underflow);
#: smaller ones are combined in logs.
_P_DIRECT = 1e-150


def sigma_from_log_p(logP) -> float:
    """sigma of eq 6-15 from a 2 x 2 table of log probabilities, logP[i, j] = log P_ij.

    log sigma = ((l_12 - l_11) + (l_21 - l_22)) / 2, so sigma <= 1 exactly when
    l_11 >= l_12 and l_22 >= l_21, and swapping the two sides gives the same number.
    """
    L = np.asarray(logP, dtype=np.float64)
    if L.shape != (2, 2) or np.any(np.isnan(L)) or np.any(L == np.inf):
        raise ValueError(f"logP must be a 2 x 2 table of log probabilities (not NaN or +inf), got {L}")
    if np.any(L == -np.inf):
        raise ValueError("logP contains -inf (a probability of zero): sigma is undefined; floor the models")
    with np.errstate(over="ignore"):       # a sigma beyond the largest float is inf, as the formula says
        return float(np.exp(0.5 * ((L[0, 1] - L[0, 0]) + (L[1, 0] - L[1, 1]))))


def sigma_from_p(P) -> float:
    """sigma = sqrt(P21 P12 / (P11 P22)) (eq 6-15) from a 2 x 2 table P[i, j] = P_ij.

    Probabilities of ordinary size use the products directly; tiny or huge ones are
    combined in logs (:func:`sigma_from_log_p`), so that nothing underflows.
    """
    P = np.asarray(P, dtype=np.float64)
    if P.shape != (2, 2) or np.any(P <= 0) or not np.all(np.isfinite(P)):
        raise ValueError(f"P must be a 2 x 2 table of positive finite probabilities, got {P}")
    if np.all((P >= _P_DIRECT) & (P <= 1 / _P_DIRECT)):
        return float(np.sqrt(P[1, 0] * P[0, 1] / (P[0, 0] * P[1, 1])))
    return sigma_from_log_p(np.log(P))


def sigma_table(logP) -> np.ndarray:
    """sigma for every pair of sets from a table logP[a, b] = log P(O_a | lambda_b) / T_a (eq 6-15).

    Computed in logs: exactly symmetric, and <= 1 wherever each row's maximum is on the
    diagonal (as :func:`cross_initialise` ensures).
    """
    L = np.asarray(logP, dtype=np.float64)
    if L.ndim != 2 or L.shape[0] != L.shape[1] or not np.all(np.isfinite(L)):
        raise ValueError(f"logP must be a finite square table, got shape {L.shape}")
    d = np.diag(L)
    A = L - d[:, None]
    with np.errstate(over="ignore"):     # only where a row's maximum is off the diagonal
        return np.exp(0.5 * (A + A.T))


@dataclass
class SimilarityResult:
    """sigma with what it was made of: ``P[i, j]`` = P_ij (eq 6-14), its logarithm, and the two models."""

    sigma: float
    P: np.ndarray
    models: tuple
    log_P: np.ndarray | None = None

    @property
    def distance(self) -> float:
        """d = -log sigma (eq 6-28)."""
        if self.log_P is not None and not self.sigma > 1e-300:
            L = self.log_P
            return float(-0.5 * ((L[0, 1] - L[0, 0]) + (L[1, 0] - L[1, 1])))
        return float(-np.log(self.sigma))

    @property
    def one_sided(self) -> tuple:
        """(sigma~(lambda_1, O_2), sigma~(lambda_2, O_1)) = (P21/P11, P12/P22), eq 7-24."""
        P, L = self.P, self.log_P
        if L is None or np.all(P >= _P_DIRECT):
            return float(P[1, 0] / P[0, 0]), float(P[0, 1] / P[1, 1])
        return float(np.exp(L[1, 0] - L[0, 0])), float(np.exp(L[0, 1] - L[1, 1]))

    def __float__(self):
        return self.sigma


def similarity(O1, O2, n_states: int = 8, n_symbols: int | None = None, rho: float | None = 1e-4,
               random_state=None, models=None, cross_init: bool = True, **hmm_kw) -> SimilarityResult:
    """The stochastic similarity sigma(O1, O2) of eq 6-15, in [0, 1].

    Parameters
    ----------
    O1, O2 : sequence or list of sequences
        The two sets of observation sequences (symbols 0..L-1).
    n_states : int
        States of both HMMs (they must be equal, eq 6-16).
    n_symbols : int, optional
        L; by default one more than the largest symbol seen on either side.
    rho : float or None
        Flooring after training (section 6.2.7); ``None`` disables it (then a
        symbol seen on one side only makes the comparison fail with a clear error).
    random_state : int, optional
        Seed of both models' random initialisation (the first model gets the first
        seed drawn from it).  Without it, each model's seed is :func:`data_seed` of
        its own data: sigma is then a function of the data alone, the same on every
        call, and sigma(O1, O2) == sigma(O2, O1) exactly.
    models : (DiscreteHMM, DiscreteHMM), optional
        Already trained lambda_1, lambda_2 (then no training happens).  Each must fit
        its own data at least as well as the other does, or sigma would exceed one:
        a ValueError says so.
    cross_init : bool
        After training, repair a model that fits its own data worse than the other
        model does (:func:`cross_initialise`; changes nothing where each already fits
        its own data best).  ``False`` keeps the single random start of section 6.2.8,
        with which sigma can exceed one (it is then returned as computed).
    **hmm_kw
        Passed to :class:`hcs_lib.validation.hmm.DiscreteHMM` (``max_iter``, ``tol``, ...).
    """
    S1, S2 = _checked(O1, "O1"), _checked(O2, "O2")
    _check_rho(rho)
    L = max(S1.max_symbol, S2.max_symbol) + 1 if n_symbols is None else check_int("n_symbols", n_symbols)
    if models is None:
        if random_state is None:
            seeds = [data_seed(S1), data_seed(S2)]
        else:
            seeds = np.random.default_rng(random_state).integers(2**31, size=2)
        m1 = _fit_hmm(S1, n_states, L, rho, int(seeds[0]), hmm_kw)
        m2 = _fit_hmm(S2, n_states, L, rho, int(seeds[1]), hmm_kw)
        if cross_init:
            m1, m2 = _cross_initialise([S1, S2], [m1, m2], rho, 1, _MAX_ROUNDS, hmm_kw)
    else:
        if not (isinstance(models, (tuple, list)) and len(models) == 2
                and all(isinstance(m, DiscreteHMM) for m in models)):
            raise TypeError("models must be a pair (lambda_1, lambda_2) of DiscreteHMM")
        m1, m2 = models
        if m1.n_states != m2.n_states:
            raise ValueError("both HMMs must have the same number of states (eq 6-16)")
    sets = (S1, S2)
    logP = _cross_log_probabilities(sets, (m1, m2), False)
    P = np.array([[normalized_probability(m, S) for m in (m1, m2)] for S in sets])
    own_best = logP[0, 0] >= logP[0, 1] and logP[1, 1] >= logP[1, 0]
    if models is not None and not own_best:
        who = "lambda_2 fits O1 better than lambda_1" if logP[0, 1] > logP[0, 0] else \
            "lambda_1 fits O2 better than lambda_2"
        raise ValueError(f"models: {who}, so sigma would exceed one (eqs 6-20..6-22 need each model to "
                         "fit its own data best); train them here (models=None) or with cross_initialise")
    assert own_best or not cross_init, "cross_initialise guarantees P11 >= P12 and P22 >= P21"
    if np.all(P >= _P_DIRECT) and P[0, 0] >= P[0, 1] and P[1, 1] >= P[1, 0]:
        sigma = float(np.sqrt(P[1, 0] * P[0, 1] / (P[0, 0] * P[1, 1])))
    else:
        sigma = sigma_from_log_p(logP)
    return SimilarityResult(sigma, P, (m1, m2), logP)


def cross_probabilities(sets, models) -> np.ndarray:
    """P[i, j] = P(O-bar_i | lambda_j)^(1/T-bar_i) for every set of sequences and every model."""
    models = _check_models(models)
    sets = [_checked(S, f"sets[{i}]") for i, S in enumerate(sets)]
    # :func:`normalized_probability` of every pair, each model checked once: exp of the same log, as a scalar
    return np.array([[float(np.exp(v)) for v in row] for row in _cross_log_probabilities(sets, models, False)])


# ------------------------------------------------------------------ Bayes classifier
class GaussianBayes(Estimator):
    """The Bayes classification measure of eqs 7-7..7-13.

    ``fit(classes)`` takes a list of (T_c, D) arrays, one per class C, and keeps
    each class's mean and covariance (eq 7-7).  ``zeta(U)`` returns, for each
    class, the posterior P(C | u_t) (eqs 7-9..7-11, equal priors by default)
    averaged over the rows u_t of ``U`` (eq 7-12); ``fraction(U)`` the share of
    rows whose most probable class is C (the alternative criterion of section 7.1.3).
    """

    def __init__(self, priors=None, reg: float = 1e-9):
        self.priors = priors
        self.reg = reg

    def _check_params(self):
        check_real("reg", self.reg, low=0)
        if self.priors is not None:
            if isinstance(self.priors, (str, bytes)) or np.ndim(self.priors) != 1:
                raise TypeError(f"priors must be None or a sequence of numbers, one per class, got {self.priors!r}")
            pri = np.asarray(self.priors)
            if pri.dtype.kind not in "iuf" or not np.all(np.isfinite(pri)) or np.any(pri <= 0):
                raise ValueError(f"priors must be positive finite numbers, got {self.priors!r}")

    def fit(self, classes):
        self._check_params()
        if len(classes) < 2:
            raise ValueError("need at least two classes")
        self.means_, self.covs_ = [], []
        D = None
        for c, U in enumerate(classes):
            U = np.asarray(U, dtype=np.float64)
            if U.ndim != 2 or U.shape[0] < 2:
                raise ValueError(f"class {c}: need a (T, D) array with T >= 2, got shape {U.shape}")
            if not np.all(np.isfinite(U)):
                raise ValueError(f"class {c} contains NaN or infinite values")
            D = U.shape[1] if D is None else D
            if U.shape[1] != D:
                raise ValueError("all classes must have the same dimension D")
            self.means_.append(U.mean(axis=0))
            cov = np.atleast_2d(np.cov(U, rowvar=False))
            self.covs_.append(cov + self.reg * np.trace(cov) / D * np.eye(D))
        n = len(classes)
        pri = np.full(n, 1.0 / n) if self.priors is None else np.asarray(self.priors, dtype=np.float64)
        if pri.shape != (n,) or not np.all(np.isfinite(pri)) or np.any(pri <= 0):
            raise ValueError(f"priors must be {n} positive finite numbers, got {self.priors!r}")
        self.log_priors_ = np.log(pri / pri.sum())
        return self

    def log_posteriors(self, U) -> np.ndarray:
        """log P(C | u_t) for every row (T, n_classes)."""
        check_fitted(self, "means_", "fit(classes)")
        U = np.asarray(U, dtype=np.float64)
        if U.ndim != 2 or U.shape[1] != self.means_[0].size:
            raise ValueError(f"U must have shape (T, {self.means_[0].size}), got {U.shape}")
        if not np.all(np.isfinite(U)):
            raise ValueError("U contains NaN or infinite values")
        D = U.shape[1]
        logp = np.empty((U.shape[0], len(self.means_)))
        for c, (mu, S) in enumerate(zip(self.means_, self.covs_)):
            Lc = np.linalg.cholesky(S)
            z = np.linalg.solve(Lc, (U - mu).T)
            logdet = 2 * np.log(np.diag(Lc)).sum()
            logp[:, c] = -0.5 * (z ** 2).sum(axis=0) - 0.5 * logdet - 0.5 * D * np.log(2 * np.pi)
        logp += self.log_priors_
        return logp - logsumexp(logp, axis=1, keepdims=True)

    def zeta(self, U) -> np.ndarray:
        """zeta_C(U) = mean over t of P(C | u_t) (eq 7-12)."""
        return np.exp(self.log_posteriors(U)).mean(axis=0)

    def fraction(self, U) -> np.ndarray:
        """Share of rows of U classified into each class (maximum posterior)."""
        lp = self.log_posteriors(U)
        return np.bincount(lp.argmax(axis=1), minlength=lp.shape[1]) / lp.shape[0]


# ------------------------------------------------------------------ spectral similarity
def spectral_features(X, s, length: int = 2**16) -> np.ndarray:
    """v* of eqs 7-16..7-18: each normalised column zero-padded to ``length``, its Fourier PSD, concatenated."""
    length = check_int("length", length, low=2)
    U = normalize(X, s)
    if U.shape[0] > length:
        raise ValueError(f"a run of {U.shape[0]} samples does not fit a frame of {length}; raise length")
    pad = np.zeros((length, U.shape[1]))
    pad[: U.shape[0]] = U
    return np.concatenate([fourier_psd(pad[:, d][None, :], window=False)[0] for d in range(U.shape[1])])


def spectral_similarity(v1, v2, length: int = 2**16) -> float:
    """sigma_s = 10^(-d_s), d_s = sqrt(|v1 - v2|^2 / 2^16) (eqs 7-19/7-20)."""
    length = check_int("length", length)
    v1 = np.asarray(v1, dtype=np.float64)
    v2 = np.asarray(v2, dtype=np.float64)
    if v1.shape != v2.shape or v1.ndim != 1 or v1.size == 0:
        raise ValueError(f"v1 and v2 must be non-empty 1-D feature vectors of equal length, got shapes "
                         f"{v1.shape} and {v2.shape}")
    if not (np.all(np.isfinite(v1)) and np.all(np.isfinite(v2))):
        raise ValueError("v1 and v2 must be finite (spectral_features of finite data are)")
    with np.errstate(over="ignore"):
        diff = v1 - v2
    m = float(np.max(np.abs(diff)))
    if m == 0.0 or 1e-150 <= m <= 1e150:
        d = np.sqrt(np.sum(diff ** 2) / length)
    else:
        # the squared distance would overflow or underflow: scale it (halves keep v1 - v2 finite)
        h = 0.5 * v1 - 0.5 * v2
        mh = float(np.max(np.abs(h)))
        with np.errstate(over="ignore"):
            d = 2.0 * mh * np.sqrt(np.sum((h / mh) ** 2) / length)
    with np.errstate(under="ignore"):
        return float(10.0 ** (-d))
