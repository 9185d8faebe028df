"""Sensor parts: the true state ``(q, q̇)`` -> the measurement the controller sees.

- ``"none"``: exact measurement;
- ``"gaussian"``: additive white Gaussian noise of given standard deviations, drawn
  from the run's seed before the loop (one draw per control sample), so reruns are
  bitwise identical.

Compiled signature: ``sensor_measure(sp, ss, k, t, q, qd, qm, qdm)``.
"""

from __future__ import annotations

import dataclasses
from typing import Any, ClassVar

import numba as nb
import numpy as np

from uvms.cache import numba_cache_depends_on
from uvms.parts import BuildContext, Part, PerDof, Registry
from uvms.validation import Range

#: A standard deviation: >= 0, in the coordinate's unit (m or rad, m/s or rad/s).
STD = Range(low=0.0, unit="m or rad (per second for qd)")

__all__ = ["Sensor", "SENSORS", "ExactSensor", "GaussianNoise", "exact_measure", "noisy_measure"]


class Sensor(Part):
    """Base class of the sensor parts: ``measure`` is the compiled ``sensor_measure``."""

    kind: ClassVar[str] = "sensor"
    stages: ClassVar[dict[str, str]] = {"sensor_measure": "measure"}


#: Registry of ``noise.type`` names.
SENSORS: Registry[type[Sensor]] = Registry("sensor", "noise.type")


# the cached code of this module's functions is kept in the uvms cache, named by content
numba_cache_depends_on(__file__, ())


@nb.njit(cache=True, inline="always")
def exact_measure(
    sp: tuple[np.ndarray, ...],
    ss: np.ndarray,
    k: int,
    t: float,
    q: np.ndarray,
    qd: np.ndarray,
    qm: np.ndarray,
    qdm: np.ndarray,
) -> None:
    """``q_m = q``, ``q̇_m = q̇``."""
    for i in range(q.shape[0]):
        qm[i] = q[i]
        qdm[i] = qd[i]


@nb.njit(cache=True, inline="always")
def noisy_measure(
    sp: tuple[np.ndarray, ...],
    ss: np.ndarray,
    k: int,
    t: float,
    q: np.ndarray,
    qd: np.ndarray,
    qm: np.ndarray,
    qdm: np.ndarray,
) -> None:
    """``q_m = q + w_k``, ``q̇_m = q̇ + v_k`` with the pre-drawn noise row ``k`` of ``sp[0]``."""
    noise = sp[0]
    n = q.shape[0]
    noisy = noise.shape[0] > 0
    for i in range(n):
        qm[i] = q[i]
        qdm[i] = qd[i]
        if noisy:
            qm[i] += noise[k, i]
            qdm[i] += noise[k, n + i]


@SENSORS.register
@dataclasses.dataclass(frozen=True)
class ExactSensor(Sensor):
    """The controller measures the true state."""

    type_name: ClassVar[str] = "none"
    measure: ClassVar[Any] = exact_measure


@SENSORS.register
@dataclasses.dataclass(frozen=True)
class GaussianNoise(Sensor):
    """Additive Gaussian measurement noise, drawn from the run's seed.

    Parameters
    ----------
    q_std : tuple of float
        Standard deviation on each coordinate [m or rad].
    qd_std : tuple of float
        Standard deviation on each rate [m/s or rad/s].
    """

    type_name: ClassVar[str] = "gaussian"
    per_dof: ClassVar[dict[str, PerDof]] = {
        "q_std": PerDof("q_std", 0.0, STD),
        "qd_std": PerDof("qd_std", 0.0, STD),
    }

    measure: ClassVar[Any] = noisy_measure
    #: Draws one noise row per control period before the run (counted in the run's memory).
    draws_noise: ClassVar[bool] = True

    q_std: tuple[float, ...] = ()
    qd_std: tuple[float, ...] = ()

    def pack(self, ctx: BuildContext) -> tuple[np.ndarray, ...]:
        """``(noise,)``: one row ``(w, v)`` per control sample, no rows if both stds are 0."""
        n = ctx.n
        q_std = np.broadcast_to(np.asarray(self.q_std, float), (n,))
        qd_std = np.broadcast_to(np.asarray(self.qd_std, float), (n,))
        if not (np.any(q_std > 0) or np.any(qd_std > 0)):
            return (np.zeros((0, 2 * n)),)
        rng = np.random.default_rng(ctx.seed)
        std = np.concatenate([q_std, qd_std])
        return (rng.standard_normal((ctx.nsteps + 1, 2 * n)) * std,)
