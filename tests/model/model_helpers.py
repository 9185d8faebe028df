"""Shared numerical helpers of the model tests (independent of the model code)."""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp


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
    sol = solve_ivp(rhs, (0.0, t_end), np.concatenate([q0, qd0]), method="DOP853",
                    rtol=rtol, atol=atol, t_eval=t_eval)
    assert sol.success, sol.message
    return sol.t, sol.y[:n].T, sol.y[n:].T


def energy(model, q, qd):
    """Total energy T + u along a trajectory."""
    return np.array([model.kinetic_energy(a, b) + model.potential_energy(a)
                     for a, b in zip(q, qd)])
