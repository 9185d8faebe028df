"""Compiled helpers of the simulation loop that do not depend on the plant or controller."""

from __future__ import annotations

import math

import numba as nb


@nb.njit(cache=True)
def reference(ref, t, qr, qdr, qddr):
    """Write ``q_d(t) = c + A sin(ωt + ϕ) + B (1 − e^(−t/T))`` and its derivatives.

    ``ref`` has one row per coordinate: ``(c, A, ω, ϕ, B, T)``; ``T <= 0`` drops
    the exponential term.  The paper's references (Eq. 33, READING.md §2) are
    ``x_d = sin t``, ``z_d = cos t`` and ``θ_d = φ_d = π (1 − e^(−t/2))``.
    """
    for i in range(ref.shape[0]):
        c, a, w, ph, b, tc = ref[i, 0], ref[i, 1], ref[i, 2], ref[i, 3], ref[i, 4], ref[i, 5]
        sn = math.sin(w * t + ph)
        cs = math.cos(w * t + ph)
        qr[i] = c + a * sn
        qdr[i] = a * w * cs
        qddr[i] = -a * w * w * sn
        if tc > 0.0:
            ex = math.exp(-t / tc)
            qr[i] += b * (1.0 - ex)
            qdr[i] += b / tc * ex
            qddr[i] -= b / (tc * tc) * ex


@nb.njit(cache=True)
def disturbance(dist, t, i):
    """``Q_d,i(t) = a_i sin(2π f_i t + ϕ_i)`` (Eq. 36); ``dist`` rows are ``(a, f, ϕ)``."""
    return dist[i, 0] * math.sin(2.0 * math.pi * dist[i, 1] * t + dist[i, 2])
