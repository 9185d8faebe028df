"""The generated compiled loop against a plain NumPy implementation of the same loop.

Fig. 11 conditions (L = 7 ms, Q_d = sin(8πt) on every coordinate, m_l(t) = 20 + 5 cos t
in the plant only), the proposed controller with the exact fuzzy kernel: the reference
below is written from the equations (Eq. 29, 31, 36, READING.md §3), step by step in
Python with ``Model.forward_dynamics`` and ``FIS.evaluate``.
"""

from __future__ import annotations

import math

import numpy as np

import uvms
import uvms.scenarios
from uvms.fuzzy import paper_fis
from uvms.model import paper_4dof


def reference_loop(duration: float) -> tuple[np.ndarray, np.ndarray]:
    sc = uvms.scenarios.load("paper-fig11-calibrated").to_dict()
    c, tn = sc["controller"], sc["controller"]["tuner"]
    base = paper_4dof()
    fis = paper_fis()
    n, L, sub = 4, c["L"], sc["sim"]["substeps"]
    Mbar = np.diag(c["M_bar"])
    N1, N2 = np.asarray(c["N1"]), np.asarray(c["N2"])
    lam, phi, kD, kP = 5.0, 0.1, 20.0, 5.0

    def ref(t):
        r = math.pi * (1 - math.exp(-t / 2))
        rd = math.pi / 2 * math.exp(-t / 2)
        rdd = -math.pi / 4 * math.exp(-t / 2)
        return (
            np.array([math.sin(t), math.cos(t), r, r]),
            np.array([math.cos(t), -math.sin(t), rd, rd]),
            np.array([-math.sin(t), -math.cos(t), rdd, rdd]),
        )

    def f(t, y, tau):
        plant = base.with_params(m_l=20 + 5 * math.cos(t))  # schedule: plant only
        qd_ = np.full(n, math.sin(8 * math.pi * t))  # Q_d of Eq. 36
        return np.concatenate([y[n:], plant.forward_dynamics(y[:n], y[n:], tau - qd_)])

    steps = int(round(duration / L))
    y = np.zeros(2 * n)
    hist_q, taus = [], []
    integ = np.zeros(n)
    s_prev = np.zeros(n)
    h = L / sub
    for k in range(steps + 1):
        t = k * L
        q, qd = y[:n].copy(), y[n:].copy()
        qr, qdr, qddr = ref(t)
        e, ed = qr - q, qdr - qd
        integ = integ + e * L
        s = ed + lam * e + lam**2 / 2 * integ
        sdot = (s - s_prev) / L if k > 0 else np.zeros(n)
        s_prev = s
        kf = np.array(
            [
                fis.evaluate(min(1, max(-1, a / tn["s_scale"])), min(1, max(-1, b / tn["sdot_scale"])))
                for a, b in zip(s, sdot, strict=True)
            ]
        )
        if k >= 2:
            qdd_prev = (q - 2 * hist_q[-1] + hist_q[-2]) / L**2
            H = taus[-1] - Mbar @ qdd_prev
        else:
            H = np.zeros(n)
        tau = H + Mbar @ (qddr + kD * ed + kP * e) + N1 * kf * np.clip(s / phi, -1, 1) + N2 * kf * s
        hist_q.append(q)
        taus.append(tau)
        if k == steps:
            break
        for m in range(sub):
            ts = t + m * h
            k1 = f(ts, y, tau)
            k2 = f(ts + h / 2, y + h / 2 * k1, tau)
            k3 = f(ts + h / 2, y + h / 2 * k2, tau)
            k4 = f(ts + h, y + h * k3, tau)
            y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return np.array(hist_q), np.array(taus)


def test_compiled_loop_matches_plain_numpy_loop():
    duration = 0.35  # 50 control periods of 7 ms
    q_ref, tau_ref = reference_loop(duration)
    res = uvms.run("paper-fig11-calibrated", {"duration": duration, "controller.tuner.surface": "exact"})
    assert res.q.shape == q_ref.shape
    np.testing.assert_allclose(res.q, q_ref, rtol=0, atol=1e-10)
    np.testing.assert_allclose(res.tau, tau_ref, rtol=1e-9, atol=1e-6)
