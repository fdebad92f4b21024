"""sigma as an online monitor of a control strategy (the last proposal of the thesis's section 9.2).

A :class:`SimilarityMonitor` learns a driver's reference: the signal-to-symbol encoder of
eq 6-70 (scale vector, frames, LBG codebook) and an HMM lambda_ref, both fitted on one reference
run.  It then watches a stream window by window: each window of ``window_s`` seconds, every
``hop_s`` seconds, is encoded with the reference's encoder, gets its own HMM lambda_w, and is
scored by sigma(reference, window) of eq 6-15 from the four normalised probabilities of
eq 6-14.  An alarm is raised once ``n_consecutive`` windows in a row score below the
threshold.  The threshold is either given or calibrated: the ``quantile`` of the window scores
over drives known to be the reference driver's own (so that, on such drives, about that share
of windows fall below it).

Only data up to a window's end is used to score it, and the encoder never sees the stream:
the monitor is causal.  sigma is computed as printed (each window's model from one start), so a
window can score slightly above one; the monitor only looks at low scores.
"""
from __future__ import annotations

import numpy as np

from ..base import Estimator, check_fitted, check_int, check_real
from .hmm import check_sequences
from .similarity import EQ_7_6, SymbolEncoder, cross_log_probabilities, fit_hmm, sigma_from_log_p

__all__ = ["SimilarityMonitor", "first_alarm"]


def first_alarm(times, low, n_consecutive: int, start: float = -np.inf) -> float:
    """The end time of the window that completes the first run of ``n_consecutive`` low windows
    among those ending after ``start`` (NaN for none)."""
    times, low = np.asarray(times, dtype=np.float64), np.asarray(low, dtype=bool)
    if times.shape != low.shape or times.ndim != 1:
        raise ValueError(f"times and low must be 1-D arrays of one length, got {times.shape} and {low.shape}")
    n_consecutive = check_int("n_consecutive", n_consecutive)
    run = 0
    for t, lo in zip(times, low):
        if t <= start:
            continue
        run = run + 1 if lo else 0
        if run >= n_consecutive:
            return float(t)
    return float("nan")


class SimilarityMonitor(Estimator):
    """Watch a stream of control data for a change of strategy, by sigma against a reference.

    Parameters
    ----------
    transforms : sequence of {'F', 'HF', 'W', 'G'}
        The transform of each signal column (eq 6-70), as for :class:`~.similarity.SymbolEncoder`.
    kappa1, kappa2, n_symbols, n_states : int
        Frame length and step, codebook size L and HMM states n_s (the book's eq 8-1 values).
    window_s, hop_s : float
        Window length and the time between window ends (s).
    dt : float
        Sampling interval of the data (s).
    quantile : float
        Calibrated threshold: this quantile of the calibration drives' window scores.
    n_consecutive : int
        Windows in a row below the threshold that raise an alarm.
    threshold : float, optional
        A fixed threshold (then no calibration drives are needed).
    rho : float
        Probability floor of every HMM (section 6.2).
    random_state : int, optional
        Seed of the reference HMM (windows' HMMs are seeded by their own data).

    Attributes
    ----------
    encoder_ : SymbolEncoder
    model_ : DiscreteHMM (lambda_ref)
    reference_ : (T,) int symbols of the reference run
    threshold_ : float
    calibration_sigma_ : (n,) the calibration windows' scores (empty with a fixed threshold)
    """

    def __init__(self, transforms=EQ_7_6, kappa1: int = 16, kappa2: int = 8, n_symbols: int = 128, n_states: int = 8,
                 window_s: float = 60.0, hop_s: float = 5.0, dt: float = 0.02, quantile: float = 0.01,
                 n_consecutive: int = 2, threshold: float | None = None, rho: float = 1e-4, random_state=None):
        self.transforms = transforms
        self.kappa1 = kappa1
        self.kappa2 = kappa2
        self.n_symbols = n_symbols
        self.n_states = n_states
        self.window_s = window_s
        self.hop_s = hop_s
        self.dt = dt
        self.quantile = quantile
        self.n_consecutive = n_consecutive
        self.threshold = threshold
        self.rho = rho
        self.random_state = random_state

    def _check_params(self):
        if isinstance(self.transforms, str) or not all(t in ("F", "HF", "W", "G") for t in self.transforms):
            raise ValueError(f"transforms must be a sequence of 'F', 'HF', 'W' or 'G', one per column, "
                             f"got {self.transforms!r}")
        for name in ("kappa1", "kappa2", "n_symbols", "n_states", "n_consecutive"):
            check_int(name, getattr(self, name))
        check_real("dt", self.dt, low=0.0, low_open=True)
        check_real("hop_s", self.hop_s, low=self.dt)
        check_real("window_s", self.window_s, low=self.dt * 2 * self.kappa1)
        check_real("quantile", self.quantile, low=0.0, high=1.0)
        check_real("rho", self.rho, low=0.0, low_open=True)
        if self.threshold is not None:
            check_real("threshold", self.threshold, low=0.0)

    def _data(self, X, name):
        X = np.asarray(X, dtype=np.float64)
        n_cols = len(self.transforms)
        if X.ndim != 2 or X.shape[1] != n_cols:
            raise ValueError(f"{name} must be a (T, {n_cols}) array of the monitored signals, got shape {X.shape}")
        if not np.all(np.isfinite(X)):
            raise ValueError(f"{name} contains NaN or inf")
        if len(X) < self._window():
            raise ValueError(f"{name} has {len(X)} samples, fewer than one window ({self._window()} samples "
                             f"= {self.window_s} s at dt = {self.dt} s)")
        return X

    def _window(self):
        return int(round(self.window_s / self.dt))

    def fit(self, reference, calibration=None):
        """Fit the encoder and lambda_ref on ``reference`` ((T, D)); calibrate the threshold on
        ``calibration`` (a list of the same driver's (T, D) drives) unless ``threshold`` is given."""
        self._check_params()
        ref = self._data(reference, "reference")
        if self.threshold is None and not calibration:
            raise ValueError("give calibration drives (the reference driver's own) or a fixed threshold")
        self.encoder_ = SymbolEncoder(list(self.transforms), self.kappa1, self.kappa2, self.n_symbols).fit([ref])
        self.reference_ = self.encoder_.transform(ref)
        self.model_ = fit_hmm([self.reference_], self.n_states, self.n_symbols, self.rho,
                              random_state=self.random_state)
        self.threshold_ = None if self.threshold is None else float(self.threshold)
        cal = [self.window_scores(x)[1] for x in (calibration or [])]
        self.calibration_sigma_ = np.concatenate(cal) if cal else np.zeros(0)
        if self.threshold is None:
            self.threshold_ = float(np.quantile(self.calibration_sigma_, self.quantile))
        return self

    def sigma(self, X) -> float:
        """sigma(reference, X) of eq 6-15 for one stretch of data X ((T, D))."""
        check_fitted(self, "model_", "fit(reference, calibration)")
        return self._sigma(self._data(X, "X"), self._reference())

    def _reference(self):
        return check_sequences([self.reference_], self.n_symbols, name="reference_")

    def _sigma(self, X, reference):
        # sigma on checked data: X's symbols are checked once here, the reference once per call of
        # sigma or window_scores
        O = check_sequences([self.encoder_.transform(X)], self.n_symbols, name="X's symbols")
        lam = fit_hmm(O, self.n_states, self.n_symbols, self.rho)
        return sigma_from_log_p(cross_log_probabilities([reference, O], [self.model_, lam]))

    def window_scores(self, X) -> tuple:
        """(times, sigma): the end time (s) of every window of X and its score."""
        check_fitted(self, "model_", "fit(reference, calibration)")
        X, reference = self._data(X, "X"), self._reference()
        w, h = self._window(), max(1, int(round(self.hop_s / self.dt)))
        ends = np.arange(w, len(X) + 1, h)
        return ends * self.dt, np.array([self._sigma(X[e - w:e], reference) for e in ends])

    def watch(self, X) -> dict:
        """Watch X: ``times`` and ``sigma`` of its windows, ``low`` (below the threshold), and
        ``alarm_time``: the end of the window that completes the first run of ``n_consecutive``
        low windows (NaN for no alarm)."""
        check_fitted(self, "threshold_", "fit(reference, calibration)")
        times, sig = self.window_scores(X)
        low = sig < self.threshold_
        return {"times": times, "sigma": sig, "low": low, "alarm_time": first_alarm(times, low, self.n_consecutive)}

    def score(self, X) -> float:
        """The mean sigma of X's windows against the reference: higher is more like the reference driver
        (the estimator contract's ``score``; :meth:`watch` gives the windows and the alarm)."""
        check_fitted(self, "threshold_", "fit(reference, calibration)")
        return float(np.mean(self.window_scores(X)[1]))
