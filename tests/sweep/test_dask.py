"""Dask executors on loopback give the same table as the embedded one."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from _sweep_helpers import comparable, stability_spec

from uvms.errors import ConfigError
from uvms.sweep import sweep
from uvms.sweep.executors import DaskExecutor

distributed = pytest.importorskip("distributed")


def test_dask_local_cluster_and_existing_scheduler_match_local(tmp_path, fake):
    spec = stability_spec(
        random={
            "n": 3,
            "disturbance.amplitude": {"dist": "normal", "mean": 0.5, "std": 0.2},
            "plant.m": {"dist": "log-uniform", "low": 0.5, "high": 2.0},
        },
        traces=[3, 20],
    )
    local = sweep(spec, tmp_path / "local", workers=2, **fake)
    # --dask-local N, threads so the test stays quick.
    threads = sweep(spec, tmp_path / "dask-threads", dask_local=2, dask_processes=False, batch_size=2, **fake)
    pd.testing.assert_frame_equal(comparable(local), comparable(threads))
    # --scheduler tcp://127.0.0.1:PORT of a cluster started beforehand, with worker processes.
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        remote = sweep(spec, tmp_path / "dask-remote", scheduler=cluster.scheduler_address, **fake)
    pd.testing.assert_frame_equal(comparable(local), comparable(remote))
    assert set(local["status"]) == {"ok", "diverged"}
    # Traces come back from the workers to the driver, identical too.
    for run in ("run-0000003.npz", "run-0000020.npz"):
        with (
            np.load(tmp_path / "local" / "traces" / run) as a,
            np.load(tmp_path / "dask-remote" / "traces" / run) as b,
        ):
            assert sorted(a.files) == sorted(b.files) and all(
                np.array_equal(a[k], b[k], equal_nan=a[k].dtype.kind == "f") for k in a.files
            )


def test_unreachable_scheduler_is_a_one_line_error(tmp_path, fake):
    with pytest.raises(ConfigError, match="--scheduler: cannot connect to tcp://127.0.0.1:9"):
        sweep(
            stability_spec(),
            tmp_path / "o",
            executor=DaskExecutor("tcp://127.0.0.1:9", connect_timeout=1),
            **fake,
        )
    with pytest.raises(ConfigError, match="--scheduler: bad address"):
        sweep(stability_spec(), tmp_path / "o", scheduler="localhost:8786", **fake)


def test_dask_worker_deaths_are_rescheduled_then_recorded(tmp_path, fake):
    import dask

    # A worker process killed once: Dask reschedules its task itself, the run is ok.
    marker = tmp_path / "crashed"
    spec = {"base": "fake", "grid": {"fake.crash_marker": ["", str(marker)]}}
    df = sweep(spec, tmp_path / "once", dask_local=2, **fake)
    assert marker.exists() and list(df["status"]) == ["ok", "ok"]
    # A run that kills its worker every time: KilledWorker, retried alone, then an error row
    # (each death costs a worker restart, so keep the counts small).
    spec = {"base": "fake", "grid": {"fake.crash_always": [False, True]}}
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        df = sweep(spec, tmp_path / "always", dask_local=2, max_retries=0, **fake)
    assert list(df["status"]) == ["ok", "error"] and list(df["attempts"]) == [1, 2]
    assert df.loc[1, "message"].startswith("worker lost in 2 attempts (last: KilledWorker")


def test_cli_dask_local_equals_embedded(tmp_path, capsys):
    from _sweep_helpers import FAKE_LOAD, FAKE_RUN

    from uvms.cli import main
    from uvms.sweep import read_results

    spec = tmp_path / "s.toml"
    spec.write_text(
        'base = "fake"\nseed = 8\n[grid]\n"controller.L" = [0.01, 0.2]\n'
        '"controller.M_bar" = { scale = [1.0, 4.0] }\n[random]\nn = 3\n'
    )
    args = ["--run-fn", FAKE_RUN, "--loader", FAKE_LOAD]
    assert main(["sweep", "run", str(spec), "--out", str(tmp_path / "d"), "--dask-local", "2", *args]) == 0
    assert "on dask, local cluster on 127.0.0.1 (processes), 2 workers" in capsys.readouterr().out
    assert main(["sweep", "run", str(spec), "--out", str(tmp_path / "l"), "--workers", "2", *args]) == 0
    pd.testing.assert_frame_equal(
        comparable(read_results(tmp_path / "d")), comparable(read_results(tmp_path / "l"))
    )
