"""What runs inside a worker process: resolve the run function, execute a batch.

Everything here is importable by name so that process pools (fork, forkserver,
spawn) and Dask workers can call it.  The run function is passed either as a
callable or as a ``"module:function"`` / ``"/path/to/file.py:function"`` string
that each worker resolves once and caches, so a worker pays its imports and its
compiled-code loading a single time whatever the number of runs it executes.
"""

from __future__ import annotations

import contextlib
import importlib
import importlib.util
import math
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["DEFAULT_RUN_FN", "resolve_run_fn", "execute_batch", "TRACE_FIELDS"]

#: The run function used when none is given.
DEFAULT_RUN_FN = "uvms:run"
#: Result attributes saved in a trace file, when present.
TRACE_FIELDS = ("t", "q", "qd", "q_ref", "qd_ref", "tau", "k_fuzz")
#: Longest error message kept in the table.
MAX_MESSAGE = 500

_RESOLVED: dict[str, Callable[..., Any]] = {}


def resolve_run_fn(run_fn: str | Callable[..., Any] | None) -> Callable[..., Any]:
    """Return the run function named by ``run_fn``.

    Parameters
    ----------
    run_fn : str, callable or None
        A callable, ``"package.module:function"``, ``"/path/file.py:function"``
        or ``None`` for :data:`DEFAULT_RUN_FN` (``uvms.run``).

    Returns
    -------
    callable
        ``run_fn(base, overrides) -> Result``.

    Raises
    ------
    uvms.errors.ConfigError
        If the name cannot be resolved.
    """
    from uvms.errors import ConfigError

    if callable(run_fn):
        return run_fn
    name = run_fn or DEFAULT_RUN_FN
    if name in _RESOLVED:
        return _RESOLVED[name]
    module_name, sep, attr = name.rpartition(":")
    if not sep or not module_name or not attr:
        raise ConfigError("run_fn", f"bad function name {name!r}", "module:function or file.py:function")
    try:
        if module_name.endswith(".py"):
            path = Path(module_name).resolve()
            mod_key = f"_uvms_sweep_runfn_{abs(hash(str(path)))}"
            module = sys.modules.get(mod_key)
            if module is None:
                spec = importlib.util.spec_from_file_location(mod_key, path)
                if spec is None or spec.loader is None:
                    raise ImportError(f"cannot load {path}")
                module = importlib.util.module_from_spec(spec)
                sys.modules[mod_key] = module
                spec.loader.exec_module(module)
        else:
            module = importlib.import_module(module_name)
        fn: Callable[..., Any] = getattr(module, attr)
    except (ImportError, AttributeError, OSError) as exc:
        raise ConfigError("run_fn", f"cannot load {name!r}: {exc}") from None
    _RESOLVED[name] = fn
    return fn


def _metric_value(value: Any) -> float | None:
    """Metrics are stored as float64 (bools as 0/1, ``None`` as missing)."""
    if value is None:
        return None
    if isinstance(value, (bool, np.bool_)):
        return 1.0 if value else 0.0
    try:
        x = float(value)
    except (TypeError, ValueError):
        return None
    return x


def _trace(result: Any) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    for name in TRACE_FIELDS:
        value = getattr(result, name, None)
        if value is not None:
            out[name] = np.asarray(value)
    names = getattr(result, "names", None)
    if names is not None:
        out["names"] = np.asarray(list(names), dtype=str)
    return out


def execute_batch(
    run_fn: str | Callable[..., Any] | None,
    base: Any,
    runs: Sequence[tuple[int, dict[str, Any], bool]],
    metrics: Sequence[str] | None,
) -> list[tuple[dict[str, Any], dict[str, np.ndarray] | None]]:
    """Execute runs one after the other and return their rows.

    Parameters
    ----------
    run_fn : str, callable or None
        See :func:`resolve_run_fn`.
    base : str or dict
        The base scenario passed to every run.
    runs : sequence of (run_id, overrides, want_trace)
        What to run.
    metrics : sequence of str or None
        Glob patterns of the metrics to keep (``None``: all).

    Returns
    -------
    list of (row, trace)
        ``row`` holds ``run_id``, ``status`` (``"ok"``, ``"diverged"``, ``"error"``),
        ``message``, ``time`` (wall seconds of the call), ``elapsed`` (the
        result's own compute time) and the kept metrics; ``trace`` the arrays of
        the result when asked, else ``None``.
    """
    import fnmatch

    fn = resolve_run_fn(run_fn)
    out: list[tuple[dict[str, Any], dict[str, np.ndarray] | None]] = []
    for run_id, overrides, want_trace in runs:
        t0 = time.perf_counter()
        row: dict[str, Any] = {"run_id": int(run_id)}
        trace = None
        try:
            result = fn(base, overrides)
            flat = result.flat_metrics()
            row["status"] = "diverged" if bool(getattr(result, "diverged", False)) else "ok"
            row["message"] = str(getattr(result, "message", "") or "") if row["status"] != "ok" else ""
            elapsed = getattr(result, "elapsed", None)
            row["elapsed"] = float(elapsed) if elapsed is not None else math.nan
            for key, value in flat.items():
                if metrics is None or any(fnmatch.fnmatchcase(key, p) for p in metrics):
                    row[key] = _metric_value(value)
            if want_trace:
                trace = _trace(result)
        except Exception as exc:  # a failing run is a row, never a failed sweep
            row["status"] = "error"
            row["message"] = f"{type(exc).__name__}: {exc}"[:MAX_MESSAGE]
            row["elapsed"] = math.nan
        row["time"] = time.perf_counter() - t0
        out.append((row, trace))
    return out


def _die_with_parent() -> None:
    """Ask Linux to kill this worker when the driver dies (e.g. ``kill -9``).

    Without it, workers of a killed sweep would wait forever on their task queue.
    Best effort: silently nothing on other platforms.
    """
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes
        import signal

        libc = ctypes.CDLL(None, use_errno=True)
        PR_SET_PDEATHSIG = 1
        libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    except (OSError, AttributeError):  # pragma: no cover
        pass


def init_worker(run_fn: str | Callable[..., Any] | None = None) -> None:
    """Process-pool initializer: single-threaded numerics, run function resolved.

    Several workers share the machine's cores, so BLAS/OpenMP thread pools in
    each would oversubscribe them.  Resolving the run function here pays its
    imports once per worker, before the first batch arrives.

    Parameters
    ----------
    run_fn : str, callable or None
        See :func:`resolve_run_fn`.
    """
    import os

    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    _die_with_parent()
    # A forked worker inherits the driver's handlers; the driver's SIGTERM handler
    # (flush and exit) means nothing here.
    import signal

    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    with contextlib.suppress(Exception):  # reported per run by execute_batch instead
        resolve_run_fn(run_fn)
