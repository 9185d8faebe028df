"""Actuator parts: commanded torque τ (held over the period) -> torque applied to the plant.

Compiled signatures::

    actuator_begin(ap, as_, k, t, L, q, qd, tau)   once per period, after the controller
    actuator_output(ap, as_, tau, s, q, qd, out)   delivered force at s ∈ [0, L] into the
                                                   period, at the stage's state (q, qd)
    actuator_commit(ap, as_, tau, L)               update the state at the end of the period

- ``"ideal"``: the plant receives exactly the commanded torque;
- ``"first-order"`` (:mod:`uvms.sim.actuator_lag`): a first-order lag per coordinate;
- ``"thrusters"`` (:mod:`uvms.sim.thrusters`): thrusters with allocation and dynamics, and
  joint motors.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any, ClassVar

import numba as nb

from uvms.cache import numba_cache_depends_on
from uvms.parts import Part, Registry

if TYPE_CHECKING:
    import numpy as np

__all__ = ["Actuator", "ACTUATORS", "IdealActuator", "ideal_begin", "ideal_commit", "ideal_output"]


class Actuator(Part):
    """Base class of the actuators: ``begin``, ``output`` and ``commit`` are their compiled stages."""

    kind: ClassVar[str] = "actuator"
    stages: ClassVar[dict[str, str]] = {
        "actuator_begin": "begin",
        "actuator_output": "output",
        "actuator_commit": "commit",
    }


#: Registry of ``actuator.type`` names.
ACTUATORS: Registry[type[Actuator]] = Registry("actuator", "actuator.type")


# the cached code of this module's functions is kept in the uvms cache, named by content
numba_cache_depends_on(__file__, ())


@nb.njit(cache=True, inline="always")
def ideal_begin(
    ap: tuple[np.ndarray, ...],
    as_: np.ndarray,
    k: int,
    t: float,
    L: float,
    q: np.ndarray,
    qd: np.ndarray,
    tau: np.ndarray,
) -> None:
    """No periodic update."""
    return


@nb.njit(cache=True, inline="always")
def ideal_output(
    ap: tuple[np.ndarray, ...],
    as_: np.ndarray,
    tau: np.ndarray,
    s: float,
    q: np.ndarray,
    qd: np.ndarray,
    out: np.ndarray,
) -> None:
    """``out = tau``."""
    for i in range(tau.shape[0]):
        out[i] = tau[i]


@nb.njit(cache=True, inline="always")
def ideal_commit(ap: tuple[np.ndarray, ...], as_: np.ndarray, tau: np.ndarray, L: float) -> None:
    """No state."""
    return


@ACTUATORS.register
@dataclasses.dataclass(frozen=True)
class IdealActuator(Actuator):
    """The applied torque equals the commanded one."""

    type_name: ClassVar[str] = "ideal"
    begin: ClassVar[Any] = ideal_begin
    output: ClassVar[Any] = ideal_output
    commit: ClassVar[Any] = ideal_commit
