"""Executors: where batches of runs are computed.

Both executors offer the same small interface to the sweep driver —
``submit(fn, *args) -> future``, ``wait(futures) -> done``, ``lost(exc)`` telling
whether a failure means the worker died (so the batch is retried), ``restart()``
and ``close()`` — so the driver holds no executor-specific branches.

- :class:`LocalExecutor`: a :class:`concurrent.futures.ProcessPoolExecutor` over
  every local core, no setup.  A worker that dies breaks the whole pool
  (``BrokenProcessPool``); the driver then restarts it and resubmits.
- :class:`DaskExecutor`: a ``distributed.Client`` on an existing scheduler
  (``tcp://HOST:PORT``) or on a ``LocalCluster`` it starts on loopback.  Dask
  reschedules tasks of a dead worker itself and raises ``KilledWorker`` after
  too many deaths.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp
import os
from collections.abc import Callable, Iterable
from concurrent.futures.process import BrokenProcessPool
from typing import Any, cast

from uvms.errors import ConfigError

__all__ = ["LocalExecutor", "DaskExecutor", "make_executor", "cpu_count"]


def cpu_count() -> int:
    """Cores this process may use (affinity-aware)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


#: Most worker processes started on this machine (embedded pool or --dask-local).
MAX_WORKERS = 1024


class LocalExecutor:
    """Process pool on the local machine.

    Parameters
    ----------
    workers : int, optional
        Number of worker processes (default: every usable core).
    """

    name = "local"

    def __init__(self, workers: int | None = None) -> None:
        if workers is not None and (isinstance(workers, bool) or not 1 <= int(workers) <= MAX_WORKERS):
            raise ConfigError("--workers", f"out of range, got {workers}", f"integer in [1, {MAX_WORKERS}]")
        self.n_workers = int(workers) if workers else cpu_count()
        self._pool: cf.ProcessPoolExecutor | None = None
        self.run_fn: Any = None

    def configure(self, run_fn: Any) -> None:
        """Tell the executor which run function its workers will call.

        Parameters
        ----------
        run_fn : str, callable or None
            As accepted by :func:`uvms.sweep.worker.resolve_run_fn`.
        """
        self.run_fn = run_fn

    def start(self) -> None:
        """Start the pool.

        Workers are forked where the platform allows: they inherit the code the
        driver has already imported and compiled (the probe run), so each is warm
        from its first batch, and a user's script is not re-executed in them as
        it would be under spawn/forkserver.  Workers only run
        :func:`uvms.sweep.worker.execute_batch`, never the driver's threads' code.
        """
        from uvms.sweep.worker import init_worker

        methods = mp.get_all_start_methods()
        ctx = mp.get_context("fork" if "fork" in methods else "spawn")
        self._pool = cf.ProcessPoolExecutor(
            max_workers=self.n_workers,
            mp_context=ctx,
            initializer=init_worker,
            initargs=(self.run_fn,),
        )

    def submit(self, fn: Callable[..., Any], *args: Any) -> cf.Future[Any]:
        """Submit ``fn(*args)``.

        Parameters
        ----------
        fn : callable
            Module-level function (picklable by reference).
        *args
            Its arguments.

        Returns
        -------
        concurrent.futures.Future
        """
        assert self._pool is not None
        return self._pool.submit(fn, *args)

    def wait(self, futures: Iterable[cf.Future[Any]], timeout: float | None) -> set[cf.Future[Any]]:
        """Return the futures that are done, waiting at most ``timeout`` s for one.

        Parameters
        ----------
        futures : iterable of futures
            Futures of this executor.
        timeout : float or None
            Longest wait in seconds (``None``: until one is done).

        Returns
        -------
        set
        """
        done, _ = cf.wait(list(futures), timeout=timeout, return_when=cf.FIRST_COMPLETED)
        return set(done)

    @staticmethod
    def lost(exc: BaseException) -> bool:
        """Whether ``exc`` means a worker process died.

        Parameters
        ----------
        exc : BaseException
            What a future raised.

        Returns
        -------
        bool
        """
        return isinstance(exc, BrokenProcessPool)

    @property
    def broken(self) -> bool:
        """Whether the pool can no longer run anything."""
        return self._pool is not None and getattr(self._pool, "_broken", False) is not False

    def restart(self) -> None:
        """Replace a broken pool by a fresh one."""
        self.close()
        self.start()

    def close(self) -> None:
        """Shut the pool down."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def describe(self) -> str:
        """One-line description for progress output."""
        return f"local process pool, {self.n_workers} workers"


class DaskExecutor:
    """Dask distributed client, on an existing scheduler or a loopback LocalCluster.

    Parameters
    ----------
    scheduler : str, optional
        Address ``tcp://HOST:PORT`` of a running scheduler.
    local_workers : int, optional
        Start a ``LocalCluster`` of this many single-threaded worker processes
        bound to 127.0.0.1 (used when ``scheduler`` is not given).
    processes : bool
        For ``local_workers``: workers as processes (default) or threads.
    connect_timeout : float
        Seconds to keep trying to reach ``scheduler``.
    """

    name = "dask"

    def __init__(
        self,
        scheduler: str | None = None,
        local_workers: int | None = None,
        processes: bool = True,
        connect_timeout: float = 20.0,
    ) -> None:
        if scheduler is None and not local_workers:
            raise ConfigError("--dask-local", "give a scheduler address or a worker count >= 1")
        if scheduler is not None and not scheduler.startswith(("tcp://", "tls://", "inproc://", "ucx://")):
            raise ConfigError("--scheduler", f"bad address {scheduler!r}", "tcp://HOST:PORT")
        if local_workers is not None and not 1 <= int(local_workers) <= MAX_WORKERS:
            raise ConfigError(
                "--dask-local", f"out of range, got {local_workers}", f"integer in [1, {MAX_WORKERS}]"
            )
        self.scheduler = scheduler
        self.local_workers = local_workers
        self.processes = processes
        self.connect_timeout = float(connect_timeout)
        self._cluster: Any = None
        self._client: Any = None
        self.n_workers = int(local_workers or 1)

    def start(self) -> None:
        """Connect (and start the local cluster if asked)."""
        try:
            from distributed import Client, LocalCluster
        except ImportError as exc:  # pragma: no cover - distributed is a dependency
            raise ConfigError("--scheduler", f"dask.distributed is not installed: {exc}") from None
        if self.scheduler is not None:
            try:
                self._client = Client(self.scheduler, timeout=f"{self.connect_timeout}s")
            except (OSError, TimeoutError) as exc:
                raise ConfigError("--scheduler", f"cannot connect to {self.scheduler}: {exc}") from None
        else:
            import dask

            # Fork the worker processes from this driver, which has already run one
            # simulation: they start in a fraction of a second with the compiled code
            # loaded, where spawned workers re-import everything and reload it (seconds
            # per worker on a small machine).  Workers Dask restarts later use its default.
            methods = mp.get_all_start_methods()
            method = (
                "fork"
                if ("fork" in methods and self.processes)
                else dask.config.get("distributed.worker.multiprocessing-method")
            )
            with dask.config.set({"distributed.worker.multiprocessing-method": method}):
                self._cluster = LocalCluster(
                    n_workers=int(cast(int, self.local_workers)),  # given without a scheduler (__init__)
                    threads_per_worker=1,
                    processes=self.processes,
                    host="127.0.0.1",
                    protocol="tcp://",
                    dashboard_address=None,
                    silence_logs=40,
                )
            self._client = Client(self._cluster)
        info = self._client.scheduler_info()
        threads = sum(int(w.get("nthreads", 1)) for w in info.get("workers", {}).values())
        self.n_workers = max(1, threads)

    def submit(self, fn: Callable[..., Any], *args: Any) -> Any:
        """Submit ``fn(*args)`` as a task (never deduplicated: ``pure=False``).

        Parameters
        ----------
        fn : callable
            Module-level function (picklable by reference).
        *args
            Its arguments.

        Returns
        -------
        distributed.Future
        """
        return self._client.submit(fn, *args, pure=False)

    def wait(self, futures: Iterable[Any], timeout: float | None) -> set[Any]:
        """Return the futures that are done, waiting at most ``timeout`` s for one.

        Parameters
        ----------
        futures : iterable of futures
            Futures of this executor.
        timeout : float or None
            Longest wait in seconds (``None``: until one is done).

        Returns
        -------
        set
        """
        from distributed import wait
        from distributed.client import TimeoutError as DaskTimeout  # type: ignore[attr-defined]

        futures = list(futures)
        try:
            done, _ = wait(futures, timeout=timeout, return_when="FIRST_COMPLETED")
        except (DaskTimeout, TimeoutError):
            return {f for f in futures if f.done()}
        return set(done)

    @staticmethod
    def lost(exc: BaseException) -> bool:
        """Whether ``exc`` means the task's workers kept dying.

        Parameters
        ----------
        exc : BaseException
            What a future raised.

        Returns
        -------
        bool
        """
        from distributed.scheduler import KilledWorker

        return isinstance(exc, KilledWorker)

    broken = False

    def configure(self, run_fn: Any) -> None:
        """Nothing to do: Dask workers resolve the run function per task.

        Parameters
        ----------
        run_fn : str, callable or None
            Unused.
        """

    def restart(self) -> None:
        """Nothing to do: the scheduler replaces dead workers itself."""

    def close(self) -> None:
        """Close the client (and the local cluster)."""
        if self._client is not None:
            self._client.close()
            self._client = None
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None

    def describe(self) -> str:
        """One-line description for progress output."""
        where = (
            self.scheduler or f"local cluster on 127.0.0.1 ({'processes' if self.processes else 'threads'})"
        )
        return f"dask, {where}, {self.n_workers} workers"


def make_executor(
    workers: int | None = None,
    scheduler: str | None = None,
    dask_local: int | None = None,
    dask_processes: bool = True,
) -> LocalExecutor | DaskExecutor:
    """Choose the executor from the command-line style options.

    Parameters
    ----------
    workers : int, optional
        Local worker processes (embedded executor only).
    scheduler : str, optional
        Dask scheduler address.
    dask_local : int, optional
        Workers of a local Dask cluster.
    dask_processes : bool
        Local Dask workers as processes (else threads).

    Returns
    -------
    LocalExecutor or DaskExecutor
    """
    if scheduler is not None and dask_local is not None:
        raise ConfigError("--scheduler", "give either --scheduler or --dask-local, not both")
    if scheduler is not None or dask_local is not None:
        if workers is not None:
            raise ConfigError("--workers", "applies to the embedded executor only")
        return DaskExecutor(scheduler=scheduler, local_workers=dask_local, processes=dask_processes)
    return LocalExecutor(workers)
