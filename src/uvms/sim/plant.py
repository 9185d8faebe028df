"""The plant part: a model's compiled kernels plus schedules of its runtime parameters.

A schedule such as ``m_l(t) = 20 + 5 cos t`` (Eq. 36) changes the plant only: the
controller's nominal model keeps the plant's parameters without schedules.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from typing import Any, ClassVar

import numpy as np

from uvms.errors import ConfigError
from uvms.model import NOMINAL_KINDS, entry_of, model_entry
from uvms.parts import BuildContext, Part
from uvms.sim.expr import STACK, compile_expression, pack_schedules

__all__ = ["Plant"]


@dataclasses.dataclass(frozen=True)
class Plant(Part):
    """A :class:`uvms.model.Model` (or anything shaped like one) with parameter schedules.

    Parameters
    ----------
    model : Model
        Provides ``kernels``, ``p``, ``n``, ``names``, ``param_names`` and
        ``param_index``.
    schedules : mapping of str to str
        Runtime parameter name -> expression in ``t`` (plant only).
    """

    kind: ClassVar[str] = "plant"
    type_name: ClassVar[str] = "model"

    model: Any = None
    schedules: Mapping[str, str] = dataclasses.field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.model is None:
            raise ConfigError("plant", "no model given", "a uvms.model.Model")
        programs = []
        for name, text in dict(self.schedules).items():
            if name not in self.model.param_names:
                raise ConfigError(f"plant.schedule.{name}",
                                  "is not a runtime parameter of the model",
                                  ", ".join(self.model.param_names))
            ops, consts = compile_expression(text, f"plant.schedule.{name}")
            programs.append((self.model.param_index(name), ops, consts))
        object.__setattr__(self, "_programs", tuple(programs))

    @property
    def n(self) -> int:
        """Number of generalized coordinates."""
        return int(self.model.n)

    @property
    def names(self) -> tuple[str, ...]:
        """Coordinate names."""
        return tuple(self.model.names)

    def pack(self, ctx: BuildContext) -> tuple[np.ndarray, ...]:
        """``(p, schedule index, bounds, ops, constants, scratch stack)`` (:mod:`uvms.sim.expr`)."""
        sidx, sb, sops, sconst = pack_schedules(list(self._programs))  # type: ignore[attr-defined]
        p_work = np.array(self.model.p, dtype=np.float64)
        return (p_work, sidx, sb, sops, sconst, np.empty(STACK))

    def functions(self) -> dict[str, Callable[..., Any]]:
        """The model's kernels (the loop itself evaluates the schedules packed by :meth:`pack`)."""
        k = self.model.kernels
        return {"forward_dynamics": k.forward_dynamics,
                "mass_matrix": k.mass_matrix, "coriolis": k.coriolis, "drag": k.drag,
                "restoring": k.restoring}

    def nominal_parameters(self, kind: str) -> np.ndarray:
        """Parameter vector of a controller's nominal model (schedules not applied).

        Parameters
        ----------
        kind : {"full", "rigid"}
            ``"rigid"`` zeroes added mass, drag and buoyancy as the model's registry
            entry says (:attr:`uvms.model.ModelEntry.rigid_zero`).

        Returns
        -------
        numpy.ndarray
        """
        if kind not in NOMINAL_KINDS:
            raise ConfigError("controller.model", f"unknown nominal model {kind!r}",
                              ", ".join(NOMINAL_KINDS))
        if kind == "full":
            return np.array(self.model.p, dtype=np.float64)
        entry = entry_of(self.model)
        if entry is None:
            raise ConfigError("controller.model", "the 'rigid' nominal model needs a plant "
                              "registered in uvms.model.MODELS", "'full'")
        return entry.nominal_parameters(self.model, kind)

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any], n: int, prefix: str = "plant") -> Plant:
        """The plant of a ``[plant]`` table, its model built by :data:`uvms.model.MODELS`."""
        entry = model_entry(cfg.get("model"), f"{prefix}.model")
        return cls(model=entry.build(cfg), schedules=dict(cfg.get("schedule", {})))
