"""Sweep throughput and memory: prints the measured figures.

Targets (issue 5), on the 2-core development machine:

1. 1 000 runs of ``paper-fig10`` with the embedded executor in <= 40 s wall;
2. the same on a local Dask cluster (2 worker processes) within 25 % of (1);
3. peak memory <= 1 GB for a 100 000-run sweep of a cheap run function
   (driver and workers together), streaming rows to Parquet.

Usage::

    python benchmarks/bench_sweep.py [--runs 1000] [--big 100000] [--workers 2] [--repeats 2]
                                     [--skip-dask] [--skip-memory] [--skip-fig10]

Wall times include starting the workers and the parent's probe run; compiled
code is warmed (and cached on disk) by one run before timing, as it would be by
any earlier use of uvms on the machine.  The load average is printed with the
figures because the machine may be shared.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any


class CheapResult:
    """A run result that costs nothing: for the memory benchmark."""

    diverged = False
    message = ""

    def __init__(self, x: float) -> None:
        self.x = x
        self.elapsed = 0.0

    def flat_metrics(self) -> dict[str, float | bool | None]:
        return {
            "rmse_x": self.x,
            "rmse_z": 2 * self.x,
            "iae_x": self.x / 3,
            "diverged": False,
            "settling_time_x": None,
        }


def cheap_run(base: Any, overrides: dict[str, Any]) -> CheapResult:
    """Run function of the memory benchmark (``file.py:cheap_run``)."""
    return CheapResult(float(overrides.get("plant.m_l", 0.0)) * 1e-3 + (overrides["seed"] % 1000) * 1e-6)


def _loadavg() -> str:
    try:
        return " ".join(f"{v:.2f}" for v in os.getloadavg())
    except OSError:  # pragma: no cover
        return "n/a"


def _tree_rss(root: int) -> int:
    """Resident bytes of ``root`` and all its descendants (Linux /proc)."""
    children: dict[int, list[int]] = {}
    rss: dict[int, int] = {}
    page = os.sysconf("SC_PAGE_SIZE")
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as fh:
                fields = fh.read().rsplit(")", 1)[1].split()
            with open(f"/proc/{entry}/statm") as fh:
                resident = int(fh.read().split()[1]) * page
        except (OSError, IndexError, ValueError):
            continue
        pid, ppid = int(entry), int(fields[1])
        children.setdefault(ppid, []).append(pid)
        rss[pid] = resident
    total, stack = 0, [root]
    while stack:
        pid = stack.pop()
        total += rss.get(pid, 0)
        stack.extend(children.get(pid, []))
    return total


#: Base scenario of the throughput benchmark (``--base``); a module global so that the
#: bare pool's forked workers see it.
BASE = "paper-fig10"


def _bare_run(m_l: float) -> bool:
    import uvms

    return bool(uvms.run(BASE, {"plant.m_l": m_l}).diverged)


def _bare_pool(runs: int, workers: int) -> float:
    """Wall time of the same runs through a bare multiprocessing pool (no sweep machinery)."""
    import multiprocessing as mp

    import numpy as np

    values = np.random.default_rng(0).uniform(15.0, 25.0, runs).tolist()
    t0 = time.perf_counter()
    with mp.get_context("fork").Pool(workers) as pool:
        pool.map(_bare_run, values, chunksize=8)
    return time.perf_counter() - t0


def _fig10_spec(runs: int) -> dict[str, Any]:
    # A Monte Carlo over the payload mass of the paper's proposed-controller study.
    return {
        "base": BASE,
        "seed": 2015,
        "random": {"n": runs, "plant.m_l": {"dist": "uniform", "low": 15.0, "high": 25.0}},
    }


def bench_fig10(runs: int, workers: int, dask: bool, repeats: int) -> None:
    import uvms
    from uvms.sweep import read_results, run_sweep

    t0 = time.perf_counter()
    res = uvms.run(BASE)
    print(f"warm-up: one {BASE} run in {time.perf_counter() - t0:.2f} s (compute {res.elapsed * 1e3:.1f} ms)")
    # Serial reference in this process, same machine state: what perfect parallelism would give.
    t0 = time.perf_counter()
    for i in range(20):
        uvms.run(BASE, {"plant.m_l": 15.0 + 0.5 * i})
    per_run = (time.perf_counter() - t0) / 20
    ideal = runs * per_run / workers
    print(f"serial: {per_run * 1e3:.1f} ms per run -> ideal {runs} runs on {workers} workers: {ideal:.1f} s")
    spec = _fig10_spec(runs)
    # The machine is shared: interleave the executors and keep each one's best time,
    # so that a burst of someone else's load does not decide the comparison.
    walls: dict[str, list[float]] = {"embedded": [], "bare": [], "dask-local": []}
    counts: dict[str, int] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for rep in range(repeats):
            print(f"round {rep + 1}: load average {_loadavg()}")
            s = run_sweep(spec, Path(tmp) / f"local{rep}", workers=workers)
            walls["embedded"].append(s.wall)
            counts = s.counts
            walls["bare"].append(_bare_pool(runs, workers))
            if dask:
                walls["dask-local"].append(run_sweep(spec, Path(tmp) / f"dask{rep}", dask_local=workers).wall)
            print("  " + ", ".join(f"{k} {v[-1]:.2f} s" for k, v in walls.items() if v))
        best = {k: min(v) for k, v in walls.items() if v}
        emb = best["embedded"]
        print(
            f"embedded executor, {workers} workers: {runs} runs in {emb:.2f} s wall (best of {repeats}; "
            f"{runs / emb:.1f} runs/s, {ideal / emb:.0%} of ideal) -> target <= 40 s: "
            f"{'met' if emb <= 40 else 'NOT met'}; statuses {counts}"
        )
        print(
            f"bare multiprocessing.Pool.map of the same runs: {best['bare']:.2f} s"
            f" -> sweep/bare {emb / best['bare']:.2f}"
        )
        if not dask:
            return
        d = best["dask-local"]
        print(
            f"dask --dask-local {workers} (cluster start included): {d:.2f} s wall (best of {repeats}), "
            f"ratio to embedded {d / emb:.2f} -> target <= 1.25: {'met' if d <= 1.25 * emb else 'NOT met'}"
        )
        from distributed import LocalCluster

        t0 = time.perf_counter()
        with LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            silence_logs=40,
        ) as cluster:
            start = time.perf_counter() - t0
            e = run_sweep(spec, Path(tmp) / "existing", scheduler=cluster.scheduler_address)
            print(
                f"dask --scheduler on a fresh (spawned, cold) cluster: {e.wall:.2f} s wall "
                f"(+{start:.1f} s cluster start not counted), ratio to embedded {e.wall / emb:.2f}"
            )
        a = read_results(Path(tmp) / "local0").drop(columns=["time", "elapsed"])
        b = read_results(Path(tmp) / "dask0").drop(columns=["time", "elapsed"])
        c = read_results(Path(tmp) / "existing").drop(columns=["time", "elapsed"])
        print(f"embedded and dask tables identical: {a.equals(b) and a.equals(c)} ({len(a)} rows)")
        print(f"load average after: {_loadavg()}")


def bench_memory(big: int, workers: int) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        spec = Path(tmp) / "big.toml"
        spec.write_text(
            f'base = "cheap"\nseed = 1\ntraces = [0, {big - 1}]\n'
            f'[random]\nn = {big}\n"plant.m_l" = {{ dist = "uniform", low = 15.0, high = 25.0 }}\n'
        )
        cmd = [
            sys.executable,
            "-m",
            "uvms",
            "sweep",
            "run",
            str(spec),
            "--out",
            str(Path(tmp) / "out"),
            "--workers",
            str(workers),
            "--no-progress",
            "--run-fn",
            f"{Path(__file__).resolve()}:cheap_run",
        ]
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        peak = [0]

        def sample() -> None:
            while proc.poll() is None:
                peak[0] = max(peak[0], _tree_rss(proc.pid))
                time.sleep(0.05)

        t0 = time.perf_counter()
        th = threading.Thread(target=sample, daemon=True)
        th.start()
        out, err = proc.communicate()
        wall = time.perf_counter() - t0
        th.join()
        if proc.returncode != 0:
            print(f"memory benchmark failed: {err.strip()}")
            return
        parts = len(list((Path(tmp) / "out").glob("part-*.parquet")))
        print(
            f"{big} cheap runs: {wall:.1f} s wall, {parts} parts; peak RSS of driver + workers "
            f"{peak[0] / 2**20:.0f} MiB -> target <= 1024 MiB: {'met' if peak[0] <= 2**30 else 'NOT met'}"
        )
        print(f"  {out.strip()}")


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--runs", type=int, default=1000)
    parser.add_argument("--big", type=int, default=100_000)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 2)
    parser.add_argument("--skip-dask", action="store_true")
    parser.add_argument("--skip-memory", action="store_true")
    parser.add_argument("--skip-fig10", action="store_true")
    parser.add_argument(
        "--base",
        default="paper-fig10",
        help="base scenario of the throughput benchmark (default paper-fig10, which "
        "diverges at 5.2 s; paper-fig10-calibrated runs the full 10 s)",
    )
    parser.add_argument(
        "--repeats", type=int, default=2, help="interleaved rounds of each executor (best kept)"
    )
    args = parser.parse_args()
    global BASE
    BASE = args.base
    print(f"machine: {os.cpu_count()} cores, load average {_loadavg()}")
    if not args.skip_fig10:
        bench_fig10(args.runs, args.workers, not args.skip_dask, max(1, args.repeats))
    if not args.skip_memory:
        bench_memory(args.big, args.workers)


if __name__ == "__main__":
    main()
