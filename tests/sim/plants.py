"""Throwaway plants with closed-form behaviour, shaped like uvms.model.Model.

``m q̈ + c q̇ + k q + g0 = τ`` on each of ``n`` uncoupled coordinates;
``p = [m, c, k, g0]``.  Kernels are module-level ``numba.njit`` functions like
the generated model kernels.
"""

from __future__ import annotations

from typing import NamedTuple

import numba as nb
import numpy as np


@nb.njit(cache=True)
def mass_matrix(q, p, out):
    n = q.shape[0]
    for i in range(n):
        for j in range(n):
            out[i, j] = p[0] if i == j else 0.0


@nb.njit(cache=True)
def coriolis(q, qd, p, out):
    for i in range(q.shape[0]):
        out[i] = 0.0


@nb.njit(cache=True)
def drag(q, qd, p, out):
    for i in range(q.shape[0]):
        out[i] = p[1] * qd[i]


@nb.njit(cache=True)
def restoring(q, p, out):
    for i in range(q.shape[0]):
        out[i] = p[2] * q[i] + p[3]


@nb.njit(cache=True)
def forward_dynamics(q, qd, tau, p, out):
    for i in range(q.shape[0]):
        out[i] = (tau[i] - p[1] * qd[i] - p[2] * q[i] - p[3]) / p[0]


class Kernels(NamedTuple):
    mass_matrix: object
    coriolis: object
    drag: object
    restoring: object
    forward_dynamics: object


class LinearPlant:
    """``n`` uncoupled ``m q̈ + c q̇ + k q + g0 = τ`` coordinates."""

    param_names = ("m", "c", "k", "g0")

    def __init__(self, n: int = 2, m: float = 2.0, c: float = 0.0, k: float = 0.0, g0: float = 0.0) -> None:
        self.n = n
        self.names = tuple(f"c{i}" for i in range(n))
        self.p = np.array([m, c, k, g0], dtype=np.float64)
        self.kernels = Kernels(mass_matrix, coriolis, drag, restoring, forward_dynamics)

    def param_index(self, name: str) -> int:
        return self.param_names.index(name)
