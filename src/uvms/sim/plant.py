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
from uvms.model import entry_of, model_entry
from uvms.parts import BuildContext, Part
from uvms.sim.expr import STACK, compile_expression, eval_on_grid, pack_schedules

#: Most times a schedule is checked at before a run.
MAX_GRID = 4_000_000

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
                raise ConfigError(
                    f"plant.schedule.{name}",
                    "is not a runtime parameter of the model",
                    ", ".join(self.model.param_names),
                )
            ops, consts = compile_expression(text, f"plant.schedule.{name}")
            programs.append((self.model.param_index(name), ops, consts))
        object.__setattr__(self, "_programs", tuple(programs))
        object.__setattr__(self, "_checked", set())

    def check_schedules(self, duration: float, L: float, substeps: int) -> None:
        """Check every scheduled parameter on the times the run will evaluate it at.

        The values must be finite and satisfy the range of the parameter's constant form
        (``uvms.model.ModelEntry.check_runtime``). The times are every RK4 stage of the run
        (``k L + (m + c) h``, ``c ∈ {0, ½, 1}``, ``h = L / substeps``), or 4·10⁶ evenly
        spaced times for longer runs.

        Parameters
        ----------
        duration, L : float
            The run's duration and control period [s].
        substeps : int
            RK4 steps per period.

        Raises
        ------
        ConfigError
            Naming ``plant.schedule.<name>``, the value and the time.
        """
        key = (float(duration), float(L), int(substeps))
        # _programs, _checked: set by __post_init__ on the frozen instance (the set hides Part._checked)
        if not self._programs or key in self._checked:  # type: ignore[attr-defined, operator]
            return
        nsteps = int(round(duration / L))
        h = L / substeps
        if nsteps * substeps * 2 + 1 <= MAX_GRID:
            starts = (np.arange(nsteps)[:, None] * L + np.arange(substeps)[None, :] * h).ravel()
            ts = np.unique(np.concatenate([starts, starts + 0.5 * h, starts + h, [0.0]]))
        else:
            ts = np.linspace(0.0, nsteps * L, MAX_GRID)
        entry = entry_of(self.model)
        names = self.model.param_names
        for index, ops, consts in self._programs:  # type: ignore[attr-defined]  # see check_schedules
            name = names[index]
            values = eval_on_grid(ops, consts, ts)
            bad = ~np.isfinite(values)
            field = f"plant.schedule.{name}"
            if np.any(bad):
                i = int(np.argmax(bad))
                raise ConfigError(field, f"is {values[i]} at t = {ts[i]:g} s", "finite values over the run")
            for i in (int(np.argmin(values)), int(np.argmax(values))):
                try:
                    if entry is not None:
                        entry.check_runtime(self.model, name, float(values[i]), field)
                    elif values[i] < 0.0:
                        raise ConfigError(field, f"is {values[i]:g}", "[0, inf)")
                except ConfigError as exc:
                    raise ConfigError(field, f"{exc.problem} at t = {ts[i]:g} s", exc.allowed) from None
        self._checked.add(key)  # type: ignore[attr-defined]  # see above

    @property
    def n(self) -> int:
        """Number of generalized coordinates."""
        return int(self.model.n)

    @property
    def names(self) -> tuple[str, ...]:
        """Coordinate names."""
        return tuple(self.model.names)

    def pack(self, ctx: BuildContext) -> tuple[np.ndarray, ...]:
        """``(p, schedule index, bounds, ops, constants, scratch stack)`` (``uvms.sim.expr``)."""
        sidx, sb, sops, sconst = pack_schedules(list(self._programs))  # type: ignore[attr-defined]
        p_work = np.array(self.model.p, dtype=np.float64)
        return (p_work, sidx, sb, sops, sconst, np.empty(STACK))

    def functions(self) -> dict[str, Callable[..., Any]]:
        """The model's kernels (the loop itself evaluates the schedules packed by :meth:`pack`)."""
        k = self.model.kernels
        return {
            "forward_dynamics": k.forward_dynamics,
            "mass_matrix": k.mass_matrix,
            "coriolis": k.coriolis,
            "drag": k.drag,
            "restoring": k.restoring,
        }

    def nominal_parameters(self, kind: str) -> np.ndarray:
        """Parameter vector of a controller's nominal model (schedules not applied).

        Parameters
        ----------
        kind : {"full", "rigid"}
            ``"rigid"`` zeroes added mass, drag and buoyancy as the model's registry
            entry says (``uvms.model.ModelEntry.rigid_zero``).

        Returns
        -------
        numpy.ndarray
        """
        entry = entry_of(self.model)
        if entry is not None:
            return entry.nominal_parameters(self.model, kind)
        if kind != "full":  # a model outside the registry has no rigid-body variant
            raise ConfigError(
                "controller.model",
                f"nominal model {kind!r} needs a plant registered in uvms.model.MODELS",
                "'full'",
            )
        return np.array(self.model.p, dtype=np.float64)

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any], n: int, prefix: str = "plant") -> Plant:
        """The plant of a ``[plant]`` table, its model built by :data:`uvms.model.MODELS`."""
        entry = model_entry(cfg.get("model"), f"{prefix}.model")
        return cls(model=entry.build(cfg), schedules=dict(cfg.get("schedule", {})))
