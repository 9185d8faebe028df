"""Filters and differentiators of the time-delay estimate (``uvms.control.tdc``).

- Defaults: the paper's estimator (Eq. 27–29) and its state layout, checked against a
  NumPy evaluation of the equations.
- Every filter × differentiator × M̄ form against a NumPy reimplementation of the
  estimator on random inputs (1e-12), for both controllers.
- The first-order filter's closed forms, through the compiled controller: white noise
  in, output variance α/(2 − α) of the input's (5 standard errors of an AR(1) variance);
  a ramp in, the exact response ``c (k − (1 − α)/α (1 − (1 − α)^(k − k0)))`` (1e-9), i.e.
  a steady lag of (1 − α)/α samples.
- Validation of ``tde_filter``, ``tde_cutoff`` (below 1/(2L)) and ``differentiator``.
- Closed loop with noisy sensor channels: the filtered TDC's torque is less noisy.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import uvms
import uvms.sim.sensor_channels  # noqa: F401 - registers the "channels" sensor
from uvms.control import TDC, TDCTSMPID, tde_time_constant
from uvms.control.tdc import TDC_LAYOUT, TDC_TSM_PID_LAYOUT, filter_alpha
from uvms.errors import ConfigError


def step(ctrl, cs, k, q, qd, qr=None, qdr=None, qddr=None, Mn=None):
    n = len(q)
    z = np.zeros(n)
    tau = np.zeros(n)
    ctrl.functions()["controller_step"](
        ctrl.pack(n),
        cs,
        k,
        k * ctrl.L,
        ctrl.L,
        np.asarray(q, float),
        np.asarray(qd, float),
        z if qr is None else np.asarray(qr, float),
        z if qdr is None else np.asarray(qdr, float),
        z if qddr is None else np.asarray(qddr, float),
        np.zeros((n, n)) if Mn is None else Mn,
        z,
        np.ones(n),
        tau,
    )
    return tau


def test_defaults_are_the_papers_estimator():
    n, L = 3, 0.002
    Mbar = np.diag([0.7, 1.3, 0.2])
    ctrl = TDC.from_config({"L": L, "M_bar": list(np.diag(Mbar)), "k_D": 4.0, "k_P": 3.0}, n)
    assert (ctrl.tde_filter, ctrl.differentiator) == ("none", "position")
    assert ctrl.layout is TDC_LAYOUT
    assert TDCTSMPID.from_config({"L": L}, n).layout is TDC_TSM_PID_LAYOUT
    rng = np.random.default_rng(3)
    cs = np.zeros(ctrl.state_size(n))
    qs, taus = [], []
    for k in range(6):
        q, qd, qr, qdr, qddr = rng.normal(size=(5, n))
        tau = step(ctrl, cs, k, q, qd, qr, qdr, qddr)
        u = qddr + 4.0 * (qdr - qd) + 3.0 * (qr - q)
        h = np.zeros(n)
        if k >= 2:  # Eq. 27 with Eq. 29
            h = taus[-1] - Mbar @ ((q - 2 * qs[-1] + qs[-2]) / L**2)
        np.testing.assert_allclose(tau, h + Mbar @ u, rtol=1e-12, atol=1e-9)
        qs.append(q)
        taus.append(tau)


def reference_tdc(Mbar_seq, L, kD, kP, q, qd, qr, qdr, qddr, mode, differentiator, alpha, tsm=None):
    """NumPy: the estimator of the module docstring, then Eq. 28 (and Eq. 31's terms with
    ``tsm = (λ1, φ, N1, N2)``, gain 1); one row per sample."""
    K, n = q.shape
    tau = np.zeros((K, n))
    first = 1 if differentiator == "velocity" else 2
    y = np.zeros(n)
    integral = np.zeros(n)
    for k in range(K):
        h = np.zeros(n)
        if k >= first:
            if differentiator == "velocity":
                x = (qd[k] - qd[k - 1]) / L
            else:
                x = (q[k] - 2 * q[k - 1] + q[k - 2]) / L**2
            if mode == "acceleration":
                y = x if k == first else y + alpha * (x - y)
                x = y
            h = tau[k - 1] - Mbar_seq[k - 1] @ x
            if mode == "estimate":
                y = h if k == first else y + alpha * (h - y)
                h = y
        u = qddr[k] + kD * (qdr[k] - qd[k]) + kP * (qr[k] - q[k])
        tau[k] = h + Mbar_seq[k] @ u
        if tsm is not None:
            lam, phi, N1, N2 = tsm
            e = qr[k] - q[k]
            integral = integral + e * L
            surface = (qdr[k] - qd[k]) + lam * e + 0.5 * lam**2 * integral
            tau[k] += N1 * np.clip(surface / phi, -1.0, 1.0) + N2 * surface
    return tau


@pytest.mark.parametrize("cls", [TDC, TDCTSMPID])
@pytest.mark.parametrize("mbar", ["constant", "model"])
@pytest.mark.parametrize(
    "mode, differentiator",
    [
        ("none", "velocity"),
        ("acceleration", "position"),
        ("acceleration", "velocity"),
        ("estimate", "position"),
        ("estimate", "velocity"),
    ],
)
def test_estimators_against_numpy(cls, mbar, mode, differentiator):
    n, L, K, fc = 2, 0.005, 40, 12.0
    rng = np.random.default_rng(hash((mode, differentiator, mbar)) % 2**32)
    q, qd, qr, qdr, qddr = rng.normal(size=(5, K, n))
    A = rng.normal(size=(K, n, n))
    Mn = A @ A.transpose(0, 2, 1) + 2 * np.eye(n)
    const = np.array([[1.2, 0.3], [0.3, 0.8]])
    cfg = {
        "L": L,
        "M_bar": "model" if mbar == "model" else const.tolist(),
        "k_D": 3.0,
        "k_P": 2.0,
        "tde_filter": mode,
        "tde_cutoff": fc,
        "differentiator": differentiator,
    }
    if cls is TDCTSMPID:
        cfg.update(lambda1=4.0, phi=0.5, N1=0.7, N2=0.3)  # its integral block sits before the filter's
    ctrl = cls.from_config(cfg, n)
    assert ctrl.layout.names[-2:] == ("qd_prev", "tde_filtered")
    cs = np.zeros(ctrl.state_size(n))
    got = np.array([step(ctrl, cs, k, q[k], qd[k], qr[k], qdr[k], qddr[k], Mn[k]) for k in range(K)])
    Mseq = Mn if mbar == "model" else np.broadcast_to(const, (K, n, n))
    alpha = 1.0 - math.exp(-2 * math.pi * fc * L)
    tsm = (4.0, 0.5, 0.7, 0.3) if cls is TDCTSMPID else None
    want = reference_tdc(Mseq, L, 3.0, 2.0, q, qd, qr, qdr, qddr, mode, differentiator, alpha, tsm)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * np.max(np.abs(want)))


def filtered_series(mode, x, L, fc):
    """Feed the estimated acceleration ``x_k`` (k >= 1) through the compiled TDC; return the filter's output.

    The velocity differentiator sees ``q̇_k = q̇_{k−1} + L x_k``; M̄ = 1, no feedback gains,
    and for the ``"estimate"`` filter ``τ(t − L)`` is zeroed before each sample so that
    its input is ``Ĥ_k = −x_k``.
    """
    ctrl = TDC(
        L=L,
        M_bar=((1.0,),),
        k_D=(0.0,),
        k_P=(0.0,),
        tde_filter=mode,
        tde_cutoff=fc,
        differentiator="velocity",
    )
    cs = np.zeros(ctrl.state_size(1))
    views = ctrl.state_views(cs, 1)
    qd = np.concatenate([[0.0], np.cumsum(L * x[1:])])
    out = np.empty(len(x))
    for k in range(len(x)):
        if mode == "estimate":
            views["tau_prev"][:] = 0.0
        step(ctrl, cs, k, [0.0], [qd[k]])
        out[k] = views["tde_filtered"][0]
    return out if mode == "acceleration" else -out


@pytest.mark.parametrize("mode", ["acceleration", "estimate"])
def test_white_noise_variance_ratio_is_alpha_over_two_minus_alpha(mode):
    L, fc, K = 0.001, 20.0, 120_000
    alpha = filter_alpha(fc, L)
    assert alpha == pytest.approx(1.0 - math.exp(-2 * math.pi * fc * L), rel=1e-14)
    x = np.random.default_rng(17).standard_normal(K)
    y = filtered_series(mode, x, L, fc)[1 + int(20 / alpha) :]  # past the start-up transient
    ratio = np.mean(y**2)  # input variance 1, output mean 0
    phi = 1.0 - alpha  # y is AR(1): the variance estimate's standard error
    se = alpha / (2 - alpha) * math.sqrt(2 * (1 + phi**2) / ((1 - phi**2) * len(y)))
    assert abs(ratio - alpha / (2 - alpha)) < 5 * se, (ratio, alpha / (2 - alpha), se)


@pytest.mark.parametrize("mode", ["acceleration", "estimate"])
@pytest.mark.parametrize("fc", [5.0, 40.0])
def test_ramp_response_and_steady_lag(mode, fc):
    L, K, c = 0.002, 1500, 3.0
    alpha = 1.0 - math.exp(-2 * math.pi * fc * L)
    k = np.arange(K, dtype=float)
    y = filtered_series(mode, c * k, L, fc)
    lag = (1 - alpha) / alpha  # samples
    exact = c * (k - lag * (1 - (1 - alpha) ** (k - 1)))  # started at its first input, k0 = 1
    np.testing.assert_allclose(y[1:], exact[1:], rtol=1e-9, atol=0)
    steady = k[-1] - y[-1] / c
    assert steady == pytest.approx(lag, rel=1e-9)
    assert lag * L == pytest.approx(L * (1 - alpha) / alpha)


def test_position_differentiator_on_a_cubic_is_a_lagged_ramp():
    """q_k = c L² (k + 1)³ / 6 has the second difference c L² k: Eq. 29 gives the ramp c k (k0 = 2)."""
    L, fc, K, c = 0.002, 10.0, 800, 2.0
    alpha = 1.0 - math.exp(-2 * math.pi * fc * L)
    ctrl = TDC(L=L, M_bar=((1.0,),), k_D=(0.0,), k_P=(0.0,), tde_filter="acceleration", tde_cutoff=fc)
    cs = np.zeros(ctrl.state_size(1))
    views = ctrl.state_views(cs, 1)
    k = np.arange(K, dtype=float)
    q = c * L**2 * (k + 1) ** 3 / 6
    y = np.empty(K)
    for i in range(K):
        step(ctrl, cs, i, [q[i]], [0.0])
        y[i] = views["tde_filtered"][0]
    exact = c * (k - (1 - alpha) / alpha * (1 - (1 - alpha) ** (k - 2)))
    np.testing.assert_allclose(y[2:], exact[2:], rtol=1e-9, atol=0)


@pytest.mark.parametrize("mode", ["none", "estimate"])
def test_estimate_filter_slows_the_estimators_convergence(mode):
    """Scalar plant m q̈ + N = τ, τ = Ĥ (no feedback): Ĥ − N shrinks by 1 − α m̄/m per sample.

    The rate differentiator sees the plant's exact q̈(t − L) (``q̇`` advanced by ``L q̈``);
    unfiltered the factor is 1 − m̄/m (READING.md §2, ``tde_time_constant``).
    """
    L, fc, m, mbar, N = 0.001, 20.0, 5.0, 2.0, 3.0
    alpha = 1.0 - math.exp(-2 * math.pi * fc * L)
    ctrl = TDC(L=L, M_bar=((mbar,),), k_D=(0.0,), k_P=(0.0,), tde_filter=mode, differentiator="velocity")
    cs = np.zeros(ctrl.state_size(1))
    qd, err = 0.0, []
    for k in range(40):
        tau = step(ctrl, cs, k, [0.0], [qd])[0]
        err.append(tau - N)
        qd += L * (tau - N) / m
    factor = 1 - (alpha if mode == "estimate" else 1.0) * mbar / m
    err = np.array(err)
    big = np.abs(err[2:-1]) > 1e-4  # before rounding dominates the differences
    assert big.sum() >= 15
    np.testing.assert_allclose((err[3:] / err[2:-1])[big], factor, rtol=1e-9)
    expected_tc = tde_time_constant(L, m, (alpha if mode == "estimate" else 1.0) * mbar)
    assert -L / math.log(abs(factor)) == pytest.approx(expected_tc, rel=1e-12)


def test_velocity_differentiator_starts_one_sample_earlier():
    L = 0.01
    pos = TDC(L=L, M_bar=((2.0,),), k_D=(0.0,), k_P=(0.0,))
    vel = TDC(L=L, M_bar=((2.0,),), k_D=(0.0,), k_P=(0.0,), differentiator="velocity")
    cp, cv = np.zeros(pos.state_size(1)), np.zeros(vel.state_size(1))
    assert step(pos, cp, 0, [0.0], [1.0])[0] == 0.0 and step(vel, cv, 0, [0.0], [1.0])[0] == 0.0
    assert step(pos, cp, 1, [0.01], [1.5])[0] == 0.0  # Eq. 29 needs q(t − 2L)
    assert step(vel, cv, 1, [0.01], [1.5])[0] == pytest.approx(-2.0 * 0.5 / L, rel=1e-14)


def test_keys_are_validated():
    TDC.from_config({"L": 0.001, "tde_filter": "acceleration", "tde_cutoff": 499.9}, 1)
    TDC.from_config({"L": 0.001, "tde_cutoff": 800.0}, 1)  # no filter: the cut-off is not used
    with pytest.raises(ConfigError, match=r"^controller\.tde_cutoff: .*\(allowed: \(0, 500\) Hz"):
        TDC.from_config({"L": 0.001, "tde_filter": "estimate", "tde_cutoff": 500.0}, 1)
    with pytest.raises(ConfigError, match=r"^controller\.tde_cutoff: out of range"):
        TDCTSMPID.from_config({"tde_cutoff": 0.0}, 1)
    with pytest.raises(ConfigError, match=r"^controller\.tde_filter: unknown choice 'kalman'"):
        TDCTSMPID.from_config({"tde_filter": "kalman"}, 1)
    with pytest.raises(ConfigError, match=r"^controller\.differentiator: unknown choice"):
        TDC.from_config({"differentiator": "acceleration"}, 1)
    with pytest.raises(ConfigError, match=r"^controller\.tde_cutoff"):
        TDC(L=0.01, tde_filter="acceleration", tde_cutoff=60.0)
    specs = TDCTSMPID.key_specs()
    assert specs["tde_filter"].default == "none" and specs["differentiator"].default == "position"
    assert TDC.resolve({"type": "tdc"}, 2)["tde_filter"] == "none"


def test_filtered_torque_is_less_noisy_in_closed_loop():
    """paper-4dof, L = 1 ms, M̄ = M(q), noisy sensor channels: std of Δτ, filtered over unfiltered.

    Measured (seed 0): 0.06 with the acceleration filter and 0.09 with the estimate filter
    at f_c = 20 Hz (α = 0.118), 0.008 with the rate differentiator (σ_q = 1e-5, σ_q̇ = 1e-4),
    with the tracking errors within 15 % of the unfiltered run's.
    """
    base = {
        "name": "tde-filter",
        "duration": 1.5,
        "plant": {"model": "paper-4dof"},
        "controller": {"type": "tdc", "L": 0.001, "M_bar": "model"},
        "sensors": {
            "type": "channels",
            **{ch: {"noise_std": 1e-5} for ch in ("position", "depth", "attitude", "joints")},
            **{ch: {"noise_std": 1e-4} for ch in ("velocity", "joint_rates")},
        },
        "sim": {"substeps": 1},
    }
    variants = {
        "none": {},
        "acceleration": {"tde_filter": "acceleration", "tde_cutoff": 20.0},
        "estimate": {"tde_filter": "estimate", "tde_cutoff": 20.0},
        "velocity": {"differentiator": "velocity"},
    }
    noise, rmse = {}, {}
    for name, extra in variants.items():
        res = uvms.run({**base, "controller": {**base["controller"], **extra}})
        assert not res.diverged, name
        noise[name] = np.std(np.diff(res.tau[500:], axis=0), axis=0)
        rmse[name] = np.array([d["rmse"] for d in res.metrics["dofs"].values()])
    for name in ("acceleration", "estimate", "velocity"):
        ratio = noise[name] / noise["none"]
        assert np.all(ratio < 0.25), (name, ratio)
        assert np.all(rmse[name] < 1.25 * rmse["none"]), (name, rmse[name], rmse["none"])
