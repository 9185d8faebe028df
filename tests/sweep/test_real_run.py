"""Sweeps of the real closed loop (``uvms.run`` on ``paper-fig10``, shortened)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from _sweep_helpers import comparable

import uvms
from uvms.errors import ConfigError
from uvms.sweep import load_spec, sweep
from uvms.sweep.engine import default_loader

SPEC = {
    "base": "paper-fig10",
    "seed": 35,
    "overrides": {"duration": 0.3, "metrics.transient": 0.1},
    "grid": {"controller.L": [0.001, 0.004], "controller.M_bar": {"scale": [1.0, 3.0]}},
    "random": {"n": 2, "plant.m_l": {"dist": "uniform", "low": 15.0, "high": 25.0}},
    "metrics": ["rmse_*", "max_abs_error_*", "diverged"],
    "traces": [5],
}


def test_paper_fig10_sweep_local_equals_dask_and_direct_runs(tmp_path):
    local = sweep(SPEC, tmp_path / "local", workers=2)
    assert len(local) == 8 and set(local["status"]) <= {"ok", "diverged"}
    dask = sweep(SPEC, tmp_path / "dask", dask_local=2, dask_processes=False)
    pd.testing.assert_frame_equal(comparable(local), comparable(dask))
    spec = load_spec(SPEC, loader=default_loader())
    # Scaled M_bar is the paper's diag(0.7, 0.7, 0.1, 0.1) times the factor.
    plan = spec.plan(5)
    factor = plan.params["scale:controller.M_bar"]
    assert np.allclose(plan.overrides["controller.M_bar"], np.array([0.7, 0.7, 0.1, 0.1]) * factor)
    # Run 5 recomputed here, directly, gives the row's metrics bit for bit.
    res = uvms.run("paper-fig10", plan.overrides)
    row = local.iloc[5]
    for name, value in res.flat_metrics().items():
        if spec.keeps_metric(name):
            expected = np.nan if value is None else float(value)
            assert np.array_equal(row[name], expected, equal_nan=True), name
    assert row["status"] == ("diverged" if res.diverged else "ok")
    with np.load(tmp_path / "local" / "traces" / "run-0000005.npz") as z:
        assert np.array_equal(z["q"], res.q) and np.array_equal(z["tau"], res.tau)
        assert list(z["names"]) == list(res.names)


def test_real_scenario_keys_are_checked_before_any_run(tmp_path):
    with pytest.raises(ConfigError, match=r"^grid\.controller\.Lx\[0\]: "):
        sweep({"base": "paper-fig10", "grid": {"controller.Lx": [0.001]}}, tmp_path / "a")
    with pytest.raises(ConfigError, match=r"^grid\.controller\.L\[1\]: controller\.L"):
        sweep({"base": "paper-fig10", "grid": {"controller.L": [0.001, -0.5]}}, tmp_path / "b")
    assert not (tmp_path / "a").exists() or not any((tmp_path / "a").iterdir())
