"""Run files, paper-style figures, metrics tables and the reproduction report.

Everything here only *reads* runs: a :class:`uvms.sim.Result` from :func:`uvms.run`,
or a :class:`~uvms.analysis.io.RunData` read back from a run folder.

- ``uvms.analysis.io`` — write a run's ``timeseries.csv``, ``metrics.json`` and
  ``scenario.toml`` (:func:`write_run`) and read them back (:func:`read_run`);
  which coordinates are angles (:func:`is_angular`, from the model registry).
- ``uvms.analysis.plots`` — the panels of the paper's Figs. 9–11 for one run
  (:func:`plot_run`) and overlays of several (:func:`plot_compare`).
- ``uvms.analysis.report`` — side-by-side metrics (:func:`metrics_table`),
  terminal summaries, the time-delay-estimator analysis (:func:`tde_analysis`)
  and the checks of the paper's claims.
- ``uvms.analysis.reproduce`` — ``report.md`` and ``report.html`` of
  ``uvms reproduce`` (:func:`build_report`).

The run metrics themselves are computed by :mod:`uvms.metrics`.  The names below
are imported on first use, so ``import uvms.analysis`` loads neither Matplotlib
nor the models.

>>> from uvms.analysis import read_run, plot_run    # doctest: +SKIP
>>> run = read_run("results/fig10")                  # doctest: +SKIP
>>> plot_run(run, "results/fig10/figures")           # doctest: +SKIP
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

_LAZY = {
    # io: run folders
    "ResultLike": "io",
    "RunData": "io",
    "write_run": "io",
    "read_run": "io",
    "write_timeseries": "io",
    "read_timeseries": "io",
    "prepare_out_dir": "io",
    "dumps_toml": "io",
    "package_versions": "io",
    "is_angular": "io",
    "angular_flags": "io",
    # plots: figures
    "plot_run": "plots",
    "plot_compare": "plots",
    "run_figures": "plots",
    "save_figure": "plots",
    "has_fuzzy": "plots",
    # report: tables and analyses
    "metrics_table": "report",
    "summary": "report",
    "status": "report",
    "tracks": "report",
    "tde_analysis": "report",
    "tde_along_run": "report",
    "m_bar_matrix": "report",
    "model_for": "report",
    # reproduce: the reproduction report
    "build_report": "reproduce",
    "REPRODUCE_RUNS": "reproduce",
    "L_ABLATION": "reproduce",
    "CLAIMS": "reproduce",
}

__all__ = sorted(_LAZY)


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'uvms.analysis' has no attribute {name!r}")
    return getattr(import_module(f"uvms.analysis.{module}"), name)


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
