"""A first-order actuator lag: the example of a part added without editing the loop.

Each coordinate's applied torque ``τ_a`` follows the commanded one through
``T τ̇_a = τ − τ_a``.  With ``τ`` held over a control period (zero-order hold),
the lag has the exact solution ``τ_a(t_k + s) = τ_k + (τ_a(t_k) − τ_k) e^(−s/T)``,
which :func:`lag_output` evaluates at every RK4 stage, so the lag adds no
continuous state to the integrator and no discretisation error; :func:`lag_commit`
stores ``τ_a(t_k + L)`` as the next period's start.  ``τ_a(0) = 0``.

Scenario table::

    [actuator]
    type = "first-order"
    time_constant = 0.05      # [s], one number or one per coordinate
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from typing import Any, ClassVar

import numba as nb
import numpy as np

from uvms.control.base import per_dof
from uvms.parts import BuildContext, Layout, Part, check_keys
from uvms.sim.actuators import ACTUATORS

__all__ = ["FirstOrderLag", "lag_commit", "lag_output"]


@nb.njit(cache=True, inline="always")
def lag_output(ap, as_, tau, s, out):
    """``out_i = τ_i + (τ_a,i − τ_i) e^(−s/T_i)`` with ``τ_a`` the state at the period start."""
    inv_T = ap[0]
    for i in range(tau.shape[0]):
        out[i] = tau[i] + (as_[i] - tau[i]) * math.exp(-s * inv_T[i])


@nb.njit(cache=True, inline="always")
def lag_commit(ap, as_, tau, L):
    """``τ_a ← τ_a(t_k + L)``."""
    inv_T = ap[0]
    for i in range(tau.shape[0]):
        as_[i] = tau[i] + (as_[i] - tau[i]) * math.exp(-L * inv_T[i])


@ACTUATORS.register
@dataclasses.dataclass(frozen=True)
class FirstOrderLag(Part):
    """First-order lag ``T τ̇_a = τ − τ_a`` per coordinate, starting from ``τ_a(0) = 0``.

    Parameters
    ----------
    time_constant : tuple of float
        ``T`` per coordinate [s], > 0.
    """

    kind: ClassVar[str] = "actuator"
    type_name: ClassVar[str] = "first-order"
    keys: ClassVar[tuple[str, ...]] = ("time_constant",)
    defaults: ClassVar[dict[str, Any]] = {"time_constant": 0.05}
    layout: ClassVar[Layout] = Layout(applied=lambda n: n)

    time_constant: tuple[float, ...] = ()

    def pack(self, ctx: BuildContext) -> tuple[np.ndarray, ...]:
        """``(1 / T,)``.

        Parameters
        ----------
        ctx : BuildContext
            The run.

        Returns
        -------
        tuple of numpy.ndarray
        """
        T = np.broadcast_to(np.asarray(self.time_constant, dtype=np.float64), (ctx.n,))
        return (np.ascontiguousarray(1.0 / T),)

    def functions(self) -> dict[str, Callable[..., Any]]:
        """``actuator_output`` and ``actuator_commit``.

        Returns
        -------
        dict of str to numba dispatcher
        """
        return {"actuator_output": lag_output, "actuator_commit": lag_commit}

    @classmethod
    def resolve(cls, cfg: Mapping[str, Any], n: int, prefix: str) -> dict[str, Any]:
        """``time_constant`` as given (a number or a list of ``n``).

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
        value = cfg.get("time_constant", cls.defaults["time_constant"])
        vals = per_dof(f"{prefix}.time_constant", value, n, positive=True)
        return {"type": cls.type_name,
                "time_constant": list(vals) if isinstance(value, list) else vals[0]}

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any], n: int,
                    prefix: str = "actuator") -> FirstOrderLag:
        """From ``{type = "first-order", time_constant = T}``.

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
        FirstOrderLag
        """
        check_keys(cfg, ("type", *cls.keys), prefix)
        return cls(time_constant=per_dof(
            f"{prefix}.time_constant", cfg.get("time_constant", cls.defaults["time_constant"]),
            n, positive=True))
