"""Actuator parts: commanded torque τ (held over the period) -> torque applied to the plant.

Compiled signatures::

    actuator_output(ap, as_, tau, s, out)   applied torque at s ∈ [0, L] into the period
    actuator_commit(ap, as_, tau, L)        update the state at the end of the period

- ``"ideal"``: the plant receives exactly the commanded torque;
- ``"first-order"`` (:mod:`uvms.sim.actuator_lag`): a first-order lag per coordinate.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from typing import Any, ClassVar

import numba as nb
import numpy as np

from uvms.parts import BuildContext, Part, Registry, check_keys

__all__ = ["ACTUATORS", "IdealActuator", "ideal_commit", "ideal_output"]

#: Registry of ``actuator.type`` names.
ACTUATORS: Registry = Registry("actuator", "actuator.type")


@nb.njit(cache=True, inline="always")
def ideal_output(ap, as_, tau, s, out):
    """``out = tau``."""
    for i in range(tau.shape[0]):
        out[i] = tau[i]


@nb.njit(cache=True, inline="always")
def ideal_commit(ap, as_, tau, L):
    """No state."""
    return


@ACTUATORS.register
@dataclasses.dataclass(frozen=True)
class IdealActuator(Part):
    """The applied torque equals the commanded one."""

    kind: ClassVar[str] = "actuator"
    type_name: ClassVar[str] = "ideal"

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
        """``actuator_output`` and ``actuator_commit``.

        Returns
        -------
        dict of str to numba dispatcher
        """
        return {"actuator_output": ideal_output, "actuator_commit": ideal_commit}

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any], n: int,
                    prefix: str = "actuator") -> IdealActuator:
        """From ``{type = "ideal"}``.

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
        IdealActuator
        """
        check_keys(cfg, ("type",), prefix)
        return cls()
