"""Sensor parts: the true state ``(q, q̇)`` -> the measurement the controller sees.

- ``"none"``: exact measurement;
- ``"gaussian"``: additive white Gaussian noise of given standard deviations, drawn
  from the run's seed before the loop (one draw per control sample), so reruns are
  bitwise identical.

Compiled signature: ``sensor_measure(sp, ss, k, t, q, qd, qm, qdm)``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from typing import Any, ClassVar

import numba as nb
import numpy as np

from uvms.control.base import per_dof
from uvms.parts import BuildContext, Part, Registry, check_keys

__all__ = ["SENSORS", "ExactSensor", "GaussianNoise", "exact_measure", "noisy_measure"]

#: Registry of ``noise.type`` names.
SENSORS: Registry = Registry("sensor", "noise.type")


@nb.njit(cache=True, inline="always")
def exact_measure(sp, ss, k, t, q, qd, qm, qdm):
    """``q_m = q``, ``q̇_m = q̇``."""
    for i in range(q.shape[0]):
        qm[i] = q[i]
        qdm[i] = qd[i]


@nb.njit(cache=True, inline="always")
def noisy_measure(sp, ss, k, t, q, qd, qm, qdm):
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
class ExactSensor(Part):
    """The controller measures the true state."""

    kind: ClassVar[str] = "sensor"
    type_name: ClassVar[str] = "none"

    def pack(self, ctx: BuildContext) -> tuple[np.ndarray, ...]:
        """No parameters (one placeholder array).

        Parameters
        ----------
        ctx : BuildContext
            The run.

        Returns
        -------
        tuple of numpy.ndarray
        """
        return (np.zeros(1),)

    def functions(self) -> dict[str, Callable[..., Any]]:
        """``sensor_measure``.

        Returns
        -------
        dict of str to numba dispatcher
        """
        return {"sensor_measure": exact_measure}

    @classmethod
    def resolve(cls, cfg: Mapping[str, Any], n: int, prefix: str) -> dict[str, Any]:
        """``{type = "none"}``.

        Parameters
        ----------
        cfg : mapping
            The table.
        n : int
            Number of coordinates.
        prefix : str
            Dotted table name.

        Returns
        -------
        dict
        """
        check_keys(cfg, ("type",), prefix)
        return {"type": "none"}

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any], n: int, prefix: str = "noise") -> ExactSensor:
        """From ``{type = "none"}``.

        Parameters
        ----------
        cfg : mapping
            The table.
        n : int
            Number of coordinates.
        prefix : str
            Dotted table name.

        Returns
        -------
        ExactSensor
        """
        check_keys(cfg, ("type",), prefix)
        return cls()


@SENSORS.register
@dataclasses.dataclass(frozen=True)
class GaussianNoise(Part):
    """Additive Gaussian measurement noise, drawn from the run's seed.

    Parameters
    ----------
    q_std : tuple of float
        Standard deviation on each coordinate [m or rad].
    qd_std : tuple of float
        Standard deviation on each rate [m/s or rad/s].
    """

    kind: ClassVar[str] = "sensor"
    type_name: ClassVar[str] = "gaussian"
    keys: ClassVar[tuple[str, ...]] = ("q_std", "qd_std")
    defaults: ClassVar[dict[str, Any]] = {"q_std": 0.0, "qd_std": 0.0}

    q_std: tuple[float, ...] = ()
    qd_std: tuple[float, ...] = ()

    def pack(self, ctx: BuildContext) -> tuple[np.ndarray, ...]:
        """``(noise,)``: one row ``(w, v)`` per control sample, or no rows if both stds are 0.

        Parameters
        ----------
        ctx : BuildContext
            The run (its seed and number of samples).

        Returns
        -------
        tuple of numpy.ndarray
        """
        n = ctx.n
        q_std = np.broadcast_to(np.asarray(self.q_std, float), (n,))
        qd_std = np.broadcast_to(np.asarray(self.qd_std, float), (n,))
        if not (np.any(q_std > 0) or np.any(qd_std > 0)):
            return (np.zeros((0, 2 * n)),)
        rng = np.random.default_rng(ctx.seed)
        std = np.concatenate([q_std, qd_std])
        return (rng.standard_normal((ctx.nsteps + 1, 2 * n)) * std,)

    def functions(self) -> dict[str, Callable[..., Any]]:
        """``sensor_measure``.

        Returns
        -------
        dict of str to numba dispatcher
        """
        return {"sensor_measure": noisy_measure}

    @classmethod
    def resolve(cls, cfg: Mapping[str, Any], n: int, prefix: str) -> dict[str, Any]:
        """Standard deviations as given (a number, or a list of ``n``).

        Parameters
        ----------
        cfg : mapping
            The table.
        n : int
            Number of coordinates.
        prefix : str
            Dotted table name.

        Returns
        -------
        dict
        """
        check_keys(cfg, ("type", *cls.keys), prefix)
        out: dict[str, Any] = {"type": cls.type_name}
        for key in cls.keys:
            vals = per_dof(f"{prefix}.{key}", cfg.get(key, 0.0), n, nonnegative=True)
            out[key] = list(vals) if isinstance(cfg.get(key), list) else vals[0]
        return out

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any], n: int,
                    prefix: str = "noise") -> GaussianNoise:
        """From ``{type = "gaussian", q_std = ..., qd_std = ...}``.

        Parameters
        ----------
        cfg : mapping
            The table.
        n : int
            Number of coordinates.
        prefix : str
            Dotted table name.

        Returns
        -------
        GaussianNoise
        """
        check_keys(cfg, ("type", *cls.keys), prefix)
        return cls(q_std=per_dof(f"{prefix}.q_std", cfg.get("q_std", 0.0), n, nonnegative=True),
                   qd_std=per_dof(f"{prefix}.qd_std", cfg.get("qd_std", 0.0), n,
                                  nonnegative=True))
