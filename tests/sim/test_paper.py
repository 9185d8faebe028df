"""The loop on the paper's 4-DOF model and the shipped scenarios.

Thresholds of the calibrated runs are those documented in docs/calibration.md;
the literal runs are asserted to do what we measured them to do.
"""

from __future__ import annotations

from itertools import pairwise

import numpy as np
import pytest
from test_loop import _analytic_error

import uvms
from uvms.control import TDC, ComputedTorque
from uvms.model import paper_4dof
from uvms.sim import ClosedLoop, SimOptions, reference_rows, simulate


@pytest.fixture(scope="module")
def model():
    return paper_4dof()


@pytest.fixture(scope="module")
def ref(model):
    return reference_rows({"type": "paper"}, model.names)


def test_tdc_with_mbar_equal_M_follows_eq26_on_the_paper_model(model, ref):
    """TDC with M̄ = M(q), no disturbance: e follows Eq. 26; the residual vanishes with L."""
    devs = []
    for L in (0.004, 0.002, 0.001):
        ctrl = TDC(L=L, M_bar="model", k_D=(20.0,) * 4, k_P=(5.0,) * 4)
        res = simulate(ClosedLoop(model, ctrl, reference=ref), 2.0)
        assert not res.diverged
        e, ed = res.e, res.qd_ref - res.qd
        k0 = 4
        t = res.t[k0:] - res.t[k0]
        devs.append(
            max(
                float(np.max(np.abs(e[k0:, i] - _analytic_error(t, e[k0, i], ed[k0, i], 20.0, 5.0))))
                for i in range(4)
            )
        )
    assert devs[-1] < 1e-3
    for a, b in pairwise(devs):
        assert 1.8 < a / b < 6.0, devs


def test_rk4_substeps_converge_at_order_4_against_adaptive(model, ref):
    """Same controller samples, plant by RK4 with 1, 2, 4 sub-steps vs DOP853 (rtol 1e-12)."""
    ctrl = ComputedTorque(L=0.02, k_D=(20.0,) * 4, k_P=(5.0,) * 4)
    system = ClosedLoop(model, ctrl, reference=ref)
    exact = simulate(system, 0.6, options=SimOptions(integrator="adaptive", rtol=1e-12, atol=1e-12))
    errs = [
        float(np.max(np.abs(simulate(system, 0.6, options=SimOptions(substeps=s)).qd - exact.qd)))
        for s in (1, 2, 4)
    ]
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(orders > 3.6) and np.all(orders < 4.6), (errs, orders)


def test_identical_runs_are_bitwise_identical():
    a = uvms.run("paper-fig11-calibrated", {"duration": 2.0})
    b = uvms.run("paper-fig11-calibrated", {"duration": 2.0})
    for key in ("t", "q", "qd", "q_ref", "tau", "k_fuzz"):
        assert np.array_equal(getattr(a, key), getattr(b, key), equal_nan=True), key
    assert a.flat_metrics() == b.flat_metrics()


# Documented thresholds (docs/calibration.md): RMSE after the 5 s transient [m or rad].
RMSE_AFTER = 2e-3
MAX_AFTER = 5e-3


@pytest.mark.parametrize(
    "name, overrides",
    [
        ("paper-fig10-calibrated", {}),
        ("paper-fig11-calibrated", {}),
        # the disturbances of Fig. 11 at the short period of Fig. 10
        ("paper-fig11-calibrated", {"controller.L": 0.001}),
        # the sampled surface table instead of the exact Mamdani kernel, in the closed loop
        ("paper-fig10-calibrated", {"controller.tuner.surface": "table"}),
        ("paper-fig11-calibrated", {"controller.tuner.surface": "table"}),
    ],
)
def test_calibrated_controller_tracks_all_references(name, overrides):
    res = uvms.run(name, overrides)
    assert not res.diverged, res.message
    for dof in res.names:
        d = res.metrics["dofs"][dof]
        assert d["rmse_after_transient"] < RMSE_AFTER, (dof, d)
        assert d["max_abs_error_after_transient"] < MAX_AFTER, (dof, d)
    # The fuzzy tuner ran: gains inside the output range and varying.
    kf = res.k_fuzz
    assert np.all((kf >= 0) & (kf <= 1)) and np.ptp(kf) > 0.1


def test_calibrated_is_slower_at_7ms_than_at_1ms():
    """The paper's claim: the larger delay converges more slowly (measured on x, pitch, joint)."""
    fast = uvms.run("paper-fig11-calibrated", {"controller.L": 0.001})
    slow = uvms.run("paper-fig11-calibrated")
    for dof in ("x", "pitch", "joint"):
        assert slow.metrics["dofs"][dof]["settling_time"] > fast.metrics["dofs"][dof]["settling_time"], dof


def test_literal_fig10_diverges_in_pitch():
    """Measured: with M̄33 = 0.1 the TDE needs ~17 s (READING §2); pitch runs away near 5.2 s."""
    res = uvms.run("paper-fig10")
    assert res.diverged and 4.5 < res.diverged_at < 6.0
    assert np.isfinite(res.q).all()
    last = np.abs(res.q[-1])
    assert last[2] == last.max() and last[2] > 100.0  # the runaway coordinate is pitch


def test_literal_fig11_diverges():
    res = uvms.run("paper-fig11")
    assert res.diverged and 6.0 < res.diverged_at < 9.0


def test_smc_baseline_loses_heave_and_the_joint():
    """Measured: the rigid-body SMC ignores ~40 kN of net buoyancy; the vehicle rises away."""
    res = uvms.run("paper-fig9-smc")
    d = res.metrics["dofs"]
    assert d["z"]["max_abs_error_after_transient"] > 100.0
    assert d["joint"]["rmse_after_transient"] > 1.0
    assert d["pitch"]["rmse_after_transient"] > 1.0


def test_conventional_tdc_with_literal_mbar_tracks_pitch_poorly():
    res = uvms.run("paper-tdc")
    assert not res.diverged
    assert res.metrics["dofs"]["pitch"]["max_abs_error_after_transient"] > 1.0
    assert res.metrics["dofs"]["x"]["rmse_after_transient"] < 0.05


def test_chunked_run_with_progress_equals_single_call():
    """The progress callback splits the loop into chunks; the state carries over exactly."""
    calls = []
    a = uvms.run("paper-fig10-calibrated", {"duration": 1.0})
    b = uvms.run("paper-fig10-calibrated", {"duration": 1.0}, progress=lambda done, total: calls.append(done))
    assert len(calls) > 50
    for key in ("q", "qd", "tau", "k_fuzz"):
        assert np.array_equal(getattr(a, key), getattr(b, key)), key


def test_seeded_measurement_noise_from_the_scenario():
    ov = {"duration": 1.0, "noise.type": "gaussian", "noise.q_std": 1e-4, "noise.qd_std": 1e-3}
    a = uvms.run("paper-fig10-calibrated", ov)
    b = uvms.run("paper-fig10-calibrated", ov)
    c = uvms.run("paper-fig10-calibrated", {**ov, "seed": 1})
    exact = uvms.run("paper-fig10-calibrated", {"duration": 1.0})
    assert np.array_equal(a.tau, b.tau)
    assert not np.array_equal(a.tau, c.tau) and not np.array_equal(a.tau, exact.tau)
    # the recorded state is the true one, and still close to the noise-free run
    assert np.max(np.abs(a.q - exact.q)) < 0.05
