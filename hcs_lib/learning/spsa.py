"""Model optimisation by simultaneous perturbation stochastic approximation (section 9.2).

The thesis's closing chapter proposes to refine a learned HCS model against a task
criterion J whose dependence on the model's weights is known only through closed-loop
trials, and names SPSA (Spall) as one way to do it.  SPSA estimates the whole gradient
from two evaluations of J, whatever the number p of parameters:

    g_k = (J(theta_k + c_k Delta_k) - J(theta_k - c_k Delta_k)) / (2 c_k) * Delta_k^-1,
    theta_{k+1} = theta_k - a_k g_k,

with Delta_k a vector of independent +-1 (Rademacher) draws and the gains
a_k = a / (k + 1 + A)^alpha, c_k = c / (k + 1)^gamma (Spall's recommended exponents
alpha = 0.602, gamma = 0.101; A about a tenth of the iterations).

:func:`spsa_minimize` runs ``r`` independent replicates side by side (one seed each): every
iteration asks the criterion for its value at all 2r perturbed points in *one* call, so a
criterion that drives a batch of cars (:func:`hcs_lib.plant.control.drive`) evaluates every
replicate's pair of trials in one closed-loop batch.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..base import check_int, check_real

__all__ = ["SPSAResult", "spsa_minimize"]


@dataclass(frozen=True)
class SPSAResult:
    """What :func:`spsa_minimize` returns (arrays have a leading replicate axis r).

    ``theta`` (r, p): the final iterates; ``theta0`` (r, p): the starts; ``loss`` (r, n_evals):
    J at the iterates ``theta_k`` for k in ``evaluated_at`` (the start and every ``eval_every``-th
    iteration, always the last); ``best_theta`` (r, p) and ``best_loss`` (r,): each replicate's
    evaluated iterate of lowest J (SPSA's iterates do not decrease J monotonically, and the best
    one seen is the usual answer); ``n_calls``: calls of the criterion; ``n_points``: points at
    which J was evaluated in all.
    """

    theta: np.ndarray
    theta0: np.ndarray
    loss: np.ndarray
    evaluated_at: np.ndarray
    best_theta: np.ndarray
    best_loss: np.ndarray
    n_calls: int
    n_points: int


def _losses(loss, points, what):
    out = np.asarray(loss(points), dtype=np.float64)
    if out.shape != (len(points),):
        raise ValueError(f"the criterion must return one value per row of its (m, p) input, got shape {out.shape} "
                         f"for {len(points)} rows ({what})")
    if not np.all(np.isfinite(out)):
        raise ValueError(f"the criterion returned a non-finite value ({what}); give a finite penalty instead")
    return out


def spsa_minimize(loss, theta0, n_iter: int, a: float, c: float, A: float | None = None, alpha: float = 0.602,
                  gamma: float = 0.101, random_state=0, eval_every: int = 10, max_step: float | None = None
                  ) -> SPSAResult:
    """Minimise ``loss`` by SPSA from ``theta0``, for ``n_iter`` iterations.

    Parameters
    ----------
    loss : callable
        ``loss(points)`` with ``points`` an (m, p) array returns the (m,) criterion values.
    theta0 : array_like (p,) or (r, p)
        The start of each of r replicates (a 1-D start is shared by one replicate per seed).
    n_iter : int
    a, c : float
        Gain constants (step size and perturbation size, in the units of theta).
    A : float, optional
        Stability constant of the step gain (default: ``n_iter / 10``).
    alpha, gamma : float
        Gain exponents (Spall's 0.602 and 0.101; the asymptotically optimal ones are 1 and 1/6).
    random_state : int or sequence of int
        The seed of each replicate's perturbations (one int: seeds int, int + 1, ... for the r
        starts of ``theta0``; a sequence: one replicate per seed).
    eval_every : int
        J at the iterates every this many iterations (an extra batch of r points).
    max_step : float, optional
        Clip each component of a step a_k g_k to this size (a common safeguard against a
        single noisy gradient estimate throwing the iterate away).
    """
    if not callable(loss):
        raise TypeError("loss must be a callable taking an (m, p) array and returning (m,) values")
    theta = np.array(theta0, dtype=np.float64)
    if theta.ndim == 1:
        theta = theta[None]
    if theta.ndim != 2 or theta.shape[1] == 0 or not np.all(np.isfinite(theta)):
        raise ValueError(f"theta0 must be a finite (p,) or (r, p) array with p >= 1, got shape {np.shape(theta0)}")
    n_iter = check_int("n_iter", n_iter)
    eval_every = check_int("eval_every", eval_every)
    a = check_real("a", a, low=0.0, low_open=True)
    c = check_real("c", c, low=0.0, low_open=True)
    A = n_iter / 10.0 if A is None else check_real("A", A, low=0.0)
    alpha = check_real("alpha", alpha, low=0.0, low_open=True)
    gamma = check_real("gamma", gamma, low=0.0, low_open=True)
    if max_step is not None:
        max_step = check_real("max_step", max_step, low=0.0, low_open=True)
    if isinstance(random_state, (int, np.integer)) and not isinstance(random_state, bool):
        seeds = [int(random_state) + i for i in range(len(theta))]
    else:
        seeds = [int(s) for s in random_state]
        if len(theta) == 1:      # one start, one replicate per seed
            theta = np.repeat(theta, len(seeds), axis=0)
        if not seeds or len(seeds) != len(theta):
            raise ValueError(f"give one seed per replicate: {len(seeds)} seeds for {len(theta)} starts")
    r, p = theta.shape
    rngs = [np.random.default_rng(s) for s in seeds]
    start = theta.copy()
    hist, at = [_losses(loss, theta, "at the start")], [0]
    best, best_loss = theta.copy(), hist[0].copy()
    n_calls, n_points = 1, r
    for k in range(n_iter):
        ak = a / (k + 1 + A) ** alpha
        ck = c / (k + 1) ** gamma
        delta = np.stack([2.0 * rng.integers(0, 2, size=p) - 1.0 for rng in rngs])
        y = _losses(loss, np.concatenate([theta + ck * delta, theta - ck * delta]), f"iteration {k}")
        g = ((y[:r] - y[r:]) / (2.0 * ck))[:, None] / delta
        step = ak * g
        if max_step is not None:
            step = np.clip(step, -max_step, max_step)
        theta = theta - step
        n_calls += 1
        n_points += 2 * r
        if (k + 1) % eval_every == 0 or k + 1 == n_iter:
            hist.append(_losses(loss, theta, f"after iteration {k}"))
            at.append(k + 1)
            better = hist[-1] < best_loss
            best[better], best_loss[better] = theta[better], hist[-1][better]
            n_calls += 1
            n_points += r
    return SPSAResult(theta, start, np.stack(hist, axis=1), np.array(at), best, best_loss, n_calls, n_points)
