"""Tracking and effort metrics of a simulation run.

All functions take the recorded samples: times ``t`` (K,), errors ``e = q_d − q``
(K,) or (K, n) and torques ``tau`` held constant from each sample to the next
(zero-order hold), so torque integrals use the left rectangle rule (exact for a
held signal recorded at every control sample) and error integrals the
trapezoidal rule.  With ``record_every > 1`` they are estimates from the
decimated record.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

__all__ = [
    "compute_metrics",
    "energy",
    "flatten",
    "iae",
    "ise",
    "itae",
    "max_abs_error",
    "rmse",
    "settling_time",
    "total_variation",
]


def _trapz(y: np.ndarray, t: np.ndarray) -> np.ndarray:
    if t.shape[0] < 2:
        return np.zeros(y.shape[1:])
    dt = np.diff(t)
    return np.tensordot(dt, 0.5 * (y[1:] + y[:-1]), axes=(0, 0))


def _per_column(e: np.ndarray, reduce: Callable[[np.ndarray], np.ndarray]) -> np.ndarray | float:
    e = np.asarray(e, dtype=float)
    if e.shape[0] == 0:
        return np.full(e.shape[1:], np.nan) if e.ndim > 1 else math.nan
    return reduce(e)


_SAMPLES_DOC = """{summary}

    Parameters
    ----------
    e : ndarray (K,) or (K, n)
        Error samples.

    Returns
    -------
    float or ndarray (n,)
        One value per column of ``e``; NaN without samples.
    """


def rmse(e: np.ndarray) -> np.ndarray | float:  # noqa: D103 - _SAMPLES_DOC
    return _per_column(e, lambda x: np.sqrt(np.mean(x**2, axis=0)))


def max_abs_error(e: np.ndarray) -> np.ndarray | float:  # noqa: D103 - _SAMPLES_DOC
    return _per_column(e, lambda x: np.max(np.abs(x), axis=0))


rmse.__doc__ = _SAMPLES_DOC.format(summary="Root-mean-square of the error samples, ``sqrt(mean(e²))``.")
max_abs_error.__doc__ = _SAMPLES_DOC.format(summary="Largest ``|e|`` of the error samples.")


def _error_integral(t: np.ndarray, e: np.ndarray, weight: str) -> np.ndarray | float:
    """``∫ w(t, e) dt`` by the trapezoidal rule, ``w`` = ``|e|``, ``e²`` or ``t |e|``."""
    t = np.asarray(t, dtype=float)
    e = np.asarray(e, dtype=float)
    if weight == "abs":
        return _trapz(np.abs(e), t)
    if weight == "square":
        return _trapz(e**2, t)
    w = t.reshape((-1,) + (1,) * (e.ndim - 1))
    return _trapz(w * np.abs(e), t)


_INTEGRAL_DOC = """Integral of {what}, ``{formula}``, by the trapezoidal rule.

    Parameters
    ----------
    t : ndarray (K,)
        Sample times [s].
    e : ndarray (K,) or (K, n)
        Error samples.

    Returns
    -------
    float or ndarray (n,)
        One value per column of ``e``.
    """


def iae(t: np.ndarray, e: np.ndarray) -> np.ndarray | float:  # noqa: D103 - _INTEGRAL_DOC
    return _error_integral(t, e, "abs")


def ise(t: np.ndarray, e: np.ndarray) -> np.ndarray | float:  # noqa: D103 - _INTEGRAL_DOC
    return _error_integral(t, e, "square")


def itae(t: np.ndarray, e: np.ndarray) -> np.ndarray | float:  # noqa: D103 - _INTEGRAL_DOC
    return _error_integral(t, e, "time")


# One parameter description for the three integrals (numpydoc-checked like the others).
iae.__doc__ = _INTEGRAL_DOC.format(what="the absolute error", formula="∫|e| dt")
ise.__doc__ = _INTEGRAL_DOC.format(what="the squared error", formula="∫e² dt")
itae.__doc__ = _INTEGRAL_DOC.format(what="time times the absolute error", formula="∫t |e| dt")


def _hold_widths(t: np.ndarray, period: float | None) -> np.ndarray:
    t = np.asarray(t, dtype=float)
    if t.shape[0] == 0:
        return t
    widths = np.empty_like(t)
    widths[:-1] = np.diff(t)
    # The last sample's torque is held for one more period (or the previous spacing).
    widths[-1] = period if period is not None else (widths[-2] if t.shape[0] > 1 else 0.0)
    return widths


def energy(
    t: np.ndarray, tau: np.ndarray, period: float | None = None, end: float | None = None
) -> np.ndarray | float:
    """Control energy ``∫τ² dt`` of a zero-order-held torque.

    Parameters
    ----------
    t : array (K,)
        Sample times.
    tau : array (K,) or (K, n)
        Torque held from each sample to the next.
    period : float, optional
        Hold width of the last sample (default: previous spacing).
    end : float, optional
        Integrate up to this time only (the last sample's hold is cut at ``end``).

    Returns
    -------
    float or ndarray
    """
    tau = np.asarray(tau, dtype=float)
    w = _hold_widths(t, period)
    if end is not None and len(t):
        w = np.clip(np.minimum(w, end - np.asarray(t)), 0.0, None)
    with np.errstate(over="ignore"):  # a torque beyond 1e154 has an infinite energy: inf is the value
        return np.tensordot(w, tau**2, axes=(0, 0))


def total_variation(tau: np.ndarray) -> np.ndarray | float:  # noqa: D103 - below
    tau = np.asarray(tau, dtype=float)
    if tau.shape[0] < 2:
        return np.zeros(tau.shape[1:]) if tau.ndim > 1 else 0.0
    tv: np.ndarray | float = np.sum(np.abs(np.diff(tau, axis=0)), axis=0)
    return tv


total_variation.__doc__ = (
    _SAMPLES_DOC.replace("e : ndarray", "tau : ndarray")
    .replace("Error samples", "Torque samples")
    .replace("``e``", "``tau``")
    .replace("NaN without samples", "0 with fewer than two samples")
    .format(summary="Total variation ``Σ |τ_{k+1} − τ_k|`` of the torque samples (chattering measure).")
)


def settling_time(t: np.ndarray, e: np.ndarray, band: float | Sequence[float]) -> list[Any]:
    """First time after which ``|e|`` stays within ``band`` until the end of the record.

    Parameters
    ----------
    t : array (K,)
    e : array (K,) or (K, n)
    band : float or sequence of float
        Absolute tolerance per coordinate (same unit as ``e``).

    Returns
    -------
    list of (float or None)
        One entry per coordinate: ``None`` if the error is outside the band at
        the last sample (never settles), ``t[0]`` if always inside.
    """
    t = np.asarray(t, dtype=float)
    e = np.abs(np.asarray(e, dtype=float))
    if e.ndim == 1:
        e = e[:, None]
    bands = np.broadcast_to(np.asarray(band, dtype=float), (e.shape[1],))
    out: list[Any] = []
    for i in range(e.shape[1]):
        outside = np.nonzero(~(e[:, i] <= bands[i]))[0]
        if e.shape[0] == 0 or (outside.size and outside[-1] == e.shape[0] - 1):
            out.append(None)
        elif outside.size == 0:
            out.append(float(t[0]))
        else:
            out.append(float(t[outside[-1] + 1]))
    return out


def _num(x: Any) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def compute_metrics(
    t: np.ndarray,
    q: np.ndarray,
    q_ref: np.ndarray,
    tau: np.ndarray,
    names: Sequence[str],
    *,
    transient: float,
    period: float | None = None,
    band: float | Sequence[float] = 0.02,
    diverged: bool = False,
    diverged_at: float | None = None,
) -> dict[str, Any]:
    """All metrics of a run, in the layout of the Simulation contract (docs/architecture.md).

    Parameters
    ----------
    t, q, q_ref, tau : arrays
        Recorded samples, shapes (K,), (K, n), (K, n), (K, n).
    names : sequence of str
        Coordinate names.
    transient : float
        Errors are also summarised over ``t >= transient`` [s].
    period : float, optional
        Control period (hold width of the last torque sample).
    band : float or sequence of float
        Settling band per coordinate.
    diverged, diverged_at
        Copied into the result.

    Returns
    -------
    dict
        ``{"dofs": {name: {...}}, "transient", "diverged", "diverged_at"}``; a
        value that cannot be computed (e.g. no samples after the transient) is ``None``.
    """
    t = np.asarray(t, dtype=float)
    e = np.asarray(q_ref, dtype=float) - np.asarray(q, dtype=float)
    after = t >= transient
    vals = {
        "rmse": rmse(e),
        "iae": iae(t, e),
        "ise": ise(t, e),
        "itae": itae(t, e),
        "max_abs_error": max_abs_error(e),
        "rmse_after_transient": rmse(e[after]),
        "max_abs_error_after_transient": max_abs_error(e[after]),
        "energy": energy(t, tau, period),
        "total_variation": total_variation(tau),
    }
    settle = settling_time(t, e, band)
    dofs = {}
    for i, name in enumerate(names):
        d = {k: _num(np.asarray(v).reshape(-1)[i]) if np.size(v) else None for k, v in vals.items()}
        d["settling_time"] = settle[i]
        dofs[name] = d
    return {
        "dofs": dofs,
        "transient": float(transient),
        "diverged": bool(diverged),
        "diverged_at": None if diverged_at is None else float(diverged_at),
    }


def flatten(metrics: dict[str, Any]) -> dict[str, float | bool | None]:
    """Flatten ``metrics`` to ``{"<metric>_<dof>": value, "diverged": ..., ...}``.

    Parameters
    ----------
    metrics : dict
        The nested metrics of :func:`compute_metrics`.

    Returns
    -------
    dict
        ``{"rmse_x": ..., "diverged": ..., ...}``.
    """
    out: dict[str, float | bool | None] = {}
    for name, d in metrics["dofs"].items():
        for k, v in d.items():
            out[f"{k}_{name}"] = v
    out["diverged"] = metrics["diverged"]
    out["diverged_at"] = metrics["diverged_at"]
    if "saturated_fraction" in metrics:  # runs with thrusters (uvms.sim.thrusters)
        out["saturated_fraction"] = metrics["saturated_fraction"]
    return out
