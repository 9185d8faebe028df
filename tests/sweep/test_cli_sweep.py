"""``uvms sweep`` end to end on real files: run, kill -9 and resume, report, errors."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
from _sweep_helpers import FAKE_LOAD, FAKE_RUN, comparable

from uvms.cli import main
from uvms.sweep import read_results, sweep
from uvms.sweep.store import SweepStore

FAKE_ARGS = ["--run-fn", FAKE_RUN, "--loader", FAKE_LOAD]

SPEC = """\
name = "fake stability region"
base = "fake"
seed = 99
[overrides]
duration = 10.0
[grid]
controller.L = [0.01, 0.05, 0.2]
"controller.M_bar" = { scale = [0.5, 1.0, 4.0] }
[random]
n = 5
disturbance.amplitude = { dist = "uniform", low = 0.0, high = 1.0 }
"""


def _raw_ids(folder) -> np.ndarray:
    """Every run id in every part, duplicates included."""
    ids = [
        pq.read_table(p, columns=["run_id"]).column("run_id").to_numpy() for p in SweepStore(folder).parts()
    ]
    return np.concatenate(ids) if ids else np.zeros(0, dtype=np.int64)


def test_killed_sweep_resumes_to_the_uninterrupted_table(tmp_path):
    spec = tmp_path / "slow.toml"
    # 120 runs of ~50 ms each, one per task, parts of 4 rows written at least every 0.2 s.
    body = (
        '[grid]\n"controller.L" = { linspace = [0.01, 0.1, 10] }\n'
        '[random]\nn = 12\n"plant.m" = { dist = "normal", mean = 1.0, std = 0.1 }\n'
    )
    spec.write_text('base = "fake"\nseed = 5\n[overrides]\n"fake.sleep" = 0.05\n' + body)
    out = tmp_path / "out"
    cmd = [
        sys.executable,
        "-m",
        "uvms",
        "sweep",
        "run",
        str(spec),
        "--out",
        str(out),
        "--workers",
        "2",
        "--batch-size",
        "1",
        "--chunk-rows",
        "4",
        "--flush-seconds",
        "0.2",
        "--no-progress",
        *FAKE_ARGS,
    ]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while len(SweepStore(out).parts()) < 3 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        assert proc.poll() is None, proc.communicate()
        # kill -9 of the sweep and its workers, as a crash or a scheduler's kill would.
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == -signal.SIGKILL
    partial = _raw_ids(out)
    assert 0 < len(partial) < 120 and len(np.unique(partial)) == len(partial)
    (out / ".part-99999.parquet.1234.tmp").write_bytes(b"half-written")  # what a killed writer leaves
    # Resume through the CLI, in a fresh process.
    done = subprocess.run(
        [*cmd[: -len(FAKE_ARGS)], "--resume", *FAKE_ARGS], capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    assert "120/120 runs" in done.stdout
    assert not list(out.glob(".*.tmp"))
    ids = _raw_ids(out)
    assert sorted(ids) == list(range(120))  # no run missing, none twice
    resumed = read_results(out)
    # Uninterrupted reference (without the sleep, which changes nothing but the time).
    quick = tmp_path / "quick.toml"
    quick.write_text('base = "fake"\nseed = 5\n' + body)
    reference = sweep(quick, tmp_path / "ref", workers=2, run_fn=FAKE_RUN, loader=None)
    pd.testing.assert_frame_equal(comparable(resumed), comparable(reference))
    assert SweepStore(out).manifest()["complete"] is True


def test_run_shorthand_check_and_report(tmp_path, capsys):
    spec = tmp_path / "region.toml"
    spec.write_text(SPEC)
    out = tmp_path / "out"
    assert main(["sweep", "check", str(spec), *FAKE_ARGS]) == 0
    assert (
        "valid; 45 runs (controller.L[3] x scale:controller.M_bar[3], 5 samples per point)"
        in capsys.readouterr().out
    )
    assert main(["sweep", str(spec), "--out", str(out), "--workers", "2", *FAKE_ARGS]) == 0
    assert "45/45 runs (diverged 5, ok 40)" in capsys.readouterr().out
    assert main(["sweep", "report", str(out), "--success", "rmse_x<0.3"]) == 0
    text = capsys.readouterr().out
    assert text.startswith("45/45 runs (diverged 5, ok 40); statistics over ok runs:")
    df = read_results(out)
    ok = df[df["status"] == "ok"]
    # Statistics against pandas' own reductions of the table.
    stats = pd.read_csv(out / "report" / "stats.csv", index_col="metric")
    for metric in ("rmse_x", "final_x"):
        x = ok[metric].dropna()
        assert stats.loc[metric, "count"] == len(x)
        assert np.isclose(stats.loc[metric, "mean"], x.mean(), rtol=1e-12)
        assert np.isclose(stats.loc[metric, "std"], x.std(), rtol=1e-12)
        for q in (5, 50, 95):
            assert np.isclose(stats.loc[metric, f"p{q}"], x.quantile(q / 100), rtol=1e-12)
    assert "| rmse_x |" in (out / "report" / "stats.md").read_text()
    # Success map over the 2-D grid: fraction of ok runs with rmse_x < 0.3 per (L, scale) cell.
    smap = pd.read_csv(out / "report" / "success.csv", index_col=0)
    expected = (
        df.assign(s=(df["status"] == "ok") & (df["rmse_x"] < 0.3))
        .groupby(["scale:controller.M_bar", "controller.L"])["s"]
        .mean()
        .unstack()
    )
    assert np.allclose(smap.to_numpy(), expected.to_numpy())
    assert smap.to_numpy().min() == 0.0 and smap.to_numpy().max() == 1.0  # a real boundary in the region
    import matplotlib.image as mpimg

    for name in ("histograms.png", "success_map.png", "vs_controller.L.png", "vs_disturbance.amplitude.png"):
        img = mpimg.imread(out / "report" / name)
        assert img.ndim == 3 and img.shape[0] > 100 and img.shape[1] > 100


@pytest.mark.parametrize(
    "text, message",
    [
        ('base = "fake"\n[grid]\n"controller.L" = []\n', "uvms: error: grid.controller.L: empty grid"),
        (
            'base = "fake"\n[random]\nn = 3\nplant.m = { dist = "beta", a = 1 }\n',
            "uvms: error: random.plant.m.dist: unknown distribution 'beta'",
        ),
        ('base = "fake"\nrepeat = 3\n', "uvms: error: repeat: unknown key in sweep spec"),
        (
            'base = "fake"\n[grid]\ncontroller.Lx = [0.1]\n',
            "uvms: error: grid.controller.Lx[0]: controller.Lx: unknown",
        ),
        ('base = "fake"\n[grid\n', "uvms: error: "),
    ],
)
def test_bad_spec_is_refused_before_any_run(tmp_path, capsys, text, message):
    spec = tmp_path / "bad.toml"
    spec.write_text(text)
    out = tmp_path / "out"
    assert main(["sweep", "run", str(spec), "--out", str(out), *FAKE_ARGS]) == 2
    err = capsys.readouterr().err
    assert err.startswith(message) and err.count("\n") == 1
    assert not out.exists() or not any(out.iterdir())


def test_cli_usage_errors(tmp_path, capsys):
    spec = tmp_path / "s.toml"
    spec.write_text(SPEC)
    assert main(["sweep", str(spec), *FAKE_ARGS]) == 2
    assert capsys.readouterr().err == "uvms: error: --out: required: the sweep's output folder\n"
    assert main(["sweep", "report", str(tmp_path / "nothing")]) == 2
    assert "no sweep in" in capsys.readouterr().err
    assert main(["sweep", "frobnicate", str(spec)]) == 2
    assert capsys.readouterr().err.startswith("uvms: error: ACTION: unknown action 'frobnicate'")


def test_sigterm_writes_the_buffered_rows(tmp_path):
    spec = tmp_path / "slow.toml"
    spec.write_text('base = "fake"\n[overrides]\n"fake.sleep" = 0.05\n[random]\nn = 200\n')
    out = tmp_path / "out"
    # Parts only every 1000 rows or 1000 s: without a flush on SIGTERM nothing would be on disk.
    cmd = [
        sys.executable,
        "-m",
        "uvms",
        "sweep",
        "run",
        str(spec),
        "--out",
        str(out),
        "--workers",
        "2",
        "--batch-size",
        "1",
        "--chunk-rows",
        "1000",
        "--flush-seconds",
        "1000",
        "--no-progress",
        *FAKE_ARGS,
    ]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while not (out / "manifest.json").exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(1.0)  # some runs finish, all still buffered
        assert SweepStore(out).parts() == []
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130 and "uvms: interrupted" in err
    ids = _raw_ids(out)
    assert 0 < len(ids) < 200 and len(np.unique(ids)) == len(ids)


def test_report_options(tmp_path, capsys):
    spec = tmp_path / "region.toml"
    spec.write_text(SPEC)
    out = tmp_path / "out"
    assert main(["sweep", "run", str(spec), "--out", str(out), "--workers", "1", *FAKE_ARGS]) == 0
    dest = tmp_path / "rep"
    assert (
        main(
            [
                "sweep",
                "report",
                str(out),
                "--metrics",
                "rmse_*,final_*",
                "--no-plots",
                "--report-dir",
                str(dest),
                "--x",
                "scale:controller.M_bar",
                "--y",
                "controller.L",
            ]
        )
        == 0
    )
    stats = pd.read_csv(dest / "stats.csv", index_col="metric")
    assert list(stats.index) == ["rmse_x", "final_x"]
    assert not list(dest.glob("*.png"))
    smap = pd.read_csv(dest / "success.csv", index_col=0)  # rows: L, columns: M_bar scale
    assert list(smap.index) == [0.01, 0.05, 0.2] and [float(c) for c in smap.columns] == [0.5, 1.0, 4.0]
    capsys.readouterr()
    assert main(["sweep", "report", str(out), "--x", "plant.nope"]) == 2
    assert "--x: not a varied parameter: 'plant.nope'" in capsys.readouterr().err
    assert main(["sweep", "report", str(out), "--success", "iae_q<1"]) == 2
    assert "--success: unknown metric 'iae_q'" in capsys.readouterr().err
    for cond, problem in [
        ("rmse_x<=", "no number after rmse_x<="),
        ("rmse_x<=nan", "threshold of rmse_x is nan"),
        ("rmse_x<1e999", "threshold of rmse_x is inf"),
        ("rmse_x<=abc", "not a number: 'abc'"),
        ("rmse_x<==1", "bad condition"),
    ]:
        before = sorted(p.name for p in out.rglob("*"))
        assert (
            main(["sweep", "report", str(out), "--success", cond, "--report-dir", str(tmp_path / "never")])
            == 2
        )
        err = capsys.readouterr().err
        assert err.startswith(f"uvms: error: --success: {problem}") and err.count("\n") == 1, err
        assert sorted(p.name for p in out.rglob("*")) == before
        assert not (tmp_path / "never").exists()
