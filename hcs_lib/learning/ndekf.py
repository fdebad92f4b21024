"""Node-decoupled extended Kalman filtering (Puskorius & Feldkamp 1991; thesis eqs 3-3..3-10).

The weights are partitioned by the node they feed; node g keeps its own
covariance P_g.  For one training pattern with error vector xi (n_o outputs):

    phi_g = P_g zeta_g                                   (3-4)
    A     = [I + sum_g (zeta_g' phi_g) psi_g psi_g']^-1   (3-5)
    w_g  += (psi_g' A xi) phi_g                           (3-3)
    P_g  -= (psi_g' A psi_g) phi_g phi_g' + eta_Q I       (3-6)

with zeta_g the node's input vector and psi_g the derivatives of the n_o
network outputs with respect to the node's net input; P_g(0) = I / eta_P (3-7).

The kernels (compiled, in :mod:`hcs_lib.learning._kernels`, re-exported here) are the two
configurations cascade learning needs (output units alone, :func:`output_epochs`; one hidden
candidate plus the output units, eqs 3-8..3-10, :func:`candidate_epochs`) and the fixed
two-hidden-layer network of Fk (:func:`fixed_epochs`).  Activation functions are coded as
integers (:data:`ACTIVATIONS`) so that the kernels can be compiled.
"""
from __future__ import annotations

import numpy as np

from ._kernels import act_columns as act_columns
from ._kernels import act_flat, value_flat
from ._kernels import candidate_epochs as candidate_epochs
from ._kernels import fixed_epochs as fixed_epochs
from ._kernels import output_epochs as output_epochs

__all__ = ["ACTIVATIONS", "activation", "ndekf_update"]

#: Activation codes: symmetric sigmoid (-0.5..0.5, as in cascor), Gaussian, sine, cosine, Bessel J0.
ACTIVATIONS = {"sigmoid": 0, "gaussian": 1, "sin": 2, "cos": 3, "bessel": 4}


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
        return value_flat(ACTIVATIONS[kind], float(freq), flat).reshape(x.shape)
    v, d = act_flat(ACTIVATIONS[kind], float(freq), flat)
    return v.reshape(x.shape), d.reshape(x.shape)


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
