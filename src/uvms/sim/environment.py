"""Environment parts: generalized forces of the surroundings on the plant.

- ``"none"``: no external force;
- ``"sine"``: the paper's disturbance ``Q_d,i(t) = a_i sin(2π f_i t + ϕ_i)`` (Eq. 36),
  which enters as ``M q̈ + C + D + h = τ − Q_d``.

Compiled signatures::

    environment_begin(ep, es, k, t, L, q, qd)      once per control period, before the plant
    environment_force(ep, es, t, s, q, qd, tau)    at every RK4 stage (time t, s into the
                                                   period, state q, qd): subtracts the
                                                   environment's generalized force from tau
                                                   (the force acting on the plant) in place

The ocean (currents and waves, :mod:`uvms.ocean.environment`) is an environment too.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, ClassVar

import numba as nb
import numpy as np

from uvms.cache import numba_cache_depends_on
from uvms.parts import BuildContext, Part, PerDof, Registry
from uvms.validation import Range

__all__ = [
    "Environment",
    "ENVIRONMENTS",
    "NoEnvironment",
    "SineDisturbance",
    "no_begin",
    "no_force",
    "sine_force",
]


class Environment(Part):
    """Base class of the environment parts: ``force`` is the compiled ``environment_force``."""

    kind: ClassVar[str] = "environment"
    stages: ClassVar[dict[str, str]] = {"environment_begin": "begin", "environment_force": "force"}


#: Registry of ``disturbance.type`` names.
ENVIRONMENTS: Registry[type[Environment]] = Registry("disturbance", "disturbance.type")


# the cached code of this module's functions is kept in the uvms cache, named by content
numba_cache_depends_on(__file__, ())


@nb.njit(cache=True, inline="always")
def no_begin(
    ep: tuple[np.ndarray, ...], es: np.ndarray, k: int, t: float, L: float, q: np.ndarray, qd: np.ndarray
) -> None:
    """No periodic update."""
    return


@nb.njit(cache=True, inline="always")
def no_force(
    ep: tuple[np.ndarray, ...],
    es: np.ndarray,
    t: float,
    s: float,
    q: np.ndarray,
    qd: np.ndarray,
    tau: np.ndarray,
) -> None:
    """Nothing acts on the plant besides ``tau``."""
    return


@nb.njit(cache=True, inline="always")
def sine_force(
    ep: tuple[np.ndarray, ...],
    es: np.ndarray,
    t: float,
    s: float,
    q: np.ndarray,
    qd: np.ndarray,
    tau: np.ndarray,
) -> None:
    """``tau_i -= a_i sin(2π f_i t + ϕ_i)``; rows of ``ep[0]`` are ``(a, f [Hz], ϕ)``."""
    dist, active = ep
    if active[0] != 0.0:
        for i in range(tau.shape[0]):
            tau[i] -= dist[i, 0] * math.sin(2.0 * math.pi * dist[i, 1] * t + dist[i, 2])


@ENVIRONMENTS.register
@dataclasses.dataclass(frozen=True)
class NoEnvironment(Environment):
    """No disturbance."""

    type_name: ClassVar[str] = "none"
    begin: ClassVar[Any] = no_begin
    force: ClassVar[Any] = no_force


@ENVIRONMENTS.register
@dataclasses.dataclass(frozen=True)
class SineDisturbance(Environment):
    """``Q_d,i(t) = amplitude_i sin(2π frequency_i t + phase_i)`` (Eq. 36).

    Parameters
    ----------
    amplitude : tuple of float
        ``a_i`` [N or N m] (Eq. 36: 1).
    frequency : tuple of float
        ``f_i`` [Hz], ≥ 0 (Eq. 36: 4, i.e. ``sin(8πt)``).
    phase : tuple of float
        ``ϕ_i`` [rad].
    """

    type_name: ClassVar[str] = "sine"
    per_dof: ClassVar[dict[str, PerDof]] = {
        "amplitude": PerDof("amplitude", 1.0, Range(unit="N or N m")),
        "frequency": PerDof("frequency", 4.0, Range(low=0.0, unit="Hz")),
        "phase": PerDof("phase", 0.0, Range(unit="rad")),
    }

    begin: ClassVar[Any] = no_begin
    force: ClassVar[Any] = sine_force

    amplitude: tuple[float, ...] = ()
    frequency: tuple[float, ...] = ()
    phase: tuple[float, ...] = ()

    def pack(self, ctx: BuildContext) -> tuple[np.ndarray, ...]:
        """``(rows (a, f, ϕ) per coordinate, [whether any amplitude is non-zero])``."""
        rows = np.ascontiguousarray(
            np.stack(
                [
                    np.asarray(self.amplitude, float),
                    np.asarray(self.frequency, float),
                    np.asarray(self.phase, float),
                ],
                axis=1,
            )
        )
        if rows.shape != (ctx.n, 3):
            raise ValueError(f"disturbance must have {ctx.n} rows, got {rows.shape[0]}")
        return (rows, np.array([1.0 if np.any(rows[:, 0] != 0.0) else 0.0]))
