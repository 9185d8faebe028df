"""The embedded executor: rows, statuses, determinism, retries, resume rules, traces."""

from __future__ import annotations

import _sweep_fake_run
import numpy as np
import pandas as pd
import pytest
from _sweep_helpers import comparable, stability_spec

import uvms
from uvms.errors import ConfigError
from uvms.sweep import load_spec, read_results, run_sweep, sweep
from uvms.sweep.store import SweepStore


def test_rows_match_direct_runs_of_each_plan(tmp_path, fake):
    spec_dict = stability_spec(traces=[0, 35])
    df = sweep(spec_dict, tmp_path / "out", workers=2, **fake)
    spec = load_spec(spec_dict, loader=_sweep_fake_run.load)
    assert list(df["run_id"]) == list(range(spec.n_runs))
    assert set(df["status"]) == {"ok", "diverged"}  # the large-L, large-gain corner diverges
    for r in range(spec.n_runs):
        plan = spec.plan(r)
        row = df.iloc[r]
        # Recomputed here, in this process, from the plan alone.
        res = _sweep_fake_run.run("fake", plan.overrides)
        assert row["status"] == ("diverged" if res.diverged else "ok")
        assert row["seed"] == plan.seed
        for col, value in plan.params.items():
            assert row[col] == value
        for name, value in res.flat_metrics().items():
            expected = np.nan if value is None else float(value)
            assert np.array_equal(row[name], expected, equal_nan=True), (r, name)
    # The diverged runs are exactly where explicit Euler at period L is unstable: L = 0.2 with 4x gain.
    div = df[df["status"] == "diverged"]
    assert set(div["controller.L"]) == {0.2} and set(div["scale:controller.M_bar"]) == {4.0}
    assert div["message"].str.contains("beyond").all()
    # Traces of the selected runs only, equal to the direct run's arrays.
    traces = sorted(p.name for p in (tmp_path / "out" / "traces").iterdir())
    assert traces == ["run-0000000.npz", "run-0000035.npz"]
    with np.load(tmp_path / "out" / "traces" / "run-0000035.npz") as z:
        res = _sweep_fake_run.run("fake", spec.plan(35).overrides)
        assert np.array_equal(z["q"], res.q, equal_nan=True) and np.array_equal(z["t"], res.t)
        assert list(z["names"]) == ["x"]


def test_identical_whatever_worker_count_and_batching(tmp_path, fake):
    spec = stability_spec()
    one = sweep(spec, tmp_path / "a", workers=1, batch_size=7, **fake)
    two = sweep(spec, tmp_path / "b", workers=2, batch_size=1, chunk_rows=5, flush_seconds=1e6, **fake)
    three = sweep(spec, tmp_path / "c", workers=2, **fake)
    pd.testing.assert_frame_equal(comparable(one), comparable(two))
    pd.testing.assert_frame_equal(comparable(one), comparable(three))
    assert len(SweepStore(tmp_path / "b").parts()) == 36 // 5 + 1


def test_errors_are_rows_and_metrics_are_filtered(tmp_path, fake):
    spec = {
        "base": "fake",
        "grid": {"fake.fail": [False, True], "controller.L": [0.01, 0.02]},
        "metrics": ["rmse_*", "diverged"],
    }
    df = sweep(spec, tmp_path / "out", workers=2, **fake)
    assert list(df["status"]) == ["ok", "ok", "error", "error"]
    assert (df.loc[df["status"] == "error", "message"] == "ValueError: fake failure requested").all()
    assert df.loc[df["status"] == "error", "rmse_x"].isna().all()
    metric_cols = [
        c
        for c in df.columns
        if c
        not in (
            "run_id",
            "status",
            "message",
            "seed",
            "attempts",
            "time",
            "elapsed",
            "fake.fail",
            "controller.L",
        )
    ]
    assert sorted(metric_cols) == ["diverged", "rmse_x"]


def test_unknown_metric_is_refused_before_writing_rows(tmp_path, fake):
    with pytest.raises(ConfigError, match=r"metrics\[1\]: no metric matches 'iae_\*'"):
        sweep({"base": "fake", "metrics": ["rmse_x", "iae_*"], "random": {"n": 3}}, tmp_path / "out", **fake)
    assert SweepStore(tmp_path / "out").parts() == [] and not SweepStore(tmp_path / "out").exists()


def test_worker_that_dies_once_is_retried(tmp_path, fake):
    marker = tmp_path / "crashed"
    # Every other run carries the marker; the first of them to execute finds no marker,
    # creates it and kills its worker process with os._exit.  Run 0 (the probe run in
    # this process) has no marker.
    spec = {
        "base": "fake",
        "seed": 2,
        "grid": {
            "controller.L": [0.01, 0.02, 0.03, 0.04, 0.05, 0.06],
            "fake.crash_marker": ["", str(marker)],
        },
        "random": {"n": 2, "disturbance.amplitude": {"dist": "uniform", "low": 0, "high": 1}},
    }
    summary = run_sweep(spec, tmp_path / "out", workers=2, batch_size=2, **fake)
    assert marker.exists()  # a worker really died
    df = read_results(tmp_path / "out")
    assert summary.retried >= 1 and summary.counts == {"ok": 24}
    assert list(df["run_id"]) == list(range(24))
    assert (df["attempts"] == 2).any() and df["attempts"].isin([1, 2]).all()
    # Reference: the marker exists from the start, so nothing dies.
    ref = sweep(spec, tmp_path / "ref", workers=2, **fake)
    assert (ref["attempts"] == 1).all()
    pd.testing.assert_frame_equal(
        comparable(df).drop(columns="attempts"), comparable(ref).drop(columns="attempts")
    )


def test_worker_that_always_dies_becomes_an_error_row(tmp_path, fake):
    spec = {"base": "fake", "grid": {"fake.crash_always": [False, True], "controller.L": [0.01, 0.02, 0.03]}}
    summary = run_sweep(spec, tmp_path / "out", workers=2, max_retries=1, **fake)
    df = read_results(tmp_path / "out")
    assert summary.counts == {"ok": 3, "error": 3}
    bad = df[df["fake.crash_always"]]
    # Lost once among other runs (not blamed), then twice alone: 1 + (max_retries + 1) attempts.
    assert (bad["status"] == "error").all() and bad["message"].str.startswith(
        "worker lost in 3 attempts"
    ).all()
    assert (bad["attempts"] == 3).all()
    assert (df.loc[~df["fake.crash_always"], "status"] == "ok").all()


def test_existing_folder_and_changed_spec_are_refused(tmp_path, fake):
    spec = stability_spec()
    out = tmp_path / "out"
    run_sweep(spec, out, workers=1, **fake)
    with pytest.raises(ConfigError, match="already holds a sweep"):
        run_sweep(spec, out, workers=1, **fake)
    with pytest.raises(ConfigError, match="--resume: the spec differs"):
        run_sweep({**spec, "seed": 12}, out, resume=True, workers=1, **fake)
    # Resuming a complete sweep runs nothing and changes nothing.
    before = read_results(out)
    summary = run_sweep(spec, out, resume=True, workers=1, **fake)
    assert summary.ran == 0 and summary.already_done == 36
    pd.testing.assert_frame_equal(before, read_results(out))


def test_python_api_is_uvms_sweep(fake):
    # uvms.sweep is callable whether it resolves to the function or to the sub-package.
    df = uvms.sweep({"base": "fake", "grid": {"controller.L": [0.01, 0.1]}}, workers=1, **fake)
    assert isinstance(df, pd.DataFrame) and list(df["status"]) == ["ok", "ok"]
    assert list(df["controller.L"]) == [0.01, 0.1]


def test_bad_options_are_one_line_errors(tmp_path, fake):
    with pytest.raises(
        ConfigError, match=r"--workers: out of range, got 0 \(allowed: integer in \[1, 1024\]\)"
    ):
        sweep(stability_spec(), tmp_path / "o", workers=0, **fake)
    with pytest.raises(ConfigError, match="run_fn: cannot load"):
        sweep(stability_spec(), tmp_path / "o", run_fn="no_such_module:run", loader=_sweep_fake_run.load)
    with pytest.raises(ConfigError, match="--scheduler: give either"):
        sweep(stability_spec(), tmp_path / "o", scheduler="tcp://127.0.0.1:1", dask_local=1, **fake)
    (tmp_path / "afile").write_text("x")
    with pytest.raises(ConfigError, match="--out: .* is a file, not a folder"):
        sweep(stability_spec(), tmp_path / "afile", **fake)


def test_uvms_sweep_is_one_object_from_the_first_access():
    """``uvms.sweep`` is callable and has the sub-package's functions, before and after import."""
    import subprocess
    import sys

    code = (
        "import uvms; first = uvms.sweep; f = first.load_spec; "
        "import uvms.sweep as pkg; print(first is pkg, callable(first), f is pkg.load_spec)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["True", "True", "True"]
