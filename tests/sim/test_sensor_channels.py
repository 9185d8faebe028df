"""The sensor channels of ``uvms.sim.sensor_channels`` against closed forms and statistics.

The compiled ``channels_measure`` is driven directly (``pack`` + ``initial_state`` +
one call per control sample) on given true trajectories:

- white noise and a constant bias: mean and variance recovered within 5 standard errors,
  lag-1 correlation within 5/√K of 0; quantities no channel covers are exact;
- the bias random walk: across 2000 independent coordinates its variance is β² t;
- the quantizer: every output on the grid ``Δ Z``, within Δ/2 of its input;
- the delay: exactly ``d`` samples on a ramp, the first value held while ``k < d``;
- the sample-and-hold: at 5 Hz with ``L = 0.01`` the output changes only every 20
  samples; at 30 Hz it samples at ``⌈j / (f L)⌉``;
- the order of the operations, against a NumPy reimplementation with the same draws;
- reruns with a seed are bitwise identical, and each quantity's noise has its own stream;
- default coordinates from the model's chain, coverage and rate checks, bad input.

Closed loop: the measurement the controller saw (``Result.q_meas``) is what the channels
make of the recorded true state, and channels without perturbation change no bit of a run.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import uvms
from uvms.errors import ConfigError
from uvms.model import MODELS
from uvms.parts import BuildContext
from uvms.sim.sensor_channels import Channel, ChannelSensor, channels_measure, default_coordinates


def names_of(n: int) -> tuple[str, ...]:
    return tuple(f"c{i}" for i in range(n))


def measure(sensor, q, qd=None, L=0.01, seed=0, model=None, names=None):
    """Run the compiled stage over true trajectories ``q``, ``qd`` (K, n); return ``(qm, qdm, sp)``."""
    q = np.asarray(q, dtype=float)
    qd = np.zeros_like(q) if qd is None else np.asarray(qd, dtype=float)
    K, n = q.shape
    names = names or (tuple(model.names) if model is not None else names_of(n))
    ctx = BuildContext(n=n, names=names, L=L, nsteps=K - 1, seed=seed, model=model)
    sp = sensor.pack(ctx)
    ss = sensor.initial_state(ctx)
    qm, qdm = np.empty((K, n)), np.empty((K, n))
    for k in range(K):
        channels_measure(sp, ss, k, k * L, q[k].copy(), qd[k].copy(), qm[k], qdm[k])
    return qm, qdm, sp


def suite(*channels: Channel) -> ChannelSensor:
    return ChannelSensor(channels=channels)


def test_white_noise_and_bias_are_recovered():
    K, sigma, bias = 40_000, 0.02, 0.3
    q = np.zeros((K, 2))
    q[:, 1] = np.linspace(0.0, 1.0, K)  # not covered: measured exactly
    qd = np.tile([0.5, -0.25], (K, 1))
    qm, qdm, _ = measure(suite(Channel("depth", noise_std=sigma, bias=bias, coordinates=("c0",))), q, qd)
    y = qm[:, 0]
    assert abs(y.mean() - bias) < 5 * sigma / math.sqrt(K)
    # sample variance of K normal numbers: standard error σ² √(2/(K−1))
    assert abs(y.var(ddof=1) / sigma**2 - 1.0) < 5 * math.sqrt(2.0 / (K - 1))
    r = y - y.mean()
    assert abs(np.dot(r[1:], r[:-1]) / np.dot(r, r)) < 5 / math.sqrt(K)  # white
    np.testing.assert_array_equal(qm[:, 1], q[:, 1])
    np.testing.assert_array_equal(qdm, qd)


def test_bias_walk_variance_grows_as_beta_squared_t():
    """w_k = β √L Σ n_i: across M independent coordinates, Var w(kL) = β² kL (5σ: √(2/M))."""
    M, K, L, beta = 2000, 201, 0.01, 0.5
    names = names_of(M)
    ch = Channel("joints", bias_walk=beta, coordinates=names)
    qm, _, _ = measure(suite(ch), np.zeros((K, M)), L=L)
    assert np.all(qm[0] == 0.0)  # the walk starts at 0
    for k in (25, 100, 200):
        var = np.mean(qm[k] ** 2)  # mean 0 is known: M degrees of freedom
        assert abs(var / (beta**2 * k * L) - 1.0) < 5 * math.sqrt(2.0 / M), k
        assert abs(np.mean(qm[k])) < 5 * beta * math.sqrt(k * L / M)
    # independent increments: Var(w(t2) − w(t1)) = β² (t2 − t1), uncorrelated with w(t1)
    inc = qm[200] - qm[100]
    assert abs(np.mean(inc**2) / (beta**2 * 100 * L) - 1.0) < 5 * math.sqrt(2.0 / M)
    assert abs(np.corrcoef(inc, qm[100])[0, 1]) < 5 / math.sqrt(M)


def test_quantization_rounds_to_the_grid():
    K, step = 2000, 0.05
    rng = np.random.default_rng(7)
    q = rng.uniform(-3.0, 3.0, (K, 1))
    ch = Channel("attitude", quantization=step, noise_std=0.01, coordinates=("c0",))
    qm, _, sp = measure(suite(ch), q)
    cells = qm[:, 0] / step
    np.testing.assert_allclose(cells, np.round(cells), rtol=0, atol=1e-9)
    unquantized = q[:, 0] + sp[0][:, 0]
    assert np.all(np.abs(qm[:, 0] - unquantized) <= step / 2 + 1e-12)
    assert len(np.unique(np.round(cells))) > 100  # the grid is used, not a constant
    # no quantizer: the values pass unrounded
    qm0, _, _ = measure(suite(Channel("attitude", coordinates=("c0",))), q)
    np.testing.assert_array_equal(qm0, q)


@pytest.mark.parametrize("delay", [0, 1, 7, 1000])
def test_delay_is_exactly_whole_control_periods(delay):
    K = 1200
    k = np.arange(K, dtype=float)
    q = np.stack([1.0 + 0.1 * k, -2.0 * k], axis=1)  # ramps
    qd = np.stack([0.5 * k, 3.0 + k], axis=1)
    s = suite(
        Channel("position", delay=delay, coordinates=("c0",)),
        Channel("joint_rates", delay=delay, coordinates=("c1",)),
    )
    qm, qdm, _ = measure(s, q, qd)
    past = np.maximum(np.arange(K) - delay, 0)
    np.testing.assert_array_equal(qm[:, 0], q[past, 0])
    np.testing.assert_array_equal(qdm[:, 1], qd[past, 1])
    np.testing.assert_array_equal(qm[:, 1], q[:, 1])  # not covered
    np.testing.assert_array_equal(qdm[:, 0], qd[:, 0])


def test_sample_and_hold_at_5_hz():
    """L = 0.01, 5 Hz: one sample every 20 control periods, held in between."""
    K, L = 401, 0.01
    k = np.arange(K)
    q = np.stack([0.01 * k, np.sin(0.1 * k)], axis=1)
    ch = Channel("position", rate=5.0, noise_std=1e-3, coordinates=("c0", "c1"))
    qm, _, sp = measure(suite(ch), q, L=L)
    changes = np.flatnonzero(np.any(np.diff(qm, axis=0) != 0.0, axis=1)) + 1
    np.testing.assert_array_equal(changes, np.arange(20, K, 20))
    sampled = 20 * (k // 20)
    np.testing.assert_array_equal(qm, q[sampled] + sp[0][sampled])


def test_a_rate_that_does_not_divide_the_control_rate():
    """30 Hz at L = 0.01: the j-th sample at the first control sample at or after j/f."""
    K, L, f = 301, 0.01, 30.0
    q = np.arange(K, dtype=float)[:, None]
    qm, _, _ = measure(suite(Channel("depth", rate=f, coordinates=("c0",))), q, L=L)
    j = np.arange(0, int(f * (K - 1) * L) + 1)
    taken = np.ceil(j / (f * L) - 1e-9).astype(int)
    np.testing.assert_array_equal(np.unique(qm[:, 0]), taken)
    last = np.searchsorted(taken, np.arange(K), side="right") - 1
    np.testing.assert_array_equal(qm[:, 0], taken[last])


def test_order_of_the_operations_against_numpy():
    """y_k = Q(x_{s−d} + b + draws_s) at the last sample s <= k (NumPy, the same draws)."""
    K, L = 600, 0.01
    rng = np.random.default_rng(11)
    q = np.cumsum(rng.normal(0.0, 0.01, (K, 3)), axis=0)
    qd = rng.normal(0.0, 1.0, (K, 3))
    chans = (
        Channel(
            "position",
            noise_std=0.02,
            bias=0.1,
            bias_walk=0.3,
            quantization=0.01,
            delay=3,
            rate=20.0,
            coordinates=("c0", "c2"),
        ),
        Channel("velocity", noise_std=0.05, bias=-0.2, delay=5, coordinates=("c1",)),
    )
    qm, qdm, sp = measure(suite(*chans), q, qd, L=L, seed=5)
    draws, slots = sp[0], sp[1]
    col = {int(r[0]): int(r[2]) for r in slots}
    k = np.arange(K)

    def expected(x, d, bias, column, step, every):
        s = every * (k // every)
        y = x[np.maximum(s - d, 0)] + bias + draws[s, column]
        return np.floor(y / step + 0.5) * step if step else y

    np.testing.assert_allclose(qm[:, 0], expected(q[:, 0], 3, 0.1, col[0], 0.01, 5), rtol=0, atol=1e-15)
    np.testing.assert_allclose(qm[:, 2], expected(q[:, 2], 3, 0.1, col[2], 0.01, 5), rtol=0, atol=1e-15)
    np.testing.assert_allclose(qdm[:, 1], expected(qd[:, 1], 5, -0.2, col[3 + 1], 0.0, 1), rtol=0, atol=1e-15)
    np.testing.assert_array_equal(qm[:, 1], q[:, 1])
    np.testing.assert_array_equal(qdm[:, [0, 2]], qd[:, [0, 2]])


def test_reruns_are_bitwise_identical_and_each_quantity_has_its_own_stream():
    K = 500
    q = np.zeros((K, 3))
    a = Channel("position", noise_std=0.1, bias_walk=0.2, coordinates=("c2",))
    b = Channel("attitude", noise_std=0.1, coordinates=("c0",))
    first = measure(suite(a), q, seed=42)[0]
    np.testing.assert_array_equal(first, measure(suite(a), q, seed=42)[0])
    assert not np.array_equal(first, measure(suite(a), q, seed=43)[0])
    # adding a channel (one that comes first in the draws) leaves the others' draws as they were
    both = measure(suite(a, b), q, seed=42)[0]
    np.testing.assert_array_equal(first[:, 2], both[:, 2])
    assert np.all(both[:, 0] != 0.0) and not np.array_equal(both[:, 0], both[:, 2])


def test_default_coordinates_follow_the_models_chain():
    four = default_coordinates(MODELS["paper-4dof"].build({}))
    assert four == {
        "position": ("x",),
        "depth": ("z",),
        "attitude": ("pitch",),
        "velocity": ("x", "z", "pitch"),
        "joints": ("joint",),
        "joint_rates": ("joint",),
    }
    eight = default_coordinates(MODELS["paper-8dof"].build({}))
    assert eight["position"] == ("x", "y") and eight["depth"] == ("z",)
    assert eight["attitude"] == ("yaw", "pitch", "roll")
    assert eight["velocity"] == ("x", "y", "z", "yaw", "pitch", "roll")
    assert eight["joints"] == eight["joint_rates"] == ("q1", "q2")
    arm = default_coordinates(MODELS["reach-alpha5"].build({}))
    assert arm["position"] == arm["velocity"] == () and len(arm["joints"]) == 4


def test_every_default_channel_measures_its_set():
    """One bias per channel identifies which channel measured each quantity (paper-4dof)."""
    model = MODELS["paper-4dof"].build({})
    bias = {
        "position": 1.0,
        "depth": 2.0,
        "attitude": 3.0,
        "velocity": 4.0,
        "joints": 5.0,
        "joint_rates": 6.0,
    }
    s = suite(*(Channel(name, bias=b) for name, b in bias.items()))
    qm, qdm, _ = measure(s, np.zeros((3, 4)), model=model)
    np.testing.assert_array_equal(qm[-1], [1.0, 2.0, 3.0, 5.0])
    np.testing.assert_array_equal(qdm[-1], [4.0, 4.0, 4.0, 6.0])
    # without the model the defaults are unknown: refused, naming the key
    with pytest.raises(ConfigError, match=r"^sensors\.depth\.coordinates: has no default"):
        measure(suite(Channel("depth")), np.zeros((3, 4)))


SCENARIO_BAD = [
    ({"sonar": {}}, r"^sensors\.sonar: unknown key"),
    ({"depth": 1.0}, r"^sensors\.depth: must be a table"),
    ({"depth": {"noise": 1.0}}, r"^sensors\.depth\.noise: unknown key"),
    ({"depth": {"noise_std": -0.1}}, r"^sensors\.depth\.noise_std: out of range.*\(allowed: \[0, inf\) m\)"),
    ({"depth": {"noise_std": "0.1"}}, r"^sensors\.depth\.noise_std: must be a number"),
    ({"velocity": {"bias_walk": -1.0}}, r"^sensors\.velocity\.bias_walk: out of range"),
    ({"attitude": {"quantization": -1e-3}}, r"^sensors\.attitude\.quantization: out of range"),
    ({"position": {"delay": 1001}}, r"^sensors\.position\.delay: out of range.*\[0, 1000\] integer"),
    ({"position": {"delay": 2.5}}, r"^sensors\.position\.delay: must be an integer"),
    ({"position": {"rate": 0.0}}, r"^sensors\.position\.rate: out of range.*\(0, inf\) Hz"),
    ({"position": {"coordinates": "x"}}, r"^sensors\.position\.coordinates: must be a list"),
    ({"position": {"coordinates": ["x", 1]}}, r"^sensors\.position\.coordinates\[1\]: must be a coordinate"),
    ({"position": {"coordinates": ["x", "x"]}}, r"^sensors\.position\.coordinates: names a coordinate twice"),
]


@pytest.mark.parametrize("table, message", SCENARIO_BAD)
def test_bad_tables_are_refused_naming_the_key(table, message):
    with pytest.raises(ConfigError, match=message):
        ChannelSensor.resolve({"type": "channels", **table}, 4, "sensors")


def test_resolve_fills_the_defaults_and_round_trips():
    out = ChannelSensor.resolve({"type": "channels", "depth": {"noise_std": 0.1, "rate": 10.0}}, 4, "sensors")
    assert out == {
        "type": "channels",
        "depth": {
            "noise_std": 0.1,
            "bias": 0.0,
            "bias_walk": 0.0,
            "quantization": 0.0,
            "delay": 0,
            "rate": 10.0,
        },
    }
    part = ChannelSensor.from_config(out, 4, "sensors")
    assert part.channels == (Channel("depth", noise_std=0.1, rate=10.0),)
    assert set(ChannelSensor.key_specs()) >= {"depth.noise_std", "joint_rates.coordinates", "velocity.rate"}


def test_check_setup_refuses_rates_and_coordinates_that_do_not_fit():
    model = MODELS["paper-4dof"].build({})

    def check(*channels, L=0.01, duration=10.0):
        ChannelSensor(channels=channels).check_setup(model, L, duration, "sensors")

    check(Channel("depth", rate=100.0), Channel("position", rate=0.1))  # the bounds themselves
    with pytest.raises(ConfigError, match=r"^sensors\.depth\.rate: .*faster.*\(allowed: \[0\.1, 100\] Hz"):
        check(Channel("depth", rate=100.5))
    with pytest.raises(ConfigError, match=r"^sensors\.depth\.rate: .*slower than 1/duration"):
        check(Channel("depth", rate=0.05))
    with pytest.raises(
        ConfigError, match=r"^sensors\.depth\.coordinates: measures the value of 'x', already"
    ):
        check(Channel("position"), Channel("depth", coordinates=("z", "x")))
    with pytest.raises(
        ConfigError, match=r"^sensors\.joint_rates\.coordinates: measures the rate of 'joint'"
    ):
        check(Channel("velocity", coordinates=("joint",)), Channel("joint_rates"))
    with pytest.raises(ConfigError, match=r"^sensors\.position\.coordinates\[1\]: 'yaw' is not a coordinate"):
        check(Channel("position", coordinates=("x", "yaw")))
    check(Channel("position", coordinates=("x",)), Channel("velocity", coordinates=("x",)))  # q and q̇ of x
    with pytest.raises(ConfigError, match=r"^sensors\.radar: unknown channel"):
        ChannelSensor(channels=(Channel("radar"),))
    with pytest.raises(ConfigError, match=r"^sensors\.depth: given twice"):
        ChannelSensor(channels=(Channel("depth"), Channel("depth")))


# -- closed loop ----------------------------------------------------------------------
BASE = {
    "name": "channels",
    "duration": 0.5,
    "plant": {"model": "paper-4dof"},
    "controller": {"type": "tdc", "L": 0.001, "M_bar": [0.7, 0.7, 0.1, 0.1]},
    "sim": {"substeps": 1},
}


def test_closed_loop_measurement_is_what_the_channels_make_of_the_true_state():
    sensors = {
        "type": "channels",
        "position": {"noise_std": 1e-4, "delay": 2},
        "depth": {"quantization": 1e-3, "rate": 100.0},
        "velocity": {"noise_std": 1e-3, "bias": 0.01},
    }
    res = uvms.run({**BASE, "sensors": sensors})
    assert not res.diverged
    part = ChannelSensor.from_config(res.scenario["sensors"], 4, "sensors")
    qm, qdm, _ = measure(part, res.q, res.qd, L=0.001, seed=0, model=MODELS["paper-4dof"].build({}))
    np.testing.assert_array_equal(res.q_meas, qm)
    np.testing.assert_array_equal(res.qd_meas, qdm)
    assert np.max(np.abs(res.q_meas[:, 0] - res.q[:, 0])) > 1e-5  # the noise reached the controller


def test_channels_without_perturbation_change_no_bit_of_a_run():
    exact = uvms.run(BASE)
    quiet = uvms.run({**BASE, "sensors": {"type": "channels", "position": {}, "velocity": {}}})
    np.testing.assert_array_equal(exact.q, quiet.q)
    np.testing.assert_array_equal(exact.tau, quiet.tau)


def test_the_cli_refuses_a_rate_above_the_control_rate(tmp_path, capsys):
    from uvms.cli import main

    path = tmp_path / "s.toml"
    path.write_text(
        'name = "bad"\nduration = 0.02\n[plant]\nmodel = "paper-4dof"\n'
        '[controller]\ntype = "tdc"\nL = 0.001\nM_bar = [0.7, 0.7, 0.1, 0.1]\n'
        '[sensors]\ntype = "channels"\n[sensors.depth]\nrate = 2000.0\n',
        encoding="utf-8",
    )
    out = tmp_path / "out"
    code = main(["run", str(path), "--out", str(out), "--no-progress", "--no-plots"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1, err
    assert err.startswith("uvms: error: sensors.depth.rate: 2000 Hz is faster"), err
    assert "allowed: [50, 1000] Hz" in err and not out.exists()
