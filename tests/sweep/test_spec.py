"""Sweep specs: validation before any run, and the run-index -> overrides mapping."""

from __future__ import annotations

import itertools
import math

import _sweep_fake_run
import numpy as np
import pytest
from _sweep_helpers import stability_spec

from uvms.errors import ConfigError, FileFormatError
from uvms.sweep import load_spec


def _err(spec, loader=None) -> str:
    with pytest.raises(ConfigError) as info:
        load_spec(spec, loader=loader)
    return str(info.value)


# ------------------------------------------------------------------ refusals
@pytest.mark.parametrize(
    "spec, field",
    [
        ({"base": "fake", "gird": {"controller.L": [0.1]}}, "gird: unknown key in sweep spec"),
        ({"grid": {"controller.L": [0.1]}}, "base: missing"),
        (
            {"base": "fake", "grid": {"controller.L": {"values": [0.1], "step": 2}}},
            "grid.controller.L.step: unknown key",
        ),
        (
            {
                "base": "fake",
                "random": {"n": 3, "plant.m": {"dist": "uniform", "low": 0, "high": 1, "mean": 2}},
            },
            "random.plant.m.mean: unknown key for uniform",
        ),
        ({"base": "fake", "seed": -1}, "seed: must be a non-negative integer"),
        ({"base": "fake", "metrics": []}, "metrics: must be"),
        ({"base": "fake", "traces": [5]}, "traces[0]: not a run id"),
    ],
)
def test_unknown_and_bad_keys_are_named(spec, field):
    assert field in _err(spec)


@pytest.mark.parametrize(
    "dist, field",
    [
        ({"dist": "gaussian", "mean": 0, "std": 1}, "random.plant.m.dist: unknown distribution 'gaussian'"),
        ({"dist": "normal", "mean": 0, "std": 0}, "random.plant.m.std: must be > 0"),
        ({"dist": "normal", "mean": 0}, "random.plant.m.std: missing"),
        ({"dist": "uniform", "low": 2, "high": 1}, "random.plant.m.high: must be > low"),
        ({"dist": "uniform", "low": 0, "high": float("inf")}, "random.plant.m.high: must be a finite number"),
        ({"dist": "log-uniform", "low": 0, "high": 1}, "random.plant.m.low: must be > 0 for log-uniform"),
        ({"dist": "choice", "values": []}, "random.plant.m.values: must be a non-empty list"),
        ({"dist": "choice", "values": [1, 2], "weights": [1]}, "random.plant.m.weights: must be a list of 2"),
        ({"dist": "choice", "values": [1, 2], "weights": [-1, 2]}, "random.plant.m.weights: must be >= 0"),
        ({"dist": "choice", "values": [1, "a"]}, "random.plant.m.values: values mix types"),
        (3.0, "random.plant.m: must be a table"),
    ],
)
def test_bad_distributions_are_refused(dist, field):
    assert field in _err({"base": "fake", "random": {"n": 4, "plant.m": dist}})


@pytest.mark.parametrize("n", [0, -3, 1.5, True, "10"])
def test_bad_sample_counts(n):
    assert _err({"base": "fake", "random": {"n": n}}).startswith("random.n: ")


def test_missing_sample_count():
    assert _err({"base": "fake", "random": {"plant.m": {"dist": "normal", "mean": 1, "std": 1}}}).startswith(
        "random.n: missing"
    )


@pytest.mark.parametrize(
    "grid, field",
    [
        ({"controller.L": []}, "grid.controller.L: empty grid"),
        ({}, "grid: empty grid"),
        ({"controller": {}}, "controller: is an empty table"),
        (
            {"controller.L": {"linspace": [0.1, 0.2, 0]}},
            "grid.controller.L.linspace[2]: must be an integer >= 1",
        ),
        (
            {"controller.L": {"logspace": [0.0, 0.2, 3]}},
            "grid.controller.L.logspace: start and stop must be > 0",
        ),
        ({"controller.L": {"values": [1], "linspace": [0, 1, 2]}}, "grid.controller.L: needs exactly one of"),
        ({"controller.L": 0.1}, "grid.controller.L: must be a list"),
        ({"controller.M_bar": {"scale": ["big"]}}, "grid.controller.M_bar[0]: must be a finite number"),
    ],
)
def test_empty_and_malformed_grids(grid, field):
    assert field in _err({"base": "fake", "grid": grid}, loader=_sweep_fake_run.load)


def test_same_key_in_grid_and_random_is_refused():
    spec = {
        "base": "fake",
        "grid": {"plant.m": [1.0, 2.0]},
        "random": {"n": 2, "plant.m": {"dist": "uniform", "low": 1, "high": 2}},
    }
    assert "random.plant.m: already varied in grid" in _err(spec)


def test_scenario_keys_and_values_are_checked_by_the_loader():
    # Unknown scenario key, bad value in the 3rd grid entry, unknown override: all before any run.
    msg = _err({"base": "fake", "grid": {"controller.Lx": [0.1]}}, loader=_sweep_fake_run.load)
    assert msg.startswith("grid.controller.Lx[0]: controller.Lx: unknown scenario key")
    msg = _err({"base": "fake", "grid": {"controller.L": [0.1, 0.2, -1.0]}}, loader=_sweep_fake_run.load)
    assert msg.startswith("grid.controller.L[2]: controller.L: must be > 0")
    msg = _err({"base": "fake", "overrides": {"plant.mass": 2.0}}, loader=_sweep_fake_run.load)
    assert msg.startswith("overrides: plant.mass: unknown scenario key")
    msg = _err(
        {"base": "fake", "random": {"n": 2, "plant.mass": {"dist": "normal", "mean": 1, "std": 1}}},
        loader=_sweep_fake_run.load,
    )
    assert msg.startswith("random.plant.mass.mean: plant.mass: unknown scenario key")
    msg = _err(
        {"base": "fake", "random": {"n": 2, "controller.L": {"dist": "uniform", "low": -1, "high": 1}}},
        loader=_sweep_fake_run.load,
    )
    assert msg.startswith("random.controller.L.low: controller.L: must be > 0")
    msg = _err(
        {"base": "fake", "random": {"n": 2, "controller.L": {"dist": "choice", "values": [0.1, 0.0]}}},
        loader=_sweep_fake_run.load,
    )
    assert msg.startswith("random.controller.L.values[1]: controller.L: must be > 0")


def test_scale_without_a_loader_is_refused():
    assert "scale needs the base scenario" in _err(
        {"base": "fake", "grid": {"controller.M_bar": {"scale": [1.0]}}}
    )


def test_toml_file_errors(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('base = "fake"\n[grid]\n"controller.L" = [0.1, \n')
    with pytest.raises(FileFormatError) as info:
        load_spec(bad)
    assert str(info.value).startswith(f"{bad}:")
    with pytest.raises(ConfigError, match="spec: file not found"):
        load_spec(tmp_path / "missing.toml")


# ------------------------------------------------------------------ mapping
def test_nested_and_dotted_toml_keys_are_the_same_spec(tmp_path):
    a = tmp_path / "a.toml"
    a.write_text(
        'base = "fake"\nseed = 4\n[grid]\n"controller.L" = [0.01, 0.02]\n'
        '[random]\nn = 3\n"plant.m" = { dist = "normal", mean = 1.0, std = 0.1 }\n'
    )
    b = tmp_path / "b.toml"
    b.write_text(
        'base = "fake"\nseed = 4\nname = "other name"\n[grid]\ncontroller.L = [0.01, 0.02]\n'
        '[random]\nn = 3\nplant.m = { dist = "normal", mean = 1.0, std = 0.1 }\n'
    )
    sa, sb = load_spec(a), load_spec(b)
    assert sa.digest() == sb.digest()
    assert [sa.plan(r).overrides for r in range(6)] == [sb.plan(r).overrides for r in range(6)]
    assert (
        load_spec(
            {
                **sa.to_dict(),
                "seed": 5,
                "random": {"n": 3, "plant.m": {"dist": "normal", "mean": 1.0, "std": 0.1}},
                "grid": {"controller.L": [0.01, 0.02]},
            }
        ).digest()
        != sa.digest()
    )


def test_grid_is_cartesian_in_c_order_times_samples():
    spec = load_spec(
        {
            "base": "fake",
            "grid": {"a.x": [1, 2, 3], "b.y": ["p", "q"], "c.z": {"linspace": [0.0, 1.0, 3]}},
            "random": {"n": 2},
        }
    )
    assert spec.n_runs == 3 * 2 * 3 * 2
    expected = [
        combo for combo in itertools.product([1, 2, 3], ["p", "q"], [0.0, 0.5, 1.0]) for _ in range(2)
    ]
    got = [
        (p.overrides["a.x"], p.overrides["b.y"], p.overrides["c.z"])
        for p in map(spec.plan, range(spec.n_runs))
    ]
    assert got == expected


def test_seeds_are_the_spawned_children_of_the_spec_seed():
    spec = load_spec(stability_spec(), loader=_sweep_fake_run.load)
    children = np.random.SeedSequence(11).spawn(spec.n_runs)
    for r in (0, 1, 17, spec.n_runs - 1):
        expected = int(children[r].spawn(2)[0].generate_state(1, np.uint32)[0])
        plan = spec.plan(r)
        assert plan.seed == expected == plan.overrides["seed"]
    seeds = [spec.plan(r).seed for r in range(spec.n_runs)]
    assert len(set(seeds)) == len(seeds)
    # A pure function of (spec, run id): the same whatever order plans are made in.
    assert [spec.plan(r).overrides for r in reversed(range(spec.n_runs))][::-1] == [
        spec.plan(r).overrides for r in range(spec.n_runs)
    ]


def test_a_seed_set_by_the_spec_wins():
    spec = load_spec({"base": "fake", "grid": {"seed": [5, 6]}})
    assert [spec.plan(r).seed for r in range(2)] == [5, 6]


def test_scale_multiplies_the_base_value():
    spec = load_spec(stability_spec(), loader=_sweep_fake_run.load)
    base = _sweep_fake_run.BASE["controller"]["M_bar"]
    for r in range(spec.n_runs):
        plan = spec.plan(r)
        factor = plan.params["scale:controller.M_bar"]
        assert plan.overrides["controller.M_bar"] == [b * factor for b in base]


def test_distributions_draw_from_the_stated_laws():
    n = 4000
    spec = load_spec(
        {
            "base": "fake",
            "seed": 1,
            "random": {
                "n": n,
                "u": {"dist": "uniform", "low": 2.0, "high": 5.0},
                "g": {"dist": "normal", "mean": -1.0, "std": 0.5},
                "l": {"dist": "log-uniform", "low": 0.01, "high": 100.0},
                "c": {"dist": "choice", "values": ["a", "b", "c"], "weights": [1, 2, 1]},
            },
        }
    )
    plans = [spec.plan(r).overrides for r in range(n)]
    u = np.array([p["u"] for p in plans])
    g = np.array([p["g"] for p in plans])
    lg = np.log10([p["l"] for p in plans])
    c = [p["c"] for p in plans]
    se = 1 / math.sqrt(n)
    assert u.min() >= 2.0 and u.max() < 5.0 and abs(u.mean() - 3.5) < 4 * (3 / math.sqrt(12)) * se
    assert abs(g.mean() + 1.0) < 4 * 0.5 * se and abs(g.std() - 0.5) < 0.05
    # log10 of a log-uniform on [0.01, 100] is uniform on [-2, 2].
    assert lg.min() >= -2 and lg.max() < 2 and abs(lg.mean()) < 4 * (4 / math.sqrt(12)) * se
    freq = {k: c.count(k) / n for k in "abc"}
    assert abs(freq["b"] - 0.5) < 4 * 0.5 * se and abs(freq["a"] - 0.25) < 4 * 0.433 * se


def test_base_path_is_relative_to_the_spec_file(tmp_path):
    (tmp_path / "scen").mkdir()
    (tmp_path / "scen" / "mine.toml").write_text('name = "mine"\n')
    spec_file = tmp_path / "sweep.toml"
    spec_file.write_text('base = "scen/mine.toml"\n')
    assert load_spec(spec_file).base == str((tmp_path / "scen" / "mine.toml").resolve())
    spec_file.write_text('base = "scen/other.toml"\n')
    with pytest.raises(ConfigError, match="base: scenario file not found"):
        load_spec(spec_file)
