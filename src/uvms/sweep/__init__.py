"""Monte Carlo and grid sweeps over scenarios.

A sweep spec (TOML or dict, see ``uvms.sweep.spec``) names a base scenario,
grids and random distributions over any scenario value, and the metrics to keep.
Each run is ``uvms.run(base, overrides)`` with its own seed derived from the
spec, so the table is the same bit for bit whatever executor runs it: the
embedded process pool (every local core, the default) or a Dask cluster.
Rows stream to a Parquet dataset as runs finish; an interrupted sweep resumes.

- :func:`~uvms.sweep.sweep` — run a sweep, return a :class:`pandas.DataFrame`;
- :func:`~uvms.sweep.run_sweep` — run a sweep into a folder (``uvms sweep run``);
- :func:`~uvms.sweep.load_spec` — read and validate a spec without running it (with
  :func:`~uvms.sweep.default_loader`, against the scenarios too);
- :func:`~uvms.sweep.read_results` — read a sweep folder's table;
- :func:`~uvms.sweep.make_report` — statistics and plots of a sweep folder (``uvms sweep report``).
"""

from __future__ import annotations

import sys as _sys
import types as _types
from typing import Any

from uvms.sweep.engine import SweepSummary, default_loader, run_sweep, sweep
from uvms.sweep.report import make_report, metric_stats
from uvms.sweep.spec import SweepSpec, load_spec
from uvms.sweep.store import read_results

__all__ = [
    "sweep",
    "run_sweep",
    "load_spec",
    "default_loader",
    "read_results",
    "make_report",
    "metric_stats",
    "SweepSpec",
    "SweepSummary",
]


class _CallableModule(_types.ModuleType):
    """This package, callable as :func:`sweep`.

    ``uvms.sweep`` is both this sub-package and the API function: once the
    sub-package is imported, Python binds the attribute ``uvms.sweep`` to the
    module, hiding the lazily exported function.  Making the module callable
    keeps ``uvms.sweep(spec)`` working either way.
    """

    def __call__(self, spec: Any, out: Any = None, **options: Any) -> Any:
        return sweep(spec, out, **options)


_sys.modules[__name__].__class__ = _CallableModule
