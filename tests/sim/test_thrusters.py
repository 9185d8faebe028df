"""The "thrusters" actuator (uvms.sim.thrusters): thruster dynamics against closed forms and an
independent integrator, the delivered generalized force against the virtual work of the
thrusts, the table's checks, and closed loops on the BlueROV2 Heavy + Alpha 5."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from test_allocation import _pose

from uvms.cli import main
from uvms.control.classic import ComputedTorque
from uvms.errors import ConfigError
from uvms.model import model_by_name
from uvms.parts import BuildContext
from uvms.sim import ACTUATORS, ClosedLoop, SimOptions, simulate
from uvms.sim.allocation import saturation_fraction
from uvms.sim.thrusters import Thrusters, thrust_table, thrusters_begin, thrusters_commit, thrusters_output

ROV = "bluerov2-heavy-alpha5"  # 6 vehicle coordinates, 4 arm joints, 8 thrusters


@pytest.fixture(scope="module")
def rov():
    return model_by_name(ROV)


def _packed(part, model, L=0.01, substeps=4):
    ctx = BuildContext(n=model.n, names=tuple(model.names), L=L, nsteps=10, model=model, substeps=substeps)
    return part.pack(ctx), part.initial_state(ctx), ctx


def _run_table(part, model, cmd, periods, L=0.01, substeps=4):
    """Delivered thrust at every stage offset over ``periods`` periods of a held command."""
    ap, st, _ = _packed(part, model, L, substeps)
    ints, reals, lo, hi = ap[0], ap[1], ap[8], ap[9]
    m = lo.shape[0]
    x0, x1 = np.zeros(m), np.zeros(m)
    table = ap[16]
    times, rows = [], []
    for k in range(periods):
        thrust_table(ints, reals, lo, hi, np.asarray(cmd, float), x0, x1, table)
        for i in range(table.shape[0] - (k < periods - 1)):
            times.append(k * L + i * L / (2 * substeps))
            rows.append(table[i].copy())
        x0[:] = x1
    return np.array(times), np.array(rows)


CMD = [30.0, -20.0, 5.0, -40.0, 50.0, 0.0, 12.5, -7.0]


def test_first_order_step_response_is_the_closed_form(rov):
    t, T = _run_table(Thrusters(dynamics="first-order", time_constant=0.05), rov, CMD, 30)
    expect = np.outer(1.0 - np.exp(-t / 0.05), CMD)
    np.testing.assert_allclose(T, expect, rtol=0, atol=1e-12)


def test_rate_limit_ramps_at_the_limit_then_follows_the_lag(rov):
    rate, tc = 100.0, 0.05
    t, T = _run_table(Thrusters(dynamics="first-order", time_constant=tc, rate_limit=rate), rov, CMD, 60)
    for j, u in enumerate(CMD):
        if abs(u) <= rate * tc:  # the lag alone never exceeds the rate
            expect = u * (1.0 - np.exp(-t / tc))
        else:  # a ramp at the limit until |u - T| = rate tc, at s1, then the lag
            s1 = (abs(u) - rate * tc) / rate
            ramp = np.sign(u) * rate * t
            expect = np.where(t <= s1, ramp, u - np.sign(u) * rate * tc * np.exp(-(t - s1) / tc))
        np.testing.assert_allclose(T[:, j], expect, atol=1e-10)
    # without dynamics the thrust ramps straight to the command
    t, T = _run_table(Thrusters(dynamics="none", rate_limit=rate), rov, CMD, 60)
    np.testing.assert_allclose(
        T, np.clip(np.outer(rate * t, np.sign(CMD)), -np.abs(CMD), np.abs(CMD)), atol=1e-12
    )
    # a rotor model keeps |dT/dt| within the limit (to the RK4 step's error)
    t, T = _run_table(Thrusters(dynamics="yoerger", rate_limit=rate), rov, CMD, 60)
    slope = np.abs(np.diff(T, axis=0)) / np.diff(t)[:, None]
    assert slope.max() <= rate * (1 + 1e-6) and slope.max() >= 0.99 * rate


def test_deadband_and_saturation_of_the_delivered_thrust(rov):
    part = Thrusters(dynamics="none", deadband=6.0, max_thrust=25.0, min_thrust=-30.0)
    _, T = _run_table(part, rov, CMD, 1)
    # the allocation's bounds clip commands; the deadband zeroes the small ones
    np.testing.assert_array_equal(T[0], [25.0, -20.0, 0.0, -30.0, 25.0, 0.0, 12.5, -7.0])


def test_yoerger_step_response_is_its_closed_form_and_settles_on_the_command(rov):
    """Ω̇ = α (u/C_t − Ω|Ω|) from rest: Ω = c tanh(α c t), c = √(u/C_t), so T = u tanh²(α c t)."""
    alpha, ct = 0.013, 3.6e-4
    part = Thrusters(dynamics="yoerger", yoerger_alpha=alpha, thrust_coefficient=ct)
    t, T = _run_table(part, rov, CMD, 1000)  # 10 s: the slowest, 5 N, settles to 1e-7 in 6 s
    for j, u in enumerate(CMD):
        c = math.sqrt(abs(u) / ct)
        np.testing.assert_allclose(T[:, j], u * np.tanh(alpha * c * t) ** 2, atol=1e-6 * max(abs(u), 1.0))
        assert T[-1, j] == pytest.approx(u, abs=1e-6)  # steady state: the command


def test_bessa_against_an_adaptive_integrator_and_its_yoerger_limit(rov):
    J, kv1, kv2, ct = 1e-4, 2e-4, 1.3e-6, 3.6e-4
    part = Thrusters(
        dynamics="bessa",
        rotor_inertia=J,
        rotor_linear_damping=kv1,
        rotor_quadratic_damping=kv2,
        thrust_coefficient=ct,
    )
    t, T = _run_table(part, rov, CMD, 1000)
    for j, u in enumerate(CMD):
        wu = math.copysign(math.sqrt(abs(u) / ct), u)

        def rhs(_t, w, wu=wu, u=u):
            return [(kv1 * (wu - w[0]) + kv2 * (u / ct - w[0] * abs(w[0]))) / J]

        sol = solve_ivp(rhs, (0.0, t[-1]), [0.0], t_eval=t, rtol=1e-11, atol=1e-12, method="DOP853")
        np.testing.assert_allclose(T[:, j], ct * sol.y[0] * np.abs(sol.y[0]), atol=1e-6 * max(abs(u), 1.0))
        assert T[-1, j] == pytest.approx(u, abs=1e-5)
    # without the linear term the model is Yoerger's with α = K_v2 / J
    _, Tb = _run_table(Thrusters(dynamics="bessa", rotor_linear_damping=0.0), rov, CMD, 20)
    _, Ty = _run_table(Thrusters(dynamics="yoerger", yoerger_alpha=1.3e-6 / 1e-4), rov, CMD, 20)
    np.testing.assert_allclose(Tb, Ty, rtol=1e-12, atol=1e-12)


def _generalized_force(model, part, q, thrusts):
    """Σ_i T_i (R d_i) · ∂p_i/∂q_v for p_i = o + R r_i: the virtual work, by central differences."""
    geo = part.geometry(model)
    chain = [(model.names[i], j, a) for i, j, a in geo.vehicle]
    qv = np.asarray(q, float)[[i for i, _, _ in geo.vehicle]]
    _, R = _pose(chain, qv)
    Q = np.zeros(len(chain))
    h = 1e-6
    for th, T in zip(geo.thrusters, thrusts, strict=True):
        f = T * (R @ np.asarray(th.direction))
        for j in range(len(chain)):
            dq = np.zeros(len(chain))
            dq[j] = h
            op, Rp = _pose(chain, qv + dq)
            om, Rm = _pose(chain, qv - dq)
            Q[j] += f @ ((op + Rp @ th.position) - (om + Rm @ th.position)) / (2 * h)
    return Q


def test_delivered_force_is_the_thrusts_virtual_work_and_joint_motors_clip_and_lag(rov):
    part = Thrusters(dynamics="first-order", time_constant=0.05, joints=True, joint_max_torque=2.0,
                     joint_time_constant=(0.02, 0.0, 0.05, 0.1))  # fmt: skip
    ap, st, ctx = _packed(part, rov)
    n = rov.n
    rng = np.random.default_rng(9)
    qk = rng.uniform(-0.4, 0.4, n)
    tau = np.array([20.0, -10.0, 30.0, 2.0, -1.0, 0.5, 3.0, -1.5, 0.2, -4.0])
    taua = np.zeros(4)
    qdk = rng.uniform(-0.5, 0.5, n)  # the vehicle turns at up to 0.5 rad/s
    grid = np.arange(9) * 0.00125  # the stage offsets of L = 0.01 s, 4 substeps
    lag = np.array([0.02, 0.0, 0.05, 0.1])
    for k in range(3):
        thrusters_begin(ap, st, k, k * 0.01, 0.01, qk, qdk, tau)
        views = part.state_layout(ctx).views(st, n)
        assert views["saturated"][0] == 0.0 and views["allocation_residual"][0] < 1e-9
        c = np.clip(tau[6:], -2.0, 2.0)
        for s in (0.0, 0.00125, 0.0031, 0.01):  # stage offsets and one between them
            q = qk + s * qdk  # a stage's state on the period's predicted path
            out = np.zeros(n)
            thrusters_output(ap, st, tau, s, q, qdk, out)
            # the exact lag at the stage offsets, interpolated linearly between them
            lagged = views["thrust_command"] + np.outer(
                np.exp(-grid / 0.05), views["start"] - views["thrust_command"]
            )
            T = np.array([np.interp(s, grid, lagged[:, i]) for i in range(8)])
            # the allocation matrix is interpolated between the period's start and end:
            # within about (|q̇| L)² ≈ 1e-4 of the force (measured 1.1e-4 at worst here)
            exact = _generalized_force(rov, part, q, T)
            np.testing.assert_allclose(out[:6], exact, atol=3e-4 * np.abs(exact).max())
            if s == 0.0:  # at the period's start the table is exact
                np.testing.assert_allclose(out[:6], exact, atol=1e-9 * np.abs(exact).max())
            motor = np.where(
                lag > 0, c + (taua - c)[None, :] * np.exp(-grid[:, None] / np.where(lag > 0, lag, 1.0)), c
            )
            expect = np.array([np.interp(s, grid, motor[:, i]) for i in range(4)])
            np.testing.assert_allclose(out[6:], expect, atol=1e-14)
        thrusters_commit(ap, st, tau, 0.01)
        taua = np.where(lag > 0, c + (taua - c) * np.exp(-0.01 / np.where(lag > 0, lag, 1.0)), c)
    # at the allocation's own state, with the thrust settled, the vehicle gets the command
    for _ in range(200):
        thrusters_begin(ap, st, 0, 0.0, 0.01, qk, np.zeros(n), tau)
        thrusters_commit(ap, st, tau, 0.01)
    thrusters_begin(ap, st, 0, 0.0, 0.01, qk, np.zeros(n), tau)
    out = np.zeros(n)
    thrusters_output(ap, st, tau, 0.0, qk, np.zeros(n), out)
    np.testing.assert_allclose(out[:6], tau[:6], atol=1e-9)
    # without [actuator.joints] the arm's commands pass unchanged
    ap, st, _ = _packed(Thrusters(), rov)
    thrusters_begin(ap, st, 0, 0.0, 0.01, qk, np.zeros(n), tau)
    thrusters_output(ap, st, tau, 0.005, qk, np.zeros(n), out)
    np.testing.assert_array_equal(out[6:], tau[6:])


def test_saturation_is_recorded_with_the_allocation_residual(rov):
    part = Thrusters(max_thrust=10.0, min_thrust=-8.0)
    ap, st, ctx = _packed(part, rov)
    n = rov.n
    q = np.zeros(n)
    q[3:6] = (0.4, -0.1, 0.2)
    tau = np.zeros(n)
    tau[:6] = (80.0, -30.0, 60.0, 4.0, -3.0, 2.0)
    thrusters_begin(ap, st, 0, 0.0, 0.01, q, np.zeros(n), tau)
    v = part.state_layout(ctx).views(st, n)
    T = v["thrust_command"]
    assert v["saturated"][0] == 1.0 and np.all(T >= -8.0) and np.all(T <= 10.0)
    assert np.any((T == 10.0) | (T == -8.0))
    G = part.geometry(rov).allocation_matrix(q)
    assert v["allocation_residual"][0] == pytest.approx(np.linalg.norm(G @ T - tau[:6]), rel=1e-12)
    # the pseudo-inverse, clipped, leaves at least the bounded least squares' residual
    ap2, st2, _ = _packed(Thrusters(max_thrust=10.0, min_thrust=-8.0, allocation="pseudo-inverse"), rov)
    thrusters_begin(ap2, st2, 0, 0.0, 0.01, q, np.zeros(n), tau)
    assert st2[17] >= v["allocation_residual"][0] * (1 - 1e-12)
    np.testing.assert_allclose(st2[:8], np.clip(np.linalg.pinv(G) @ tau[:6], -8.0, 10.0), atol=1e-12)
    # a one-way thruster idling at 0 is not saturated
    ap3, st3, _ = _packed(Thrusters(min_thrust=0.0), rov)
    thrusters_begin(ap3, st3, 0, 0.0, 0.01, q, np.zeros(n), np.zeros(n))
    assert st3[16] == 0.0 and np.all(st3[:8] == 0.0)


def test_table_defaults_columns_and_layout(rov):
    cfg = ACTUATORS.get("thrusters").resolve({"type": "thrusters"}, rov.n, "actuators")
    assert cfg["allocation"] == "bounded-lsq" and cfg["dynamics"] == "first-order"
    assert cfg["max_thrust"] == 50.0 and cfg["min_thrust"] == -40.0 and "joints" not in cfg
    part = Thrusters.from_config(cfg, rov.n, "actuators")
    ctx = BuildContext(n=rov.n, names=tuple(rov.names), L=0.01, nsteps=1, model=rov)
    cols = part.record_columns(ctx)
    assert cols[:2] == ("thrust_command.t1", "thrust_command.t2") and cols[8] == "thrust.t1"
    assert cols[-2:] == ("saturated", "allocation_residual") and len(cols) == 18
    assert part.state_layout(ctx).names[:4] == (
        "thrust_command",
        "thrust",
        "saturated",
        "allocation_residual",
    )
    given = {
        "type": "thrusters",
        "max_thrust": [40.0, 40.0, 40.0, 40.0, 30.0, 30.0, 30.0, 30.0],
        "thruster": [{"name": "h", "position": [0.0, 0.0, 0.0], "direction": [0.0, 0.0, 2.0]}],
        "joints": {"max_torque": [1.0, 2.0, 3.0, 4.0]},
    }
    out = Thrusters.resolve(given, rov.n, "actuators")
    assert out["thruster"] == [{"name": "h", "position": [0.0, 0.0, 0.0], "direction": [0.0, 0.0, 1.0]}]
    assert out["joints"] == {"max_torque": [1.0, 2.0, 3.0, 4.0], "time_constant": 0.0}
    assert Thrusters.from_config(out, rov.n, "actuators") == Thrusters.from_config(
        Thrusters.resolve(out, rov.n, "actuators"), rov.n, "actuators"
    )


@pytest.mark.parametrize(
    "table, field",
    [
        ({"allocation": "qp"}, "actuators.allocation"),
        ({"dynamics": 3}, "actuators.dynamics"),
        ({"time_constant": 0.0}, "actuators.time_constant"),
        ({"time_constant": [0.1]}, "actuators.time_constant"),
        ({"max_thrust": -1.0}, "actuators.max_thrust"),
        ({"min_thrust": 5.0}, "actuators.min_thrust"),
        ({"max_thrust": [10.0, "a"]}, "actuators.max_thrust[1]"),
        ({"max_thrust": []}, "actuators.max_thrust"),
        ({"rate_limit": -1.0}, "actuators.rate_limit"),
        ({"spin": 1.0}, "actuators.spin"),
        ({"thruster": {"name": "a"}}, "actuators.thruster"),
        ({"thruster": [{"position": [0, 0, 0]}]}, "actuators.thruster[0].direction"),
        ({"thruster": [{"position": [0, 0, 0], "direction": [0, 0, 0]}]}, "actuators.thruster[0].direction"),
        ({"thruster": [{"position": [0, 0], "direction": [1, 0, 0]}]}, "actuators.thruster[0].position"),
        (
            {"thruster": [{"position": [0, 0, 0], "direction": [1, 0, 0], "rpm": 1}]},
            "actuators.thruster[0].rpm",
        ),
        (
            {"thruster": [{"name": "a", "position": [0, 0, 0], "direction": [1, 0, 0]}] * 2},
            "actuators.thruster[1].name",
        ),
        ({"joints": {"max_torque": 0.0}}, "actuators.joints.max_torque"),
        ({"joints": {"stiffness": 1.0}}, "actuators.joints.stiffness"),
        ({"joints": 1.0}, "actuators.joints"),
    ],
)
def test_bad_tables_name_the_key(rov, table, field):
    with pytest.raises(ConfigError) as info:
        Thrusters.resolve({"type": "thrusters", **table}, rov.n, "actuators")
    assert info.value.field == field, str(info.value)


def test_setup_checks_against_the_model(rov):
    with pytest.raises(ConfigError, match=r"^actuators.max_thrust: has 3 entries, the model has 8 thrusters"):
        Thrusters(max_thrust=(1.0, 2.0, 3.0)).check_setup(rov, 0.01, 1.0, "actuators")
    with pytest.raises(
        ConfigError, match=r"^actuators.joints.max_torque: has 2 entries, the model has 4 arm"
    ):
        Thrusters(joints=True, joint_max_torque=(1.0, 2.0)).check_setup(rov, 0.01, 1.0, "actuators")
    # the paper's 4-DOF vehicle has no thruster geometry
    with pytest.raises(ConfigError, match=r"^actuators.thruster: the model has no thrusters"):
        Thrusters().check_setup(model_by_name("paper-4dof"), 0.01, 1.0, "actuators")
    # the BlueROV2's four horizontal thrusters cannot heave
    horizontal = Thrusters(thrusters=model_by_name("bluerov2-heavy").params.thrusters[:4])
    with pytest.raises(
        ConfigError, match=r"^actuators.thruster: thrusters cannot span the controlled axes: .*z"
    ):
        horizontal.check_setup(rov, 0.01, 1.0, "actuators")
    # a rotor far faster than the control period
    with pytest.raises(ConfigError, match=r"^actuators.yoerger_alpha: the rotor's time constant"):
        Thrusters(dynamics="yoerger", yoerger_alpha=500.0).check_setup(rov, 0.1, 1.0, "actuators")
    Thrusters(dynamics="bessa").check_setup(rov, 0.01, 1.0, "actuators")  # the defaults fit


# -- closed loops on the BlueROV2 Heavy + Alpha 5 ---------------------------------------------------
SETPOINT = {0: 0.5, 1: -0.2, 2: 0.3, 3: 0.4, 7: 1.2, 8: 1.5}


def _loop(model, part, duration=8.0):
    n = model.n
    ref = np.zeros((n, 7))
    q0 = np.zeros(n)
    for i, v in SETPOINT.items():
        ref[i, 0] = v
        q0[i] = v if i >= 6 else 0.0
    system = ClosedLoop(
        plant=model,
        controller=ComputedTorque(L=0.01, k_D=(4.0,) * n, k_P=(4.0,) * n),
        reference=ref,
        actuator=part,
    )
    return simulate(system, duration, q0=q0, options=SimOptions(substeps=4, record_every=1))


def test_closed_loop_reaches_the_setpoint_and_records_the_thrusts(rov):
    res = _loop(rov, Thrusters(dynamics="first-order", time_constant=0.05))
    assert not res.diverged, res.message
    target = np.array([SETPOINT.get(i, 0.0) for i in range(rov.n)])
    np.testing.assert_allclose(res.q[-1], target, atol=2e-3)
    sig = res.signals
    cmd = np.column_stack([sig[f"actuator.thrust_command.t{i}"] for i in range(1, 9)])
    thr = np.column_stack([sig[f"actuator.thrust.t{i}"] for i in range(1, 9)])
    # the delivered thrust follows the lag exactly from each sample to the next
    np.testing.assert_allclose(thr[1:], cmd[:-1] + (thr[:-1] - cmd[:-1]) * math.exp(-0.01 / 0.05), atol=1e-10)
    # unsaturated: at each sample the vehicle receives the allocated wrench, A(q_k)ᵀ B T(0)
    assert saturation_fraction(tuple(sig), sig) == 0.0
    assert np.all(sig["actuator.allocation_residual"] <= 1e-9 * (1 + np.abs(res.tau).max()))
    geo = Thrusters().geometry(rov)
    for k in range(0, len(res.t), 97):
        G = geo.allocation_matrix(res.q[k])
        np.testing.assert_allclose(res.tau_applied[k, :6], G @ thr[k], atol=1e-9)
        np.testing.assert_allclose(G @ cmd[k], res.tau[k, :6], atol=1e-8)
    np.testing.assert_array_equal(res.tau_applied[:, 6:], res.tau[:, 6:])
    # a rerun is bitwise the same
    again = _loop(rov, Thrusters(dynamics="first-order", time_constant=0.05))
    np.testing.assert_array_equal(again.q, res.q)


def test_closed_loop_saturates_within_the_bounds_without_failing(rov):
    # 15 N is about a third of what the step asks for at first: saturated half the time in 4 s
    res = _loop(rov, Thrusters(dynamics="yoerger", max_thrust=15.0, min_thrust=-12.0, rate_limit=200.0), 4.0)
    assert not res.diverged, res.message
    sig = res.signals
    cmd = np.column_stack([sig[f"actuator.thrust_command.t{i}"] for i in range(1, 9)])
    thr = np.column_stack([sig[f"actuator.thrust.t{i}"] for i in range(1, 9)])
    assert cmd.min() >= -12.0 and cmd.max() <= 15.0 and thr.min() >= -12.0 and thr.max() <= 15.0
    assert cmd.max() == 15.0 and cmd.min() == -12.0
    frac = saturation_fraction(tuple(sig), sig)
    assert 0.2 < frac < 0.8
    assert np.all(sig["actuator.saturated"][-50:] == 0.0)  # recovered
    flagged = sig["actuator.saturated"] > 0.5
    assert np.all(
        sig["actuator.allocation_residual"][~flagged] <= 1e-6 * (1 + np.abs(res.tau[~flagged, :6]).sum(1))
    )
    assert np.all(np.abs(np.diff(thr, axis=0)) <= 200.0 * 0.01 * (1 + 1e-6))


SCENARIO = """name = "thrusters"
duration = 0.05
[plant]
model = "{model}"
[controller]
type = "pid"
L = 0.01
[actuators]
{extra}
"""


@pytest.mark.parametrize(
    "model, extra, words",
    [
        ("paper-4dof", "", "actuators.thruster: the model has no thrusters"),
        (ROV, "max_thrust = [1.0, 2.0]", "actuators.max_thrust: has 2 entries, the model has 8 thrusters"),
        (
            ROV,
            "[[actuators.thruster]]\nposition = [0.0, 0.0, 0.0]\ndirection = [1.0, 0.0, 0.0]",
            "actuators.thruster: thrusters cannot span the controlled axes: ",
        ),
    ],
)
def test_cli_refuses_a_layout_that_does_not_fit(tmp_path, capsys, model, extra, words):
    path = tmp_path / "s.toml"
    path.write_text(SCENARIO.format(model=model, extra=extra), encoding="utf-8")
    out = tmp_path / "out"
    code = main(["run", str(path), "--out", str(out), "--no-progress", "--no-plots"])
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.startswith("uvms: error: ") and err.count("\n") == 1 and words in err, err
    assert not out.exists()
