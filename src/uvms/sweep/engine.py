"""The sweep driver: plan runs, feed an executor, stream rows to disk.

The driver never holds more than a bounded window of in-flight batches and one
buffer of rows, so memory stays flat whatever the number of runs: run plans are
made from the run id when a batch is submitted, rows leave for a Parquet part as
soon as the buffer fills, and traces are written as they arrive.
"""

from __future__ import annotations

import contextlib
import fnmatch
import math
import os
import sys
import tempfile
import time
from collections import Counter, deque
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from uvms.errors import ConfigError
from uvms.sweep.executors import DaskExecutor, LocalExecutor, make_executor
from uvms.sweep.spec import MAX_RUNS, Loader, RunPlan, SweepSpec, load_spec
from uvms.sweep.store import PartWriter, SweepStore, warn
from uvms.sweep.worker import execute_batch, resolve_run_fn

__all__ = ["run_sweep", "sweep", "SweepSummary", "default_loader"]

#: Aim for batches of about this many seconds of work (amortises task overhead).
TARGET_BATCH_SECONDS = 0.25
#: Never put more runs than this in one batch.
MAX_BATCH = 256
#: Batches in flight per worker (one running, one queued).
WINDOW_PER_WORKER = 2
#: Bounds of the options ``--chunk-rows`` and ``--max-retries``.
MAX_CHUNK_ROWS = 1_000_000
MAX_RETRIES = 100


def default_loader() -> Loader:
    """Return the scenario loader used to check specs.

    Returns
    -------
    callable
        ``loader(base, overrides) -> dict`` built on :func:`uvms.scenarios.load`.
    """
    from uvms import scenarios

    def loader(base: Any, overrides: dict[str, Any]) -> Mapping[str, Any]:
        return scenarios.load(base, overrides).to_dict()

    return loader


@dataclass
class SweepSummary:
    """What a call of :func:`run_sweep` did.

    Parameters
    ----------
    out : pathlib.Path
        Output folder.
    n_runs : int
        Runs in the spec.
    already_done : int
        Runs found finished on disk before this call (``--resume``).
    ran : int
        Runs finished by this call.
    counts : dict
        Status -> number of rows in the whole table.
    wall : float
        Seconds of this call.
    executor : str
        Description of the executor.
    retried : int
        Runs resubmitted because their worker died.
    set_aside : list of (path, new path, reason)
        Unreadable parts renamed by ``--resume`` (their runs were run again).
    """

    out: Path
    n_runs: int
    already_done: int
    ran: int
    counts: dict[str, int] = field(default_factory=dict)
    wall: float = 0.0
    executor: str = ""
    retried: int = 0
    set_aside: list[tuple[Path, Path, str]] = field(default_factory=list)

    def line(self) -> str:
        """One-line human summary."""
        counts = ", ".join(f"{k} {v}" for k, v in sorted(self.counts.items()))
        return (
            f"{self.ran} runs in {self.wall:.1f} s on {self.executor}; table {self.out}: "
            f"{sum(self.counts.values())}/{self.n_runs} runs ({counts or 'none'})"
        )


def _auto_batch(probe_seconds: float, n_missing: int, n_workers: int) -> int:
    by_time = int(TARGET_BATCH_SECONDS / max(probe_seconds, 1e-5))
    by_balance = math.ceil(n_missing / max(1, n_workers * 4))
    return max(1, min(MAX_BATCH, by_time, by_balance))


class _Driver:
    """State of one sweep execution (see :func:`run_sweep`)."""

    def __init__(
        self, spec: SweepSpec, store: SweepStore, writer: PartWriter, run_fn: Any, max_retries: int
    ) -> None:
        self.spec = spec
        self.store = store
        self.writer = writer
        self.run_fn = run_fn
        self.max_retries = max_retries
        self.traces = set(spec.traces)
        self.failures: dict[int, int] = {}  # run id -> executions lost with their worker
        self.charged: dict[int, int] = {}  # run id -> losses while running alone
        self.suspects: deque[int] = deque()  # lost runs, to be run alone
        self.requeue: deque[int] = deque()  # never started (pool broke before they ran)
        self.retried = 0
        self.ran = 0

    def payload(self, plans: list[RunPlan]) -> list[tuple[int, dict[str, Any], bool]]:
        return [(p.run_id, p.overrides, p.run_id in self.traces) for p in plans]

    def accept(
        self, plans: list[RunPlan], results: list[tuple[dict[str, Any], Any]], completed: bool = True
    ) -> None:
        """Merge worker rows with the recorded parameters and buffer them."""
        by_id = {p.run_id: p for p in plans}
        rows = []
        for row, trace in results:
            plan = by_id[row["run_id"]]
            row.update(plan.params)
            row["seed"] = plan.seed
            row["attempts"] = self.failures.get(plan.run_id, 0) + (1 if completed else 0)
            if trace:
                self.store.write_trace(plan.run_id, trace)
            rows.append(row)
        self.writer.add(rows)
        self.ran += len(rows)

    def error_rows(self, plans: list[RunPlan], message: str, completed: bool = True) -> None:
        """Record runs that could not be computed at all."""
        rows = [
            {"run_id": p.run_id, "status": "error", "message": message, "time": math.nan, "elapsed": math.nan}
            for p in plans
        ]
        self.accept(plans, [(r, None) for r in rows], completed=completed)

    def worker_lost(self, plans: list[RunPlan], exc: BaseException, alone: bool) -> None:
        """Handle runs whose worker died.

        A worker's death cannot be blamed on one run of a batch, nor, with a
        process pool, on one batch among those in flight.  So lost runs become
        suspects, each later run alone with nothing else in flight; only a death
        while alone counts against the run, up to ``max_retries`` retries.
        """
        for p in plans:
            self.failures[p.run_id] = self.failures.get(p.run_id, 0) + 1
            if not alone:
                self.suspects.append(p.run_id)
                self.retried += 1
                continue
            charged = self.charged[p.run_id] = self.charged.get(p.run_id, 0) + 1
            if charged > self.max_retries:
                n = self.failures[p.run_id]
                self.error_rows(
                    [p],
                    f"worker lost in {n} attempts (last: {type(exc).__name__}: {exc})"[:500],
                    completed=False,
                )
            else:
                self.suspects.appendleft(p.run_id)
                self.retried += 1


def _probe(driver: _Driver, run_id: int) -> float:
    """Run one run in this process: warms compiled code and checks metric names.

    Returns the run's wall time, used to size batches.
    """
    spec = driver.spec
    plan = spec.plan(run_id)
    [(row, trace)] = execute_batch(driver.run_fn, spec.base, driver.payload([plan]), None)
    if row["status"] != "error" and spec.metrics is not None:
        names = [k for k in row if k not in ("run_id", "status", "message", "time", "elapsed")]
        for i, pattern in enumerate(spec.metrics):
            if not any(fnmatch.fnmatchcase(n, pattern) for n in names):
                shown = ", ".join(sorted(names)[:40])
                raise ConfigError(f"metrics[{i}]", f"no metric matches {pattern!r}", shown)
    kept = {
        k: v
        for k, v in row.items()
        if k in ("run_id", "status", "message", "time", "elapsed") or spec.keeps_metric(k)
    }
    driver.accept([plan], [(kept, trace)])
    return float(row["time"])


def _missing(spec: SweepSpec, done: np.ndarray) -> np.ndarray:
    all_ids = np.arange(spec.n_runs, dtype=np.int64)
    if done.size == 0:
        return all_ids
    return np.setdiff1d(all_ids, done, assume_unique=True)


def run_sweep(
    spec: str | os.PathLike[str] | Mapping[str, Any] | SweepSpec,
    out: str | os.PathLike[str],
    *,
    run_fn: str | Callable[..., Any] | None = None,
    loader: Loader | None | str = "auto",
    workers: int | None = None,
    scheduler: str | None = None,
    dask_local: int | None = None,
    dask_processes: bool = True,
    resume: bool = False,
    batch_size: int | None = None,
    chunk_rows: int = 1000,
    flush_seconds: float = 10.0,
    max_retries: int = 3,
    progress: bool = False,
    executor: LocalExecutor | DaskExecutor | None = None,
) -> SweepSummary:
    """Run a sweep into an output folder (the engine behind ``uvms sweep run``).

    Parameters
    ----------
    spec : str, path, dict or SweepSpec
        The sweep spec (validated completely before any run).
    out : str or path
        Output folder: ``manifest.json``, ``part-*.parquet``, ``traces/``.
    run_fn : str or callable, optional
        ``run_fn(base, overrides) -> Result``; default ``uvms.run``.  A
        ``"module:function"`` or ``"file.py:function"`` string is resolved in
        each worker.
    loader : callable, None or "auto"
        Scenario loader used to check the spec (see :func:`load_spec`); ``"auto"``
        uses :func:`uvms.scenarios.load` with the default run function, none otherwise.
    workers : int, optional
        Worker processes of the embedded executor (default: every core).
    scheduler : str, optional
        Address of a Dask scheduler to run on instead.
    dask_local : int, optional
        Start a loopback Dask ``LocalCluster`` of this many workers instead.
    dask_processes : bool
        Local Dask workers as processes (default) or threads.
    resume : bool
        Continue the sweep already in ``out`` (same spec) instead of refusing.
    batch_size : int, optional
        Runs per task (default: sized from a probe run to about 0.25 s of work).
    chunk_rows : int
        Rows per Parquet part.
    flush_seconds : float
        Write a part at least this often while runs finish.
    max_retries : int
        Retries of a run that killed its worker while running alone, before it is
        recorded as an error (runs lost alongside others are retried alone first).
    progress : bool
        Show a progress bar on stderr.
    executor : LocalExecutor or DaskExecutor, optional
        A ready executor object (overrides ``workers``/``scheduler``/``dask_local``).

    Returns
    -------
    SweepSummary

    Raises
    ------
    ConfigError
        For a bad spec or options, before any run starts.
    """
    t_start = time.perf_counter()
    if loader == "auto":
        loader = default_loader() if run_fn is None else None
    spec = load_spec(spec, loader=loader)  # type: ignore[arg-type]
    for name, value, low, high in (
        ("chunk_rows", chunk_rows, 1, MAX_CHUNK_ROWS),
        ("max_retries", max_retries, 0, MAX_RETRIES),
    ):
        if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
            raise ConfigError(name, f"out of range, got {value!r}", f"integer in [{low}, {high}]")
    if batch_size is not None and (
        isinstance(batch_size, bool) or not isinstance(batch_size, int) or not 1 <= batch_size <= MAX_RUNS
    ):
        raise ConfigError("batch_size", f"out of range, got {batch_size!r}", f"integer in [1, {MAX_RUNS}]")
    if (
        isinstance(flush_seconds, bool)
        or not isinstance(flush_seconds, (int, float))
        or not flush_seconds >= 0
    ):  # nan too
        raise ConfigError(
            "flush_seconds",
            f"out of range, got {flush_seconds!r}",
            "seconds >= 0; inf writes parts by --chunk-rows only",
        )
    resolve_run_fn(run_fn)  # fail now, in one line, if the name is wrong
    ex = executor or make_executor(
        workers=workers, scheduler=scheduler, dask_local=dask_local, dask_processes=dask_processes
    )
    store = SweepStore(out)
    if store.folder.exists() and not store.folder.is_dir():
        raise ConfigError("--out", f"{out} is a file, not a folder")
    digest = spec.digest()
    set_aside: list[tuple[Path, Path, str]] = []
    if store.exists():
        if not resume:
            raise ConfigError(
                "--out", f"{out} already holds a sweep", "--resume to continue it, or a new folder"
            )
        manifest = store.manifest()  # FileFormatError for a damaged or foreign manifest
        if manifest["spec_digest"] != digest or manifest["n_runs"] != spec.n_runs:
            raise ConfigError(
                "--resume",
                f"the spec differs from the one that started {out}",
                "the same spec, or a new folder",
            )
        # Every check has passed: now (and only now) set damaged parts aside, so that
        # their runs count as missing and run again.
        for part, reason in store.damaged_parts(spec.n_runs):
            try:
                moved = store.set_aside(part)
            except OSError as exc:
                raise ConfigError(
                    "--resume", f"cannot set aside the unreadable part {part}: {exc.strerror or exc}"
                ) from None
            warn(f"{part}: unreadable part set aside as {moved.name} ({reason})")
            set_aside.append((part, moved, reason))
    elif store.parts():
        raise ConfigError("--out", f"{out} holds sweep parts but no manifest", "an empty or new folder")
    created = not store.exists()
    store.clean_temporaries()
    done = store.finished_ids()
    grid_cols = [a.column for a in spec.grid]
    try:
        store.write_manifest(
            spec.to_dict(),
            digest,
            spec.n_runs,
            spec.param_columns,
            grid_cols,
            complete=False,
            executor=ex.describe(),
        )
    except OSError as exc:
        raise ConfigError("--out", f"cannot write to {out}: {exc.strerror or exc}") from None
    writer = PartWriter(store, spec.param_columns, chunk_rows=chunk_rows, flush_seconds=flush_seconds)
    driver = _Driver(spec, store, writer, run_fn, max_retries)
    missing = _missing(spec, done)
    started = False
    try:
        if missing.size:
            probe_time = _probe(driver, int(missing[0]))
            missing = missing[1:]
        else:
            probe_time = 0.0
        if missing.size:
            ex.configure(run_fn)
            ex.start()
            started = True
            _drive(
                driver, ex, iter(missing.tolist()), batch_size, probe_time, progress, int(missing.size) + 1
            )
        writer.flush()
    except BaseException:
        writer.flush()  # keep every finished run, whatever stopped us
        if created and not store.parts():
            store.manifest_path.unlink(missing_ok=True)  # nothing ran: leave no sweep behind
        raise
    finally:
        if started:
            ex.close()
    statuses = store.read(["run_id", "status"])
    counts = {str(k): int(v) for k, v in Counter(statuses["status"]).items()}
    complete = len(statuses) == spec.n_runs
    wall = time.perf_counter() - t_start
    store.write_manifest(
        spec.to_dict(),
        digest,
        spec.n_runs,
        spec.param_columns,
        grid_cols,
        complete=complete,
        counts=counts,
        executor=ex.describe(),
        last_wall_seconds=round(wall, 3),
    )
    return SweepSummary(
        out=Path(out),
        n_runs=spec.n_runs,
        already_done=int(done.size),
        ran=driver.ran,
        counts=counts,
        wall=wall,
        executor=ex.describe(),
        retried=driver.retried,
        set_aside=set_aside,
    )


def _drive(
    driver: _Driver,
    ex: Any,
    pending: Iterator[int],
    fixed_batch: int | None,
    probe_time: float,
    progress: bool,
    total: int,
) -> None:
    """Keep the executor busy until every pending run has a row.

    Without ``fixed_batch``, the batch size follows the mean wall time of the runs
    finished by the workers (the probe run's at first, which may include loading
    compiled code: an underestimate of the batch size, corrected by the first results).
    """
    from tqdm import tqdm

    spec = driver.spec
    window = max(2, WINDOW_PER_WORKER * ex.n_workers)
    in_flight: dict[Any, tuple[list[RunPlan], bool]] = {}
    bar = tqdm(
        total=total,
        initial=driver.ran,
        unit="run",
        disable=not progress,
        file=sys.stderr,
        smoothing=0.1,
        dynamic_ncols=True,
    )
    exhausted = False
    timed_sum, timed_n = 0.0, 0  # the probe's time may include loading code: not averaged in
    remaining = total
    batch_size = fixed_batch or _auto_batch(probe_time, remaining, ex.n_workers)
    try:
        while True:
            while len(in_flight) < window:
                alone = False
                if driver.suspects:
                    if in_flight:
                        break  # a suspect runs alone: let the others drain first
                    ids, alone = [driver.suspects.popleft()], True
                elif driver.requeue:
                    ids = [driver.requeue.popleft() for _ in range(min(batch_size, len(driver.requeue)))]
                elif not exhausted:
                    ids = []
                    for rid in pending:
                        ids.append(rid)
                        if len(ids) >= batch_size:
                            break
                    if len(ids) < batch_size:
                        exhausted = True
                    if not ids:
                        break
                else:
                    break
                plans = [spec.plan(r) for r in ids]
                try:
                    fut = ex.submit(
                        execute_batch, driver.run_fn, spec.base, driver.payload(plans), spec.metrics
                    )
                except Exception as exc:
                    if not ex.lost(exc):
                        raise
                    # The pool broke under us: these runs never started, so they are
                    # not suspects; they go back to the queue.
                    (driver.suspects if alone else driver.requeue).extendleft(reversed(ids))
                    break
                in_flight[fut] = (plans, alone)
                if alone:
                    break
            if not in_flight:
                if ex.broken:
                    ex.restart()
                    continue
                if driver.suspects or driver.requeue or not exhausted:
                    continue
                break
            finished = ex.wait(in_flight.keys(), timeout=1.0)
            lost: list[tuple[list[RunPlan], BaseException, bool]] = []
            before = driver.ran
            for fut in finished:
                plans, alone = in_flight.pop(fut)
                try:
                    results = fut.result()
                except BaseException as exc:  # noqa: BLE001 - classified below
                    if ex.lost(exc):
                        lost.append((plans, exc, alone))
                    elif isinstance(exc, (KeyboardInterrupt, SystemExit)):
                        raise
                    else:  # the batch itself failed (e.g. results not transferable)
                        driver.error_rows(plans, f"{type(exc).__name__}: {exc}"[:500])
                    continue
                driver.accept(plans, results)
                remaining -= len(results)
                if fixed_batch is None:
                    for row, _ in results:
                        if math.isfinite(row.get("time", math.nan)):
                            timed_sum += row["time"]
                            timed_n += 1
                    if timed_n:
                        batch_size = _auto_batch(timed_sum / timed_n, remaining, ex.n_workers)
            if ex.broken:
                # Every future of a broken pool fails; collect them now and start afresh.
                from concurrent.futures.process import BrokenProcessPool

                for plans, alone in in_flight.values():
                    lost.append((plans, BrokenProcessPool("a worker process died"), alone))
                in_flight.clear()
                ex.restart()
            for plans, failure, alone in lost:
                driver.worker_lost(plans, failure, alone)
            driver.writer.tick()
            bar.update(driver.ran - before)
    finally:
        bar.close()
        for fut in in_flight:
            with contextlib.suppress(Exception):  # best effort on the way out
                fut.cancel()


def sweep(
    spec: str | os.PathLike[str] | Mapping[str, Any] | SweepSpec,
    out: str | os.PathLike[str] | None = None,
    **options: Any,
) -> pd.DataFrame:
    """Run a sweep and return its table (the Python API ``uvms.sweep``).

    Parameters
    ----------
    spec : str, path, dict or SweepSpec
        The sweep spec: a TOML file or a dict of the same shape (see
        ``uvms.sweep.spec``).
    out : str or path, optional
        Keep the Parquet dataset there (default: a temporary folder, deleted).
    **options
        Passed to :func:`run_sweep` (``workers``, ``scheduler``, ``dask_local``,
        ``resume``, ``run_fn``, ``progress``…).

    Returns
    -------
    pandas.DataFrame
        One row per run sorted by ``run_id``: ``run_id``, ``status`` (``ok``,
        ``diverged``, ``error``), ``message``, ``seed``, ``attempts``, ``time``
        (wall s), ``elapsed`` (the run's own compute s), the parameter columns and
        the kept metrics (float64; booleans as 0/1).
    """
    if out is not None:
        run_sweep(spec, out, **options)
        return SweepStore(out).read()
    with tempfile.TemporaryDirectory(prefix="uvms-sweep-") as tmp:
        run_sweep(spec, tmp, **options)
        return SweepStore(tmp).read()
