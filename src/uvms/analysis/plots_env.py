"""Figures of a run's environment, actuators and sensors (docs/environment.md).

They read only the run's records (``Result`` or a run folder's ``signals.csv``):

- ``ocean``: the wave elevation above the vehicle, and the water's velocity and the
  current there;
- ``thrusters``: every thruster's command against its delivered thrust, with the
  samples where the allocation saturated shaded;
- ``measured``: what the controller measured against the true state, per coordinate.

Each figure is made only when the run has its signals.
"""

from __future__ import annotations

from typing import Any

import matplotlib

matplotlib.use("Agg", force=False)

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

__all__ = ["environment_figures"]


def _signals(result: Any) -> dict[str, np.ndarray]:
    return dict(getattr(result, "signals", None) or {})


def _ocean(result: Any, title: str) -> Figure | None:
    sig = _signals(result)
    if "environment.eta" not in sig:
        return None
    t = np.asarray(result.t)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 5), sharex=True, layout="constrained")
    a1.plot(t, sig["environment.eta"], color="tab:blue", lw=1.0)
    a1.set_ylabel("η above the vehicle [m]")
    a1.set_title("wave elevation", fontsize=9)
    for key, label, style in (
        ("environment.u_x", "water u_x", "-"),
        ("environment.u_z", "water u_z", "-"),
        ("environment.current_x", "current x", "--"),
        ("environment.current_z", "current z", "--"),
    ):
        if key in sig and np.any(sig[key] != 0.0):
            a2.plot(t, sig[key], ls=style, lw=1.0, label=label)
    a2.set_ylabel("velocity at the vehicle [m/s]")
    a2.set_xlabel("t [s]")
    a2.legend(fontsize=7, ncol=4, frameon=False)
    for ax in (a1, a2):
        ax.grid(True, lw=0.3)
    fig.suptitle(f"The ocean at the vehicle {title}".strip(), fontsize=10)
    return fig


def _thrusters(result: Any, title: str) -> Figure | None:
    sig = _signals(result)
    names = sorted(
        k.removeprefix("actuator.thrust_command.") for k in sig if k.startswith("actuator.thrust_command.")
    )
    if not names:
        return None
    t = np.asarray(result.t)
    rows = (len(names) + 1) // 2
    fig, axes = plt.subplots(
        rows, 2, figsize=(9, 2.2 * rows + 0.6), sharex=True, layout="constrained", squeeze=False
    )
    sat = sig.get("actuator.saturated")
    for ax, name in zip(axes.ravel(), names, strict=False):
        ax.plot(t, sig[f"actuator.thrust_command.{name}"], color="k", ls="--", lw=0.9, label="command")
        ax.plot(t, sig[f"actuator.thrust.{name}"], color="tab:orange", lw=1.0, label="delivered")
        if sat is not None and np.any(sat > 0.5):
            ax.fill_between(
                t,
                0,
                1,
                where=sat > 0.5,
                transform=ax.get_xaxis_transform(),
                color="tab:red",
                alpha=0.12,
                lw=0,
            )
        ax.set_title(name, fontsize=9)
        ax.set_ylabel("thrust [N]")
        ax.grid(True, lw=0.3)
    for ax in axes.ravel()[len(names) :]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    axes[0, 0].legend(fontsize=7, frameon=False)
    frac = float(np.mean(sat > 0.5)) if sat is not None and sat.size else 0.0
    fig.suptitle(
        f"Thrust commands and delivered thrust (saturated {100 * frac:.1f} % of the samples) {title}".strip(),
        fontsize=10,
    )
    return fig


def _measured(result: Any, title: str) -> Figure | None:
    qm = getattr(result, "q_meas", None)
    if qm is None or np.array_equal(qm, result.q, equal_nan=True):
        return None
    names = tuple(result.names)
    t = np.asarray(result.t)
    q = np.asarray(result.q)
    cols = 2 if len(names) > 1 else 1
    rows = (len(names) + cols - 1) // cols
    fig, axes = plt.subplots(
        rows, cols, figsize=(9, 2.2 * rows + 0.6), sharex=True, layout="constrained", squeeze=False
    )
    for i, (ax, name) in enumerate(zip(axes.ravel(), names, strict=False)):
        ax.plot(t, np.asarray(qm)[:, i] - q[:, i], color="tab:purple", lw=0.6)
        ax.set_title(f"{name}: measured − true", fontsize=9)
        ax.grid(True, lw=0.3)
    for ax in axes.ravel()[len(names) :]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle(f"Measurement errors (m or rad) {title}".strip(), fontsize=10)
    return fig


def environment_figures(result: Any, title: str = "") -> dict[str, Figure]:
    """The environment's, the actuators' and the sensors' figures a run has signals for.

    Parameters
    ----------
    result : Result-like
        The run (``signals``, ``q_meas`` are read when present).
    title : str
        Appended to each title.

    Returns
    -------
    dict
        ``{stem: Figure}`` among ``ocean``, ``thrusters``, ``measured``.
    """
    out: dict[str, Figure] = {}
    for stem, make in (("ocean", _ocean), ("thrusters", _thrusters), ("measured", _measured)):
        fig = make(result, title)
        if fig is not None:
            out[stem] = fig
    return out
