"""Figures of a FIS: membership functions of each variable and the control surface.

For the paper's system these are Figs. 5-6 (membership functions of ``s`` and
``sdot``, and of ``k_fuzz``) and Fig. 7 (the surface ``k_fuzz(s, sdot)``).
Matplotlib runs with the Agg backend; files are written atomically.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from uvms.fileio import atomic_path
from uvms.fuzzy.model import FIS, Variable


def _save(fig, path: Path) -> None:  # noqa: ANN001 - matplotlib Figure
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=path.suffix[1:], dpi=150)


def plot_variable(v: Variable, ax, n: int = 1001) -> None:  # noqa: ANN001 - matplotlib Axes
    """Draw every term of ``v`` on ``ax``."""
    x = np.linspace(v.low, v.high, n)
    for t in v.terms:
        if t.kind == "singleton":
            ax.vlines([t.params[0]], 0, 1, label=t.name)
            continue
        # add the vertices so corners are drawn sharp
        xs = np.union1d(x, [p for p in t.vertices()[0] if v.low <= p <= v.high])
        ax.plot(xs, t(xs), label=t.name)
    ax.set_xlim(v.low, v.high)
    ax.set_ylim(-0.02, 1.05)
    ax.set_xlabel(v.name)
    ax.set_ylabel("membership")
    ax.legend(loc="upper center", ncol=len(v.terms), fontsize=8, frameon=False, bbox_to_anchor=(0.5, 1.15))
    ax.grid(alpha=0.3)


def plot_fis(fis: FIS, out_dir: str | os.PathLike, formats: tuple[str, ...] = ("png", "svg"),
             resolution: int = 81) -> list[Path]:
    """Write the membership-function figures and (for two inputs) the control surface.

    Parameters
    ----------
    fis : FIS
    out_dir : path
        Created if missing.
    formats : tuple of str
        File types.
    resolution : int
        Grid points per input axis of the surface.

    Returns
    -------
    list of Path
        The files written.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for v in fis.inputs + fis.outputs:
        fig, ax = plt.subplots(figsize=(6, 3.2), constrained_layout=True)
        plot_variable(v, ax)
        for fmt in formats:
            p = out / f"mf_{v.name}.{fmt}"
            _save(fig, p)
            written.append(p)
        plt.close(fig)
    if len(fis.inputs) == 2:
        a, b = fis.inputs
        xa = np.linspace(a.low, a.high, resolution)
        xb = np.linspace(b.low, b.high, resolution)
        A, B = np.meshgrid(xa, xb)
        Z = fis.evaluate(A, B, output=0)
        fig = plt.figure(figsize=(6, 4.5), constrained_layout=True)
        ax = fig.add_subplot(projection="3d")
        ax.plot_surface(A, B, Z, cmap="viridis", linewidth=0, antialiased=True)
        ax.set_xlabel(a.name)
        ax.set_ylabel(b.name)
        ax.set_zlabel(fis.outputs[0].name)
        ax.set_title(f"{fis.name}: {fis.outputs[0].name}({a.name}, {b.name}), {fis.defuzzifier}")
        for fmt in formats:
            p = out / f"surface.{fmt}"
            _save(fig, p)
            written.append(p)
        plt.close(fig)
    return written
