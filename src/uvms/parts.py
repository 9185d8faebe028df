"""The parts protocol: what every piece of a closed loop declares.

A closed loop is composed of parts of fixed *kinds* (the order in which the
simulator calls them each control period is in ``uvms.sim.loop``):

=========== ======================================= ======================
kind        does                                    scenario table
=========== ======================================= ======================
plant       model kernels plus parameter schedules  ``[plant]``
reference   ``q_d(t), q̇_d(t), q̈_d(t)``              ``[reference]``
sensor      true state -> measurement               ``[noise]``
tuner       controller signals -> gains             ``[controller.tuner]``
controller  measurement, reference, gains -> τ      ``[controller]``
actuator    commanded τ -> applied τ                ``[actuator]``
environment forces on the plant (``Q_d`` of Eq. 36) ``[disturbance]``
=========== ======================================= ======================

Each part is a frozen, validated dataclass (its parameters, with units in its
docstring) that declares

- its discrete state, as a :class:`Layout` of named blocks whose sizes depend
  on the number of coordinates ``n`` (one definition: the compiled functions
  read the offsets from the packed parameters, tests and users read the named
  views from :meth:`Layout.views`);
- its packed parameters, a tuple of contiguous float64/int64 arrays built by
  :meth:`Part.pack` for one :class:`BuildContext`;
- its compiled functions: module-level ``numba.njit(cache=True)`` functions
  with the fixed signature of its kind (listed in ``uvms.sim.loop``).

Parts of one kind are registered by name in a :class:`Registry`; a scenario
table's ``type`` picks one.  Adding a part is a new module with the class and
one registry entry; the loop is never edited.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterator, Mapping
from typing import Any, ClassVar, Generic, NamedTuple, Self, TypeVar

import numpy as np

from uvms.errors import ConfigError
from uvms.validation import REAL, Range, Spec, per_dof

__all__ = ["KINDS", "BuildContext", "Layout", "Part", "PerDof", "Registry", "check_keys"]

#: The kinds of part a closed loop is composed of.
KINDS = ("plant", "reference", "sensor", "tuner", "controller", "actuator", "environment")


@dataclasses.dataclass(frozen=True)
class BuildContext:
    """What a part may need to know to pack its parameters for one run.

    Parameters
    ----------
    n : int
        Number of generalized coordinates of the plant.
    names : tuple of str
        Their names.
    L : float
        Control period [s].
    nsteps : int
        Number of control periods of the run (samples ``k = 0 .. nsteps``).
    seed : int
        Seed of the run (a part draws its random numbers before the loop, from it).
    model : Model or None
        The plant's model (``uvms.model.Model``): the geometry a part may need, e.g. the
        thrusters' or the strips' (``uvms.model.kinematics.chain_of(model)``).
    substeps : int
        RK4 steps per control period: a period's stages sit at ``s = m h`` and
        ``m h + h/2`` into it, ``h = L / substeps``.
    """

    n: int
    names: tuple[str, ...]
    L: float
    nsteps: int
    seed: int = 0
    model: Any = None
    substeps: int = 4


class Layout:
    """Named blocks of a part's discrete state vector, sized from ``n``.

    Parameters
    ----------
    **blocks : callable or int
        Block name -> size, either a number or ``size(n) -> int``.  Blocks are
        laid out in the given order.

    Examples
    --------
    >>> lay = Layout(q_prev=lambda n: n, count=1)
    >>> lay.size(4), lay.offsets(4).tolist()
    (5, [0, 4, 5])
    """

    def __init__(self, **blocks: Callable[[int], int] | int) -> None:
        self._blocks = dict(blocks)

    @property
    def names(self) -> tuple[str, ...]:
        """Block names in layout order."""
        return tuple(self._blocks)

    def sizes(self, n: int) -> dict[str, int]:
        """Size of every block for ``n`` coordinates."""
        return {k: int(v(n) if callable(v) else v) for k, v in self._blocks.items()}

    def size(self, n: int) -> int:
        """Length of the state vector for ``n`` coordinates."""
        return sum(self.sizes(n).values())

    def offsets(self, n: int) -> np.ndarray:
        """Start of every block and the end of the last one (int64, ``len(names) + 1``).

        What compiled functions read the blocks' positions from, for ``n`` coordinates.
        """
        out = [0]
        for s in self.sizes(n).values():
            out.append(out[-1] + s)
        return np.asarray(out, dtype=np.int64)

    def views(self, state: np.ndarray, n: int) -> dict[str, np.ndarray]:
        """Named views into a state vector of :meth:`size` entries (for tests and debugging)."""
        off = self.offsets(n)
        if state.shape != (int(off[-1]),):
            raise ValueError(f"state has shape {state.shape}, the layout needs ({off[-1]},)")
        return {name: state[off[i] : off[i + 1]] for i, name in enumerate(self.names)}


EMPTY = Layout()


class PerDof(NamedTuple):
    """A scenario key holding one value per coordinate (a number or a list of ``n``).

    Attributes
    ----------
    field : str
        The part's dataclass field that receives the tuple of ``n`` values.
    default : float
        Value for every coordinate when the key is not given.
    rule : Range
        Range of every value (:data:`uvms.validation.REAL`, ``POSITIVE``, ...).
    """

    field: str
    default: float
    rule: Range = REAL


@dataclasses.dataclass(frozen=True)
class Part:
    """Base class of every part (see the module docstring).

    Subclasses set :attr:`kind` and ``type_name``, declare their scenario keys
    (:attr:`keys`, :attr:`defaults` and, for one-value-per-coordinate keys,
    ``per_dof``), their ``layout``, and implement :meth:`functions` and,
    when they have parameters, :meth:`pack`.  The generic :meth:`resolve` and
    :meth:`from_config` handle tables whose keys are all declared in ``per_dof``.
    """

    #: Kind of part (one of ``KINDS``).
    kind: ClassVar[str] = ""
    #: Registry name (the scenario table's ``type``).
    type_name: ClassVar[str] = ""
    #: Keys accepted in the part's scenario table besides ``type`` (derived: see below).
    keys: ClassVar[tuple[str, ...]] = ()
    #: Default value of every key in :attr:`keys` (derived: see below).
    defaults: ClassVar[dict[str, Any]] = {}
    #: Keys holding one value per coordinate, with their field, default and rule.
    per_dof: ClassVar[dict[str, PerDof]] = {}
    #: Other keys, and defaults of keys that are not in ``per_dof``.
    special_keys: ClassVar[tuple[str, ...]] = ()
    special_defaults: ClassVar[dict[str, Any]] = {}
    #: Declaration of every key that is not in ``per_dof`` (its validator uses it).
    special_specs: ClassVar[dict[str, Spec]] = {}

    def __init_subclass__(cls, **kwargs: Any) -> None:
        # One declaration per key: `keys` and `defaults` follow from `special_keys`,
        # `special_defaults` and `per_dof` unless a class sets them itself.
        super().__init_subclass__(**kwargs)
        own = cls.__dict__
        if "keys" not in own and ("per_dof" in own or "special_keys" in own):
            cls.keys = (*cls.special_keys, *(k for k in cls.per_dof if k not in cls.special_keys))
        if "defaults" not in own and ("per_dof" in own or "special_defaults" in own):
            cls.defaults = {**cls.special_defaults, **{k: d.default for k, d in cls.per_dof.items()}}

    #: Named blocks of the discrete state.
    layout: ClassVar[Layout] = EMPTY
    #: Stage name -> name of the class attribute holding its compiled function.
    stages: ClassVar[dict[str, str]] = {}

    def state_size(self, n: int) -> int:
        """Length of the part's discrete state for ``n`` coordinates (``layout``)."""
        return self.layout.size(n)

    def initial_state(self, ctx: BuildContext) -> np.ndarray:
        """The discrete state at ``t = 0`` for the run ``ctx``: zeros, never empty.

        Compiled code is typed on a float64 vector, so a part without state gets one entry.
        """
        return np.zeros(max(1, self.state_size(ctx.n)))

    def check_setup(self, model: Any, L: float, duration: float, prefix: str) -> None:
        """Check the part against the run it is in; the scenario loader calls it once.

        The default accepts everything.  A part whose valid values depend on the model, the
        control period or the duration (a sensor's rate, a thruster layout) overrides it.

        Parameters
        ----------
        model : Model
            The plant's model.
        L : float
            Control period [s].
        duration : float
            Simulated time [s].
        prefix : str
            Dotted table name for error messages.

        Raises
        ------
        ConfigError
            Naming the key that does not fit.
        """
        return

    def record_columns(self, ctx: BuildContext) -> tuple[str, ...]:
        """Names of the state entries the loop records at every recorded sample.

        The loop copies the first ``len(columns)`` entries of the part's discrete state
        into the run's time series (``Result.parts``), so a part puts what it wants
        recorded at the start of its :attr:`layout`.  Default: nothing.

        Parameters
        ----------
        ctx : BuildContext
            The run.

        Returns
        -------
        tuple of str
        """
        return ()

    def pack(self, ctx: BuildContext) -> tuple[np.ndarray, ...]:
        """The part's parameters as a tuple of contiguous arrays for one run.

        Parameters
        ----------
        ctx : BuildContext
            The run.

        Returns
        -------
        tuple of numpy.ndarray
            One placeholder array for a part without parameters (compiled code is
            typed on it).
        """
        return (np.zeros(1),)

    def functions(self) -> dict[str, Callable[..., Any]]:
        """The part's compiled functions by stage name (signatures in ``uvms.sim.loop``).

        Returns
        -------
        dict of str to numba dispatcher
            By default the class attributes named in :attr:`stages`.
        """
        return {stage: getattr(type(self), attr) for stage, attr in self.stages.items()}

    @classmethod
    def key_specs(cls) -> dict[str, Spec]:
        """Every key of the part's table (``type`` aside) with its declaration.

        What the key table (``uvms.scenarios.keys.key_table``) lists: the keys of
        ``per_dof`` as ``per_dof`` specs, the others from :attr:`special_specs`.

        Returns
        -------
        dict of str to Spec

        Raises
        ------
        TypeError
            A key without a declaration (a programming error of the part).
        """
        out: dict[str, Spec] = {}
        for key in cls.keys:
            if key in cls.per_dof:
                d = cls.per_dof[key]
                out[key] = Spec("per_dof", d.rule, default=d.default)
            elif key in cls.special_specs:
                spec = cls.special_specs[key]
                if spec.default is None and cls.defaults.get(key) is not None:
                    spec = dataclasses.replace(spec, default=cls.defaults[key])
                out[key] = spec
            else:
                raise TypeError(f"{cls.__name__}: key {key!r} has no Spec in special_specs")
        return out

    @classmethod
    def _checked(cls, cfg: Mapping[str, Any], n: int, prefix: str, key: str) -> tuple[float, ...]:
        return per_dof(f"{prefix}.{key}", cfg.get(key, cls.defaults[key]), n, rng=cls.per_dof[key].rule)

    @classmethod
    def resolve(cls, cfg: Mapping[str, Any], n: int, prefix: str) -> dict[str, Any]:
        """Check a scenario table for this part and return it with defaults filled in.

        Per-coordinate keys stay a number when given as one, and become a list of
        ``n`` numbers otherwise.

        Parameters
        ----------
        cfg : mapping
            The table (``type`` included).
        n : int
            Number of coordinates.
        prefix : str
            Dotted table name for error messages.

        Returns
        -------
        dict
            The resolved table (TOML-serialisable); :meth:`from_config` accepts it.
        """
        check_keys(cfg, ("type", *cls.keys), prefix)
        out: dict[str, Any] = {"type": cls.type_name}
        for key in cls.keys:
            value = cfg.get(key, cls.defaults[key])
            if key in cls.per_dof:
                vals = cls._checked(cfg, n, prefix, key)
                value = list(vals) if isinstance(value, list) else vals[0]
            out[key] = value
        cls.from_config(out, n, prefix)  # validates every value, names the key
        return out

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any], n: int, prefix: str) -> Self:
        """Build the part from its (resolved) scenario table; arguments as :meth:`resolve`.

        The generic version fills the fields of ``per_dof``; a part with other keys
        overrides it.
        """
        check_keys(cfg, ("type", *cls.keys), prefix)
        return cls(**{d.field: cls._checked(cfg, n, prefix, key) for key, d in cls.per_dof.items()})


P = TypeVar("P", bound="type[Part]")


class Registry(Generic[P]):
    """Part classes of one kind by name.

    Parameters
    ----------
    kind : str
        The kind (for error messages).
    field : str
        Dotted key naming the type in a scenario (``"actuator.type"``).
    """

    def __init__(self, kind: str, field: str) -> None:
        self.kind = kind
        self.field = field
        self._classes: dict[str, P] = {}

    def register(self, cls: P) -> P:
        """Class decorator: add ``cls`` under its ``type_name``.

        Parameters
        ----------
        cls : type
            A part class.

        Returns
        -------
        type
            ``cls``.
        """
        name = cls.type_name
        if not name:
            raise ValueError(f"{cls.__name__} has no type_name")
        self._classes[name] = cls
        return cls

    def get(self, name: Any, field: str | None = None) -> P:
        """The class registered as ``name``.

        Parameters
        ----------
        name : str
            Registry name.
        field : str, optional
            Dotted key for the error message (default: the registry's).

        Returns
        -------
        type

        Raises
        ------
        ConfigError
            If ``name`` is not a registered name (or not a string).
        """
        if not isinstance(name, str) or name not in self._classes:
            raise ConfigError(
                field or self.field, f"unknown {self.kind} {name!r}", ", ".join(sorted(self._classes))
            )
        return self._classes[name]

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str) and name in self._classes

    def __getitem__(self, name: str) -> P:
        return self._classes[name]

    def __iter__(self) -> Iterator[str]:
        return iter(sorted(self._classes))

    def __len__(self) -> int:
        return len(self._classes)

    def names(self) -> tuple[str, ...]:
        """Registered names, sorted."""
        return tuple(sorted(self._classes))

    def items(self) -> list[tuple[str, P]]:
        """``(name, class)`` pairs, sorted by name."""
        return sorted(self._classes.items())


def check_keys(cfg: Mapping[str, Any], allowed: tuple[str, ...], prefix: str) -> None:
    """Raise :class:`~uvms.errors.ConfigError` naming the first key of ``cfg`` not in ``allowed``.

    Parameters
    ----------
    cfg : mapping
        A scenario table.
    allowed : tuple of str
        Accepted keys.
    prefix : str
        Dotted table name.
    """
    for key in cfg:
        if key not in allowed:
            raise ConfigError(
                f"{prefix}.{key}" if prefix else str(key), "unknown key", ", ".join(sorted(allowed))
            )
