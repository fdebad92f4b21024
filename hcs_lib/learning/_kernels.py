"""The compiled kernels of :mod:`hcs_lib.learning`: every ``@njit`` function of the subpackage lives here.

- NDEKF (used by :mod:`.ndekf` and :mod:`.networks`): the activation functions and their derivatives,
  the node-decoupled Kalman updates, and the training epochs of cascade learning (output units alone;
  one candidate plus the outputs) and of the fixed two-hidden-layer network;
- quickprop's step (used by :mod:`.quickprop`);
- the two-loop recursion of L-BFGS (used by :mod:`.lbfgs`) and Adam's epoch on a tanh MLP (used by :mod:`.mlp`);
- the Mackey-Glass integrator of problems D and E (used by :mod:`.problems`);
- the hybrid controller of Chapter 5 (used by :mod:`.hybrid`): the labelling of pedal actions, the linear
  Ck steering, the pedal's action probabilities and draw, one step of many cars, and the compiled drive
  loop, which calls the plant's kernels (:mod:`hcs_lib.plant._kernels`) and the vector quantiser's
  (:mod:`hcs_lib.validation._vq_kernels`) in the order of :func:`~hcs_lib.plant.control.drive`'s own loop;
- an HCS model with a cascade network in the loop (used by :mod:`.hcs_model`): its controls, row by row,
  and its compiled drive loop, in the same order.

The modules named above import their kernels from here (and re-export those that were public there);
this module imports nothing from them.
"""
from __future__ import annotations

import numpy as np

from .._jit import njit
from ..plant._kernels import advance_drive, observe_drive, pedal_next, store_controls
from ..validation._vq_kernels import assign_near

#: The pedal models of the compiled hybrid step (:func:`hybrid_step`): the codes' table, the classifier,
#: and the switched pedal of Fig. 5-13.
PEDAL_VQ, PEDAL_MLP, PEDAL_SWITCHED = 0, 1, 2


# ------------------------------------------------------------------ NDEKF (ndekf.py)
#: float64s in one vector register (AVX-512): the node-last layers' node dimension is padded to a multiple.
LANES = 8

@njit(inline="always")
def bessel_j0_j1(x):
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


@njit()
def act(kind, freq, x):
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
    j0, j1 = bessel_j0_j1(x)
    return j0, -j1


@njit()
def value(kind, freq, x):
    """The activation value alone: the first result of :func:`act`, by the same expressions."""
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
    return bessel_j0_j1(x)[0]


@njit()
def act_flat(kind, freq, x):
    v = np.empty(x.size)
    d = np.empty(x.size)
    for i in range(x.size):
        v[i], d[i] = act(kind, freq, x[i])
    return v, d


@njit()
def value_flat(kind, freq, x):
    v = np.empty(x.size)
    for i in range(x.size):
        v[i] = value(kind, freq, x[i])
    return v


@njit()
def act_columns(kinds, freqs, net):
    """Values and derivatives of a candidate pool's net inputs, ``net`` (N, C), column c of activation
    ``kinds[c]`` at frequency ``freqs[c]``: what :func:`activation` gives column by column, in one call."""
    N, C = net.shape
    V = np.empty((N, C))
    D = np.empty((N, C))
    for p in range(N):
        for c in range(C):
            V[p, c], D[p, c] = act(kinds[c], freqs[c], net[p, c])
    return V, D


@njit(inline="always")
def rank1_update(Pt, phi, coef, eta_q):
    """P -= coef phi phi' and P += eta_q I (eq 3-6), on a covariance stored transposed (see cov_matvec).

    Each element gets the same operations as ``P[a, b] -= (coef * phi[a]) * phi[b]`` in row order,
    so the result is bit-identical to the untransposed update; the inner loop runs along a row.
    """
    n = phi.shape[0]
    for b in range(n):
        pb = phi[b]
        for a in range(n):
            Pt[b, a] -= (coef * phi[a]) * pb
        Pt[b, b] += eta_q


@njit(inline="always")
def cov_matvec(Pt, z, out):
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


@njit(inline="always")
def matvec(P, z, out):
    n = z.shape[0]
    for a in range(n):
        acc = 0.0
        for b in range(n):
            acc += P[a, b] * z[b]
        out[a] = acc


@njit()
def inv_small(M):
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


@njit()
def check_perms(perms, N):
    """Every kernel reads pattern perms[e, q] for q < N: the orders must be N indices in 0..N-1 each."""
    if perms.shape[1] != N:
        raise ValueError("perms must have one row of N pattern indices per epoch (N = the patterns' count)")
    for e in range(perms.shape[0]):
        for q in range(N):
            if perms[e, q] < 0 or perms[e, q] >= N:
                raise ValueError("perms must hold pattern indices in 0..N-1")


@njit(nogil=True)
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
    check_perms(perms, N)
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
                cov_matvec(P[o], z, phi)
                s = 1.0
                for a in range(nz):
                    s += z[a] * phi[a]
                g = xi / s
                for a in range(nz):
                    W[o, a] += g * phi[a]
                rank1_update(P[o], phi, 1.0 / s, eta_q)
    out = np.empty_like(P)              # P was kept transposed (see cov_matvec): return it upright
    for o in range(n_o):
        for a in range(nz):             # element by element, as in plant._kernels.positions
            for b in range(nz):
                out[o, a, b] = P[o, b, a]
    return out


@njit(nogil=True)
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
    check_perms(perms, N)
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
                h, hp = act(kinds[c], freqs[c], net)
                zo[nz] = h
                for o in range(n_o):
                    out = 0.0
                    for a in range(nzo):
                        out += Wout[c, o, a] * zo[a]
                    xi[o] = Y[p, o] - out
                    psi0[o] = Wout[c, o, nz] * hp          # eq 3-10 (linear outputs: Gamma_O' = 1)
                cov_matvec(P0, Z[p], phi0)
                a0 = 0.0
                for a in range(nz):
                    a0 += Z[p, a] * phi0[a]
                for o in range(n_o):
                    cov_matvec(Po[o], zo, phio[o])
                    s = 0.0
                    for a in range(nzo):
                        s += zo[a] * phio[o, a]
                    ao[o] = s
                for i in range(n_o):
                    for j in range(n_o):
                        M[i, j] = a0 * psi0[i] * psi0[j]
                    M[i, i] += 1.0 + ao[i]
                Minv = inv_small(M)
                matvec(Minv, xi, Axi)       # plain loops: '@' on these small arrays is slower in numba
                matvec(Minv, psi0, Apsi)
                g0 = 0.0
                c0 = 0.0
                for o in range(n_o):
                    g0 += psi0[o] * Axi[o]
                    c0 += psi0[o] * Apsi[o]
                for a in range(nz):
                    Wc[c, a] += g0 * phi0[a]
                rank1_update(P0, phi0, c0, eta_q)
                # output groups: psi_o = e_o, so psi_o' A xi = (A xi)_o and psi_o' A psi_o = A_oo
                for o in range(n_o):
                    for a in range(nzo):
                        Wout[c, o, a] += Axi[o] * phio[o, a]
                    rank1_update(Po[o], phio[o], Minv[o, o], eta_q)
        # training error with this candidate
        tot = 0.0
        for p in range(N):
            net = 0.0
            for a in range(nz):
                net += Wc[c, a] * Z[p, a]
            h, hp = act(kinds[c], freqs[c], net)
            for o in range(n_o):
                out = Wout[c, o, nz] * h
                for a in range(nz):
                    out += Wout[c, o, a] * Z[p, a]
                tot += (Y[p, o] - out) ** 2
        sse[c] = tot
    return sse


@njit(inline="always")
def layer_forward(W, z_in, z_out, deriv, kind, freq):
    """z_out = [1, g(W z_in)] and deriv = g'(W z_in) for one hidden layer (bias first)."""
    z_out[0] = 1.0
    for i in range(W.shape[0]):
        net = 0.0
        for a in range(z_in.shape[0]):
            net += W[i, a] * z_in[a]
        v, d = act(kind, freq, net)
        z_out[i + 1] = v
        deriv[i] = d


@njit(inline="always")
def gain_sums(z, phi, s):
    """s[i] = z' phi[:, i] (the zeta' phi of eq 3-5) for every node of a layer."""
    n, h = phi.shape
    for i in range(h):
        s[i] = 0.0
    for a in range(n):
        za = z[a]
        for i in range(h):
            s[i] += za * phi[a, i]


@njit(inline="always")
def packed_update_gains(PU, phi, cc, eta_q, z, phi_next, s, ca, acc):
    """Eq 3-6 for every node i of a layer, P_i -= cc_i phi_i phi_i' - eta_Q I, and in the same pass the gains
    of the next pattern's inputs z (which all the layer's nodes share): phi_next[:, i] = P_i z, s = z' phi_next.

    Each node's covariance is symmetric and kept as its upper triangle, row after row, node-last:
    ``PU[k, i] = P_i[a, b]`` for the k-th pair a <= b, so the innermost loops run over the layer's nodes along
    contiguous memory and vectorise, and one read and one write of each element serve P[a, b], P[b, a] and the
    update.  phi_next[a] is summed over b in order (b < a from the rows before, then row a), as
    :func:`cov_matvec` sums it.  With phi and cc zero (and eta_q 0) it forms the gains alone.  ``ca`` and
    ``acc`` are (h,) scratch.
    """
    n, h = phi.shape
    for a in range(n):
        for i in range(h):
            phi_next[a, i] = 0.0
    k = 0
    for a in range(n):
        za = z[a]
        for i in range(h):
            ca[i] = cc[i] * phi[a, i]
        for i in range(h):
            p = PU[k, i] - ca[i] * phi[a, i] + eta_q
            PU[k, i] = p
            acc[i] = phi_next[a, i] + p * za
        k += 1
        for b in range(a + 1, n):
            zb = z[b]
            for i in range(h):
                p = PU[k, i] - ca[i] * phi[b, i]
                PU[k, i] = p
                acc[i] += p * zb
                phi_next[b, i] += p * za
            k += 1
        for i in range(h):
            phi_next[a, i] = acc[i]
    gain_sums(z, phi_next, s)


@njit(inline="always")
def packed_identity(n, h, value):
    """Every node's covariance value * I, packed as in :func:`packed_update_gains`: (n (n + 1) / 2, h)."""
    PU = np.zeros((n * (n + 1) // 2, h))
    k = 0
    for a in range(n):
        for i in range(h):
            PU[k, i] = value
        k += n - a
    return PU


@njit(inline="always")
def node_coefs(psi, Minv, Axi, g, cc):
    """g_i = psi_i' A xi and cc_i = psi_i' A psi_i (eqs 3-3 and 3-6) for every node i of a layer."""
    h, n_o = psi.shape
    for i in range(h):
        gi = 0.0
        ci = 0.0
        for o in range(n_o):
            ap = 0.0
            for r in range(n_o):
                ap += Minv[o, r] * psi[i, r]
            gi += psi[i, o] * Axi[o]
            ci += psi[i, o] * ap
        g[i] = gi
        cc[i] = ci


@njit(inline="always")
def add_gains_to_M(s, psi, M):
    """M += sum_i s[i] psi_i psi_i' (the layer's nodes' terms of eq 3-5), node after node, over psi's rows
    (s may be longer: a padded layer's)."""
    n_o = psi.shape[1]
    for i in range(psi.shape[0]):
        for r in range(n_o):
            for c in range(n_o):
                M[r, c] += s[i] * psi[i, r] * psi[i, c]


@njit(inline="always")
def fixed_forward(X, Y, p, W1, W2, W3, kind, freq, z1, z2, z3, d1, d2, xi):
    """Pattern p through the fixed network: the layers' inputs z1, z2, z3 (bias first), the hidden
    derivatives d1, d2 and the output error xi."""
    z1[0] = 1.0
    for a in range(X.shape[1]):
        z1[a + 1] = X[p, a]
    layer_forward(W1, z1, z2, d1, kind, freq)
    layer_forward(W2, z2, z3, d2, kind, freq)
    for o in range(W3.shape[0]):
        out = 0.0
        for a in range(z3.shape[0]):
            out += W3[o, a] * z3[a]
        xi[o] = Y[p, o] - out


@njit(nogil=True)
def fixed_epochs(X, Y, W1, W2, W3, kind, freq, perms, eta_q, eta_p):
    """Fk: NDEKF on a two-hidden-layer network, every node its own group, all weights at once.

    X (N, n_in); W1 (h1, n_in + 1), W2 (h2, h1 + 1), W3 (n_o, h2 + 1) (bias first), updated
    in place; hidden units all of activation ``kind``; linear outputs.  A hidden layer's nodes
    share their inputs, so their gains and updates run side by side, each node's covariance kept as
    its upper triangle (:func:`packed_update_gains`).  Once a pattern's weights are updated, the next
    pattern's forward pass runs, and its gains are formed in the same pass over the covariances as
    this pattern's update of them.  The output units keep full covariances (:func:`cov_matvec`).
    """
    N, n_in = X.shape
    h1 = W1.shape[0]
    h2 = W2.shape[0]
    n_o = W3.shape[0]
    if (Y.shape[0] != N or Y.shape[1] != n_o or W1.shape[1] != n_in + 1 or W2.shape[1] != h1 + 1
            or W3.shape[1] != h2 + 1):
        raise ValueError("fixed_epochs needs X (N, n_in), Y (N, n_o), W1 (h1, n_in + 1), W2 (h2, h1 + 1) "
                         "and W3 (n_o, h2 + 1)")
    check_perms(perms, N)
    # a layer's node dimension is padded to whole vectors of LANES: the padding's covariances start as the
    # others, but its cc and g stay 0, so its gains are only ever multiplied by 0 and no real node sees them
    q1, q2 = -(-h1 // LANES) * LANES, -(-h2 // LANES) * LANES
    P1 = packed_identity(n_in + 1, q1, 1.0 / eta_p)
    P2 = packed_identity(h1 + 1, q2, 1.0 / eta_p)
    P3 = np.zeros((n_o, h2 + 1, h2 + 1))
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
    phi1, phi1n = np.zeros((n_in + 1, q1)), np.zeros((n_in + 1, q1))
    phi2, phi2n = np.zeros((h1 + 1, q2)), np.zeros((h1 + 1, q2))
    ca1, acc1, ca2, acc2 = np.empty(q1), np.empty(q1), np.empty(q2), np.empty(q2)
    phi3 = np.empty((n_o, h2 + 1))
    s1, g1, c1 = np.empty(q1), np.zeros(q1), np.zeros(q1)
    s2, g2, c2 = np.empty(q2), np.zeros(q2), np.zeros(q2)
    xi = np.empty(n_o)
    Axi = np.empty(n_o)
    M = np.empty((n_o, n_o))
    for e in range(perms.shape[0]):
        fixed_forward(X, Y, perms[e, 0], W1, W2, W3, kind, freq, z1, z2, z3, d1, d2, xi)
        c1[:] = 0.0                          # the first pattern's gains: no update before them
        c2[:] = 0.0
        phi1n[:, :] = 0.0
        phi2n[:, :] = 0.0
        packed_update_gains(P1, phi1n, c1, 0.0, z1, phi1, s1, ca1, acc1)
        packed_update_gains(P2, phi2n, c2, 0.0, z2, phi2, s2, ca2, acc2)
        for q in range(N):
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
            add_gains_to_M(s1, psi1, M)
            add_gains_to_M(s2, psi2, M)
            for o in range(n_o):
                cov_matvec(P3[o], z3, phi3[o])
                s = 0.0
                for a in range(h2 + 1):
                    s += z3[a] * phi3[o, a]
                M[o, o] += s
            Minv = inv_small(M)
            matvec(Minv, xi, Axi)
            node_coefs(psi1, Minv, Axi, g1, c1)
            node_coefs(psi2, Minv, Axi, g2, c2)
            for i in range(h1):
                for a in range(n_in + 1):
                    W1[i, a] += g1[i] * phi1[a, i]
            for i in range(h2):
                for a in range(h1 + 1):
                    W2[i, a] += g2[i] * phi2[a, i]
            for o in range(n_o):
                for a in range(h2 + 1):
                    W3[o, a] += Axi[o] * phi3[o, a]
                rank1_update(P3[o], phi3[o], Minv[o, o], eta_q)
            if q + 1 < N:
                fixed_forward(X, Y, perms[e, q + 1], W1, W2, W3, kind, freq, z1, z2, z3, d1, d2, xi)
            packed_update_gains(P1, phi1, c1, eta_q, z1, phi1n, s1, ca1, acc1)    # after the last pattern the
            packed_update_gains(P2, phi2, c2, eta_q, z2, phi2n, s2, ca2, acc2)    # gains are of its own inputs
            phi1, phi1n = phi1n, phi1
            phi2, phi2n = phi2n, phi2


# ------------------------------------------------------------------ quickprop (quickprop.py)
@njit(error_model="numpy")
def quickprop_kernel(w, slope, prev_step, prev_slope, epsilon, mu, decay):
    """The step of :func:`quickprop_step`, weight by weight, in place (w, prev_step, prev_slope)."""
    shrink = mu / (1.0 + mu)
    wf, gf, df, pf = w.ravel(), slope.ravel(), prev_step.ravel(), prev_slope.ravel()
    big = np.finfo(np.float64).max
    for i in range(wf.size):
        s = gf[i] + decay * wf[i]
        d = df[i]
        p = pf[i]
        neg, pos, zero = d < 0, d > 0, d == 0
        step = 0.0
        # linear term while the slope still points the same way (or after a zero step)
        step = step - (epsilon * s if ((neg and s > 0) or (pos and s < 0) or zero) else 0.0)
        quad = d * s / (p - s)
        cap_neg = neg and s >= shrink * p
        cap_pos = pos and s <= shrink * p
        step = step + (mu * d if (cap_neg or cap_pos) else 0.0)
        q = 0.0 if np.isnan(quad) else (big if quad == np.inf else (-big if quad == -np.inf else quad))
        step = step + (q if ((neg and not cap_neg) or (pos and not cap_pos)) else 0.0)
        wf[i] = wf[i] + step
        df[i] = step
        pf[i] = s


# ------------------------------------------------------------------ the learning problems (problems.py)
@njit()
def mackey_glass_rk4(t_end, dt, tau, a, b, x0):
    n_tau = int(round(tau / dt))
    n = int(round(t_end / dt))
    x = np.empty(n + n_tau + 1)
    x[: n_tau + 1] = x0
    for k in range(n_tau, n_tau + n):
        xd0 = x[k - n_tau]
        xd1 = x[k - n_tau + 1]
        xdm = 0.5 * (xd0 + xd1)
        f = lambda xx, xd: a * xd / (1.0 + xd**10) - b * xx  # noqa: E731
        k1 = f(x[k], xd0)
        k2 = f(x[k] + 0.5 * dt * k1, xdm)
        k3 = f(x[k] + 0.5 * dt * k2, xdm)
        k4 = f(x[k] + dt * k3, xd1)
        x[k + 1] = x[k] + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x[n_tau:]


# ------------------------------------------------------------------ the hybrid controller (hybrid.py)
@njit()
def label_transitions(phi0, phi1, dg, db, phi_min, phi_max, atol):
    """Action (0-based) taking phi0[k] to phi1[k] (ties: hold, press, ease, switch); -1 if none does."""
    out = np.empty(phi0.size, dtype=np.int64)
    for k in range(phi0.size):
        base = 1 if phi0[k] >= 0.0 else 5
        best, bj = np.inf, -1
        for j in range(4):
            e = abs(pedal_next(phi0[k], base + j, dg, db, phi_min, phi_max) - phi1[k])
            if e < best:
                best, bj = e, j
        out[k] = base + bj - 1 if best <= atol else -1
    return out


@njit()
def act_kernel(P, phi, v, v_min, u, dg, db, phi_min, phi_max, fired):
    """Draw each car's action from its row of ``P`` (n, 8) (eq 5-5, with rule 5-27); return phi(k+1)."""
    n = phi.size
    out = np.empty(n)
    p = np.empty(4)
    for c in range(n):
        gas = phi[c] >= 0.0
        for j in range(4):
            p[j] = P[c, j] if gas else P[c, 4 + j]
        if v[c] < v_min:
            if not gas:                       # eq 5-27: release the brake
                for j in range(4):
                    p[j] = 0.0
                p[3] = 1.0
                fired[c] += 1
            else:                             # our rule for the gas: no switch to the brake
                p[3] = 0.0
                tot = p[0] + p[1] + p[2]
                if tot > 0.0:
                    for j in range(3):
                        p[j] /= tot
                else:
                    p[1] = 1.0
        a = -1
        acc = 0.0
        for j in range(4):
            acc += p[j]
            if u[c] < acc:
                a = j
                break
        if a < 0:                             # rounding left u past the sum: the last possible action
            a = 0
            for j in range(4):
                if p[j] > 0.0:
                    a = j
        out[c] = pedal_next(phi[c], (1 if gas else 5) + a, dg, db, phi_min, phi_max)
    return out


@njit()
def linear_steer(zeta, in_c, in_s, net_scaled, net_c, net_s, w, out_c, out_s, q_c, q_s):
    """The linear Ck model's delta of every car, and the pedal model's normalised input ``Z``.

    The steering is the model's first output written out row by row (input scaling,
    ``w[0] + sum_a x_a w[a + 1]`` in the order of the inputs, output scaling), so a car's delta does not
    depend on which other cars share the batch (BLAS's matrix product rounds a row differently for
    different batch sizes).
    """
    n, d = zeta.shape
    delta = np.empty(n)
    Z = np.empty((n, d))
    for c in range(n):
        acc = w[0]
        for a in range(d):
            x = (zeta[c, a] - in_c[a]) / in_s[a]
            if net_scaled:
                x = (x - net_c[a]) / net_s[a]
            acc += x * w[a + 1]
            Z[c, a] = (zeta[c, a] - q_c[a]) / q_s[a]
        delta[c] = acc * out_s + out_c
    return delta, Z


@njit()
def over_active(P, phi_k):
    """Each row of ``P`` (n, 8) in place: zero off the active pedal, normalised over its four actions;
    a pedal none of whose actions has probability is held (A1 or A5)."""
    for c in range(P.shape[0]):
        off = 0 if phi_k[c] >= 0.0 else 4
        tot = 0.0
        for j in range(8):
            if j < off or j >= off + 4:
                P[c, j] = 0.0
            else:
                tot += P[c, j]
        if tot <= 0.0:
            P[c, off] = 1.0
        else:
            for j in range(4):
                P[c, off + j] /= tot


@njit()
def table_probs(Z, phi_k, Q, table, hint, order, D):
    """Eq 5-19 for every car: the posterior row of its nearest code, over the active pedal; and the codes.
    ``hint``: a guess of each car's code (its code at the previous step), where the search starts;
    ``order``, ``D``: the codebook's neighbour lists (:func:`~hcs_lib.validation.vq.code_neighbours`)."""
    codes, _ = assign_near(Z, Q, hint, order, D)
    P = np.empty((Z.shape[0], 8))
    for c in range(Z.shape[0]):
        for j in range(8):
            P[c, j] = table[codes[c], j]
    over_active(P, phi_k)
    return P, codes


@njit()
def mlp_probs(Z, phi_k, Ws, bs, ratio, width):
    """The classifier's action probabilities for every car, row by row: tanh layers ``h W^T + b``, the
    softmax over the active pedal's four logits, reweighted by ``ratio`` (a modified prior over the
    data's) and normalised over the active pedal."""
    n = Z.shape[0]
    P = np.zeros((n, 8))
    h = np.empty(width)
    g = np.empty(width)
    n_layers = len(Ws)
    for c in range(n):
        m = Z.shape[1]
        for a in range(m):
            h[a] = Z[c, a]
        for layer in range(n_layers):
            W = Ws[layer]
            b = bs[layer]
            for j in range(W.shape[0]):
                acc = 0.0
                for a in range(m):
                    acc += h[a] * W[j, a]
                acc += b[j]
                g[j] = np.tanh(acc) if layer < n_layers - 1 else acc
            m = W.shape[0]
            for j in range(m):
                h[j] = g[j]
        off = 0 if phi_k[c] >= 0.0 else 4
        top = h[off]
        for j in range(1, 4):
            top = max(top, h[off + j])
        tot = 0.0
        for j in range(4):
            P[c, off + j] = np.exp(h[off + j] - top)
            tot += P[c, off + j]
        for j in range(4):
            P[c, off + j] = P[c, off + j] / tot * ratio[off + j]
    over_active(P, phi_k)
    return P


@njit()
def switched_force(Z, phi_k, phi, gas_coef, brake_coef, phi_min, phi_max, brake_min):
    """Fig. 5-13, in place on ``phi``: where the drawn action does not switch pedals, the active pedal's
    continuous model ``sum_a Z_a c_a + c_d`` sets the force (clipped to its pedal's range), row by row."""
    d = Z.shape[1]
    for c in range(Z.shape[0]):
        gas = phi_k[c] >= 0.0
        if (phi[c] >= 0.0) != gas:
            continue                       # a switch: -dphi_b or +dphi_g, as drawn
        coef = gas_coef if gas else brake_coef
        acc = 0.0
        for a in range(d):
            acc += Z[c, a] * coef[a]
        acc += coef[d]
        phi[c] = min(max(acc, 0.0), phi_max) if gas else min(max(acc, phi_min), -brake_min)


@njit()
def hybrid_step(zeta, steer, pedal, rules, hint, u, fired):
    """One step of the hybrid controller (linear Ck steering) for every car in one compiled call.

    ``steer``: the arrays of :func:`linear_steer`; ``pedal``: (kind, Q, table, order, D, Ws, bs, ratio, width,
    gas_coef, brake_coef) as :meth:`HybridModel._pedal_arrays` gives them; ``rules``: (i_phi, i_v, v_min, dphi_g,
    dphi_b, phi_min, phi_max, brake_min).  :func:`linear_steer`, then the pedal's action probabilities
    (:func:`table_probs` or :func:`mlp_probs`), the draw of :func:`act_kernel` with rule 5-27 and, for
    Fig. 5-13's pedal, :func:`switched_force`.  Returns u(k+1) (n, 2) and the codes (``hint`` for the
    classifier's pedal, which has none).
    """
    in_c, in_s, net_scaled, net_c, net_s, w, out_c, out_s, q_c, q_s = steer
    kind, Q, table, order, D, Ws, bs, ratio, width, gas_coef, brake_coef = pedal
    i_phi, i_v, v_min, dg, db, phi_min, phi_max, brake_min = rules
    delta, Z = linear_steer(zeta, in_c, in_s, net_scaled, net_c, net_s, w, out_c, out_s, q_c, q_s)
    n = zeta.shape[0]
    phi_k = np.empty(n)
    v = np.empty(n)
    for c in range(n):
        phi_k[c] = zeta[c, i_phi]
        v[c] = zeta[c, i_v]
    if kind == PEDAL_MLP:
        P = mlp_probs(Z, phi_k, Ws, bs, ratio, width)
        codes = hint.copy()
    else:
        P, codes = table_probs(Z, phi_k, Q, table, hint, order, D)
    phi = act_kernel(P, phi_k, v, v_min, u, dg, db, phi_min, phi_max, fired)
    if kind == PEDAL_SWITCHED:
        switched_force(Z, phi_k, phi, gas_coef, brake_coef, phi_min, phi_max, brake_min)
    out = np.empty((n, 2))
    for c in range(n):
        out[c, 0] = delta[c]
        out[c, 1] = phi[c]
    return out, codes


@njit(inline="always")
def active_cars(active):
    """The indices of the cars still driving (``active`` true), in ascending order: the drive loop's cars."""
    n = 0
    for c in range(active.shape[0]):
        if active[c]:
            n += 1
    cars = np.empty(n, dtype=np.int64)
    i = 0
    for c in range(active.shape[0]):
        if active[c]:
            cars[i] = c
            i += 1
    return cars


@njit()
def drive_steps(k0, k1, sim, steer, pedal, rules, codes, vmin_count, rng):
    """Steps ``k0 .. k1 - 1`` of :func:`~hcs_lib.plant.control.drive` with the hybrid controller driving
    every car, in compiled code: the same kernels in the same order as the drive's Python loop
    (``observe_drive``, :func:`hybrid_step` on the cars still driving with their uniform draws from ``rng``,
    the clip to eqs 2-18/2-19, ``advance_drive``), so the drive is the same bit for bit.

    ``sim``: the drive's arrays, a :class:`~hcs_lib.plant._kernels.DriveState`
    (:meth:`~hcs_lib.plant.control.Controller.compiled_steps`), updated in place.  Returns (the last step
    taken, the cars still driving after it or ``advance``'s blow-up code, whether a control came out
    non-finite at that step).
    """
    n_now = 0
    for k in range(k0, k1):
        cars = active_cars(sim.active)
        n = cars.shape[0]
        hint = np.empty(n, dtype=np.int64)
        for i in range(n):
            hint[i] = codes[cars[i]]
        zeta = np.empty((n, sim.n_in))
        observe_drive(sim, k, cars, sim.counts, zeta)
        draws = rng.random(n)
        fired = np.zeros(n, dtype=np.int64)
        out, new = hybrid_step(zeta, steer, pedal, rules, hint, draws, fired)
        for i in range(n):
            codes[cars[i]] = new[i]
            vmin_count[cars[i]] += fired[i]
        if not store_controls(sim.u, cars, k, out, sim.lo, sim.hi):
            return k, n, True
        n_now = advance_drive(sim, k)
        if n_now <= 0:
            return k, n_now, False
    return k1 - 1, n_now, False


# ------------------------------------------------------------------ Adam on a tanh MLP (mlp.py)
@njit()
def adam_epoch(theta, m, v, t, X, Y, perm, batch, sizes, lr, beta1, beta2, eps):
    """Adam's steps on the mini-batches ``perm[i:i + batch]`` of (X, Y), in order, in place (theta, m,
    v); returns the step count after them (``t`` before).  The network: ``sizes`` (inputs, hidden...,
    outputs), tanh between layers, linear outputs, its (W, b) per layer flat in ``theta`` (W row-major,
    out x in); the loss torch's ``mse_loss`` (the mean over every output of the batch).  Each step is
    :func:`~hcs_lib.learning.mlp._loss_grad`'s backpropagation and torch's Adam update, operation for
    operation and with the same BLAS products, in one call for the epoch instead of some twenty NumPy
    calls a step; its tanh is the C library's, not NumPy's own vectorised one, so the weights agree with
    the NumPy route's to rounding, not bit for bit."""
    n_layers = sizes.shape[0] - 1
    off = np.zeros(n_layers + 1, np.int64)
    for l in range(n_layers):
        off[l + 1] = off[l] + sizes[l] * sizes[l + 1] + sizes[l + 1]
    grad = np.zeros(theta.shape[0])
    n, n_in = perm.shape[0], sizes[0]
    for i0 in range(0, n, batch):
        nb_ = min(batch, n - i0)
        xb = np.empty((nb_, n_in))
        yb = np.empty((nb_, sizes[n_layers]))
        for r in range(nb_):            # element by element (a row assignment compiles numba's shape-error text)
            for q in range(n_in):
                xb[r, q] = X[perm[i0 + r], q]
            for q in range(yb.shape[1]):
                yb[r, q] = Y[perm[i0 + r], q]
        acts = [xb]
        for l in range(n_layers):
            a, b, o = sizes[l], sizes[l + 1], off[l]
            W = theta[o:o + a * b].reshape((b, a))
            z = np.dot(acts[l], W.T)
            z += theta[o + a * b:o + a * b + b]
            if l < n_layers - 1:
                z = np.tanh(z)
            acts.append(z)
        e = acts[n_layers] - yb
        delta = e * (2.0 / e.size)
        for l in range(n_layers - 1, -1, -1):
            a, b, o = sizes[l], sizes[l + 1], off[l]
            gW = np.dot(delta.T, acts[l])
            for q in range(b):
                for p in range(a):
                    grad[o + q * a + p] = gW[q, p]
            gb = grad[o + a * b:o + a * b + b]
            gb[:] = 0.0
            for r in range(nb_):
                gb += delta[r]
            if l > 0:
                W = theta[o:o + a * b].reshape((b, a))
                delta = np.dot(delta, W)
                delta *= 1.0 - acts[l] * acts[l]
        # torch's Adam update: bias-corrected moments, eps added to the corrected root of the second
        t += 1
        m += (1 - beta1) * (grad - m)
        v *= beta2
        v += (1 - beta2) * grad * grad
        denom = np.sqrt(v)
        denom /= (1 - beta2 ** float(t)) ** 0.5
        denom += eps
        theta -= (lr / (1 - beta1 ** float(t))) * (m / denom)
    return t


# ------------------------------------------------------------------ L-BFGS (lbfgs.py)
@njit()
def lbfgs_direction(g, Y, S, ro, H_diag):
    """The L-BFGS direction -H g by the two-loop recursion (torch's order of operations): Y and S hold
    the history's gradient differences and steps, one pair a row, oldest first; ro[i] = 1 / (y_i' s_i);
    H_diag scales the initial inverse Hessian."""
    k, n = ro.shape[0], g.shape[0]
    q = -g
    al = np.empty(k)
    for i in range(k - 1, -1, -1):
        a = 0.0
        for j in range(n):
            a += S[i, j] * q[j]
        a *= ro[i]
        al[i] = a
        for j in range(n):
            q[j] += -a * Y[i, j]
    r = q * H_diag
    for i in range(k):
        b = 0.0
        for j in range(n):
            b += Y[i, j] * r[j]
        b *= ro[i]
        for j in range(n):
            r[j] += (al[i] - b) * S[i, j]
    return r


# ------------------------------------------------------------------ a cascade HCS model in the loop (hcs_model.py)
@njit()
def cascade_controls(zeta, cars, in_c, in_s, net_scaled, net_c, net_s, Hw, kinds, freqs, W, out_c, out_s):
    """u(k+1) of each row of zeta(k) by an HCS model whose map is a cascade network, row by row.

    The model's input normalisation ``(zeta - in_c) / in_s`` (and the network's own input scaling with
    ``net_scaled``), the network's Z = [1, x, h_1 .. h_n] with hidden unit i of input weights
    ``Hw[i, :1 + d + i]``, activation ``kinds[i]`` at frequency ``freqs[i]``, the linear outputs
    ``sum_a Z_a W[o, a]`` and the output scaling ``* out_s + out_c``.  ``W`` is (n_w, n_o, nz): row c
    uses ``W[cars[c]]`` when n_w > 1 (a map per car: Chapter 9's perturbed steering), ``W[0]`` otherwise.
    Each row's sums run in the order of its inputs, so a car's controls do not depend on which other
    cars share the batch; with no hidden unit the steering is :func:`linear_steer`'s, bit for bit.
    """
    n, d = zeta.shape
    n_h = Hw.shape[0]
    n_o = W.shape[1]
    nz = 1 + d + n_h
    if (d != in_c.shape[0] or W.shape[2] != nz or Hw.shape[1] < d + n_h or cars.shape[0] != n
            or kinds.shape[0] != n_h or freqs.shape[0] != n_h):
        raise ValueError("cascade_controls: zeta (n, d) must have the model's d inputs, and Hw, kinds, freqs, W "
                         "and cars agree with it")
    if W.shape[0] > 1:
        for c in range(n):
            if cars[c] < 0 or cars[c] >= W.shape[0]:
                raise ValueError("cascade_controls: a car index lies outside the output layers per car")
    out = np.empty((n, n_o))
    z = np.empty(nz)
    for c in range(n):
        z[0] = 1.0
        for a in range(d):
            x = (zeta[c, a] - in_c[a]) / in_s[a]
            if net_scaled:
                x = (x - net_c[a]) / net_s[a]
            z[1 + a] = x
        for i in range(n_h):
            net = 0.0
            for a in range(1 + d + i):
                net += z[a] * Hw[i, a]
            z[1 + d + i] = value(kinds[i], freqs[i], net)
        w = W[cars[c]] if W.shape[0] > 1 else W[0]
        for o in range(n_o):
            acc = 0.0
            for a in range(nz):
                acc += z[a] * w[o, a]
            out[c, o] = acc * out_s[o] + out_c[o]
    return out


@njit()
def cascade_drive_steps(k0, k1, sim, in_c, in_s, net_scaled, net_c, net_s, Hw, kinds, freqs, W, out_c, out_s):
    """Steps ``k0 .. k1 - 1`` of :func:`~hcs_lib.plant.control.drive` with a cascade HCS model driving every car
    (:func:`cascade_controls`), in compiled code: the drive's own kernels in its loop's order (``observe_drive``,
    the controls of the cars still driving, the clip to eqs 2-18/2-19, ``advance_drive``), so the drive is the
    Python loop's bit for bit.  Returns as :func:`drive_steps` does."""
    if W.shape[0] != 1 and W.shape[0] != sim.states.shape[0]:
        raise ValueError("cascade_drive_steps: give one output layer for every car, or one for all")
    n_now = 0
    for k in range(k0, k1):
        cars = active_cars(sim.active)
        n = cars.shape[0]
        zeta = np.empty((n, sim.n_in))
        observe_drive(sim, k, cars, sim.counts, zeta)
        out = cascade_controls(zeta, cars, in_c, in_s, net_scaled, net_c, net_s, Hw, kinds, freqs, W, out_c, out_s)
        if not store_controls(sim.u, cars, k, out, sim.lo, sim.hi):
            return k, n, True
        n_now = advance_drive(sim, k)
        if n_now <= 0:
            return k, n_now, False
    return k1 - 1, n_now, False
