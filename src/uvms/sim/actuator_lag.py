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
from typing import Any, ClassVar

import numba as nb
import numpy as np

from uvms.cache import numba_cache_depends_on
from uvms.parts import BuildContext, Layout, PerDof
from uvms.sim.actuators import ACTUATORS, Actuator, ideal_begin
from uvms.validation import Range

__all__ = ["FirstOrderLag", "lag_commit", "lag_output"]


# the cached code of this module's functions is kept in the uvms cache, named by content
numba_cache_depends_on(__file__, ())


@nb.njit(cache=True, inline="always")
def lag_output(
    ap: tuple[np.ndarray, ...],
    as_: np.ndarray,
    tau: np.ndarray,
    s: float,
    q: np.ndarray,
    qd: np.ndarray,
    out: np.ndarray,
) -> None:
    """``out_i = τ_i + (τ_a,i − τ_i) e^(−s/T_i)`` with ``τ_a`` the state at the period start."""
    inv_T = ap[0]
    for i in range(tau.shape[0]):
        out[i] = tau[i] + (as_[i] - tau[i]) * math.exp(-s * inv_T[i])


@nb.njit(cache=True, inline="always")
def lag_commit(ap: tuple[np.ndarray, ...], as_: np.ndarray, tau: np.ndarray, L: float) -> None:
    """``τ_a ← τ_a(t_k + L)``."""
    inv_T = ap[0]
    for i in range(tau.shape[0]):
        as_[i] = tau[i] + (as_[i] - tau[i]) * math.exp(-L * inv_T[i])


@ACTUATORS.register
@dataclasses.dataclass(frozen=True)
class FirstOrderLag(Actuator):
    """First-order lag ``T τ̇_a = τ − τ_a`` per coordinate, starting from ``τ_a(0) = 0``.

    Parameters
    ----------
    time_constant : tuple of float
        ``T`` per coordinate [s], > 0.
    """

    type_name: ClassVar[str] = "first-order"
    per_dof: ClassVar[dict[str, PerDof]] = {
        "time_constant": PerDof("time_constant", 0.05, Range(low=0.0, low_open=True, unit="s"))
    }
    layout: ClassVar[Layout] = Layout(applied=lambda n: n)
    begin: ClassVar[Any] = ideal_begin
    output: ClassVar[Any] = lag_output
    commit: ClassVar[Any] = lag_commit

    time_constant: tuple[float, ...] = ()

    def pack(self, ctx: BuildContext) -> tuple[np.ndarray, ...]:
        """``(1 / T,)``: the lag's rate per coordinate."""
        T = np.broadcast_to(np.asarray(self.time_constant, dtype=np.float64), (ctx.n,))
        return (np.ascontiguousarray(1.0 / T),)
