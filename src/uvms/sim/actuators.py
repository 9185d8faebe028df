"""Actuator parts: commanded torque τ (held over the period) -> torque applied to the plant.

Compiled signatures::

    actuator_output(ap, as_, tau, s, out)   applied torque at s ∈ [0, L] into the period
    actuator_commit(ap, as_, tau, L)        update the state at the end of the period

- ``"ideal"``: the plant receives exactly the commanded torque;
- ``"first-order"`` (:mod:`uvms.sim.actuator_lag`): a first-order lag per coordinate.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any, ClassVar

import numba as nb

from uvms.cache import numba_cache_depends_on
from uvms.parts import Part, Registry

if TYPE_CHECKING:
    import numpy as np

__all__ = ["Actuator", "ACTUATORS", "IdealActuator", "ideal_commit", "ideal_output"]


class Actuator(Part):
    """Base class of the actuators: ``output`` and ``commit`` are their compiled stages."""

    kind: ClassVar[str] = "actuator"
    stages: ClassVar[dict[str, str]] = {"actuator_output": "output", "actuator_commit": "commit"}


#: Registry of ``actuator.type`` names.
ACTUATORS: Registry[type[Actuator]] = Registry("actuator", "actuator.type")


# the cached code of this module's functions is kept in the uvms cache, named by content
numba_cache_depends_on(__file__, ())


@nb.njit(cache=True, inline="always")
def ideal_output(
    ap: tuple[np.ndarray, ...], as_: np.ndarray, tau: np.ndarray, s: float, out: np.ndarray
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
    output: ClassVar[Any] = ideal_output
    commit: ClassVar[Any] = ideal_commit
