"""The thesis's schematics, drawn from the objects they explain (plumbing for the chapters, not science).

Each function takes a fitted object of the library (or the settings in use) and returns a
matplotlib figure whose boxes, units, states and arrows are read off that object: change a
parameter (hidden units, states, codes, k) and the picture changes with it.  Every figure also
carries what it drew as ``fig.schematic`` (a dict of plain values), which the tests compare
with the object.

- :func:`hcs_model`          Fig. 2-4: the human controller, and the HCS model with its input space
- :func:`body_view`          the road as the models see it: the body-frame view z of eq 2-24
- :func:`cascade`            Fig. 3-1: a cascade network as it grows, unit by unit
- :func:`hybrid_controller`  Fig. 5-1 (and Fig. 5-13 for ``pedal="switched"``): the hybrid controller
- :func:`hmm`                Fig. 6-3: an HMM's states, strongest transitions and output symbols
- :func:`similarity`         Fig. 6-4: the four normalised probabilities that make up sigma
- :func:`symbol_conversion`  Fig. 6-7: data to symbols, stage by stage, through a fitted encoder
- :func:`walsh`              Fig. 6-8: the Walsh functions and a stretch of control data
- :func:`lbg`                Fig. 6-10: the LBG algorithm with a fitted quantiser's codebook sizes
- :func:`instructors`        Fig. 9-1: virtual instructors, from a model-by-human table of sigma
- :func:`advice`             Fig. 9-2: an expert's model advising an apprentice, along his recorded run
"""
from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Circle, FancyArrowPatch, FancyBboxPatch

from .base import check_fitted

__all__ = ["pretty_space", "hcs_model", "body_view", "cascade", "hybrid_controller", "hmm", "similarity",
           "symbol_conversion", "walsh", "lbg", "instructors", "advice"]

_BOX = {"boxstyle": "round,pad=0.02,rounding_size=0.02", "linewidth": 1.0, "edgecolor": "0.25"}
_FILL = {"data": "#eef3fb", "model": "#fdf1e0", "plant": "#e9f5e9", "human": "#f6e8f3", "out": "#ffffff"}


def _canvas(w=7.5, h=3.6):
    fig, ax = plt.subplots(figsize=(w, h))
    ax.set_axis_off()
    return fig, ax


def _box(ax, x, y, w, h, text, kind="model", size=10):
    """A rounded box centred at (x, y), ``w`` by ``h`` in axes units; returns its centre and size."""
    ax.add_patch(FancyBboxPatch((x - w / 2, y - h / 2), w, h, facecolor=_FILL[kind], **_BOX,
                                transform=ax.transAxes))
    ax.text(x, y, text, ha="center", va="center", fontsize=size, transform=ax.transAxes, wrap=True)
    return (x, y, w, h)


def _edge(b, toward):
    """The point on box ``b``'s border toward the point ``toward`` (both in axes units)."""
    x, y, w, h = b
    dx, dy = toward[0] - x, toward[1] - y
    if dx == dy == 0:
        return x, y
    t = min((w / 2) / abs(dx) if dx else np.inf, (h / 2) / abs(dy) if dy else np.inf)
    return x + t * dx, y + t * dy


def _arrow(ax, a, b, text=None, rad=0.0, size=9, offset=(0.0, 0.02), width=0.9, color="0.2"):
    """An arrow from box (or point) ``a`` to box (or point) ``b``, labelled ``text`` at its middle;
    returns its two ends."""
    pa = a[:2] if len(a) == 2 else _edge(a, b[:2])
    pb = b[:2] if len(b) == 2 else _edge(b, a[:2])
    ax.add_patch(FancyArrowPatch(pa, pb, arrowstyle="-|>", mutation_scale=11, linewidth=width, color=color,
                                 connectionstyle=f"arc3,rad={rad}", transform=ax.transAxes))
    if text:
        ax.text((pa[0] + pb[0]) / 2 + offset[0], (pa[1] + pb[1]) / 2 + offset[1], text, ha="center",
                va="bottom", fontsize=size, transform=ax.transAxes, color="0.15")
    return pa, pb


_SUP = str.maketrans("0123456789", "⁰¹²³⁴⁵⁶⁷⁸⁹")


def pretty_space(space) -> str:
    """An input space as the thesis writes it: {x³, u³, z¹⁰} for the shorthand of eq 2-28, else each
    history and the view with its length as an exponent."""
    c = space.counts
    if c[0] == c[1] == c[2] and c[3] == c[4] and c[5] == c[6]:
        parts = [("x", c[0]), ("u", c[3]), ("z", c[5])]
    else:
        parts = list(zip(("v_ξ", "v_η", "ω", "δ", "φ", "r_x", "r_y"), c))
    return "{" + ", ".join(f"{n}{str(k).translate(_SUP)}" for n, k in parts if k) + "}"


# --------------------------------------------------------------------------------------- Chapter 2
def hcs_model(space, title: str = "Fig. 2-4"):
    """Fig. 2-4 from an :class:`~hcs_lib.plant.input_space.InputSpace`: (a) the human closes the loop;
    (b) a static HCS model does, fed the time-delayed histories and the road view that ``space`` holds."""
    fig, (a, b) = plt.subplots(1, 2, figsize=(10.5, 3.8), gridspec_kw={"width_ratios": [1, 1.7]})
    for ax in (a, b):
        ax.set_axis_off()
    road = _box(a, 0.2, 0.82, 0.3, 0.14, "road ahead", "data")
    human = _box(a, 0.2, 0.45, 0.3, 0.16, "human driver", "human")
    car = _box(a, 0.8, 0.45, 0.3, 0.16, "car\n(eqs 2-1..2-19)", "plant")
    _arrow(a, road, human, "what he sees", offset=(0.12, 0.0))
    _arrow(a, human, car, "δ, φ (mouse)")
    _arrow(a, (0.8, 0.37), (0.2, 0.37), "motion he feels and sees", rad=-0.5, offset=(0, -0.24))
    a.set_title("(a) the human controls the car", fontsize=10)

    hist = [("v_ξ", space.n_vxi), ("v_η", space.n_veta), ("ω", space.n_omega), ("δ", space.n_delta),
            ("φ", space.n_phi)]
    shown = [(n, k) for n, k in hist if k]
    y = np.linspace(0.9, 0.26, max(len(shown) + (1 if space.n_rx else 0), 1))
    inputs = []
    for (name, k), yy in zip(shown, y):
        taps = f"{name}(k), …, {name}(k−{k - 1})" if k > 1 else f"{name}(k)"
        inputs.append(_box(b, 0.22, yy, 0.38, 0.075, f"{taps}  [{k}]", "data", 8.5))
    if space.n_rx:
        inputs.append(_box(b, 0.22, y[len(shown)], 0.38, 0.075, f"road view z: r_x, r_y (1..{space.n_rx})  "
                           f"[{space.n_rx + space.n_ry}]", "data", 8.5))
    model = _box(b, 0.62, 0.6, 0.2, 0.3, f"HCS model Γ\n{space.n_in} inputs\n(a static map)", "model", 9)
    car_b = _box(b, 0.9, 0.6, 0.15, 0.18, "car", "plant", 9)
    for box in inputs:
        _arrow(b, box, model)
    _arrow(b, model, car_b, "δ, φ\n(k+1)", offset=(0, 0.03))
    _arrow(b, (0.9, 0.5), (0.2, 0.22), None, rad=-0.35)
    b.text(0.55, 0.04, "each step, delays z⁻¹ turn the state and the controls into the next step's history",
           fontsize=8.5, ha="center", transform=b.transAxes, color="0.3")
    b.set_title(f"(b) a model of the input space {pretty_space(space)} replaces him", fontsize=10)
    fig.suptitle(f"{title}: from a human controller to an HCS model", fontsize=10)
    fig.tight_layout()
    fig.schematic = {"inputs": {n: k for n, k in hist}, "n_view": space.n_rx + space.n_ry, "n_in": space.n_in}
    return fig


def body_view(road, state, n_r: int, horizon: float | None = None, title: str = "the road view z (eq 2-24)"):
    """The road around a car at ``state`` (left) and the ``n_r`` median points the models see, in the
    car's own frame (right): ``r_x`` to the right, ``r_y`` ahead (:meth:`~hcs_lib.plant.roads.Road.view`)."""
    from .plant.roads import HORIZON

    horizon = HORIZON if horizon is None else float(horizon)
    state = np.asarray(state, dtype=np.float64)
    z = road.view(state, n_r, horizon=horizon)
    rx, ry = z[:n_r], z[n_r:]
    x, y, th = state[3], state[4], state[5]
    s0 = road.project(x, y)[0]
    s = np.linspace(max(s0 - 40, 0), min(s0 + 1.5 * horizon, road.length), 300)
    px, py = road.position(s).T
    fig, (a, b) = plt.subplots(1, 2, figsize=(8.5, 3.6))
    a.plot(px, py, color="0.4", lw=1, label="median")
    right = np.array([np.cos(th), -np.sin(th)])
    fwd = np.array([np.sin(th), np.cos(th)])
    a.plot(x, y, "o", ms=6, color="C3", label="car (arrow: its heading)")
    a.annotate("", xy=(x + 0.12 * horizon * fwd[0], y + 0.12 * horizon * fwd[1]), xytext=(x, y),
               arrowprops={"arrowstyle": "-|>", "color": "C3", "lw": 1.5})
    pts = np.outer(rx, right) + np.outer(ry, fwd) + [x, y]
    a.plot(pts[:, 0], pts[:, 1], "o", ms=4, color="C0", label=f"the {n_r} points of z")
    a.set_aspect("equal", adjustable="datalim")
    a.legend(fontsize=8.5, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2)
    a.set_title("world frame (m)", fontsize=10)
    b.axhline(0, color="0.8", lw=0.6)
    b.axvline(0, color="0.8", lw=0.6)
    b.plot(rx, ry, "o-", ms=4, color="C0")
    for i in range(n_r):
        b.annotate(f"{i + 1}", (rx[i], ry[i]), textcoords="offset points", xytext=(4, 0), fontsize=8)
    b.plot(0, 0, marker="^", ms=10, color="C3")
    b.set_xlabel("r_x: to the right (m)")
    b.set_ylabel("r_y: ahead (m)")
    b.set_title(f"body frame: z = (r_x(1..{n_r}), r_y(1..{n_r})), {horizon:g} m ahead", fontsize=10)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.schematic = {"n_r": n_r, "r_x": rx.copy(), "r_y": ry.copy(), "horizon": horizon}
    return fig


# --------------------------------------------------------------------------------------- Chapter 3
def cascade(net, stages=None, max_inputs: int = 6, title: str = "Fig. 3-1"):
    """Fig. 3-1 from a fitted :class:`~hcs_lib.learning.networks.CascadeNetwork`: the network at each of
    ``stages`` (default: no hidden unit, one, and all of them), its input lines (bias first), each hidden
    unit with its activation and its frozen input weights (filled squares: from every input and every
    earlier unit, the cascade), and the output weights, trained again after every unit (crosses)."""
    check_fitted(net, "hidden_", "fit(X, y)")
    n_h = int(net.n_hidden_)
    if stages is None:
        stages = sorted({0, min(1, n_h), n_h})
    stages = [int(s) for s in stages]
    if any(s < 0 or s > n_h for s in stages):
        raise ValueError(f"stages must lie in 0..{n_h} (the network's hidden units), got {stages}")
    n_in, n_o = int(net.n_inputs_), int(net.n_outputs_)
    cols = ["1"] + [f"x{i + 1}" for i in range(n_in)]
    if len(cols) > max_inputs + 1:           # many inputs (an HCS model): the first few, a gap, the last
        cols = cols[:max_inputs - 1] + ["…"] + cols[-1:]
    acts = [u["kind"] for u in net.hidden_]
    fig, axes = plt.subplots(1, len(stages), figsize=(3.2 * len(stages), 3.4), squeeze=False)
    for ax, h in zip(axes[0], stages):
        nc = len(cols)
        xs = np.arange(nc + h, dtype=float)
        top = h + 1.0
        for i, c in enumerate(cols):        # input lines
            ax.plot([i, i], [0, top + 0.3], color="0.55", lw=0.8)
            ax.text(i, -0.35, c, ha="center", va="top", fontsize=10)
        for k in range(h):                  # hidden unit k at row k + 1, its output line at column nc + k
            yk = k + 1.0
            ax.plot([0, nc + k], [yk, yk], color="0.3", lw=0.8)
            ax.plot(xs[:nc + k], np.full(nc + k, yk), "s", ms=4, color="0.2")
            ax.add_patch(Circle((nc + k, yk), 0.28, facecolor=_FILL["model"], edgecolor="0.2", zorder=3))
            ax.text(nc + k, yk, str(k + 1), ha="center", va="center", fontsize=8.5, zorder=4)
            ax.text(nc + k + 0.35, yk - 0.3, acts[k], fontsize=8, color="0.3")
            ax.plot([nc + k, nc + k], [yk + 0.28, top + 0.3], color="C1", lw=0.9)
        for o in range(n_o):                # output units: every line, weights retrained each stage
            yo = top + 0.3 + 0.5 * o
            ax.plot([0, nc + h], [yo, yo], color="C0", lw=0.9)
            ax.plot(xs[:nc + h], np.full(nc + h, yo), "x", ms=5, color="C0")
            ax.add_patch(Circle((nc + h + 0.2, yo), 0.25, facecolor=_FILL["data"], edgecolor="C0", zorder=3))
            ax.text(nc + h + 0.2, yo, f"y{o + 1}" if n_o > 1 else "y", ha="center", va="center", fontsize=8.5,
                    zorder=4)
        ax.set_xlim(-0.8, nc + h + 1.2)
        ax.set_ylim(-1.0, top + 0.6 + 0.5 * n_o)
        ax.set_aspect("equal", adjustable="box")
        ax.set_axis_off()
        n_w = (n_in + 1) * h + h * (h - 1) // 2 + (n_in + 1 + h) * n_o
        ax.set_title(f"{h} hidden unit{'s' if h != 1 else ''} ({n_w} weights)", fontsize=10)
    fig.suptitle(f"{title}: the cascade grows one hidden unit at a time (■ frozen, × trained)", fontsize=10)
    fig.tight_layout()
    fig.schematic = {"stages": stages, "activations": acts, "n_inputs": n_in, "n_outputs": n_o}
    return fig


# --------------------------------------------------------------------------------------- Chapter 5
def hybrid_controller(model, title: str | None = None):
    """Fig. 5-1 from a fitted :class:`~hcs_lib.learning.hybrid.HybridModel` (Fig. 5-13 when its pedal is
    ``"switched"``): the input vector, the linear Ck steering, the code of the vector quantiser, the
    action models and priors, the pedal's increments and the v_min rule, with the values fitted."""
    from .learning.hybrid import N_ACTIONS
    from .plant.runs import MPS_TO_MPH

    check_fitted(model, "steering_", "fit(runs, roads)")
    pedal = model.pedal
    title = title or ("Fig. 5-13" if pedal == "switched" else "Fig. 5-1")
    fig, ax = _canvas(10, 3.4 if pedal != "switched" else 4.4)
    space = model.space
    top, mid, low = 0.84, 0.5, 0.16
    zeta = _box(ax, 0.11, mid, 0.17, 0.3, f"input vector ζ(k)\n{pretty_space(space)}\n{space.n_in} inputs",
                "data", 7.5)
    steer = _box(ax, 0.46, top, 0.3, 0.14, f"steering: linear Ck\n({space.n_in} weights + bias)", "model", 9)
    out_d = _box(ax, 0.88, top, 0.16, 0.1, "δ(k+1)", "out")
    _arrow(ax, zeta, steer)
    _arrow(ax, steer, out_d)
    n_codes = int(model.codebook_.shape[0]) if getattr(model, "codebook_", None) is not None else None
    drawn = {"pedal": pedal, "n_inputs": space.n_in, "n_codes": n_codes, "n_actions": N_ACTIONS,
             "dphi_g": float(model.dphi_g_), "dphi_b": float(model.dphi_b_)}
    increments = f"Δφ_g = {model.dphi_g_:.0f} N, Δφ_b = {model.dphi_b_:.0f} N"
    if pedal == "mlp":
        last = _box(ax, 0.46, mid, 0.3, 0.16, f"behaviour-cloning MLP\nP(A_i | ζ) over the {N_ACTIONS} actions",
                    "model", 7.5)
        _arrow(ax, zeta, last)
    else:
        vq = _box(ax, 0.35, mid, 0.16, 0.16, f"vector quantiser\n{n_codes} codes:\ncode S_l", "model", 9)
        _arrow(ax, zeta, vq)
        if pedal == "switched":
            last = _box(ax, 0.6, mid, 0.22, 0.18, "switch gas ↔ brake?\n(the one discrete event,\nfrom the code)",
                        "model", 7.5)
            _arrow(ax, vq, last)
            gas = _box(ax, 0.36, low, 0.21, 0.12, "φ ≥ 0: least-squares\npedal model", "model", 9)
            brake = _box(ax, 0.61, low, 0.21, 0.12, "φ < 0: least-squares\npedal model", "model", 9)
            _arrow(ax, last, gas)
            _arrow(ax, last, brake)
            drawn["pedal_models"] = len(model.pedal_models_)
        else:
            last = _box(ax, 0.6, mid, 0.22, 0.18, f"P(A_i | S_l), eq 5-19\n{N_ACTIONS} actions A_i, priors\n"
                        f"ε_s = {model.eps_s_:g} ({model.modification_})", "model", 9)
            _arrow(ax, vq, last)
    pedal_box = _box(ax, 0.88, mid, 0.16, 0.18, "φ(k+1):\nφ(k) ± Δφ\nor a switch" if pedal == "switched" else
                     "φ(k+1) =\nφ(k) ± Δφ", "out", 9)
    _arrow(ax, last, pedal_box, None)
    if pedal == "switched":
        _arrow(ax, gas, pedal_box)
        _arrow(ax, brake, pedal_box)
    ax.text(0.88, mid - 0.17, increments, ha="center", fontsize=8.5, transform=ax.transAxes, color="0.3")
    if getattr(model, "v_min_", None) is not None:
        ax.text(0.88, mid - 0.24, f"rule 5-27: no braking below\nv_min = {model.v_min_ * MPS_TO_MPH:.1f} mi/h",
                ha="center", va="top", fontsize=8.5, transform=ax.transAxes, color="0.3")
        drawn["v_min"] = float(model.v_min_)
    ax.text(0.11, 0.2 if pedal != "switched" else 0.08, "the car (eqs 2-1..2-19) gives\nx(k+1); the road z(k+1)",
            ha="center", fontsize=8.5, transform=ax.transAxes, color="0.3")
    ax.set_title(f"{title}: the hybrid controller — continuous steering, "
                 f"{'switched' if pedal == 'switched' else 'stochastic'} pedal", fontsize=10)
    fig.schematic = drawn
    return fig


# --------------------------------------------------------------------------------------- Chapter 6
def hmm(model, top: int = 2, title: str = "Fig. 6-3"):
    """Fig. 6-3 from a fitted :class:`~hcs_lib.validation.hmm.DiscreteHMM`: its states on a ring with their
    self-transition probability, each state's ``top`` strongest transitions to other states as arrows
    (width by probability), and each state's output probabilities over the L symbols (right)."""
    check_fitted(model, "transmat_", "fit(sequences)")
    A, B, pi = model.transmat_, model.emissionprob_, model.startprob_
    n, L = B.shape
    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.8), gridspec_kw={"width_ratios": [1, 1.2]})
    ang = np.pi / 2 - 2 * np.pi * np.arange(n) / n
    pos = np.column_stack([np.cos(ang), np.sin(ang)]) * (0.0 if n == 1 else 1.0)
    edges = []
    for i in range(n):
        others = [j for j in np.argsort(-A[i], kind="stable") if j != i][:top]
        for j in others:
            if A[i, j] > 1e-3:
                edges.append((i, int(j), float(A[i, j])))
                a.add_patch(FancyArrowPatch(pos[i], pos[j], arrowstyle="-|>", mutation_scale=11,
                                            linewidth=0.5 + 3 * A[i, j], color="C0", alpha=0.8,
                                            connectionstyle="arc3,rad=0.18", shrinkA=14, shrinkB=14))
    for i in range(n):
        a.add_patch(Circle(pos[i], 0.2, facecolor=_FILL["model"], edgecolor="0.2", zorder=3))
        a.text(*pos[i], f"q{i + 1}\n{A[i, i]:.2f}", ha="center", va="center", fontsize=8.5, zorder=4)
    a.set_xlim(-1.5, 1.5)
    a.set_ylim(-1.5, 1.5)
    a.set_aspect("equal")
    a.set_axis_off()
    a.set_title(f"{n} states: a_ii inside, the {top} strongest a_ij as arrows", fontsize=10)
    im = b.imshow(B, aspect="auto", cmap="Blues", interpolation="nearest")
    b.set_yticks(range(n), [f"q{i + 1}" for i in range(n)])
    b.set_xlabel(f"output symbol l (L = {L})")
    b.set_title("b_j(l): each state's output probabilities", fontsize=10)
    fig.colorbar(im, ax=b, fraction=0.04)
    fig.suptitle(f"{title}: a {n}-state HMM with {L} output symbols (λ = (A, B, π))", fontsize=10)
    fig.tight_layout()
    fig.schematic = {"n_states": n, "n_symbols": L, "edges": edges, "self": np.diag(A).copy(), "start": pi.copy()}
    return fig


def similarity(result, names=("O₁", "O₂"), title: str = "Fig. 6-4"):
    """Fig. 6-4 from a :class:`~hcs_lib.validation.similarity.SimilarityResult`: each set of sequences
    trains its own HMM (P11, P22), is scored on the other's (P12, P21), and sigma (eq 6-15) is made of
    the four normalised probabilities (eq 6-14), with the values of this comparison."""
    if not (hasattr(result, "P") and hasattr(result, "models")):
        raise TypeError("result must be a SimilarityResult (what hcs_lib.validation.similarity.similarity returns), "
                        f"got {type(result).__name__}")
    P, sigma = np.asarray(result.P), float(result.sigma)
    m1, m2 = result.models
    fig, ax = _canvas(9.0, 4.0)
    o1 = _box(ax, 0.11, 0.78, 0.17, 0.13, names[0], "data")
    o2 = _box(ax, 0.11, 0.22, 0.17, 0.13, names[1], "data")
    l1 = _box(ax, 0.5, 0.78, 0.2, 0.17, f"λ₁\n{m1.n_states} states,\n{m1.n_symbols} symbols", "model", 9)
    l2 = _box(ax, 0.5, 0.22, 0.2, 0.17, f"λ₂\n{m2.n_states} states,\n{m2.n_symbols} symbols", "model", 9)
    _arrow(ax, o1, l1)
    _arrow(ax, o2, l2)
    _arrow(ax, o1, l2)
    _arrow(ax, o2, l1)
    ax.text(0.27, 0.86, f"trains λ₁; P₁₁ = {P[0, 0]:.3f}", fontsize=9, transform=ax.transAxes, ha="center")
    ax.text(0.27, 0.1, f"trains λ₂; P₂₂ = {P[1, 1]:.3f}", fontsize=9, transform=ax.transAxes, ha="center")
    ax.text(0.21, 0.5, f"{names[0]} on λ₂:\nP₁₂ = {P[0, 1]:.3f}", fontsize=9, transform=ax.transAxes, ha="right",
            va="center")
    ax.text(0.39, 0.5, f"{names[1]} on λ₁:\nP₂₁ = {P[1, 0]:.3f}", fontsize=9, transform=ax.transAxes, ha="left",
            va="center")
    sig = _box(ax, 0.83, 0.5, 0.28, 0.3, "σ = √(P₁₂ P₂₁ / (P₁₁ P₂₂))\n(eq 6-15)\n" + f"= {sigma:.3g}", "out", 10)
    _arrow(ax, l1, sig)
    _arrow(ax, l2, sig)
    ax.text(0.5, -0.02, "Pᵢⱼ = P(Oᵢ | λⱼ)^(1/Tᵢ), the probability per symbol (eq 6-14)", ha="center",
            fontsize=9, transform=ax.transAxes, color="0.3")
    ax.set_title(f"{title}: four normalised probabilities make up the similarity measure", fontsize=10)
    fig.schematic = {"P": P.copy(), "sigma": sigma, "n_states": (m1.n_states, m2.n_states)}
    return fig


def symbol_conversion(encoder, X, signals=None, title: str = "Fig. 6-7"):
    """Fig. 6-7 from a fitted :class:`~hcs_lib.validation.similarity.SymbolEncoder` and one data set ``X``
    (t, D): the signals as they are, normalised by the encoder's scale vector, cut into frames of kappa_1
    samples every kappa_2 and turned into spectra (one transform per signal: the feature matrix), and
    quantised into the symbol sequence the HMMs see."""
    from .validation.spectral import feature_matrix, normalize

    check_fitted(encoder, "quantizer_", "fit(datasets)")
    X = np.asarray(X, dtype=np.float64)
    if X.ndim != 2 or X.shape[1] != len(encoder.transforms):
        raise ValueError(f"X must be a (t, {len(encoder.transforms)}) data set, one column per transform of the "
                         f"encoder, got shape {X.shape}")
    D = X.shape[1]
    signals = list(signals) if signals is not None else [f"signal {d + 1}" for d in range(D)]
    U = normalize(X, encoder.scale_)
    F = encoder.features(X)
    O = encoder.transform(X)
    tr = list(encoder.transforms)
    fig, axes = plt.subplots(4, 1, figsize=(7.5, 7.2), gridspec_kw={"height_ratios": [1, 1, 1.3, 0.8]})
    for d in range(D):
        axes[0].plot(X[:, d], lw=0.6, label=signals[d])
        axes[1].plot(U[:, d], lw=0.6)
    axes[0].set_title("(1) the data set X: one column per signal", fontsize=10)
    axes[0].legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))   # beside the traces, not on them
    axes[1].set_title("(2) normalised by the scale vector s (eq 6-40)", fontsize=10)
    shown = np.log10(F.T + 1e-6 * max(float(F.max()), 1e-300))      # spectra span decades: a log scale
    im = axes[2].imshow(shown, aspect="auto", cmap="magma", interpolation="nearest")
    axes[2].grid(False)
    # each signal's band: the features of its transform on one frame (kappa_1 samples)
    widths = [feature_matrix(U[:encoder.kappa1, [d]], [tr[d]], encoder.kappa1, encoder.kappa2).shape[1]
              for d in range(D)]
    edges = np.cumsum([0] + widths)
    for e in edges[1:-1]:
        axes[2].axhline(e - 0.5, color="w", lw=0.6)
    axes[2].set_yticks((edges[:-1] + edges[1:]) / 2 - 0.5, [f"{s} ({t})" for s, t in zip(signals, tr)], fontsize=8)
    axes[2].set_title(f"(3) spectra of frames of κ₁ = {encoder.kappa1} samples every κ₂ = {encoder.kappa2}: "
                      f"{F.shape[1]} features per frame (log₁₀)", fontsize=10)
    fig.colorbar(im, ax=axes[2], fraction=0.03)
    axes[3].step(np.arange(O.size), O, where="post", lw=0.8, color="C3")
    axes[3].set_title(f"(4) vector-quantised: {O.size} symbols from L = {encoder.n_symbols}", fontsize=10)
    axes[3].set_xlabel("frame")
    fig.suptitle(f"{title}: from control data to a sequence of discrete symbols", fontsize=10)
    fig.tight_layout()
    fig.schematic = {"transforms": tr, "widths": widths, "n_features": F.shape[1], "n_frames": F.shape[0],
                     "n_symbols": encoder.n_symbols,
                     "kappa": (encoder.kappa1, encoder.kappa2)}
    return fig


def walsh(k: int, sample=None, sample_label: str = "φ", n_shown: int = 8, title: str = "Fig. 6-8"):
    """Fig. 6-8: (a) the first ``n_shown`` Walsh functions of length ``k`` in sequency order
    (:func:`~hcs_lib.validation.spectral.walsh_matrix`), and (b) a stretch of control data ``sample``
    with one frame of k samples marked and its Walsh spectrum."""
    from .validation.spectral import walsh_matrix, walsh_psd

    W = np.asarray(walsh_matrix(k))[:n_shown]
    fig, axes = plt.subplots(1, 2 if sample is None else 3, figsize=(9.5 if sample is not None else 6.5, 3.6))
    a = axes[0]
    for p, row in enumerate(W):
        a.step(np.arange(k + 1), np.r_[row, row[-1]] * 0.4 - 1.2 * p, where="post", lw=1)
        a.text(-0.5, -1.2 * p, f"wal({p})", ha="right", va="center", fontsize=8.5)
    a.set_xlim(-4, k)
    a.set_axis_off()
    a.set_title(f"(a) the first {len(W)} Walsh functions, k = {k}", fontsize=10)
    drawn = {"k": k, "rows": W.copy()}
    if sample is not None:
        y = np.asarray(sample, dtype=np.float64)
        b, c = axes[1], axes[2]
        b.plot(y, lw=0.8, color="C0")
        start = int(np.argmax(np.abs(np.diff(y)))) // k * k if y.size > k else 0
        start = min(start, max(y.size - k, 0))
        b.axvspan(start, start + k, color="C1", alpha=0.2)
        b.set_title(f"(b) {sample_label}, one frame marked", fontsize=10)
        frame = y[start:start + k]
        psd = walsh_psd(frame[None, :])[0]
        c.bar(np.arange(psd.size), psd / max(psd.sum(), 1e-300), color="C1")
        c.set_title("(c) its Walsh spectrum (normalised)", fontsize=10)
        c.set_xlabel("sequency band")
        drawn["frame_start"] = start
    else:
        axes[1].set_axis_off()
    fig.suptitle(f"{title}: Walsh functions, and control data that steps as they do", fontsize=10)
    fig.tight_layout()
    fig.schematic = drawn
    return fig


def lbg(quantizer, title: str = "Fig. 6-10"):
    """Fig. 6-10 from a fitted :class:`~hcs_lib.validation.vq.LBGQuantizer`: the algorithm's steps with the
    quantiser's own split offset and stopping tolerance, and the total distortion of every codebook size
    it passed through on the way to L = ``n_codes``."""
    check_fitted(quantizer, "history_", "fit(V)")
    last = {}
    for L, d in quantizer.history_:        # the distortion each codebook size ended with
        last[int(L)] = float(d)
    sizes, dist = sorted(last), [last[L] for L in sorted(last)]
    fig, (a, b) = plt.subplots(1, 2, figsize=(9.5, 3.6), gridspec_kw={"width_ratios": [1.2, 1]})
    a.set_axis_off()
    s1 = _box(a, 0.5, 0.9, 0.8, 0.11, "#1 one codeword: the mean of the data (L = 1)", "model", 9)
    s2 = _box(a, 0.5, 0.7, 0.8, 0.11, f"#2 split each codeword q into q(1 ± ε), ε = {quantizer.split_offset:g}",
              "model", 7.5)
    s3 = _box(a, 0.5, 0.5, 0.8, 0.11, "#3 assign every vector to its nearest codeword", "model", 9)
    s4 = _box(a, 0.5, 0.3, 0.8, 0.11, "#4 move each codeword to its cell's mean", "model", 9)
    s5 = _box(a, 0.5, 0.1, 0.8, 0.11, f"#5 distortion still falling by ≥ {quantizer.tol:g}? back to #3; "
              f"L < {quantizer.n_codes}? back to #2", "model", 10)
    for p, q in ((s1, s2), (s2, s3), (s3, s4), (s4, s5)):
        _arrow(a, p, q)
    _arrow(a, (0.92, 0.1), (0.92, 0.5), None, rad=0.4)
    _arrow(a, (0.08, 0.1), (0.08, 0.7), None, rad=-0.4)
    a.set_title("the LBG algorithm", fontsize=10)
    b.plot(sizes, dist, "o-", color="C0")
    b.set_xscale("log", base=2)
    b.set_xlabel("codebook size L")
    b.set_ylabel("total distortion")
    b.set_title(f"this quantiser: L = 1 … {quantizer.n_codes}", fontsize=10)
    fig.suptitle(f"{title}: the LBG algorithm doubles the codebook until it has L codewords", fontsize=10)
    fig.tight_layout()
    fig.schematic = {"sizes": sizes, "distortion": dist, "split_offset": quantizer.split_offset,
                     "tol": quantizer.tol}
    return fig


def instructors(sigma, names, expert: str, apprentice: str, title: str = "Fig. 9-1"):
    """Fig. 9-1 from a model-by-human table of sigma (Chapter 8's Table 8-2 or 8-3): (a) one expert's
    model and every other human it could advise; (b) one apprentice and every other subject's model
    that could advise him.  Each arrow carries the sigma between that model's drive and that human's
    run, its width growing with it: how alike the two already drive, so 1 - sigma is how far the
    apprentice has to come.

    ``sigma`` (n, n): row i a subject's model, column j a human, in the order of ``names``.
    """
    S = np.asarray(sigma, dtype=float)
    names = [str(n) for n in names]
    if S.ndim != 2 or S.shape != (len(names), len(names)):
        raise ValueError(f"sigma must be ({len(names)}, {len(names)}): one row per model and one column per "
                         f"human of names, got shape {S.shape}")
    if not np.all(np.isfinite(S)) or S.min() < 0 or S.max() > 1:
        raise ValueError("sigma must hold similarities in [0, 1] (eq 6-15)")
    for who, name in (("expert", expert), ("apprentice", apprentice)):
        if name not in names:
            raise ValueError(f"{who} must be one of {names}, got {name!r}")
    e, p = names.index(expert), names.index(apprentice)
    others_e = [j for j in range(len(names)) if j != e]
    others_p = [i for i in range(len(names)) if i != p]
    fig, (a, b) = plt.subplots(1, 2, figsize=(9.2, 3.9))
    for ax in (a, b):
        ax.set_axis_off()

    def fan(ax, kind_c, label_c, kind_e, labels, values, outward):
        c = _box(ax, 0.2 if outward else 0.8, 0.5, 0.3, 0.16, label_c, kind_c)
        for y, lab, v in zip(np.linspace(0.88, 0.12, len(labels)), labels, values):
            o = _box(ax, 0.8 if outward else 0.2, y, 0.3, 0.12, lab, kind_e)
            src, dst = (c, o) if outward else (o, c)
            pa, pb = _arrow(ax, src, dst, width=0.6 + 4.0 * v, color="0.25")
            ax.text(0.5, (pa[1] + pb[1]) / 2 + 0.015, f"σ = {v:.2f}", ha="center", va="bottom",
                    fontsize=9.5, transform=ax.transAxes, color="0.15",
                    bbox={"facecolor": "white", "edgecolor": "none", "pad": 0.5})

    fan(a, "model", f"{expert}'s model\n(the expert)", "human",
        [f"{names[j]} (apprentice)" for j in others_e], [S[e, j] for j in others_e], True)
    a.set_title("(a) one expert can teach many apprentices", fontsize=10)
    fan(b, "human", f"{apprentice}\n(the apprentice)", "model",
        [f"{names[i]}'s model" for i in others_p], [S[i, p] for i in others_p], False)
    b.set_title("(b) many experts can teach one apprentice", fontsize=10)
    fig.suptitle(f"{title}: virtual instructors, each arrow the σ between the model's drive and the human's run",
                 fontsize=10)
    fig.tight_layout()
    fig.schematic = {"expert": expert, "apprentice": apprentice,
                     "one_to_many": {names[j]: float(S[e, j]) for j in others_e},
                     "many_to_one": {names[i]: float(S[i, p]) for i in others_p}}
    return fig


def advice(model, run, road, seconds: float = 60.0, start: float = 0.0, expert: str = "the expert",
           apprentice: str = "the apprentice", title: str = "Fig. 9-2"):
    """Fig. 9-2 from an expert's fitted :class:`~hcs_lib.learning.hcs_model.HCSModel` and an apprentice's
    recorded run: (a) the augmented interface, in which the expert's model reads the same car and road
    as the apprentice and shows its own command beside his; (b) that advice over a stretch of his run.

    The advice is computed, as a *shadow* of the expert: from ``start`` on, at every step the expert's
    model is given the apprentice's state and road view (eq 2-26) with its *own* earlier commands as its
    control history (the apprentice's before ``start``), and its command, clipped to eqs 2-18/2-19, is
    what the interface would show.  (Given the apprentice's own controls instead, a model of steering
    smooth enough to drive at all mostly repeats them a step later, which advises nothing.)
    """
    from .plant.input_space import input_vectors
    from .plant.sim import DT, VehicleParams

    check_fitted(model, "network_", "fit(runs, roads)")
    X, Y, k = input_vectors(run, road, model.space)
    t = np.asarray(k, dtype=float) * DT
    on = (t >= start) & (t <= start + seconds)
    if not on.any():
        raise ValueError(f"the run has no samples between {start:g} s and {start + seconds:g} s")
    counts = model.space.counts[:5]
    off = np.concatenate([[0], np.cumsum(counts)])
    veh = VehicleParams()
    lo, hi = np.array([-veh.delta_max, veh.phi_min]), np.array([veh.delta_max, veh.phi_max])
    u_hist = {"delta": np.asarray(run["delta"], dtype=float).copy(), "phi": np.asarray(run["phi"], dtype=float).copy()}
    shadow = np.empty((int(on.sum()), 2))
    for n, r in enumerate(np.flatnonzero(on)):
        x = X[r].copy()
        for j, name in ((3, "delta"), (4, "phi")):            # the model's own control history
            lags = np.arange(counts[j] - 1, -1, -1)
            x[off[j]:off[j + 1]] = u_hist[name][k[r] - lags]
        u = np.clip(model.predict(x[None])[0], lo, hi)
        u_hist["delta"][k[r] + 1], u_hist["phi"][k[r] + 1] = u
        shadow[n] = u
    fig, (a, b) = plt.subplots(1, 2, figsize=(9.2, 3.7), gridspec_kw={"width_ratios": [1, 1.25]})
    a.set_axis_off()
    human = _box(a, 0.22, 0.72, 0.36, 0.16, f"{apprentice}\n(at the controls)", "human")
    car = _box(a, 0.78, 0.72, 0.3, 0.16, "simulator\n(car and road)", "plant")
    screen = _box(a, 0.5, 0.4, 0.66, 0.15, "screen: the road, and\nthe expert's δ beside his", "out", 9.5)
    expert_box = _box(a, 0.5, 0.1, 0.62, 0.14, f"{expert}'s HCS model\n{pretty_space(model.space)}, "
                                                f"{model.space.n_in} inputs", "model", 9.5)
    _arrow(a, human, car, "δ, φ")
    _arrow(a, car, screen, None, rad=-0.2)
    _arrow(a, screen, human, None, rad=-0.2)
    a.text(0.03, 0.53, "what he\nsees", fontsize=9.5, ha="left", va="center", transform=a.transAxes, color="0.15")
    _arrow(a, (0.9, 0.64), (0.81, 0.17), "state", rad=-0.3, offset=(0.08, 0.0))
    _arrow(a, expert_box, screen, "advice δ̂", offset=(0.1, -0.03))
    a.set_title("(a) the augmented interface", fontsize=10)
    b.plot(t[on], Y[on, 0], color="0.35", lw=0.9, label=f"{apprentice}'s δ")
    b.plot(t[on], shadow[:, 0], color="C3", lw=0.9, label=f"advice: {expert}'s model")
    b.set_xlabel("time (s)")
    b.set_ylabel("δ (rad)")
    b.legend(loc="upper right", frameon=True, framealpha=0.9, edgecolor="none")
    b.set_title("(b) the advice over his drive", fontsize=10)
    fig.suptitle(f"{title}: an expert's model advising an apprentice as he drives", fontsize=10)
    fig.tight_layout()
    gap = shadow[:, 0] - Y[on, 0]
    fig.schematic = {"n_in": model.space.n_in, "space": pretty_space(model.space), "n_steps": int(on.sum()),
                     "advice": shadow[:, 0].copy(), "own": Y[on, 0].copy(),
                     "rms_gap": float(np.sqrt(np.mean(gap ** 2)))}
    return fig
