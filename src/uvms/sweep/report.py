"""Summaries of a finished (or partial) sweep: statistics and plots.

``make_report(DIR)`` reads the sweep's table and writes, into ``DIR/report/``:

- ``stats.csv`` and ``stats.md``: per metric, over the runs with status ``ok``,
  the count, mean, standard deviation, min, p5, p50, p95 and max;
- ``status.csv``: number of runs per status;
- ``histograms.png``: one histogram per metric;
- ``vs_<parameter>.png``: each metric against each numeric varied parameter
  (points, and the median per value for grid parameters);
- ``success_map.png`` / ``success.csv``: the fraction of successful runs over
  the first two grid axes (e.g. the stability region over ``M̄`` scale × ``L``),
  or along the only grid axis.  Success is status ``ok`` plus, optionally,
  conditions such as ``rmse_after_transient_x<=0.05``.

Plots only read the table, with Matplotlib's non-interactive Agg backend.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from uvms.analysis.io import prepare_out_dir
from uvms.errors import ConfigError
from uvms.fileio import atomic_path, write_text_atomic
from uvms.sweep.store import FIXED_COLUMNS, SweepStore, read_manifest, warn

__all__ = ["metric_stats", "make_report", "parse_success", "success_mask", "Report"]

STAT_COLUMNS = ("count", "mean", "std", "min", "p5", "p50", "p95", "max")
_COND_RE = re.compile(r"^\s*([^<>=!\s]+)\s*(<=|>=|<|>|==|!=)\s*([^\s<>=!][^\s]*)?\s*$")
#: Most metrics drawn in one figure.
MAX_PANELS = 16


def metric_stats(df: pd.DataFrame, metrics: Sequence[str]) -> pd.DataFrame:
    """Mean, spread and percentiles of each metric.

    Parameters
    ----------
    df : pandas.DataFrame
        Rows to summarise (typically the ``ok`` runs).
    metrics : sequence of str
        Metric columns.

    Returns
    -------
    pandas.DataFrame
        Index: metric; columns ``STAT_COLUMNS``.  Missing values (NaN) are
        left out; a metric with no value has count 0 and NaN statistics.
    """
    rows = []
    for m in metrics:
        x = pd.to_numeric(df[m], errors="coerce").to_numpy(dtype=float) if m in df else np.array([])
        x = x[np.isfinite(x)]
        if x.size:
            p5, p50, p95 = np.percentile(x, [5, 50, 95])
            rows.append(
                [x.size, x.mean(), x.std(ddof=1) if x.size > 1 else 0.0, x.min(), p5, p50, p95, x.max()]
            )
        else:
            rows.append([0] + [math.nan] * (len(STAT_COLUMNS) - 1))
    out = pd.DataFrame(rows, index=pd.Index(list(metrics), name="metric"), columns=list(STAT_COLUMNS))
    out["count"] = out["count"].astype(int)
    return out


def parse_success(text: str | None) -> list[tuple[str, str, float]]:
    """Parse success conditions such as ``"rmse_after_transient_x<=0.05,rmse_after_transient_z<0.1"``.

    Parameters
    ----------
    text : str or None
        Comma-separated ``METRIC OP NUMBER`` conditions (``<=``, ``<``, ``>=``,
        ``>``, ``==``, ``!=``); ``None`` or empty for none.

    Returns
    -------
    list of (metric, op, value)
    """
    if not text:
        return []
    out = []
    for part in text.split(","):
        m = _COND_RE.match(part)
        if not m:
            raise ConfigError(
                "--success", f"bad condition {part.strip()!r}", "METRIC<=NUMBER, comma-separated"
            )
        if m.group(3) is None:
            raise ConfigError(
                "--success", f"no number after {m.group(1)}{m.group(2)}", "METRIC<=NUMBER, comma-separated"
            )
        try:
            value = float(m.group(3))
        except ValueError:
            raise ConfigError("--success", f"not a number: {m.group(3)!r}") from None
        if not math.isfinite(value):
            raise ConfigError("--success", f"threshold of {m.group(1)} is {value}", "a finite number")
        out.append((m.group(1), m.group(2), value))
    return out


def success_mask(df: pd.DataFrame, conditions: Sequence[tuple[str, str, float]]) -> np.ndarray:
    """Which rows succeeded: status ``ok`` and every condition true.

    Parameters
    ----------
    df : pandas.DataFrame
        The sweep table.
    conditions : sequence of (metric, op, value)
        From ``parse_success``.

    Returns
    -------
    numpy.ndarray of bool
    """
    ok = (df["status"] == "ok").to_numpy().copy()
    for metric, op, value in conditions:
        if metric not in df:
            raise ConfigError("--success", f"unknown metric {metric!r}")
        x = pd.to_numeric(df[metric], errors="coerce").to_numpy(dtype=float)
        with np.errstate(invalid="ignore"):
            cmp = {
                "<=": x <= value,
                "<": x < value,
                ">=": x >= value,
                ">": x > value,
                "==": x == value,
                "!=": x != value,
            }[op]
        ok &= cmp & np.isfinite(x)
    return ok


@dataclass
class Report:
    """What :func:`make_report` produced.

    Parameters
    ----------
    folder : pathlib.Path
        Where the files are.
    stats : pandas.DataFrame
        The statistics table.
    counts : dict
        Status -> runs.
    n_runs : int
        Runs in the spec.
    files : list of pathlib.Path
        Files written.
    success_map : pandas.DataFrame or None
        Success fraction over the grid, when there is a grid.
    damaged : list of (path, reason)
        Unreadable parts left out (each also named by a warning line on stderr).
    """

    folder: Path
    stats: pd.DataFrame
    counts: dict[str, int]
    n_runs: int
    files: list[Path] = field(default_factory=list)
    success_map: pd.DataFrame | None = None
    damaged: list[tuple[Path, str]] = field(default_factory=list)

    def text(self) -> str:
        """The summary printed by ``uvms sweep report``."""
        done = sum(self.counts.values())
        counts = ", ".join(f"{k} {v}" for k, v in sorted(self.counts.items()))
        left_out = f"; {len(self.damaged)} unreadable parts left out" if self.damaged else ""
        lines = [f"{done}/{self.n_runs} runs ({counts}{left_out}); statistics over ok runs:"]
        lines.append(_text_table(self.stats))
        if self.success_map is not None:
            lines.append("success fraction:")
            lines.append(self.success_map.to_string(float_format=lambda v: f"{v:.2f}"))
        lines.append(f"report files in {self.folder}")
        return "\n".join(lines)


def _fmt(v: Any) -> str:
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    try:
        x = float(v)
    except (TypeError, ValueError):
        return str(v)
    return "nan" if not math.isfinite(x) else f"{x:.4g}"


def _text_table(stats: pd.DataFrame) -> str:
    header = ["metric", *stats.columns]
    body = [
        [str(i), *(_fmt(v) for v in row)]
        for i, row in zip(stats.index, stats.to_numpy(dtype=object), strict=True)
    ]
    widths = [max(len(r[j]) for r in [header, *body]) for j in range(len(header))]

    def fmt(r: list[str]) -> str:
        return "  ".join(
            c.rjust(w) if j else c.ljust(w) for j, (c, w) in enumerate(zip(r, widths, strict=True))
        )

    return "\n".join([fmt(header), *(fmt(r) for r in body)])


def _markdown_table(stats: pd.DataFrame) -> str:
    header = ["metric", *stats.columns]
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join(["---"] + ["---:"] * len(stats.columns)) + "|"]
    for i, row in zip(stats.index, stats.to_numpy(dtype=object), strict=True):
        lines.append("| " + " | ".join([str(i), *(_fmt(v) for v in row)]) + " |")
    return "\n".join(lines) + "\n"


def _save_fig(fig: Any, path: Path) -> None:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)


def _is_numeric(series: pd.Series) -> bool:
    return pd.api.types.is_numeric_dtype(series) and not pd.api.types.is_bool_dtype(series)


def _safe_name(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name)


def _panels(n: int) -> tuple[int, int]:
    cols = min(4, n)
    return math.ceil(n / cols), cols


def make_report(
    folder: str | os.PathLike[str],
    out: str | os.PathLike[str] | None = None,
    *,
    metrics: Sequence[str] | None = None,
    success: str | None = None,
    x: str | None = None,
    y: str | None = None,
    plots: bool = True,
) -> Report:
    """Write statistics and plots of a sweep folder.

    Parameters
    ----------
    folder : str or path
        The sweep's output folder.
    out : str or path, optional
        Where to write (default ``folder/report``).
    metrics : sequence of str, optional
        Metric names or glob patterns to summarise (default: all).
    success : str, optional
        Extra success conditions, see ``parse_success``.
    x, y : str, optional
        Parameter columns of the success map (default: the first two grid axes).
    plots : bool
        Draw the PNG figures (statistics are always written).

    Returns
    -------
    Report
    """
    import fnmatch

    folder = Path(folder)
    manifest = read_manifest(folder)
    store = SweepStore(folder)
    damaged: list[tuple[Path, str]] = []
    df = store.read(damaged=damaged)
    for part, reason in damaged:
        warn(
            f"{part}: unreadable part left out of the report ({reason}; `uvms sweep run SPEC --out "
            f"{folder} --resume` sets it aside and reruns its runs)"
        )
    if damaged and len(damaged) == len(store.parts()):
        raise ConfigError(
            str(folder),
            f"no readable part ({len(damaged)} unreadable)",
            "a sweep with at least one readable part; --resume reruns the runs",
        )
    params = [c for c in manifest.get("param_columns", []) if c in df]
    grid_cols = [c for c in manifest.get("grid_columns", []) if c in df]
    all_metrics = [c for c in df.columns if c not in FIXED_COLUMNS and c not in params]
    if metrics:
        chosen = [m for m in all_metrics if any(fnmatch.fnmatchcase(m, p) for p in metrics)]
        if not chosen:
            raise ConfigError(
                "--metrics", f"no metric matches {', '.join(metrics)}", ", ".join(all_metrics[:30])
            )
    else:
        chosen = all_metrics
    conditions = parse_success(success)
    for metric, _, _ in conditions:
        if metric not in all_metrics:
            raise ConfigError("--success", f"unknown metric {metric!r}", ", ".join(all_metrics[:30]))
    for name, col in (("--x", x), ("--y", y)):
        if col is not None and col not in params:
            raise ConfigError(name, f"not a varied parameter: {col!r}", ", ".join(params) or "none")
    dest = (
        prepare_out_dir(out, "--report-dir")
        if out is not None
        else prepare_out_dir(folder / "report", "--report-dir")
    )
    ok = df[df["status"] == "ok"] if len(df) else df
    stats = metric_stats(ok, chosen)
    counts = {str(k): int(v) for k, v in df["status"].value_counts().items()} if len(df) else {}
    files: list[Path] = []
    write_text_atomic(dest / "stats.csv", stats.to_csv())
    write_text_atomic(
        dest / "stats.md",
        f"# Sweep statistics\n\n{sum(counts.values())}/{manifest['n_runs']} runs "
        f"({', '.join(f'{k} {v}' for k, v in sorted(counts.items()))}); statistics over `ok` runs.\n\n"
        + _markdown_table(stats),
    )
    write_text_atomic(
        dest / "status.csv", "status,runs\n" + "".join(f"{k},{v}\n" for k, v in sorted(counts.items()))
    )
    files += [dest / "stats.csv", dest / "stats.md", dest / "status.csv"]
    axes = [c for c in (x, y) if c is not None] or grid_cols[:2]
    smap = None
    if len(df) and axes:
        mask = success_mask(df, conditions)
        table = pd.DataFrame({a: df[a] for a in axes}).assign(success=mask.astype(float))
        if len(axes) >= 2:
            smap = table.pivot_table(index=axes[1], columns=axes[0], values="success", aggfunc="mean")
        else:
            smap = table.groupby(axes[0])["success"].mean().to_frame().T
        write_text_atomic(dest / "success.csv", smap.to_csv())
        files.append(dest / "success.csv")
    if plots and len(df):
        files += _plots(df, ok, chosen, params, grid_cols, smap, axes, conditions, dest)
    return Report(
        folder=dest,
        stats=stats,
        counts=counts,
        n_runs=int(manifest["n_runs"]),
        files=files,
        success_map=smap,
        damaged=damaged,
    )


def _plots(
    df: pd.DataFrame,
    ok: pd.DataFrame,
    metrics: list[str],
    params: list[str],
    grid_cols: list[str],
    smap: pd.DataFrame | None,
    axes: list[str],
    conditions: Sequence[tuple[str, str, float]],
    dest: Path,
) -> list[Path]:
    # Figures without pyplot: no backend is chosen or switched, so a caller's (a notebook's
    # inline backend, an interactive session) is left alone.
    from matplotlib.figure import Figure

    files: list[Path] = []
    shown = (
        [m for m in metrics if pd.to_numeric(ok[m], errors="coerce").notna().any()][:MAX_PANELS]
        if len(ok)
        else []
    )
    if shown:
        rows, cols = _panels(len(shown))
        fig = Figure(figsize=(3.6 * cols, 2.8 * rows))
        axs = fig.subplots(rows, cols, squeeze=False)
        for ax, m in zip(axs.flat, shown, strict=False):
            v = pd.to_numeric(ok[m], errors="coerce").to_numpy(dtype=float)
            v = v[np.isfinite(v)]
            ax.hist(v, bins=min(50, max(5, int(np.sqrt(v.size)))), color="tab:blue", alpha=0.8)
            ax.set_title(m, fontsize=9)
            ax.tick_params(labelsize=7)
        for ax in list(axs.flat)[len(shown) :]:
            ax.set_visible(False)
        fig.suptitle(f"Metrics over {len(ok)} ok runs", fontsize=10)
        fig.tight_layout()
        _save_fig(fig, dest / "histograms.png")
        files.append(dest / "histograms.png")
    for p in params:
        if not _is_numeric(df[p]) or not shown:
            continue
        rows, cols = _panels(len(shown))
        fig = Figure(figsize=(3.6 * cols, 2.8 * rows))
        axs = fig.subplots(rows, cols, squeeze=False)
        xv = ok[p].to_numpy(dtype=float)
        finite = xv[np.isfinite(xv)]
        # Parameters spanning decades (logspace, log-uniform) read better on a log axis.
        log_x = finite.size > 0 and finite.min() > 0 and finite.max() / finite.min() > 20
        for ax, m in zip(axs.flat, shown, strict=False):
            if log_x:
                ax.set_xscale("log")
            yv = pd.to_numeric(ok[m], errors="coerce").to_numpy(dtype=float)
            ax.plot(xv, yv, ".", ms=3, alpha=0.5, color="tab:blue", rasterized=True)
            if p in grid_cols:
                med = ok.assign(_y=yv).groupby(p)["_y"].median()
                ax.plot(
                    med.index.to_numpy(dtype=float),
                    med.to_numpy(),
                    "-o",
                    ms=3,
                    color="tab:red",
                    label="median",
                )
            ax.set_xlabel(p, fontsize=8)
            ax.set_title(m, fontsize=9)
            ax.tick_params(labelsize=7)
        for ax in list(axs.flat)[len(shown) :]:
            ax.set_visible(False)
        fig.tight_layout()
        path = dest / f"vs_{_safe_name(p)}.png"
        _save_fig(fig, path)
        files.append(path)
    if smap is not None:
        fig = Figure(figsize=(1.2 + 0.6 * max(4, smap.shape[1]), 1.2 + 0.5 * max(3, smap.shape[0])))
        ax = fig.subplots()
        im = ax.imshow(
            smap.to_numpy(dtype=float), origin="lower", cmap="RdYlGn", vmin=0.0, vmax=1.0, aspect="auto"
        )
        ax.set_xticks(range(smap.shape[1]), [_fmt(v) for v in smap.columns], rotation=45, fontsize=7)
        ax.set_yticks(range(smap.shape[0]), [_fmt(v) for v in smap.index], fontsize=7)
        ax.set_xlabel(axes[0])
        ax.set_ylabel(axes[1] if len(axes) > 1 else "")
        if smap.size <= 400:
            for (i, j), v in np.ndenumerate(smap.to_numpy(dtype=float)):
                if np.isfinite(v):
                    ax.text(j, i, f"{v:.2f}", ha="center", va="center", fontsize=6)
        rule = "status ok" + "".join(f" and {m}{op}{v:g}" for m, op, v in conditions)
        ax.set_title(f"success fraction ({rule})", fontsize=9)
        fig.colorbar(im, ax=ax, shrink=0.8)
        fig.tight_layout()
        _save_fig(fig, dest / "success_map.png")
        files.append(dest / "success_map.png")
    return files
