"""L-BFGS with a strong-Wolfe line search: ``torch.optim.LBFGS`` transcribed to NumPy.

The MLP baseline (:class:`~hcs_lib.learning.mlp.MLPRegressor` with ``optimizer="lbfgs"``) trains
networks of a few dozen weights, where torch's optimizer spends most of its time in per-call
overhead: the two-loop recursion over a history of 50 pairs is some 200 tensor calls an iteration.
:class:`LBFGS` is the same algorithm, step for step (torch 2.13's ``lbfgs.py``, itself after
minFunc and the Lua ``optim`` package): the same memory update (a pair is kept when
``y's > 1e-10``; the oldest is dropped past ``history_size``), the same initial step
``min(1, 1 / |g|_1) lr`` on the first iteration and ``lr`` after, the same strong-Wolfe bracketing
and zoom with cubic interpolation (c1 = 1e-4, c2 = 0.9, at most ``max_eval`` evaluations a step)
and the same stopping tests.  Only the rounding differs: the sums run in another order.
``tests/test_mlp_torch_oracle.py`` holds it to torch's own optimizer.
"""
from __future__ import annotations

import numpy as np

from ._kernels import lbfgs_direction

__all__ = ["LBFGS"]


def _cubic_interpolate(x1, f1, g1, x2, f2, g2, bounds=None):
    """The minimiser of the cubic through (x1, f1, g1) and (x2, f2, g2), clipped to ``bounds``
    (default: the interval between the points); the interval's middle when the cubic has none."""
    xmin_bound, xmax_bound = bounds if bounds is not None else ((x1, x2) if x1 <= x2 else (x2, x1))
    d1 = g1 + g2 - 3 * (f1 - f2) / (x1 - x2)
    d2_square = d1 ** 2 - g1 * g2
    if d2_square >= 0:
        d2 = np.sqrt(d2_square)
        if x1 <= x2:
            min_pos = x2 - (x2 - x1) * ((g2 + d2 - d1) / (g2 - g1 + 2 * d2))
        else:
            min_pos = x1 - (x1 - x2) * ((g1 + d2 - d1) / (g1 - g2 + 2 * d2))
        return min(max(min_pos, xmin_bound), xmax_bound)
    return (xmin_bound + xmax_bound) / 2.0


def _strong_wolfe(obj_func, x, t, d, f, g, gtd, c1=1e-4, c2=0.9, tolerance_change=1e-9, max_ls=25):
    """Step length along ``d`` from ``x`` meeting the strong Wolfe conditions: (f, g, t, evaluations)."""
    d_norm = float(np.max(np.abs(d)))
    f_new, g_new = obj_func(x, t, d)
    ls_func_evals = 1
    gtd_new = float(g_new @ d)
    t_prev, f_prev, g_prev, gtd_prev = 0.0, f, g, gtd
    done = False
    ls_iter = 0
    # bracket an interval containing a point satisfying the Wolfe criteria
    while ls_iter < max_ls:
        if f_new > (f + c1 * t * gtd) or (ls_iter > 1 and f_new >= f_prev):
            bracket, bracket_f = [t_prev, t], [f_prev, f_new]
            bracket_g, bracket_gtd = [g_prev, g_new], [gtd_prev, gtd_new]
            break
        if abs(gtd_new) <= -c2 * gtd:
            bracket, bracket_f, bracket_g = [t], [f_new], [g_new]
            done = True
            break
        if gtd_new >= 0:
            bracket, bracket_f = [t_prev, t], [f_prev, f_new]
            bracket_g, bracket_gtd = [g_prev, g_new], [gtd_prev, gtd_new]
            break
        # interpolate
        min_step = t + 0.01 * (t - t_prev)
        max_step = t * 10
        tmp = t
        t = _cubic_interpolate(t_prev, f_prev, gtd_prev, t, f_new, gtd_new, bounds=(min_step, max_step))
        t_prev, f_prev, g_prev, gtd_prev = tmp, f_new, g_new, gtd_new
        f_new, g_new = obj_func(x, t, d)
        ls_func_evals += 1
        gtd_new = float(g_new @ d)
        ls_iter += 1
    if ls_iter == max_ls:
        bracket, bracket_f, bracket_g = [0, t], [f, f_new], [g, g_new]
    # zoom: refine the bracket until a point satisfies the criteria
    insuf_progress = False
    low_pos, high_pos = (0, 1) if bracket_f[0] <= bracket_f[-1] else (1, 0)
    while not done and ls_iter < max_ls:
        if abs(bracket[1] - bracket[0]) * d_norm < tolerance_change:
            break
        t = _cubic_interpolate(bracket[0], bracket_f[0], bracket_gtd[0], bracket[1], bracket_f[1], bracket_gtd[1])
        # a point too close to an end of the bracket moves to 0.1 of its length from it
        eps = 0.1 * (max(bracket) - min(bracket))
        if min(max(bracket) - t, t - min(bracket)) < eps:
            if insuf_progress or t >= max(bracket) or t <= min(bracket):
                t = max(bracket) - eps if abs(t - max(bracket)) < abs(t - min(bracket)) else min(bracket) + eps
                insuf_progress = False
            else:
                insuf_progress = True
        else:
            insuf_progress = False
        f_new, g_new = obj_func(x, t, d)
        ls_func_evals += 1
        gtd_new = float(g_new @ d)
        ls_iter += 1
        if f_new > (f + c1 * t * gtd) or f_new >= bracket_f[low_pos]:
            # Armijo condition not met, or not lower than the lowest point
            bracket[high_pos], bracket_f[high_pos], bracket_g[high_pos] = t, f_new, g_new
            bracket_gtd[high_pos] = gtd_new
            low_pos, high_pos = (0, 1) if bracket_f[0] <= bracket_f[1] else (1, 0)
        else:
            if abs(gtd_new) <= -c2 * gtd:
                done = True          # Wolfe conditions met
            elif gtd_new * (bracket[high_pos] - bracket[low_pos]) >= 0:
                # the old high becomes the new low
                bracket[high_pos], bracket_f[high_pos] = bracket[low_pos], bracket_f[low_pos]
                bracket_g[high_pos], bracket_gtd[high_pos] = bracket_g[low_pos], bracket_gtd[low_pos]
            bracket[low_pos], bracket_f[low_pos], bracket_g[low_pos] = t, f_new, g_new
            bracket_gtd[low_pos] = gtd_new
    return bracket_f[low_pos], bracket_g[low_pos], bracket[low_pos], ls_func_evals


class LBFGS:
    """``torch.optim.LBFGS(lr, max_iter, max_eval, tolerance_grad, tolerance_change, history_size,
    line_search_fn="strong_wolfe")`` on one flat float64 vector.

    ``step(x, fun)`` runs up to ``max_iter`` iterations from ``x`` (updated in place), ``fun(w)``
    returning the loss at ``w`` and its gradient (a new array); the memory (the history of pairs, the
    last direction and step) carries from one ``step`` to the next, as torch's state does.  Returns
    the loss at ``x`` on entry.
    """

    def __init__(self, lr: float = 1.0, max_iter: int = 20, max_eval: int | None = None,
                 tolerance_grad: float = 1e-7, tolerance_change: float = 1e-9, history_size: int = 100):
        self.lr, self.max_iter = float(lr), int(max_iter)
        self.max_eval = max_iter * 5 // 4 if max_eval is None else int(max_eval)
        self.tolerance_grad, self.tolerance_change = float(tolerance_grad), float(tolerance_change)
        self.history_size = int(history_size)
        self.n_iter = 0
        self.func_evals = 0
        self.d = self.t = self.prev_flat_grad = None
        self.old_dirs, self.old_stps, self.ro = [], [], []
        self.H_diag = 1.0

    def step(self, x: np.ndarray, fun) -> float:
        lr, tolerance_change = self.lr, self.tolerance_change
        orig_loss, flat_grad = fun(x)
        loss = float(orig_loss)
        current_evals = 1
        self.func_evals += 1
        if np.max(np.abs(flat_grad)) <= self.tolerance_grad:
            return orig_loss
        d, t = self.d, self.t
        n_iter = 0
        while n_iter < self.max_iter:
            n_iter += 1
            self.n_iter += 1
            # the descent direction
            if self.n_iter == 1:
                d = -flat_grad
                self.old_dirs, self.old_stps, self.ro = [], [], []
                self.H_diag = 1.0
            else:
                y = flat_grad - self.prev_flat_grad
                s = d * t
                ys = float(y @ s)
                if ys > 1e-10:
                    if len(self.old_dirs) == self.history_size:
                        self.old_dirs.pop(0)
                        self.old_stps.pop(0)
                        self.ro.pop(0)
                    self.old_dirs.append(y)
                    self.old_stps.append(s)
                    self.ro.append(1.0 / ys)
                    self.H_diag = ys / float(y @ y)
                # the approximate inverse Hessian times the gradient (the two-loop recursion)
                d = lbfgs_direction(flat_grad, np.array(self.old_dirs).reshape(-1, flat_grad.size),
                                    np.array(self.old_stps).reshape(-1, flat_grad.size),
                                    np.array(self.ro, dtype=np.float64), self.H_diag)
            self.prev_flat_grad = flat_grad.copy()
            prev_loss = loss
            # the step length
            t = min(1.0, 1.0 / float(np.sum(np.abs(flat_grad)))) * lr if self.n_iter == 1 else lr
            gtd = float(flat_grad @ d)
            if gtd > -tolerance_change:
                break
            x_init = x.copy()

            def obj_func(x0, t, d):
                return fun(x0 + t * d)

            loss, flat_grad, t, ls_func_evals = _strong_wolfe(obj_func, x_init, t, d, loss, flat_grad, gtd,
                                                              max_ls=self.max_eval - current_evals)
            loss = float(loss)
            x += t * d
            opt_cond = np.max(np.abs(flat_grad)) <= self.tolerance_grad
            current_evals += ls_func_evals
            self.func_evals += ls_func_evals
            if n_iter == self.max_iter or current_evals >= self.max_eval or opt_cond:
                break
            if np.max(np.abs(d * t)) <= tolerance_change:     # no progress
                break
            if abs(loss - prev_loss) < tolerance_change:
                break
        self.d, self.t = d, t
        return orig_loss
