"""Environment parts: generalized forces of the surroundings on the plant.

- ``"none"``: no external force;
- ``"sine"``: the paper's disturbance ``Q_d,i(t) = a_i sin(2π f_i t + ϕ_i)`` (Eq. 36),
  which enters as ``M q̈ + C + D + h = τ − Q_d``.

Compiled signature: ``environment_force(ep, es, t, q, qd, tau)``: subtracts the
environment's generalized force from ``tau`` (the torque acting on the plant) in place.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from typing import Any, ClassVar

import numba as nb
import numpy as np

from uvms.control.base import per_dof
from uvms.parts import BuildContext, Part, Registry, check_keys

__all__ = ["ENVIRONMENTS", "NoEnvironment", "SineDisturbance", "no_force", "sine_force"]

#: Registry of ``disturbance.type`` names.
ENVIRONMENTS: Registry = Registry("disturbance", "disturbance.type")


@nb.njit(cache=True, inline="always")
def no_force(ep, es, t, q, qd, tau):
    """Nothing acts on the plant besides ``tau``."""
    return


@nb.njit(cache=True, inline="always")
def sine_force(ep, es, t, q, qd, tau):
    """``tau_i -= a_i sin(2π f_i t + ϕ_i)``; rows of ``ep[0]`` are ``(a, f [Hz], ϕ)``."""
    dist, active = ep
    if active[0] != 0.0:
        for i in range(tau.shape[0]):
            tau[i] -= dist[i, 0] * math.sin(2.0 * math.pi * dist[i, 1] * t + dist[i, 2])


@ENVIRONMENTS.register
@dataclasses.dataclass(frozen=True)
class NoEnvironment(Part):
    """No disturbance."""

    kind: ClassVar[str] = "environment"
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
        """``environment_force``.

        Returns
        -------
        dict of str to numba dispatcher
        """
        return {"environment_force": no_force}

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
    def from_config(cls, cfg: Mapping[str, Any], n: int,
                    prefix: str = "disturbance") -> NoEnvironment:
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
        NoEnvironment
        """
        check_keys(cfg, ("type",), prefix)
        return cls()


@ENVIRONMENTS.register
@dataclasses.dataclass(frozen=True)
class SineDisturbance(Part):
    """``Q_d,i(t) = amplitude_i sin(2π frequency_i t + phase_i)`` (Eq. 36).

    Parameters
    ----------
    amplitude : tuple of float
        ``a_i`` [N or N m] (Eq. 36: 1).
    frequency : tuple of float
        ``f_i`` [Hz] (Eq. 36: 4, i.e. ``sin(8πt)``).
    phase : tuple of float
        ``ϕ_i`` [rad].
    """

    kind: ClassVar[str] = "environment"
    type_name: ClassVar[str] = "sine"
    keys: ClassVar[tuple[str, ...]] = ("amplitude", "frequency", "phase")
    defaults: ClassVar[dict[str, Any]] = {"amplitude": 1.0, "frequency": 4.0, "phase": 0.0}

    amplitude: tuple[float, ...] = ()
    frequency: tuple[float, ...] = ()
    phase: tuple[float, ...] = ()

    def rows(self) -> np.ndarray:
        """Rows ``(a, f, ϕ)`` per coordinate.

        Returns
        -------
        numpy.ndarray (n, 3)
        """
        return np.ascontiguousarray(np.stack([np.asarray(self.amplitude, float),
                                              np.asarray(self.frequency, float),
                                              np.asarray(self.phase, float)], axis=1))

    def pack(self, ctx: BuildContext) -> tuple[np.ndarray, ...]:
        """``(rows (n, 3), [any amplitude non-zero])``.

        Parameters
        ----------
        ctx : BuildContext
            The run.

        Returns
        -------
        tuple of numpy.ndarray
        """
        rows = self.rows()
        if rows.shape != (ctx.n, 3):
            raise ValueError(f"disturbance must have {ctx.n} rows, got {rows.shape[0]}")
        return (rows, np.array([1.0 if np.any(rows[:, 0] != 0.0) else 0.0]))

    def functions(self) -> dict[str, Callable[..., Any]]:
        """``environment_force``.

        Returns
        -------
        dict of str to numba dispatcher
        """
        return {"environment_force": sine_force}

    @classmethod
    def resolve(cls, cfg: Mapping[str, Any], n: int, prefix: str) -> dict[str, Any]:
        """Each key a number if it is one value for every coordinate, else a list.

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
        for key, default in cls.defaults.items():
            vals = per_dof(f"{prefix}.{key}", cfg.get(key, default), n,
                           nonnegative=key == "frequency")
            out[key] = vals[0] if len(set(vals)) == 1 and not isinstance(cfg.get(key), list) \
                else list(vals)
        return out

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any], n: int,
                    prefix: str = "disturbance") -> SineDisturbance:
        """From ``{type = "sine", amplitude = ..., frequency = ..., phase = ...}``.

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
        SineDisturbance
        """
        check_keys(cfg, ("type", *cls.keys), prefix)
        return cls(**{k: per_dof(f"{prefix}.{k}", cfg.get(k, d), n,
                                 nonnegative=k == "frequency")
                      for k, d in cls.defaults.items()})
