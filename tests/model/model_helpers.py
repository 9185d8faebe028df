"""Shared numerical helpers of the model tests (independent of the model code)."""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

RHO, G = 1000.0, 9.81

# --------------------------------------------------------------------------
# Closed forms of the paper's 4-DOF model (READING.md §2), written out by hand
# with the Table 3 values as defaults.  They do not use the model code, so they
# are oracles for its kernels.


def closed_form_M(q, m_v=100.0, m_l=20.0, l_v=1.0, l=1.0, E=(2, 2, 1, 1), literal=False):
    """M(q) of READING.md §2 written out by hand."""
    th, ph = q[2], q[3]
    I_v = 8 / 15 * math.pi * RHO * l_v**5
    I_l = m_l * l**2 / 12
    s1, c1 = math.sin(th), math.cos(th)
    s12, c12 = math.sin(th + ph), math.cos(th + ph)
    M = np.zeros((4, 4))
    M[0, 0] = m_v + E[0] + m_l
    M[1, 1] = m_v + E[1] + m_l
    M[0, 2] = -m_l * (l_v * s1 + l / 2 * s12)
    M[0, 3] = -m_l * l / 2 * s12
    M[1, 2] = m_l * (l_v * c1 + l / 2 * c12)
    M[1, 3] = m_l * l / 2 * c12
    rot = 0.0 if literal else I_l
    M[2, 2] = I_v + E[2] + m_l * (l_v**2 + l**2 / 4 + l_v * l * math.cos(ph)) + rot
    M[2, 3] = m_l * (l**2 / 4 + l_v * l / 2 * math.cos(ph)) + rot
    M[3, 3] = E[3] + m_l * l**2 / 4 + I_l
    return np.triu(M) + np.triu(M, 1).T


def closed_form_h(q, m_v=100.0, m_l=20.0, l_v=1.0, l=1.0, dia=0.1, truncated=False):
    """h(q) = ∂u/∂q of READING.md §2, and the paper's truncated Eq. 15–17."""
    th, ph = q[2], q[3]
    Bv = (m_v - RHO * 4 / 3 * math.pi * l_v**3) * G
    Bl = (m_l - RHO * math.pi * (dia / 2) ** 2 * l) * G
    h8 = Bl * l / 2 * math.cos(th + ph)
    if truncated:
        return np.array([0.0, Bv, 0.0, h8])
    return np.array([0.0, Bv + Bl, Bl * (l_v * math.cos(th) + l / 2 * math.cos(th + ph)), h8])


def closed_form_u(q, m_v=100.0, m_l=20.0, l_v=1.0, l=1.0, dia=0.1):
    """Potential energy u(q): net weights times the heights of the two centres."""
    z, th, ph = q[1], q[2], q[3]
    Bv = (m_v - RHO * 4 / 3 * math.pi * l_v**3) * G
    Bl = (m_l - RHO * math.pi * (dia / 2) ** 2 * l) * G
    return Bv * z + Bl * (z + l_v * math.sin(th) + l / 2 * math.sin(th + ph))


def closed_form_D(qd, F=(5.0, 5.0, 1.0, 1.0)):
    """Quadratic drag D_i = F_i |q̇_i| q̇_i (Table 3 coefficients)."""
    qd = np.asarray(qd, float)
    return np.asarray(F, float) * np.abs(qd) * qd


def dM_fd(M_of_q, q, eps=1e-3):
    """∂M/∂q_k for every k, shape (k, i, j), by the 5-point central difference."""
    q = np.asarray(q, float)
    out = []
    for k in range(q.size):
        e = np.zeros(q.size)
        e[k] = eps
        out.append(
            (-M_of_q(q + 2 * e) + 8 * M_of_q(q + e) - 8 * M_of_q(q - e) + M_of_q(q - 2 * e)) / (12 * eps)
        )
    return np.array(out)


def christoffel_coriolis(M_of_q, q, qd, eps=1e-3):
    """c_i = Σ_jk (∂M_ij/∂q_k − ½ ∂M_jk/∂q_i) q̇_j q̇_k with ∂M by central differences."""
    dM = dM_fd(M_of_q, q, eps)  # dM[k, i, j] = ∂M_ij/∂q_k
    qd = np.asarray(qd, float)
    return np.einsum("kij,j,k->i", dM, qd, qd) - 0.5 * np.einsum("ijk,j,k->i", dM, qd, qd)


def mdot_fd(model, q, qd, eps=1e-6):
    """Ṁ along the motion, by central differences of M(q)."""
    return (model.mass_matrix(q + eps * qd) - model.mass_matrix(q - eps * qd)) / (2 * eps)


def simulate(model, q0, qd0, t_end, tau=None, rtol=1e-11, atol=1e-11, n_out=201):
    """Integrate M q̈ + C + D + h = τ with DOP853; returns (t, q, qd)."""
    n = model.n
    tau = np.zeros(n) if tau is None else np.asarray(tau, float)
    k = model.kernels
    p = model.p
    acc = np.empty(n)

    def rhs(_t, y):
        q = np.ascontiguousarray(y[:n])
        qd = np.ascontiguousarray(y[n:])
        k.forward_dynamics(q, qd, tau, p, acc)
        return np.concatenate([qd, acc])

    t_eval = np.linspace(0.0, t_end, n_out)
    sol = solve_ivp(
        rhs, (0.0, t_end), np.concatenate([q0, qd0]), method="DOP853", rtol=rtol, atol=atol, t_eval=t_eval
    )
    assert sol.success, sol.message
    return sol.t, sol.y[:n].T, sol.y[n:].T


def energy(model, q, qd):
    """Total energy T + u along a trajectory."""
    return np.array(
        [model.kinetic_energy(a, b) + model.potential_energy(a) for a, b in zip(q, qd, strict=True)]
    )
