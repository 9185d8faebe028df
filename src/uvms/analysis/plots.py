"""Figures of a run, laid out as the paper's Figs. 9–11, and overlays for comparisons.

The paper shows each study as panels (a) trajectory tracking, (b) tracking errors,
(c) input forces and torques and (d) fuzzy gains, each panel one sub-plot per degree of
freedom.  :func:`plot_run` writes one figure per panel — ``tracking``, ``errors``, ``tau``
and ``kfuzz`` (only when the controller has a fuzzy tuner) — as PNG and SVG, and for a
model whose vehicle moves in ``x``, ``y`` and ``z`` the figure ``path``
(``path_figure``): the vehicle's and the end effector's paths in the world frame with
their references, and the distances between them over time.
:func:`plot_compare` overlays several runs in the same layout.

Figures only *read* a run: anything with the attributes ``names, t, q, q_ref, tau,
k_fuzz, metrics, diverged_at`` works (a :class:`uvms.sim.Result` or a
:class:`uvms.analysis.io.RunData` read from disk).  The object-oriented Matplotlib API
with the Agg/SVG canvases is used, never ``pyplot``, so nothing depends on a display or
on global figure state.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib
import numpy as np
from matplotlib.figure import Figure

from uvms.analysis.io import ResultLike, angular_flags, atomic_path
from uvms.analysis.plots_env import environment_figures
from uvms.errors import ConfigError

if TYPE_CHECKING:
    from matplotlib.axes import Axes

#: Panels of the paper's figures: (file stem, letter, title, y-label kind).
PANELS = (
    ("tracking", "a", "Trajectory tracking", "q"),
    ("errors", "b", "Tracking error", "e"),
    ("tau", "c", "Input forces and torques", "tau"),
    ("kfuzz", "d", "Fuzzy gains", "k"),
)
FORMATS = ("png", "svg")

_DOF_TITLES = {"x": "surge x", "z": "heave z", "pitch": "pitch θ", "joint": "joint φ"}

#: Coordinates of a run that gets the 3-D path figure: a vehicle moving in space.
SPATIAL = ("x", "y", "z")
#: Most samples of a run drawn in the path figure (evenly spaced, the last one included).
PATH_SAMPLES = 1500


def _units(angular: bool) -> tuple[str, str]:
    """(position unit, generalized-force unit) of a rotation or a translation."""
    return ("rad", "N·m") if angular else ("m", "N")


def _ylabel(kind: str, angular: bool) -> str:
    pos, force = _units(angular)
    return {"q": f"q [{pos}]", "e": f"e [{pos}]", "tau": f"τ [{force}]", "k": "k_fuzz [-]"}[kind]


def has_fuzzy(result: ResultLike) -> bool:
    """Whether the run recorded tuner gains (a finite ``k_fuzz`` value).

    Parameters
    ----------
    result : Result or RunData
        A run, simulated or read back from its folder.

    Returns
    -------
    bool
        ``False`` for a run without a tuner (all ``k_fuzz`` NaN).
    """
    k = getattr(result, "k_fuzz", None)
    return k is not None and np.size(k) > 0 and bool(np.isfinite(np.asarray(k)).any())


def _grid(n: int) -> tuple[int, int]:
    cols = 1 if n == 1 else 2
    return math.ceil(n / cols), cols


def _series(result: ResultLike, kind: str) -> np.ndarray:
    if kind == "q":
        return np.asarray(result.q)
    if kind == "e":
        e: np.ndarray = np.asarray(result.q_ref) - np.asarray(result.q)
        return e
    if kind == "tau":
        return np.asarray(result.tau)
    return np.asarray(result.k_fuzz)


def _new_figure(n: int, letter: str, title: str, suptitle: str) -> tuple[Figure, list[Axes]]:
    rows, cols = _grid(n)
    height = 2.6 * rows + 0.6
    fig = Figure(figsize=(5.0 * cols, height))
    # A fixed layout: Matplotlib's constrained layout doubles the time to save a figure.
    fig.subplots_adjust(
        left=0.09 if cols == 2 else 0.14,
        right=0.98,
        bottom=0.5 / height * 1.1,
        top=1.0 - 0.75 / height,
        hspace=0.55,
        wspace=0.28,
    )
    axes = fig.subplots(rows, cols, squeeze=False).ravel().tolist()
    for ax in axes[n:]:
        ax.set_visible(False)
    # A fixed distance from the top edge: the title stays clear of the first row's titles.
    fig.suptitle(f"({letter}) {title}" + (f" — {suptitle}" if suptitle else ""), y=1.0 - 0.3 / height)
    return fig, axes[:n]


def _mark_events(ax: Axes, result: ResultLike) -> None:
    transient = (getattr(result, "metrics", None) or {}).get("transient")
    if transient:
        ax.axvspan(0.0, float(transient), color="0.92", zorder=0, lw=0)
    at = getattr(result, "diverged_at", None)
    if at is not None and np.isfinite(at):
        ax.axvline(float(at), color="tab:red", ls=":", lw=1.2)
        ax.annotate(
            f"diverged at t={float(at):.3g} s",
            xy=(float(at), 0.5),
            xycoords=("data", "axes fraction"),
            rotation=90,
            va="center",
            ha="right",
            fontsize=7,
            color="tab:red",
        )


def save_figure(fig: Figure, stem: str | os.PathLike[str], formats: Sequence[str] = FORMATS) -> list[Path]:
    """Save ``fig`` as ``stem.<fmt>`` for each format, each file atomically.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    stem : path-like
        Path without extension.
    formats : sequence of str
        File formats (``"png"``, ``"svg"``).

    Returns
    -------
    list of Path
        The files written.
    """
    out = []
    for fmt in formats:
        path = Path(f"{stem}.{fmt}")
        # Fixed metadata keeps reruns byte-identical (no creation date in the files).
        meta = {"Date": None} if fmt == "svg" else {"Software": None}
        # zlib level 3 instead of 6: a third of the PNG time for files ~10 % larger.
        extra: dict[str, Any] = {"pil_kwargs": {"compress_level": 3}} if fmt == "png" else {}
        # A fixed hash salt makes the SVG element ids reproducible too.
        with atomic_path(path) as tmp, matplotlib.rc_context({"svg.hashsalt": "uvms"}):
            fig.savefig(tmp, format=fmt, dpi=110, metadata=meta, **extra)
        out.append(path)
    return out


def run_figures(result: ResultLike, title: str = "") -> dict[str, Figure]:
    """Build the panel figures of one run (without saving them).

    Parameters
    ----------
    result : Result-like
        The run.
    title : str
        Appended to each figure's title (e.g. the scenario name).

    Returns
    -------
    dict
        ``{stem: Figure}`` for ``tracking``, ``errors``, ``tau``, ``kfuzz`` when the run
        has fuzzy gains, ``path`` when its model moves in space (``is_spatial``), and
        ``ocean``, ``thrusters``, ``measured`` when it recorded their signals
        (``uvms.analysis.plots_env``).
    """
    names = tuple(result.names)
    angular = angular_flags(result)
    t = np.asarray(result.t)
    figs: dict[str, Figure] = {}
    for stem, letter, ptitle, kind in PANELS:
        if kind == "k" and not has_fuzzy(result):
            continue
        fig, axes = _new_figure(len(names), letter, ptitle, title)
        data = _series(result, kind)
        ref = np.asarray(result.q_ref)
        for i, (ax, name) in enumerate(zip(axes, names, strict=False)):
            _mark_events(ax, result)
            if kind == "q":
                ax.plot(t, ref[:, i], color="k", ls="--", lw=1.0, label="reference")
                ax.plot(t, data[:, i], color="tab:blue", lw=1.2, label="actual")
            else:
                ax.plot(t, data[:, i], color="tab:blue", lw=1.0)
                if kind == "e":
                    ax.axhline(0.0, color="k", lw=0.5)
            ax.set_title(_DOF_TITLES.get(name, name), fontsize=9)
            ax.set_xlabel("t [s]")
            ax.set_ylabel(_ylabel(kind, angular[i]))
            ax.grid(True, lw=0.3)
        if kind == "q":  # one legend for the figure, in the title row, off the data
            fig.legend(
                *axes[0].get_legend_handles_labels(), loc="upper right", fontsize=7, ncol=2, frameon=False
            )
        figs[stem] = fig
    if is_spatial(result):
        figs["path"] = path_figure(result, title)
    figs.update(environment_figures(result, title))
    return figs


def is_spatial(result: ResultLike) -> bool:
    """Whether a run's coordinates include the vehicle's ``x``, ``y`` and ``z`` (a 3-D model).

    Parameters
    ----------
    result : Result-like
        The run.

    Returns
    -------
    bool
    """
    return all(c in tuple(result.names) for c in SPATIAL)


def path_samples(t: np.ndarray, q: np.ndarray, limit: int = PATH_SAMPLES) -> np.ndarray:
    """Indices of at most ``limit`` evenly spaced finite samples, the last one included.

    Parameters
    ----------
    t : ndarray (K,)
        Times.
    q : ndarray (K, n)
        Coordinates.
    limit : int
        Most indices.

    Returns
    -------
    ndarray of int
    """
    finite = np.flatnonzero(np.isfinite(t) & np.isfinite(q).all(axis=1))
    if len(finite) <= limit:
        return finite
    picked: np.ndarray = finite[np.unique(np.linspace(0, len(finite) - 1, limit).round().astype(int))]
    return picked


def path_figure(result: ResultLike, title: str = "", model: Any = None) -> Figure:
    """The vehicle's and the end effector's paths in 3-D, and their position errors over time.

    Left: the world-frame paths (z up) of the vehicle's body origin and of the end
    effector, actual (solid) and reference (dashed: the forward kinematics of ``q_ref``),
    start and end marked.  Right: the distances ``|p − p_ref|`` of the end effector and of
    the vehicle over time, on a log scale.

    Parameters
    ----------
    result : Result-like
        The run; needs ``names, t, q, q_ref`` and ``scenario`` (its ``[plant]`` table)
        unless ``model`` is given.
    title : str
        Appended to the figure's title.
    model : uvms.model.Model, optional
        The run's plant model; default: built from ``result.scenario``.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from uvms.analysis.report import model_for
    from uvms.model.kinematics import skeleton

    if model is None:
        model = model_for(result.scenario)
    t = np.asarray(result.t, dtype=np.float64)
    q = np.asarray(result.q, dtype=np.float64)
    q_ref = np.asarray(result.q_ref, dtype=np.float64)
    idx = path_samples(t, q)
    fig = Figure(figsize=(11.0, 5.2))
    fig.subplots_adjust(left=0.02, right=0.97, bottom=0.1, top=0.88, wspace=0.12, hspace=0.45)
    fig.suptitle("(e) Vehicle and end-effector paths" + (f" — {title}" if title else ""))
    grid = fig.add_gridspec(2, 2, width_ratios=(1.25, 1.0))
    ax3: Any = fig.add_subplot(grid[:, 0], projection="3d")
    err_ee = fig.add_subplot(grid[0, 1])
    err_v = fig.add_subplot(grid[1, 1], sharex=err_ee)
    if len(idx) == 0:
        ax3.set_title("no finite sample", fontsize=9)
        return fig
    actual = skeleton(model, np.ascontiguousarray(q[idx])).points
    ref = skeleton(model, np.ascontiguousarray(q_ref[idx])).points
    lines = (
        ("end effector", -1, "tab:blue"),
        ("vehicle", 0, "tab:orange"),
    )
    for label, k, color in lines:
        a, r = actual[:, k], ref[:, k]
        ax3.plot(r[:, 0], r[:, 1], r[:, 2], color="k", ls="--", lw=0.9)
        ax3.plot(a[:, 0], a[:, 1], a[:, 2], color=color, lw=1.3, label=label)
        ax3.scatter(*a[0], color=color, marker="o", s=14)
        ax3.scatter(*a[-1], color=color, marker="s", s=14)
    ax3.plot([], [], color="k", ls="--", lw=0.9, label="reference")
    pts = np.concatenate([actual.reshape(-1, 3), ref.reshape(-1, 3)])
    span = np.ptp(pts, axis=0)
    # Equal scales on the three axes, none flatter than a fifth of the largest.
    ax3.set_box_aspect(tuple(np.maximum(span, 0.2 * max(span.max(), 1e-9))))
    ax3.set_xlabel("x [m]", fontsize=8)
    ax3.set_ylabel("y [m]", fontsize=8)
    ax3.set_zlabel("z [m]", fontsize=8)
    ax3.tick_params(labelsize=7)
    ax3.legend(loc="upper left", fontsize=7, frameon=False)
    ax3.set_title("world frame, z up (o start, □ end)", fontsize=9)
    ts = t[idx]
    for ax, (label, k, color) in zip((err_ee, err_v), lines, strict=True):
        dist = np.linalg.norm(actual[:, k] - ref[:, k], axis=1)
        _mark_events(ax, result)
        # a floor keeps exact zeros (a start on the reference) on the log scale
        ax.semilogy(ts, np.maximum(dist, 1e-12), color=color, lw=1.0)
        ax.set_title(f"{label}: |p − p_ref|", fontsize=9)
        ax.set_ylabel("distance [m]")
        ax.grid(True, lw=0.3, which="both")
    err_v.set_xlabel("t [s]")
    return fig


def plot_run(
    result: ResultLike, out_dir: str | os.PathLike[str], title: str = "", formats: Sequence[str] = FORMATS
) -> list[Path]:
    """Write the paper-style figures of one run into ``out_dir``.

    Parameters
    ----------
    result : Result-like
        The run (see module docstring).
    out_dir : path-like
        Folder (created if missing).
    title : str
        Appended to each figure's title.
    formats : sequence of str
        File formats, PNG and SVG by default.

    Returns
    -------
    list of Path
        The files written (``tracking.png``, ``tracking.svg``, ``errors.*``, ``tau.*``
        and ``kfuzz.*`` when present).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for stem, fig in run_figures(result, title).items():
        written += save_figure(fig, out / stem, formats)
    return written


def plot_compare(
    results: Sequence[ResultLike],
    labels: Sequence[str],
    out_dir: str | os.PathLike[str],
    formats: Sequence[str] = FORMATS,
) -> list[Path]:
    """Overlay several runs in the paper's layout: ``compare_tracking.*`` etc.

    Runs must share the degree-of-freedom names.  The reference of the first run is drawn
    once as a dashed black line in the tracking panel.

    Parameters
    ----------
    results : sequence of Result-like
        The runs.
    labels : sequence of str
        Legend label of each run.
    out_dir : path-like
        Folder (created if missing).
    formats : sequence of str
        File formats.

    Returns
    -------
    list of Path
        The files written.
    """
    if len(labels) != len(results):
        raise ConfigError("labels", f"{len(labels)} labels for {len(results)} runs", "one label per run")
    if not results:
        return []
    names = tuple(results[0].names)
    angular = angular_flags(results[0])
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    colors = [f"C{i % 10}" for i in range(len(results))]
    for stem, letter, ptitle, kind in PANELS:
        members = [
            (r, lab, c)
            for r, lab, c in zip(results, labels, colors, strict=True)
            if kind != "k" or has_fuzzy(r)
        ]
        if not members:
            continue
        fig, axes = _new_figure(len(names), letter, ptitle, "comparison")
        for i, (ax, name) in enumerate(zip(axes, names, strict=False)):
            if kind == "q":
                r0 = results[0]
                ax.plot(r0.t, np.asarray(r0.q_ref)[:, i], color="k", ls="--", lw=1.0, label="reference")
            for r, lab, c in members:
                data = _series(r, kind)
                ax.plot(r.t, data[:, i], color=c, lw=1.0, label=lab)
                at = getattr(r, "diverged_at", None)
                if at is not None and np.isfinite(at):
                    ax.axvline(float(at), color=c, ls=":", lw=1.0)
            if kind == "e":
                ax.axhline(0.0, color="k", lw=0.5)
            ax.set_title(_DOF_TITLES.get(name, name), fontsize=9)
            ax.set_xlabel("t [s]")
            ax.set_ylabel(_ylabel(kind, angular[i]))
            ax.grid(True, lw=0.3)
        # Run labels can be long: the legend goes under the sub-plots, in its own strip.
        fig.subplots_adjust(bottom=fig.subplotpars.bottom + 0.07)
        fig.legend(
            *axes[0].get_legend_handles_labels(),
            loc="lower center",
            fontsize=7,
            ncol=min(4, len(members) + (kind == "q")),
            frameon=False,
        )
        written += save_figure(fig, out / f"compare_{stem}", formats)
    return written
