"""The parts protocol: a part added without editing the loop, layouts, registries, loop keys.

- The first-order actuator lag (``uvms.sim.actuator_lag``, one module plus a registry
  entry) against the closed form of a lagged constant torque on a double integrator, and
  against an independent integration of the augmented state by ``solve_ivp``.
- A controller defined here, in a test module, runs in the same loop.
- Each coordinate of a tuner whose FIS holds its last value (``no_fire = "hold"``) keeps
  its own held value.
- The bound loop's file name follows the source digest of every function it calls.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from typing import Any, ClassVar

import numba as nb
import numpy as np
import pytest
from plants import LinearPlant
from scipy.integrate import solve_ivp

import uvms
from conftest import constant_reference
from uvms.control import PID, TDC, Controller, FuzzyGainTuner
from uvms.errors import ConfigError
from uvms.fuzzy import FIS, Rule, as_variable
from uvms.parts import Layout
from uvms.sim import ACTUATORS, ClosedLoop, FirstOrderLag, SimOptions, compose, simulate


@nb.njit(cache=True)
def constant_step(cp, cs, k, t, L, q, qd, qr, qdr, qddr, Mn, nn, gain, tau):
    """τ = cp[0], and count the samples in the state."""
    level, off = cp
    for i in range(q.shape[0]):
        tau[i] = level[i]
    cs[off[0]] += 1.0


@dataclasses.dataclass(frozen=True)
class ConstantTorque(Controller):
    """A controller written outside the package: a constant torque."""

    type_name: ClassVar[str] = "test-constant"
    step: ClassVar[Any] = constant_step
    layout: ClassVar[Layout] = Layout(samples=1)

    level: tuple[float, ...] = ()

    def pack_gains(self, n: int) -> tuple[np.ndarray, ...]:
        return (np.asarray(self.level, dtype=np.float64),)


def lagged_double_integrator(t, tau_c, T, m=1.0):
    """q(t) of m q̈ = τ_a with T τ̇_a = τ_c − τ_a, τ_a(0) = 0, from rest."""
    return tau_c / m * (t**2 / 2 - T * t + T**2 * (1 - np.exp(-t / T)))


def test_first_order_lag_matches_its_closed_form():
    T, tau_c = 0.05, 2.0
    system = ClosedLoop(
        LinearPlant(n=1, m=1.0),
        ConstantTorque(L=0.002, level=(tau_c,)),
        reference=constant_reference(1, 0.0),
        actuator=FirstOrderLag(time_constant=(T,)),
    )
    res = simulate(system, 0.5, options=SimOptions(substeps=4))
    exact = lagged_double_integrator(res.t, tau_c, T)
    np.testing.assert_allclose(res.q[:, 0], exact, rtol=0, atol=1e-12)
    # the lag is visible: an ideal actuator gives tau_c t²/2, far from it
    assert np.max(np.abs(res.q[:, 0] - tau_c * res.t**2 / 2)) > 1e-2
    # the controller's own state (its layout) counted every sample
    assert res.tau[-1, 0] == tau_c


def test_first_order_lag_against_solve_ivp_with_a_feedback_controller():
    """Augmented state (q, q̇, τ_a) integrated by DOP853 with the recorded, held τ_k."""
    T, L, m = 0.02, 0.01, 2.0
    plant = LinearPlant(n=1, m=m, c=0.5, k=1.0)
    ctrl = PID(L=L, K_P=(40.0,), K_I=(2.0,), K_D=(8.0,))
    res = simulate(
        ClosedLoop(
            plant, ctrl, reference=constant_reference(1, 1.0), actuator=FirstOrderLag(time_constant=(T,))
        ),
        1.0,
        options=SimOptions(substeps=8),
    )
    y = np.zeros(3)
    for k in range(len(res.t) - 1):
        tau_k = res.tau[k, 0]

        def rhs(t, y, tau_k=tau_k):
            q, qd, ta = y
            return [qd, (ta - 0.5 * qd - 1.0 * q) / m, (tau_k - ta) / T]

        y = solve_ivp(rhs, (0.0, L), y, method="DOP853", rtol=1e-12, atol=1e-13).y[:, -1]
        assert y[0] == pytest.approx(res.q[k + 1, 0], abs=1e-9)
        assert y[1] == pytest.approx(res.qd[k + 1, 0], abs=1e-8)


def test_lag_from_a_scenario_and_its_limits():
    ideal = uvms.run("paper-fig10-calibrated", {"duration": 0.5})
    fast = uvms.run(
        "paper-fig10-calibrated",
        {"duration": 0.5, "actuator.type": "first-order", "actuator.time_constant": 1e-9},
    )
    slow = uvms.run(
        "paper-fig10-calibrated",
        {"duration": 0.5, "actuator.type": "first-order", "actuator.time_constant": 0.05},
    )
    assert fast.scenario["actuator"] == {"type": "first-order", "time_constant": 1e-9}
    assert ideal.scenario["actuator"] == {"type": "ideal"}
    # T → 0 approaches the ideal actuator; it is not equal to it: at the first RK4 stage
    # of each period (s = 0) the lagged torque is still the previous period's.
    assert not fast.diverged and 0 < np.max(np.abs(fast.q - ideal.q)) < 1e-2
    # A slow actuator breaks time-delay estimation, which takes the commanded τ(t − L)
    # for the applied one (Eq. 27): the loop diverges.
    assert slow.diverged and not ideal.diverged
    with pytest.raises(
        ConfigError, match=r"^actuator.time_constant: out of range, got 0 \(allowed: \(0, inf\) s\)"
    ):
        uvms.scenarios.load("paper-fig10", {"actuator.type": "first-order", "actuator.time_constant": 0.0})
    with pytest.raises(ConfigError, match=r"^actuator.type: unknown actuator 'x'"):
        uvms.scenarios.load("paper-fig10", {"actuator.type": "x"})
    assert set(ACTUATORS) == {"ideal", "first-order", "thrusters"}


def _gappy_fis() -> FIS:
    """Two inputs on [-1, 1] whose terms leave (-0.2, 0.2) of ``s`` uncovered: no rule fires."""
    s = as_variable(
        "s",
        -1.0,
        1.0,
        [("N", "trapezoid", (-1.0, -1.0, -0.5, -0.2)), ("P", "trapezoid", (0.2, 0.5, 1.0, 1.0))],
    )
    sd = as_variable("sdot", -1.0, 1.0, [("A", "trapezoid", (-1.0, -1.0, 1.0, 1.0))])
    k = as_variable("k", 0.0, 1.0, [("lo", "triangle", (0.0, 0.0, 0.6)), ("hi", "triangle", (0.4, 1.0, 1.0))])
    rules = (
        Rule((("s", "N", False), ("sdot", "A", False)), (("k", "lo"),)),
        Rule((("s", "P", False), ("sdot", "A", False)), (("k", "hi"),)),
    )
    return FIS(inputs=(s, sd), outputs=(k,), rules=rules, no_fire="hold", no_fire_value=0.5)


def test_hold_policy_keeps_one_held_value_per_coordinate():
    """Coordinate 0 starts far from its reference (rules fire), coordinate 1 on it (none fires).

    Expected gains come from one FIS object per coordinate evaluated in sequence by
    ``FIS.evaluate`` (the Python path), on the features recomputed from the record.
    """
    fis = _gappy_fis()
    n, L, lam, s_scale, sd_scale = 2, 0.01, 5.0, 1.0, 100.0
    ctrl = PID(L=L, K_P=(10.0,) * n, K_I=(0.0,) * n, K_D=(2.0,) * n)
    tuner = FuzzyGainTuner(fis=fis, lam=(lam,) * n, s_scale=(s_scale,) * n, sdot_scale=(sd_scale,) * n)
    assert tuner.kernel_state
    ref = constant_reference(n, 0.0)
    ref[0, 0] = 1.0  # coordinate 0 must travel to 1; coordinate 1 stays at 0
    res = simulate(ClosedLoop(LinearPlant(n=n, m=1.0, c=1.0), ctrl, reference=ref, tuner=tuner), 1.0)
    e, ed = res.e, res.qd_ref - res.qd
    integ = np.cumsum(e, axis=0) * L
    s = ed + lam * e + lam**2 / 2 * integ
    sdot = np.vstack([np.zeros((1, n)), np.diff(s, axis=0) / L])
    x1 = np.clip(s / s_scale, -1, 1)
    x2 = np.clip(sdot / sd_scale, -1, 1)
    for i in range(n):
        own = copy.deepcopy(fis)
        expected = [own.evaluate(a, b) for a, b in zip(x1[:, i], x2[:, i], strict=True)]
        np.testing.assert_allclose(res.k_fuzz[:, i], expected, rtol=0, atol=1e-12)
    # the case matters: coordinate 0 fires (gain ≠ 0.5), coordinate 1 never does and holds
    # its own start value 0.5 -- with one shared state it would hold coordinate 0's value
    assert np.any(np.abs(res.k_fuzz[:, 0] - 0.5) > 0.1)
    assert np.all(res.k_fuzz[:, 1] == 0.5)


def test_tuner_surface_default_is_exact_everywhere():
    assert FuzzyGainTuner.defaults["surface"] == "exact"
    assert FuzzyGainTuner().surface == "exact"


def test_layout_offsets_and_views_of_a_controller_state():
    ctrl = TDC(L=0.001, M_bar=((1.0, 0.0), (0.0, 1.0)), k_D=(1.0, 1.0), k_P=(1.0, 1.0))
    n = 2
    assert ctrl.layout.names == ("q_prev", "q_prev2", "tau_prev", "count", "mbar_prev")
    assert ctrl.layout.offsets(n).tolist() == [0, 2, 4, 6, 7, 11]
    cs = np.zeros(ctrl.state_size(n))
    step = ctrl.functions()["controller_step"]
    q = np.array([0.1, -0.2])
    tau = np.zeros(n)
    z = np.zeros(n)
    step(ctrl.pack(n), cs, 0, 0.0, 0.001, q, z, z, z, z, np.zeros((n, n)), z, np.ones(n), tau)
    views = ctrl.state_views(cs, n)
    np.testing.assert_array_equal(views["q_prev"], q)
    np.testing.assert_array_equal(views["tau_prev"], tau)
    assert views["count"][0] == 1.0
    with pytest.raises(ValueError, match="layout needs"):
        ctrl.layout.views(np.zeros(3), n)


def test_model_registry_agrees_with_the_models():
    from uvms.model import MODELS, entry_of

    for name, entry in MODELS.items():
        m = entry.build({})
        assert m.names == entry.coordinates and m.angular == entry.angular, name
        assert entry_of(m) is entry
        assert set(entry.rigid_zero) <= set(m.param_names), name
        rigid = entry.nominal_parameters(m, "rigid")
        for i, pname in enumerate(m.param_names):
            assert rigid[i] == (0.0 if pname in entry.rigid_zero else m.p[i]), pname
        assert set(entry.structural) <= set(entry.parameter_keys)


def test_plant_key_errors_come_from_the_registry():
    with pytest.raises(
        ConfigError,
        match=r"^plant.model: unknown model 'paper-5dof' "
        r"\(allowed: bluerov2-heavy, .*paper-4dof, paper-8dof, .*or a vehicle file \(\.toml\)\)",
    ):
        uvms.scenarios.load({"plant": {"model": "paper-5dof"}, "controller": {"type": "tdc"}})
    with pytest.raises(ConfigError, match=r"^plant.energy: unknown value 'x'"):
        uvms.scenarios.load("paper-fig10", {"plant.energy": "x"})
    with pytest.raises(ConfigError, match=r"^plant.schedule.nope: is not a runtime parameter"):
        uvms.scenarios.load("paper-fig10", {"plant.schedule.nope": "1 + t"})


def test_bound_loop_changes_with_the_source_of_a_called_function(monkeypatch):
    """Every function a stage calls is in the key: a new digest of tdc.py gives a new loop."""
    import uvms.cache
    import uvms.control.tdc

    system = ClosedLoop(
        LinearPlant(n=1),
        TDC(L=0.001, M_bar=((1.0,),), k_D=(1.0,), k_P=(1.0,)),
        reference=constant_reference(1, 0.0),
    )
    tdc_file = uvms.control.tdc.__file__
    assert any(
        f.endswith("control/tdc.py") for f in compose.dependencies(system.functions()["controller_step"])
    )
    first = system.compiled().__name__
    monkeypatch.setattr(compose, "_BOUND", {})
    assert system.compiled().__name__ == first  # same sources: the same module
    real = uvms.cache.file_digest

    def edited(path):
        return "0" * 64 if str(path).endswith("control/tdc.py") else real(path)

    monkeypatch.setattr(uvms.cache, "file_digest", edited)
    monkeypatch.setattr(compose, "_BOUND", {})
    second = system.compiled()
    assert second.__name__ != first and tdc_file
    res = simulate(system, 0.01)  # the new loop runs
    assert not res.diverged


def test_parts_of_the_wrong_kind_are_refused():
    pl = LinearPlant(n=1)
    ctrl = PID(L=0.01, K_P=(1.0,), K_I=(0.0,), K_D=(0.0,))
    with pytest.raises(ConfigError, match="is not a sensor part"):
        ClosedLoop(pl, ctrl, sensor=FirstOrderLag(time_constant=(1.0,)))
    with pytest.raises(ConfigError, match="has no gains to tune"):
        ClosedLoop(
            pl,
            TDC(L=0.01, M_bar=((1.0,),), k_D=(1.0,), k_P=(1.0,)),
            tuner=FuzzyGainTuner(lam=(1.0,), s_scale=(1.0,), sdot_scale=(1.0,)),
        )
    assert math.isfinite(simulate(ClosedLoop(pl, ctrl), 0.05).q[-1, 0])
