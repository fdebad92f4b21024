"""Node-decoupled extended Kalman filtering (Puskorius & Feldkamp 1991; thesis eqs 3-3..3-10).

The weights are partitioned by the node they feed; node g keeps its own
covariance P_g.  For one training pattern with error vector xi (n_o outputs):

    phi_g = P_g zeta_g                                   (3-4)
    A     = [I + sum_g (zeta_g' phi_g) psi_g psi_g']^-1   (3-5)
    w_g  += (psi_g' A xi) phi_g                           (3-3)
    P_g  -= (psi_g' A psi_g) phi_g phi_g' + eta_Q I       (3-6)

with zeta_g the node's input vector and psi_g the derivatives of the n_o
network outputs with respect to the node's net input; P_g(0) = I / eta_P (3-7).

The kernels here are the two configurations cascade learning needs (output units
alone; one hidden candidate plus the output units, eqs 3-8..3-10) and the fixed
two-hidden-layer network of Fk.  Activation functions are coded as integers
(:data:`ACTIVATIONS`) so that the kernels can be compiled.
"""
from __future__ import annotations

import numba as nb
import numpy as np

__all__ = ["ACTIVATIONS", "activation", "ndekf_update"]

#: Activation codes: symmetric sigmoid (-0.5..0.5, as in cascor), Gaussian, sine, cosine, Bessel J0.
ACTIVATIONS = {"sigmoid": 0, "gaussian": 1, "sin": 2, "cos": 3, "bessel": 4}


@nb.njit(cache=True, inline="always")
def _bessel_j0_j1(x):
    """J0(x) and J1(x) by the rational/asymptotic approximations of Numerical Recipes (|err| < 1e-7)."""
    ax = abs(x)
    if ax < 8.0:
        y = x * x
        a1 = 57568490574.0 + y * (-13362590354.0 + y * (651619640.7 + y * (-11214424.18 + y * (77392.33017 + y * (-184.9052456)))))  # noqa: E501
        a2 = 57568490411.0 + y * (1029532985.0 + y * (9494680.718 + y * (59272.64853 + y * (267.8532712 + y))))
        j0 = a1 / a2
        b1 = x * (72362614232.0 + y * (-7895059235.0 + y * (242396853.1 + y * (-2972611.439 + y * (15704.48260 + y * (-30.16036606))))))  # noqa: E501
        b2 = 144725228442.0 + y * (2300535178.0 + y * (18583304.74 + y * (99447.43394 + y * (376.9991397 + y))))
        j1 = b1 / b2
    else:
        z = 8.0 / ax
        y = z * z
        xx = ax - 0.785398164
        p1 = 1.0 + y * (-0.1098628627e-2 + y * (0.2734510407e-4 + y * (-0.2073370639e-5 + y * 0.2093887211e-6)))
        p2 = -0.1562499995e-1 + y * (0.1430488765e-3 + y * (-0.6911147651e-5 + y * (0.7621095161e-6 - y * 0.934935152e-7)))  # noqa: E501
        j0 = np.sqrt(0.636619772 / ax) * (np.cos(xx) * p1 - z * np.sin(xx) * p2)
        xx = ax - 2.356194491
        q1 = 1.0 + y * (0.183105e-2 + y * (-0.3516396496e-4 + y * (0.2457520174e-5 + y * (-0.240337019e-6))))
        q2 = 0.04687499995 + y * (-0.2002690873e-3 + y * (0.8449199096e-5 + y * (-0.88228987e-6 + y * 0.105787412e-6)))
        j1 = np.sqrt(0.636619772 / ax) * (np.cos(xx) * q1 - z * np.sin(xx) * q2)
        if x < 0.0:
            j1 = -j1
    return j0, j1


@nb.njit(cache=True)
def _act(kind, freq, x):
    """Activation value and derivative at net input x."""
    if kind == 0:
        if x < -50.0:
            return -0.5, 0.0
        if x > 50.0:
            return 0.5, 0.0
        s = 1.0 / (1.0 + np.exp(-x))
        return s - 0.5, s * (1.0 - s)
    if kind == 1:
        g = np.exp(-x * x)
        return g, -2.0 * x * g
    if kind == 2:
        return np.sin(freq * x), freq * np.cos(freq * x)
    if kind == 3:
        return np.cos(freq * x), -freq * np.sin(freq * x)
    j0, j1 = _bessel_j0_j1(x)
    return j0, -j1


@nb.njit(cache=True)
def _value(kind, freq, x):
    """The activation value alone: the first result of :func:`_act`, by the same expressions."""
    if kind == 0:
        if x < -50.0:
            return -0.5
        if x > 50.0:
            return 0.5
        s = 1.0 / (1.0 + np.exp(-x))
        return s - 0.5
    if kind == 1:
        return np.exp(-x * x)
    if kind == 2:
        return np.sin(freq * x)
    if kind == 3:
        return np.cos(freq * x)
    return _bessel_j0_j1(x)[0]


@nb.njit(cache=True)
def _act_flat(kind, freq, x):
    v = np.empty(x.size)
    d = np.empty(x.size)
    for i in range(x.size):
        v[i], d[i] = _act(kind, freq, x[i])
    return v, d


@nb.njit(cache=True)
def _value_flat(kind, freq, x):
    v = np.empty(x.size)
    for i in range(x.size):
        v[i] = _value(kind, freq, x[i])
    return v


@nb.njit(cache=True)
def act_columns(kinds, freqs, net):
    """Values and derivatives of a candidate pool's net inputs, ``net`` (N, C), column c of activation
    ``kinds[c]`` at frequency ``freqs[c]``: what :func:`activation` gives column by column, in one call."""
    N, C = net.shape
    V = np.empty((N, C))
    D = np.empty((N, C))
    for p in range(N):
        for c in range(C):
            V[p, c], D[p, c] = _act(kinds[c], freqs[c], net[p, c])
    return V, D


def activation(kind: str, x, freq: float = 1.0, derivative: bool = True):
    """Activation value and derivative of an array of net inputs (the kernels' own formulas).

    With ``derivative=False`` only the values (the same numbers), at about half the cost for the
    sine and cosine.
    """
    if kind not in ACTIVATIONS:
        raise ValueError(f"unknown activation {kind!r}; choose from {sorted(ACTIVATIONS)}")
    x = np.asarray(x, dtype=np.float64)
    flat = np.ascontiguousarray(x).ravel()
    if not derivative:
        return _value_flat(ACTIVATIONS[kind], float(freq), flat).reshape(x.shape)
    v, d = _act_flat(ACTIVATIONS[kind], float(freq), flat)
    return v.reshape(x.shape), d.reshape(x.shape)


@nb.njit(cache=True, inline="always")
def _rank1_update(Pt, phi, coef, eta_q):
    """P -= coef phi phi' and P += eta_q I (eq 3-6), on a covariance stored transposed (see _cov_matvec).

    Each element gets the same operations as ``P[a, b] -= (coef * phi[a]) * phi[b]`` in row order,
    so the result is bit-identical to the untransposed update; the inner loop runs along a row.
    """
    n = phi.shape[0]
    for b in range(n):
        pb = phi[b]
        for a in range(n):
            Pt[b, a] -= (coef * phi[a]) * pb
        Pt[b, b] += eta_q


@nb.njit(cache=True, inline="always")
def _cov_matvec(Pt, z, out):
    """out = P z for a node covariance stored transposed, ``Pt[b, a] = P[a, b]``.

    Every out[a] is summed over b in the order ``P[a, :] @ z`` sums it (bit-identical to a row-wise
    dot product), but the inner loop runs over a along a contiguous row of ``Pt``, so it vectorises
    instead of waiting on one floating-point sum per row.  P is symmetric only up to rounding, which
    is why the transpose is kept rather than assumed away.
    """
    n = z.shape[0]
    for a in range(n):
        out[a] = 0.0
    for b in range(n):
        zb = z[b]
        for a in range(n):
            out[a] += Pt[b, a] * zb


@nb.njit(cache=True, inline="always")
def _matvec(P, z, out):
    n = z.shape[0]
    for a in range(n):
        acc = 0.0
        for b in range(n):
            acc += P[a, b] * z[b]
        out[a] = acc


@nb.njit(cache=True)
def _inv_small(M):
    """Inverse of the small symmetric positive-definite A-matrix of eq 3-5 (n_o x n_o)."""
    n = M.shape[0]
    if n == 1:
        out = np.empty((1, 1))
        out[0, 0] = 1.0 / M[0, 0]
        return out
    if n == 2:
        det = M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0]
        out = np.empty((2, 2))
        out[0, 0] = M[1, 1] / det
        out[1, 1] = M[0, 0] / det
        out[0, 1] = -M[0, 1] / det
        out[1, 0] = -M[1, 0] / det
        return out
    return np.linalg.inv(M)


def ndekf_update(groups, xi, eta_q):
    """One NDEKF step (eqs 3-3..3-6) for arbitrary groups, in plain NumPy (reference and tests).

    ``groups`` is a list of dicts with ``w`` (n_g,), ``P`` (n_g, n_g), ``zeta`` (n_g,) and
    ``psi`` (n_o,); ``w`` and ``P`` are updated in place.
    """
    xi = np.asarray(xi, dtype=np.float64)
    n_o = xi.size
    M = np.eye(n_o)
    for g in groups:
        g["phi"] = g["P"] @ g["zeta"]
        M += float(g["zeta"] @ g["phi"]) * np.outer(g["psi"], g["psi"])
    A = np.linalg.inv(M)
    for g in groups:
        g["w"] += float(g["psi"] @ (A @ xi)) * g["phi"]
        g["P"] -= float(g["psi"] @ (A @ g["psi"])) * np.outer(g["phi"], g["phi"])
        g["P"] += eta_q * np.eye(g["P"].shape[0])


# ------------------------------------------------------------------ cascade kernels
@nb.njit(cache=True)
def _check_perms(perms, N):
    """Every kernel reads pattern perms[e, q] for q < N: the orders must be N indices in 0..N-1 each."""
    if perms.shape[1] != N:
        raise ValueError("perms must have one row of N pattern indices per epoch (N = the patterns' count)")
    for e in range(perms.shape[0]):
        for q in range(N):
            if perms[e, q] < 0 or perms[e, q] >= N:
                raise ValueError("perms must hold pattern indices in 0..N-1")


@nb.njit(cache=True, nogil=True)
def output_epochs(Z, Y, W, perms, eta_q, eta_p):
    """NDEKF training of linear output units on fixed inputs Z (N, nz): W (n_o, nz) in place.

    With linear outputs psi_o = e_o and A is diagonal, so each output is its own filter.
    ``perms`` (epochs, N) gives the pattern order of each epoch.  Returns the final P
    of each output unit, (n_o, nz, nz).
    """
    N, nz = Z.shape
    n_o = Y.shape[1]
    if Y.shape[0] != N or W.shape[0] != n_o or W.shape[1] != nz:
        raise ValueError("output_epochs needs Z (N, nz), Y (N, n_o) and W (n_o, nz)")
    _check_perms(perms, N)
    P = np.zeros((n_o, nz, nz))
    for o in range(n_o):
        for a in range(nz):
            P[o, a, a] = 1.0 / eta_p
    phi = np.empty(nz)
    for e in range(perms.shape[0]):
        for q in range(N):
            p = perms[e, q]
            z = Z[p]
            for o in range(n_o):
                out = 0.0
                for a in range(nz):
                    out += W[o, a] * z[a]
                xi = Y[p, o] - out
                _cov_matvec(P[o], z, phi)
                s = 1.0
                for a in range(nz):
                    s += z[a] * phi[a]
                g = xi / s
                for a in range(nz):
                    W[o, a] += g * phi[a]
                _rank1_update(P[o], phi, 1.0 / s, eta_q)
    out = np.empty_like(P)              # P was kept transposed (see _cov_matvec): return it upright
    for o in range(n_o):
        out[o] = P[o].T
    return out


@nb.njit(cache=True, nogil=True)
def candidate_epochs(Z, Y, Wc, kinds, freqs, Wout, perms, eta_q, eta_p):
    """Ck candidate training: each candidate c with its own copy of the output weights.

    Z (N, nz) are the inputs every candidate sees (bias, inputs, installed hidden units);
    Wc (n_c, nz) candidate input weights; Wout (n_c, n_o, nz + 1) output weights whose
    last column connects the candidate.  The n_o + 1 node groups (the candidate, each
    output) are trained jointly by NDEKF on the network's error with the candidate in
    place (the residual error), eqs 3-3..3-10.  Arrays are updated in place.
    Returns each candidate's training SSE after training, (n_c,).
    """
    N, nz = Z.shape
    n_c = Wc.shape[0]
    n_o = Y.shape[1]
    nzo = nz + 1
    if (Y.shape[0] != N or Wc.shape[1] != nz or kinds.shape[0] != n_c or freqs.shape[0] != n_c
            or Wout.shape[0] != n_c or Wout.shape[1] != n_o or Wout.shape[2] != nzo):
        raise ValueError("candidate_epochs needs Z (N, nz), Y (N, n_o), Wc (n_c, nz), kinds and freqs (n_c,) "
                         "and Wout (n_c, n_o, nz + 1)")
    _check_perms(perms, N)
    sse = np.zeros(n_c)
    P0 = np.empty((nz, nz))
    Po = np.empty((n_o, nzo, nzo))
    phi0 = np.empty(nz)
    phio = np.empty((n_o, nzo))
    zo = np.empty(nzo)
    psi0 = np.empty(n_o)
    xi = np.empty(n_o)
    ao = np.empty(n_o)
    M = np.empty((n_o, n_o))
    Axi = np.empty(n_o)
    Apsi = np.empty(n_o)
    for c in range(n_c):
        P0[:, :] = 0.0
        for a in range(nz):
            P0[a, a] = 1.0 / eta_p
        Po[:, :, :] = 0.0
        for o in range(n_o):
            for a in range(nzo):
                Po[o, a, a] = 1.0 / eta_p
        for e in range(perms.shape[0]):
            for q in range(N):
                p = perms[e, q]
                net = 0.0
                for a in range(nz):
                    net += Wc[c, a] * Z[p, a]
                    zo[a] = Z[p, a]
                h, hp = _act(kinds[c], freqs[c], net)
                zo[nz] = h
                for o in range(n_o):
                    out = 0.0
                    for a in range(nzo):
                        out += Wout[c, o, a] * zo[a]
                    xi[o] = Y[p, o] - out
                    psi0[o] = Wout[c, o, nz] * hp          # eq 3-10 (linear outputs: Gamma_O' = 1)
                _cov_matvec(P0, Z[p], phi0)
                a0 = 0.0
                for a in range(nz):
                    a0 += Z[p, a] * phi0[a]
                for o in range(n_o):
                    _cov_matvec(Po[o], zo, phio[o])
                    s = 0.0
                    for a in range(nzo):
                        s += zo[a] * phio[o, a]
                    ao[o] = s
                for i in range(n_o):
                    for j in range(n_o):
                        M[i, j] = a0 * psi0[i] * psi0[j]
                    M[i, i] += 1.0 + ao[i]
                Minv = _inv_small(M)
                _matvec(Minv, xi, Axi)       # plain loops: '@' on these small arrays is slower in numba
                _matvec(Minv, psi0, Apsi)
                g0 = 0.0
                c0 = 0.0
                for o in range(n_o):
                    g0 += psi0[o] * Axi[o]
                    c0 += psi0[o] * Apsi[o]
                for a in range(nz):
                    Wc[c, a] += g0 * phi0[a]
                _rank1_update(P0, phi0, c0, eta_q)
                # output groups: psi_o = e_o, so psi_o' A xi = (A xi)_o and psi_o' A psi_o = A_oo
                for o in range(n_o):
                    for a in range(nzo):
                        Wout[c, o, a] += Axi[o] * phio[o, a]
                    _rank1_update(Po[o], phio[o], Minv[o, o], eta_q)
        # training error with this candidate
        tot = 0.0
        for p in range(N):
            net = 0.0
            for a in range(nz):
                net += Wc[c, a] * Z[p, a]
            h, hp = _act(kinds[c], freqs[c], net)
            for o in range(n_o):
                out = Wout[c, o, nz] * h
                for a in range(nz):
                    out += Wout[c, o, a] * Z[p, a]
                tot += (Y[p, o] - out) ** 2
        sse[c] = tot
    return sse


@nb.njit(cache=True, inline="always")
def _layer_forward(W, z_in, z_out, deriv, kind, freq):
    """z_out = [1, g(W z_in)] and deriv = g'(W z_in) for one hidden layer (bias first)."""
    z_out[0] = 1.0
    for i in range(W.shape[0]):
        net = 0.0
        for a in range(z_in.shape[0]):
            net += W[i, a] * z_in[a]
        v, d = _act(kind, freq, net)
        z_out[i + 1] = v
        deriv[i] = d


@nb.njit(cache=True, inline="always")
def _gain_into_M(P, z, phi, psi, M):
    """phi = P z; add (z' phi) psi psi' to M (a node's term of eq 3-5); P stored transposed."""
    _cov_matvec(P, z, phi)
    s = 0.0
    for a in range(z.shape[0]):
        s += z[a] * phi[a]
    n_o = psi.shape[0]
    for r in range(n_o):
        for c in range(n_o):
            M[r, c] += s * psi[r] * psi[c]


@nb.njit(cache=True, inline="always")
def _node_update(w, P, phi, psi, Minv, Axi, eta_q):
    """Eqs 3-3 and 3-6 for one node: w += (psi' A xi) phi, P -= (psi' A psi) phi phi' - eta_Q I."""
    n_o = psi.shape[0]
    g = 0.0
    cc = 0.0
    for o in range(n_o):
        ap = 0.0
        for r in range(n_o):
            ap += Minv[o, r] * psi[r]
        g += psi[o] * Axi[o]
        cc += psi[o] * ap
    for a in range(w.shape[0]):
        w[a] += g * phi[a]
    _rank1_update(P, phi, cc, eta_q)


# ------------------------------------------------------------------ fixed-architecture kernel
@nb.njit(cache=True, nogil=True)
def fixed_epochs(X, Y, W1, W2, W3, kind, freq, perms, eta_q, eta_p):
    """Fk: NDEKF on a two-hidden-layer network, every node its own group, all weights at once.

    X (N, n_in); W1 (h1, n_in + 1), W2 (h2, h1 + 1), W3 (n_o, h2 + 1) (bias first), updated
    in place; hidden units all of activation ``kind``; linear outputs.
    """
    N, n_in = X.shape
    h1 = W1.shape[0]
    h2 = W2.shape[0]
    n_o = W3.shape[0]
    if (Y.shape[0] != N or Y.shape[1] != n_o or W1.shape[1] != n_in + 1 or W2.shape[1] != h1 + 1
            or W3.shape[1] != h2 + 1):
        raise ValueError("fixed_epochs needs X (N, n_in), Y (N, n_o), W1 (h1, n_in + 1), W2 (h2, h1 + 1) "
                         "and W3 (n_o, h2 + 1)")
    _check_perms(perms, N)
    P1 = np.zeros((h1, n_in + 1, n_in + 1))
    P2 = np.zeros((h2, h1 + 1, h1 + 1))
    P3 = np.zeros((n_o, h2 + 1, h2 + 1))
    for i in range(h1):
        for a in range(n_in + 1):
            P1[i, a, a] = 1.0 / eta_p
    for i in range(h2):
        for a in range(h1 + 1):
            P2[i, a, a] = 1.0 / eta_p
    for i in range(n_o):
        for a in range(h2 + 1):
            P3[i, a, a] = 1.0 / eta_p
    z1 = np.empty(n_in + 1)
    z2 = np.empty(h1 + 1)
    z3 = np.empty(h2 + 1)
    d1 = np.empty(h1)
    d2 = np.empty(h2)
    psi1 = np.empty((h1, n_o))
    psi2 = np.empty((h2, n_o))
    phi1 = np.empty((h1, n_in + 1))
    phi2 = np.empty((h2, h1 + 1))
    phi3 = np.empty((n_o, h2 + 1))
    a3 = np.empty(n_o)
    xi = np.empty(n_o)
    Axi = np.empty(n_o)
    M = np.empty((n_o, n_o))
    for e in range(perms.shape[0]):
        for q in range(N):
            p = perms[e, q]
            z1[0] = 1.0
            for a in range(n_in):
                z1[a + 1] = X[p, a]
            _layer_forward(W1, z1, z2, d1, kind, freq)
            _layer_forward(W2, z2, z3, d2, kind, freq)
            for o in range(n_o):
                out = 0.0
                for a in range(h2 + 1):
                    out += W3[o, a] * z3[a]
                xi[o] = Y[p, o] - out
            # psi: derivatives of the outputs with respect to each node's net input
            for i in range(h2):
                for o in range(n_o):
                    psi2[i, o] = W3[o, i + 1] * d2[i]
            for i in range(h1):
                for o in range(n_o):
                    acc = 0.0
                    for j in range(h2):
                        acc += psi2[j, o] * W2[j, i + 1]
                    psi1[i, o] = acc * d1[i]
            for i in range(n_o):
                for j in range(n_o):
                    M[i, j] = 0.0
                M[i, i] = 1.0
            for i in range(h1):
                _gain_into_M(P1[i], z1, phi1[i], psi1[i], M)
            for i in range(h2):
                _gain_into_M(P2[i], z2, phi2[i], psi2[i], M)
            for o in range(n_o):
                _cov_matvec(P3[o], z3, phi3[o])
                s = 0.0
                for a in range(h2 + 1):
                    s += z3[a] * phi3[o, a]
                a3[o] = s
                M[o, o] += s
            Minv = _inv_small(M)
            _matvec(Minv, xi, Axi)
            for i in range(h1):
                _node_update(W1[i], P1[i], phi1[i], psi1[i], Minv, Axi, eta_q)
            for i in range(h2):
                _node_update(W2[i], P2[i], phi2[i], psi2[i], Minv, Axi, eta_q)
            for o in range(n_o):
                for a in range(h2 + 1):
                    W3[o, a] += Axi[o] * phi3[o, a]
                _rank1_update(P3[o], phi3[o], Minv[o, o], eta_q)
