"""Common interface of the discrete-time controllers and the registry of names.

A controller is a part (:mod:`uvms.parts`) of kind ``"controller"``: an explicit
discrete update with its own period ``L``::

    (parameters cp, state cs, measurement (q, q̇), reference (q_d, q̇_d, q̈_d), gains g)
        -> (torque τ_k held over [kL, (k+1)L), new state cs)

The Python object (a frozen, validated dataclass) describes the controller,
declares its state :attr:`Controller.layout` and packs its parameters into a
tuple of arrays ``cp`` (the last one the layout's offsets); the update itself is
a module-level ``numba.njit(cache=True)`` function with the uniform signature::

    controller_step(cp, cs, k, t, L, q, qd, qr, qdr, qddr, Mn, nn, gain, tau)

``cs`` is updated in place and ``tau`` written.  ``Mn`` and ``nn`` are the
nominal model's ``M(q)`` and ``C + D + h`` at the measured state, filled by the
simulator only for controllers that declare :attr:`Controller.needs_model`;
``gain`` is the per-coordinate gain schedule of a tuner (ones without one).  The
simulator owns the sampling: it calls the step once per period and holds ``tau``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from typing import Any, ClassVar

import numpy as np

from uvms.errors import ConfigError
from uvms.parts import BuildContext, Part, PerDof, Registry, check_keys
from uvms.validation import POSITIVE, Range, Spec, per_dof, type_name

__all__ = [
    "REGISTRY",
    "Controller",
    "PerDof",
    "as_array",
    "check_keys",
    "check_period",
    "per_dof",
    "register",
    "resolve_mbar",
]

#: Registry of ``controller.type`` names -> classes (filled by :func:`register`).
REGISTRY: Registry[type[Controller]] = Registry("controller", "controller.type")


def register(cls: type[Controller]) -> type[Controller]:
    """Class decorator adding a controller class to :data:`REGISTRY` under ``cls.type_name``.

    Parameters
    ----------
    cls : type
        A :class:`Controller` subclass.

    Returns
    -------
    type
        ``cls``.
    """
    return REGISTRY.register(cls)


#: The control period: one sample a second at the slowest; ``L <= 0`` has no meaning.
PERIOD = Range(
    low=0.0,
    low_open=True,
    high=1.0,
    unit="s",
    why="a period; above 1 s the sampled-data loop models no UVMS controller",
)
#: Gains, slopes and boundary layers that must be > 0, and those that may be 0.
GAIN_POSITIVE = Range(
    low=0.0, low_open=True, why="a slope or boundary layer of 0 divides by zero or removes the surface"
)
GAIN = Range(low=0.0, why="a negative gain turns negative feedback into positive feedback")


def check_period(field: str, value: Any) -> float:
    """Check a control period ``L`` in seconds (``0 < L <= 1``).

    Parameters
    ----------
    field : str
        Dotted key for error messages.
    value : float
        The period [s].

    Returns
    -------
    float
    """
    return PERIOD.check(field, value)  # type: ignore[no-any-return]


@dataclasses.dataclass(frozen=True)
class Controller(Part):
    """Base class of every discrete-time controller.

    Subclasses are frozen dataclasses with a class attribute ``type_name``
    (registry key), a ``layout`` of their state, the compiled update
    :attr:`step` and implement :meth:`pack_gains` and :meth:`from_config`.

    Parameters
    ----------
    L : float
        Control period [s]; the simulator calls the update once per period and
        holds its torque (zero-order hold).
    """

    kind: ClassVar[str] = "controller"
    stages: ClassVar[dict[str, str]] = {"controller_step": "step"}
    #: Whether a gain tuner may schedule this controller's gains.
    tunable: ClassVar[bool] = False
    #: The compiled update (signature in the module docstring).
    step: ClassVar[Callable[..., Any] | None] = None

    L: float

    @property
    def needs_model(self) -> bool:
        """Whether the step needs the nominal ``M(q)`` and ``C + D + h``."""
        return False

    @property
    def nominal(self) -> str:
        """Which nominal model the step uses: ``"full"`` or ``"rigid"``."""
        return "full"

    @property
    def surface_lambda(self) -> tuple[float, ...] | None:
        """Slope λ of the controller's sliding surface, if it has one (tuners reuse it)."""
        return None

    def pack_gains(self, n: int) -> tuple[np.ndarray, ...]:
        """The controller's parameter arrays for ``n`` coordinates (without the offsets).

        Parameters
        ----------
        n : int
            Number of coordinates.

        Returns
        -------
        tuple of numpy.ndarray
        """
        raise NotImplementedError

    def pack(self, ctx: BuildContext | int) -> tuple[np.ndarray, ...]:
        """Parameter tuple ``cp``: :meth:`pack_gains` and the state layout's offsets.

        Parameters
        ----------
        ctx : BuildContext or int
            The run, or just the number of coordinates.

        Returns
        -------
        tuple of numpy.ndarray
        """
        n = ctx if isinstance(ctx, int) else ctx.n
        return (*self.pack_gains(n), self.layout.offsets(n))

    def state_views(self, cs: np.ndarray, n: int) -> dict[str, np.ndarray]:
        """Named views of a state vector ``cs`` (see ``layout``).

        Parameters
        ----------
        cs : numpy.ndarray
            The controller's state.
        n : int
            Number of coordinates.

        Returns
        -------
        dict of str to numpy.ndarray
        """
        return self.layout.views(cs, n)

    @classmethod
    def default(cls, cfg: Mapping[str, Any], key: str) -> Any:
        """``cfg[key]`` if given, else the class default of ``key``.

        Parameters
        ----------
        cfg : mapping
            A ``[controller]`` table.
        key : str
            The key.

        Returns
        -------
        object
        """
        return cfg.get(key, cls.defaults[key])

    @classmethod
    def resolve(cls, cfg: Mapping[str, Any], n: int, prefix: str = "controller") -> dict[str, Any]:
        """The ``[controller]`` table with defaults filled in (its tuner table aside)."""
        out = {"type": cls.type_name, **cls.defaults, **{k: v for k, v in cfg.items() if k != "tuner"}}
        cls.from_config(out, n, prefix)
        return out

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any], n: int, prefix: str = "controller") -> Controller:
        """Build the controller from ``L``, the keys of ``per_dof`` and :meth:`special_fields`.

        ``type`` and ``tuner`` are ignored; missing keys take the class defaults.
        """
        check_keys(cfg, ("type", "L", "tuner", *cls.keys), prefix)
        kw: dict[str, Any] = {"L": check_period(f"{prefix}.L", cls.default(cfg, "L"))}
        kw.update(cls.special_fields(cfg, n, prefix))
        kw.update({d.field: cls._checked(cfg, n, prefix, key) for key, d in cls.per_dof.items()})
        return cls(**kw)

    @classmethod
    def key_specs(cls) -> dict[str, Spec]:
        """The keys of the ``[controller]`` table: ``L`` and those of the type (see Part)."""
        return {
            "L": Spec("number", PERIOD, default=cls.defaults.get("L", 0.001), doc="control period"),
            **super().key_specs(),
        }

    @classmethod
    def special_fields(cls, cfg: Mapping[str, Any], n: int, prefix: str) -> dict[str, Any]:
        """Dataclass fields from the keys that are not per coordinate (``M_bar``, ``model``)."""
        return {}


def resolve_mbar(field: str, value: Any, n: int) -> tuple[tuple[float, ...], ...] | str:
    """Check ``M̄`` (Eq. 22, 30): a diagonal list, an n×n matrix, a scalar γ or ``"model"``.

    Parameters
    ----------
    field : str
        Dotted key for error messages.
    value : float, list, list of lists or str
        ``"model"`` means ``M̄ = M(q)`` of the nominal model at each sample.
    n : int
        Number of coordinates.

    Returns
    -------
    tuple of tuples or "model"
        The full matrix (rows) or the string ``"model"``.
    """
    if isinstance(value, str):
        if value != "model":
            raise ConfigError(
                field, f"unknown value {value!r}", "'model', a number, a list of n numbers or an n x n matrix"
            )
        return "model"
    if isinstance(value, (list, tuple, np.ndarray)) and any(
        isinstance(row, (list, tuple, np.ndarray)) for row in value
    ):
        rows = []
        if len(value) != n:
            raise ConfigError(field, f"matrix must have {n} rows, got {len(value)}")
        for i, row in enumerate(value):
            if not isinstance(row, (list, tuple, np.ndarray)):
                raise ConfigError(
                    f"{field}[{i}]",
                    f"must be a row of {n} numbers, got {type_name(row)} {row!r}",
                    "an n x n matrix",
                )
            rows.append(per_dof(f"{field}[{i}]", list(row), n))
        mat = np.array(rows)
        # Eq. 30 asks for a positive definite estimate of M: a constant M̄ that is not
        # symmetric positive definite makes the time-delay estimate diverge or meaningless.
        if not np.allclose(mat, mat.T, rtol=1e-12, atol=0.0):
            raise ConfigError(field, "matrix must be symmetric", "a symmetric positive definite n x n matrix")
        if np.min(np.linalg.eigvalsh(0.5 * (mat + mat.T))) <= 0.0:
            raise ConfigError(
                field,
                "matrix must be positive definite (an eigenvalue is <= 0)",
                "a symmetric positive definite n x n matrix",
            )
    else:
        diag = per_dof(field, value, n, rng=POSITIVE)
        mat = np.diag(diag)
    return tuple(tuple(float(v) for v in row) for row in mat)


def as_array(values: Any, n: int | None = None, field: str = "controller") -> np.ndarray:
    """Contiguous float64 copy of ``values``, checked to hold ``n`` entries if given.

    Compiled updates index their parameter vectors by coordinate without bounds
    checks, so a controller built directly (not from a scenario) with vectors of the
    wrong length must be refused here.
    """
    arr = np.ascontiguousarray(values, dtype=np.float64)
    if n is not None and arr.shape[:1] != (n,):
        raise ConfigError(
            field,
            f"must have {n} entries (one per coordinate), got {arr.shape[0] if arr.ndim else 'a scalar'}",
        )
    return arr
