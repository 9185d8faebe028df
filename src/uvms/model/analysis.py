"""Properties of ``M(q)`` that the TDC design needs (Eq. 30) and the model registry.

- :func:`mass_matrix_bounds`: extreme eigenvalues of ``M(q)`` over the ranges of
  the angular coordinates (``α`` of Eq. 30 is the lower one);
- :func:`tdc_condition`: ``max_q ‖I − M(q)⁻¹ M̄‖₂``, which must stay below 1
  for the time-delay estimation to converge;

``M`` does not depend on the positions ``x, y, z`` (translations are cyclic
coordinates), so only the angles are sampled: a full grid when there are at
most two of them, a scrambled Sobol sequence otherwise, plus ``q = 0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from uvms.errors import ConfigError
from uvms.model.model import Model

#: The middle Euler angle is kept away from ±90°, where the convention is singular.
PITCH_LIMIT = 1.4


def angle_ranges(model: Model) -> dict[str, tuple[float, float]]:
    """Default sampling range [rad] of each angular coordinate.

    Parameters
    ----------
    model : Model
        The model.

    Returns
    -------
    dict of str to (float, float)
    """
    out = {}
    euler = "yaw" in model.names or "roll" in model.names
    middle = "roll" if getattr(model.params, "euler", "zyx") == "zxy" else "pitch"
    for name, ang in zip(model.names, model.angular):
        if ang:
            lim = PITCH_LIMIT if (name == middle and euler) else math.pi
            out[name] = (-lim, lim)
    return out


def sample_configurations(model: Model, samples: int = 4096, seed: int = 0) -> np.ndarray:
    """Configurations covering the angular ranges (positions at 0).

    Parameters
    ----------
    model : Model
        The model.
    samples : int
        Approximate number of configurations.
    seed : int
        Seed of the scrambled Sobol sequence (more than two angles).

    Returns
    -------
    numpy.ndarray
        ``(K, n)`` configurations, the first one ``q = 0``.
    """
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise ConfigError("samples", f"must be a positive integer, got {samples!r}", ">= 1")
    ranges = angle_ranges(model)
    idx = [model.names.index(k) for k in ranges]
    lo = np.array([r[0] for r in ranges.values()])
    hi = np.array([r[1] for r in ranges.values()])
    if len(idx) == 0:
        pts = np.zeros((0, 0))
    elif len(idx) <= 2:
        k = max(2, int(round(samples ** (1.0 / len(idx)))))
        axes = [np.linspace(a, b, k) for a, b in zip(lo, hi)]
        pts = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, len(idx))
    else:
        from scipy.stats import qmc

        u = qmc.Sobol(len(idx), scramble=True, seed=seed).random(samples)
        pts = lo + u * (hi - lo)
    Q = np.zeros((len(pts) + 1, model.n))
    if len(idx):
        Q[1:, idx] = pts
    return Q


@dataclass(frozen=True)
class MassBounds:
    """Eigenvalue bounds of ``M(q)`` over sampled configurations.

    Parameters
    ----------
    alpha : float
        Smallest eigenvalue found (``α`` of Eq. 30).
    beta : float
        Largest eigenvalue found.
    q_alpha, q_beta : numpy.ndarray
        Where they occur.
    samples : int
        Number of configurations evaluated.
    """

    alpha: float
    beta: float
    q_alpha: np.ndarray
    q_beta: np.ndarray
    samples: int


def _mass_matrices(model: Model, Q: np.ndarray) -> np.ndarray:
    k = model.kernels.mass_matrix
    out = np.empty((len(Q), model.n, model.n))
    for i, q in enumerate(Q):
        k(np.ascontiguousarray(q), model.p, out[i])
    return out


def mass_matrix_bounds(model: Model, samples: int = 4096, seed: int = 0) -> MassBounds:
    """Extreme eigenvalues of ``M(q)`` over the joint ranges (Eq. 30).

    Parameters
    ----------
    model : Model
        The model.
    samples : int
        Number of configurations (see :func:`sample_configurations`).
    seed : int
        Sampling seed.

    Returns
    -------
    MassBounds
    """
    Q = sample_configurations(model, samples, seed)
    ev = np.linalg.eigvalsh(_mass_matrices(model, Q))
    i_lo, i_hi = int(np.argmin(ev[:, 0])), int(np.argmax(ev[:, -1]))
    return MassBounds(alpha=float(ev[i_lo, 0]), beta=float(ev[i_hi, -1]),
                      q_alpha=Q[i_lo].copy(), q_beta=Q[i_hi].copy(), samples=len(Q))


def parse_mbar(model: Model, value: Any) -> np.ndarray:
    """Interpret ``M̄`` given as a scalar ``γ`` (``γ I``), ``n`` diagonal entries or an ``n×n`` matrix.

    Parameters
    ----------
    model : Model
        The model (for ``n``).
    value : float, sequence or array
        The nominal inertia.

    Returns
    -------
    numpy.ndarray
        ``(n, n)`` matrix.
    """
    n = model.n
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError("M_bar", f"must be numbers, got {value!r}") from None
    if not np.all(np.isfinite(a)):
        raise ConfigError("M_bar", "must be finite")
    if a.ndim == 0 or a.size == 1:
        a = float(a.reshape(-1)[0]) * np.eye(n)
    elif a.shape == (n,):
        a = np.diag(a)
    elif a.shape != (n, n):
        raise ConfigError("M_bar", f"has shape {a.shape}", f"a scalar, {n} values or {n}x{n}")
    return a


@dataclass(frozen=True)
class TDCCondition:
    """``max_q ‖I − M(q)⁻¹ M̄‖₂`` over sampled configurations.

    Parameters
    ----------
    worst : float
        The largest norm found; the condition holds when it is below 1.
    q_worst : numpy.ndarray
        Where it occurs.
    samples : int
        Number of configurations evaluated.
    """

    worst: float
    q_worst: np.ndarray
    samples: int

    @property
    def satisfied(self) -> bool:
        """Whether ``worst < 1``."""
        return self.worst < 1.0


def tdc_condition(model: Model, m_bar: Any, samples: int = 4096, seed: int = 0) -> TDCCondition:
    """Evaluate the TDC stability condition ``‖I − M(q)⁻¹ M̄‖ < 1`` (Eq. 30).

    Parameters
    ----------
    model : Model
        The model.
    m_bar : float, sequence or array
        Nominal inertia ``M̄`` (see :func:`parse_mbar`).
    samples : int
        Number of configurations.
    seed : int
        Sampling seed.

    Returns
    -------
    TDCCondition
    """
    Mb = parse_mbar(model, m_bar)
    Q = sample_configurations(model, samples, seed)
    Ms = _mass_matrices(model, Q)
    X = np.eye(model.n) - np.linalg.solve(Ms, np.broadcast_to(Mb, Ms.shape))
    norms = np.linalg.svd(X, compute_uv=False)[:, 0]
    i = int(np.argmax(norms))
    return TDCCondition(worst=float(norms[i]), q_worst=Q[i].copy(), samples=len(Q))
