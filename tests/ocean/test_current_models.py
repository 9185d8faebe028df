"""Ocean current models: closed forms, Gauss–Markov statistics, bounds, depth profiles, bad input.

The statistics are checked against the stationary Ornstein–Uhlenbeck process
(variance σ², lag-j autocovariance σ² e^{-jL/T}, independent states) with the
estimator's own spread measured across seeds: each estimate must lie within five
standard errors of its closed form.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from uvms.errors import ConfigError
from uvms.ocean.current import (
    CurrentProfile,
    CurrentSpec,
    memory_bytes,
    profile_factor,
    profile_pack,
    series,
    state_series,
)

# ---------------------------------------------------------------- constant current


def test_constant_current_is_the_spherical_vector_on_every_sample() -> None:
    spec = CurrentSpec.from_config({"type": "constant", "speed": 0.8, "heading": 2.0, "elevation": -0.4})
    out = series(spec, 50, 0.05, seed=7)
    assert out.shape == (51, 3)
    expected = 0.8 * np.array(
        [math.cos(-0.4) * math.cos(2.0), math.cos(-0.4) * math.sin(2.0), math.sin(-0.4)]
    )
    np.testing.assert_allclose(out, np.broadcast_to(expected, out.shape), rtol=0, atol=1e-15)


@pytest.mark.parametrize(
    ("heading", "elevation", "direction"),
    [
        (0.0, 0.0, (1.0, 0.0, 0.0)),  # flows to +x
        (math.pi / 2, 0.0, (0.0, 1.0, 0.0)),  # headings turn from +x towards +y
        (math.pi, 0.0, (-1.0, 0.0, 0.0)),
        (0.0, math.pi / 2, (0.0, 0.0, 1.0)),  # positive elevation is upward (z up)
        (1.0, -math.pi / 2, (0.0, 0.0, -1.0)),
    ],
)
def test_constant_current_directions(heading: float, elevation: float, direction: tuple[float, ...]) -> None:
    spec = CurrentSpec.from_config(
        {"type": "constant", "speed": 0.3, "heading": heading, "elevation": elevation}
    )
    np.testing.assert_allclose(series(spec, 3, 0.1, 0), 0.3 * np.tile(direction, (4, 1)), atol=1e-15)


def test_constant_defaults_and_round_trip() -> None:
    spec = CurrentSpec.from_config({"type": "constant"})
    assert (spec.speed, spec.heading, spec.elevation) == (0.5, 0.0, 0.0)
    table = spec.to_dict()
    assert table == {
        "type": "constant",
        "speed": 0.5,
        "heading": 0.0,
        "elevation": 0.0,
        "profile": {"type": "uniform"},
    }
    assert CurrentSpec.from_config(table) == spec


def _assert_toml_types(value: Any, where: str = "") -> None:
    """Only the types a TOML writer takes: str, bool, int, float, lists and tables of them."""
    if isinstance(value, dict):
        for k, v in value.items():
            assert isinstance(k, str), where
            _assert_toml_types(v, f"{where}.{k}")
    elif isinstance(value, list):
        for i, v in enumerate(value):
            _assert_toml_types(v, f"{where}[{i}]")
    else:
        assert type(value) in (str, bool, int, float), f"{where}: {type(value).__name__}"


@pytest.mark.parametrize(
    "profile",
    [
        {"type": "uniform"},
        {"type": "power", "exponent": 0.2, "z_ref": -1.0, "z_bed": -40.0},
        {"type": "table", "depths": [-20, -10, 0], "factors": [0.1, 0.5, 1]},
    ],
)
def test_gauss_markov_resolved_table_round_trips(profile: dict[str, Any]) -> None:
    spec = CurrentSpec.from_config(
        {"type": "gauss-markov", "speed": 0.4, "heading_std": 0.1, "profile": profile}
    )
    table = spec.to_dict()
    _assert_toml_types(table)
    assert table["speed_time_constant"] == 60.0 and table["bounded"] is True
    assert CurrentSpec.from_config(table) == spec


# ---------------------------------------------------------------- Gauss–Markov statistics

L_STATS = 0.1
BURN_IN = 400  # steps: 40 s, at least 13 time constants below, so x_0 = mean is forgotten
NSTEPS_STATS = 3000
NSEEDS = 400
LAGS = (1, 5, 20, 40)
# (name, mean, std, time constant [s]) of the three states
STATES = (("speed", 0.5, 0.05, 2.0), ("heading", 0.3, 0.2, 1.0), ("elevation", 0.1, 0.1, 3.0))


def _within_five_standard_errors(samples: np.ndarray, expected: float, what: str) -> None:
    """``samples``: one estimate per seed; their mean must be within 5 SE of ``expected``."""
    se = samples.std(ddof=1) / math.sqrt(samples.size)
    assert abs(samples.mean() - expected) < 5.0 * se, (
        f"{what}: {samples.mean():.6g} vs {expected:.6g} ± 5·{se:.3g}"
    )


@pytest.fixture(scope="module")
def unbounded_states() -> np.ndarray:
    """(NSEEDS, NSTEPS_STATS, 3) speed, heading, elevation recovered from the current vectors."""
    cfg: dict[str, Any] = {"type": "gauss-markov", "bounded": False}
    for name, mean, std, tc in STATES:
        cfg.update({name: mean, f"{name}_std": std, f"{name}_time_constant": tc})
    spec = CurrentSpec.from_config(cfg)
    runs = np.stack(
        [series(spec, BURN_IN + NSTEPS_STATS - 1, L_STATS, seed)[BURN_IN:] for seed in range(NSEEDS)]
    )
    # invert v = V (cos α cos ψ, cos α sin ψ, sin α); V stays > 0 (10 σ below the mean is 0)
    speed = np.linalg.norm(runs, axis=2)
    heading = np.arctan2(runs[..., 1], runs[..., 0])
    elevation = np.arcsin(runs[..., 2] / speed)
    return np.stack([speed, heading, elevation], axis=2)


@pytest.mark.parametrize("index", range(3), ids=[s[0] for s in STATES])
def test_unbounded_gauss_markov_variance_and_autocovariance(unbounded_states: np.ndarray, index: int) -> None:
    name, mean, std, tc = STATES[index]
    dev = unbounded_states[:, :, index] - mean  # the true mean: the estimators below are unbiased
    _within_five_standard_errors((dev**2).mean(axis=1), std**2, f"{name} variance")
    for j in LAGS:
        cov = (dev[:, :-j] * dev[:, j:]).mean(axis=1)
        _within_five_standard_errors(cov, std**2 * math.exp(-j * L_STATS / tc), f"{name} lag {j}")


def test_unbounded_gauss_markov_states_are_independent(unbounded_states: np.ndarray) -> None:
    devs = [unbounded_states[:, :, i] - STATES[i][1] for i in range(3)]
    for a, b in ((0, 1), (0, 2), (1, 2)):
        _within_five_standard_errors((devs[a] * devs[b]).mean(axis=1), 0.0, f"cov({a}, {b})")


def test_gauss_markov_reruns_are_identical_and_seeds_differ() -> None:
    spec = CurrentSpec.from_config({"type": "gauss-markov", "heading_std": 0.1})
    a, b, c = series(spec, 200, 0.1, 11), series(spec, 200, 0.1, 11), series(spec, 200, 0.1, 12)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
    np.testing.assert_array_equal(a[0], [0.5, 0.0, 0.0])  # x_0 = the means


def test_gauss_markov_with_zero_std_stays_at_the_mean() -> None:
    spec = CurrentSpec.from_config(
        {"type": "gauss-markov", "speed": 0.7, "heading": -1.0, "elevation": 0.2, "speed_std": 0.0}
    )
    np.testing.assert_allclose(series(spec, 100, 0.5, 3), np.tile(series(spec, 0, 0.5, 3), (101, 1)), atol=0)


# ---------------------------------------------------------------- bounded Gauss–Markov

BOUNDED: dict[str, Any] = {
    "type": "gauss-markov",
    "speed": 0.5,
    "speed_std": 0.3,
    "speed_time_constant": 1.0,
    "speed_min": 0.3,
    "speed_max": 0.7,
    "heading": 0.2,
    "heading_std": 0.5,
    "heading_time_constant": 2.0,
    "heading_min": -0.3,
    "heading_max": 0.6,
    "elevation_std": 0.2,
    "elevation_time_constant": 0.5,
    "elevation_min": -0.1,
    "elevation_max": 0.15,
}


def test_bounded_gauss_markov_stays_within_and_reaches_its_bounds() -> None:
    spec = CurrentSpec.from_config(BOUNDED)
    states = state_series(spec, 5000, 0.1, seed=5)
    for j, name in enumerate(("speed", "heading", "elevation")):
        low, high = BOUNDED[f"{name}_min"], BOUNDED[f"{name}_max"]
        x = states[:, j]
        assert np.all((low <= x) & (x <= high)), name
        # the clamp puts a state exactly on its bound: both bounds are hit often
        assert np.count_nonzero(x == low) > 10 and np.count_nonzero(x == high) > 10, name
    # the vector carries the bounded states
    vec = series(spec, 5000, 0.1, seed=5)
    np.testing.assert_allclose(np.linalg.norm(vec, axis=1), states[:, 0], rtol=1e-14)
    np.testing.assert_allclose(np.arctan2(vec[:, 1], vec[:, 0]), states[:, 1], atol=1e-14)


def test_bounded_gauss_markov_follows_the_clamped_exact_recursion() -> None:
    """A plain-Python rendering of the documented recipe, from the documented sub-stream."""
    spec = CurrentSpec.from_config(BOUNDED)
    nsteps, L, seed = 300, 0.1, 9
    noise = np.random.default_rng([seed, 0xC0FFEE]).standard_normal((nsteps, 3))
    expected = np.empty((nsteps + 1, 3))
    for j, name in enumerate(("speed", "heading", "elevation")):
        m, s, tc = BOUNDED.get(name, 0.0), BOUNDED[f"{name}_std"], BOUNDED[f"{name}_time_constant"]
        low, high = BOUNDED[f"{name}_min"], BOUNDED[f"{name}_max"]
        x = m
        expected[0, j] = x
        for k in range(nsteps):
            x = m + math.exp(-L / tc) * (x - m) + s * math.sqrt(1.0 - math.exp(-2.0 * L / tc)) * noise[k, j]
            x = min(max(x, low), high)
            expected[k + 1, j] = x
    np.testing.assert_allclose(state_series(spec, nsteps, L, seed), expected, rtol=1e-13, atol=1e-15)


def test_memory_bytes_is_the_size_of_the_series() -> None:
    spec = CurrentSpec.from_config({"type": "gauss-markov"})
    for n in (0, 1, 17, 1000):
        assert memory_bytes(n) == series(spec, n, 0.1, 0).nbytes


# ---------------------------------------------------------------- depth profiles


def test_uniform_profile_is_one_everywhere() -> None:
    pp = profile_pack(CurrentSpec.from_config({"type": "constant"}))
    assert all(profile_factor(pp, z) == 1.0 for z in (-5000.0, -10.0, 0.0, 3.0))


def test_power_law_profile_against_closed_form() -> None:
    spec = CurrentSpec.from_config(
        {"type": "constant", "profile": {"type": "power", "z_ref": -2.0, "z_bed": -30.0}}
    )
    assert spec.profile.exponent == pytest.approx(1.0 / 7.0, rel=1e-15)  # the 1/7 law by default
    pp = profile_pack(spec)
    for z in (-29.9, -25.0, -16.0, -5.0, -2.001):
        assert profile_factor(pp, z) == pytest.approx(((z + 30.0) / 28.0) ** (1.0 / 7.0), rel=1e-14)
    assert profile_factor(pp, -16.0) == pytest.approx(0.5 ** (1.0 / 7.0), rel=1e-14)  # 0.9057 at mid-height
    assert profile_factor(pp, -30.0) == 0.0 and profile_factor(pp, -45.0) == 0.0  # at and below the bed
    assert profile_factor(pp, -2.0) == 1.0 and profile_factor(pp, 4.0) == 1.0  # at and above z_ref


def test_power_law_with_another_exponent() -> None:
    prof = CurrentProfile.from_config({"type": "power", "exponent": 0.5, "z_ref": 0.0, "z_bed": -16.0})
    pp = profile_pack(prof)
    assert profile_factor(pp, -12.0) == pytest.approx(0.5, rel=1e-14)  # sqrt(4/16)
    assert profile_factor(pp, -15.0) == pytest.approx(0.25, rel=1e-14)  # sqrt(1/16)


def test_table_profile_is_linear_interpolation_constant_beyond_the_ends() -> None:
    depths, factors = [-20.0, -10.0, -5.0, -4.0, 0.0], [0.2, 0.6, 1.0, -0.3, 1.0]
    pp = profile_pack(CurrentProfile.from_config({"type": "table", "depths": depths, "factors": factors}))
    z = np.random.default_rng(1).uniform(-30.0, 10.0, 500)
    z = np.concatenate([z, depths, [-20.0 - 1e-9, 1e-9]])
    got = np.array([profile_factor(pp, float(v)) for v in z])
    np.testing.assert_allclose(got, np.interp(z, depths, factors), rtol=0, atol=1e-14)
    assert profile_factor(pp, -7.5) == pytest.approx(0.8, abs=1e-15)  # half-way between 0.6 and 1.0


# ---------------------------------------------------------------- bad input

BAD = [
    ({}, "current.type", "constant, gauss-markov"),
    ({"type": "steady"}, "current.type", "constant, gauss-markov"),
    ({"type": "constant", "speed": -0.1}, "current.speed", "[0, 10] m/s"),
    ({"type": "constant", "speed": "0.5"}, "current.speed", "must be a number"),
    ({"type": "constant", "speed": True}, "current.speed", "must be a number"),
    ({"type": "constant", "heading": 7.0}, "current.heading", "[-6.28319, 6.28319] rad"),
    ({"type": "constant", "elevation": 2.0}, "current.elevation", "[-1.5708, 1.5708] rad"),
    ({"type": "constant", "sped": 0.5}, "current.sped", "unknown key"),
    ({"type": "constant", "speed_std": 0.1}, "current.speed_std", "only valid with type = 'gauss-markov'"),
    ({"type": "gauss-markov", "speed_time_constant": 0}, "current.speed_time_constant", "(0, 1e+07] s"),
    (
        {"type": "gauss-markov", "elevation_time_constant": -1.0},
        "current.elevation_time_constant",
        "(0, 1e+07]",
    ),
    ({"type": "gauss-markov", "speed_std": -0.01}, "current.speed_std", "[0, 10] m/s"),
    ({"type": "gauss-markov", "heading_std": 7.0}, "current.heading_std", "[0, 6.28319] rad"),
    ({"type": "gauss-markov", "speed_min": 0.8, "speed_max": 0.2}, "current.speed_max", "> 0.8"),
    ({"type": "gauss-markov", "speed": 0.9, "speed_max": 0.8}, "current.speed", "[0, 0.8]"),
    ({"type": "gauss-markov", "heading_min": 0.5}, "current.heading", "[0.5, 6.28319]"),
    ({"type": "gauss-markov", "elevation_max": 2.0}, "current.elevation_max", "[-1.5708, 1.5708] rad"),
    ({"type": "gauss-markov", "bounded": "yes"}, "current.bounded", "true or false"),
    ({"type": "constant", "profile": 3}, "current.profile", "must be a table"),
    ({"type": "constant", "profile": {}}, "current.profile.type", "uniform, power, table"),
    ({"type": "constant", "profile": {"type": "log"}}, "current.profile.type", "uniform, power, table"),
    ({"type": "constant", "profile": {"type": "power", "exponent": 0}}, "current.profile.exponent", "(0, 1]"),
    (
        {"type": "constant", "profile": {"type": "power", "z_ref": -20.0, "z_bed": -20.0}},
        "current.profile.z_bed",
        "z_ref",
    ),
    ({"type": "constant", "profile": {"type": "power", "z_ref": 1e5}}, "current.profile.z_ref", "12000] m"),
    ({"type": "constant", "profile": {"type": "uniform", "z_ref": 0.0}}, "current.profile.z_ref", "unknown"),
    (
        {"type": "constant", "profile": {"type": "table", "depths": [-2, 0]}},
        "current.profile.factors",
        "missing",
    ),
    (
        {"type": "constant", "profile": {"type": "table", "depths": [-2, 0], "factors": [1, 1, 1]}},
        "current.profile.factors",
        "one entry per depth (2)",
    ),
    (
        {"type": "constant", "profile": {"type": "table", "depths": [-9, -2, -2], "factors": [0, 1, 1]}},
        "current.profile.depths[2]",
        "strictly increasing",
    ),
    (
        {"type": "constant", "profile": {"type": "table", "depths": [0], "factors": [1]}},
        "current.profile.depths",
        "2 to 10000 entries",
    ),
    (
        {"type": "constant", "profile": {"type": "table", "depths": [-1, 0], "factors": [1, 11]}},
        "current.profile.factors[1]",
        "[-10, 10]",
    ),
    (
        {
            "type": "constant",
            "profile": {"type": "table", "depths": [-1, 0], "factors": [1, 1], "exponent": 1},
        },
        "current.profile.exponent",
        "unknown key",
    ),
]


@pytest.mark.parametrize(("table", "field", "fragment"), BAD, ids=[f"{i}-{b[1]}" for i, b in enumerate(BAD)])
def test_bad_current_tables_name_the_key(table: dict[str, Any], field: str, fragment: str) -> None:
    with pytest.raises(ConfigError) as info:
        CurrentSpec.from_config(table)
    assert info.value.field == field
    assert str(info.value).startswith(f"{field}: ")
    assert fragment in str(info.value)


def test_bad_input_uses_the_given_prefix() -> None:
    with pytest.raises(ConfigError) as info:
        CurrentSpec.from_config(
            {"type": "constant", "profile": {"type": "power", "exponent": 2}}, "ocean.flow"
        )
    assert info.value.field == "ocean.flow.profile.exponent"


@pytest.mark.parametrize(
    ("args", "field"),
    [((-1, 0.1, 0), "nsteps"), ((2.0, 0.1, 0), "nsteps"), ((10, 0.0, 0), "L"), ((10, 0.1, -3), "seed")],
)
def test_bad_series_arguments(args: tuple[Any, Any, Any], field: str) -> None:
    spec = CurrentSpec.from_config({"type": "gauss-markov"})
    with pytest.raises(ConfigError) as info:
        series(spec, *args)
    assert info.value.field == field
