"""Metrics against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uvms.metrics import (
    compute_metrics,
    energy,
    flatten,
    iae,
    ise,
    itae,
    max_abs_error,
    rmse,
    settling_time,
    total_variation,
)


def test_error_integrals_of_a_sine():
    t = np.linspace(0.0, 2 * math.pi, 20001)
    e = np.sin(t)
    assert iae(t, e) == pytest.approx(4.0, rel=1e-6)
    assert ise(t, e) == pytest.approx(math.pi, rel=1e-6)
    assert itae(t, e) == pytest.approx(4 * math.pi, rel=1e-6)  # π + 3π
    assert rmse(e) == pytest.approx(1 / math.sqrt(2), rel=1e-3)
    assert max_abs_error(e) == pytest.approx(1.0, abs=1e-6)


def test_energy_of_a_held_torque_is_exact():
    L = 0.01
    t = np.arange(100) * L
    tau = np.where(t < 0.5, 2.0, -3.0)[:, None] * np.array([1.0, 0.5])
    # 50 periods at 2 and 50 at −3, each held for L
    np.testing.assert_allclose(energy(t, tau, period=L), [0.5 * 4 + 0.5 * 9, 0.25 * (0.5 * 4 + 0.5 * 9)])
    np.testing.assert_allclose(total_variation(tau), [5.0, 2.5])


def test_settling_time():
    t = np.linspace(0, 10, 10001)
    e = np.exp(-t)
    st = settling_time(t, np.stack([e, np.ones_like(t), 0.001 * e], axis=1), 0.02)
    assert st[0] == pytest.approx(math.log(50), abs=1e-3)
    assert st[1] is None  # never inside the band
    assert st[2] == 0.0  # always inside


def test_compute_metrics_layout_and_after_transient():
    t = np.linspace(0, 10, 1001)
    q_ref = np.stack([np.ones_like(t), np.zeros_like(t)], axis=1)
    q = np.stack([1 - np.exp(-t), 0.1 * np.ones_like(t)], axis=1)
    tau = np.ones_like(q)
    m = compute_metrics(t, q, q_ref, tau, ("a", "b"), transient=5.0, period=0.01)
    assert set(m) == {"dofs", "transient", "diverged", "diverged_at"}
    a = m["dofs"]["a"]
    assert a["max_abs_error_after_transient"] == pytest.approx(math.exp(-5.0))
    assert a["rmse_after_transient"] < a["rmse"]
    assert m["dofs"]["b"]["rmse_after_transient"] == pytest.approx(0.1)
    assert a["energy"] == pytest.approx(10.01)
    flat = flatten(m)
    assert flat["rmse_a"] == a["rmse"] and flat["diverged"] is False
    # no samples after the transient: values are None, not NaN
    m2 = compute_metrics(t, q, q_ref, tau, ("a", "b"), transient=20.0)
    assert m2["dofs"]["a"]["rmse_after_transient"] is None
