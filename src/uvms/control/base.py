"""Common interface of the discrete-time controllers and the registry of names.

A controller here is an explicit discrete update with its own period ``L``::

    (parameters cp, state cs, measurement (q, q̇), reference (q_d, q̇_d, q̈_d))
        -> (torque τ_k held over [kL, (k+1)L), new state cs)

The Python object (a frozen, validated dataclass) describes the controller and
packs its parameters into a tuple of float64 arrays ``cp``; the update itself
is a module-level ``numba.njit(cache=True)`` function with the uniform
signature::

    step(cp, cs, k, t, L, q, qd, qr, qdr, qddr, Mn, nn, gain, tau)

``cs`` (float64, length :meth:`Controller.state_size`) is updated in place and
``tau`` written.  ``Mn`` and ``nn`` are the nominal model's ``M(q)`` and
``C + D + h`` at the measured state, filled by the simulator only for
controllers that declare :attr:`Controller.needs_model`; ``gain`` is the
per-coordinate gain schedule of a tuner (ones without one).  The simulator owns
the sampling: it calls ``step`` once per period and holds ``tau``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from typing import Any, ClassVar

import numpy as np

from uvms.errors import ConfigError
from uvms.validation import check_positive, check_real

#: Registry of controller names -> classes (filled by :func:`register`).
REGISTRY: dict[str, type[Controller]] = {}


def register(cls: type[Controller]) -> type[Controller]:
    """Class decorator adding a controller class to :data:`REGISTRY` under ``cls.type_name``."""
    REGISTRY[cls.type_name] = cls
    return cls


def per_dof(field: str, value: Any, n: int, *, positive: bool = False,
            nonnegative: bool = False) -> tuple[float, ...]:
    """Broadcast a scalar or check a list of ``n`` numbers.

    Parameters
    ----------
    field : str
        Dotted key used in error messages (``"controller.k_D"``).
    value : float or sequence of float
        One value for every coordinate, or one per coordinate.
    n : int
        Number of coordinates.
    positive, nonnegative : bool
        Require ``> 0`` / ``>= 0``.

    Returns
    -------
    tuple of float
    """
    if isinstance(value, (list, tuple, np.ndarray)):
        if len(value) != n:
            raise ConfigError(field,
                              f"must have {n} entries (one per coordinate), got {len(value)}",
                              f"a number or a list of {n} numbers")
        vals = tuple(check_real(f"{field}[{i}]", v) for i, v in enumerate(value))
    else:
        vals = (check_real(field, value),) * n
    scalar = not isinstance(value, (list, tuple, np.ndarray))
    for i, v in enumerate(vals):
        name = field if scalar else f"{field}[{i}]"
        if positive and not v > 0:
            raise ConfigError(name, f"must be > 0, got {v:g}", "(0, inf)")
        if nonnegative and v < 0:
            raise ConfigError(name, f"must be >= 0, got {v:g}", "[0, inf)")
    return vals


def check_period(field: str, value: Any) -> float:
    """Check a control period ``L`` in seconds (``0 < L <= 1``)."""
    from uvms.validation import check_range

    return check_range(field, value, 0.0, 1.0, low_open=True, unit="s")


@dataclasses.dataclass(frozen=True)
class Controller:
    """Base class of every discrete-time controller.

    Subclasses are frozen dataclasses with a class attribute :attr:`type_name`
    (registry key) and implement :meth:`step_function`, :meth:`pack` and
    :meth:`state_size`.

    Parameters
    ----------
    L : float
        Control period [s]; the simulator calls the update once per period and
        holds its torque (zero-order hold).
    """

    type_name: ClassVar[str] = ""
    #: Whether a gain tuner may wrap this controller (it has gains to schedule).
    tunable: ClassVar[bool] = False
    #: Keys accepted in a scenario's ``[controller]`` table besides ``type``, ``L``, ``tuner``.
    keys: ClassVar[tuple[str, ...]] = ()
    #: Default value of ``L`` and of every key in :attr:`keys`.
    defaults: ClassVar[dict[str, Any]] = {}

    L: float

    # -- what the simulator needs ----------------------------------------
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

    def step_function(self) -> Callable:
        """Return the ``numba.njit`` update function (signature in the module docstring)."""
        raise NotImplementedError

    def pack(self, n: int) -> tuple[np.ndarray, ...]:
        """Return the parameter tuple ``cp`` of float64 arrays for ``n`` coordinates."""
        raise NotImplementedError

    def state_size(self, n: int) -> int:
        """Length of the controller state vector ``cs``."""
        raise NotImplementedError

    @classmethod
    def default(cls, cfg: Mapping[str, Any], key: str) -> Any:
        """``cfg[key]`` if given, else the class default of ``key``."""
        return cfg.get(key, cls.defaults[key])

    def tuner_parts(self) -> Any:
        """Return the gain tuner, or ``None`` (plain controllers have none)."""
        return None

    @property
    def base(self) -> Controller:
        """The controller computing τ (itself; a tuner returns the wrapped one)."""
        return self

    # -- construction from a scenario ------------------------------------
    @classmethod
    def from_config(cls, cfg: Mapping[str, Any], n: int, prefix: str = "controller") -> Controller:
        """Build the controller from a scenario's ``[controller]`` table.

        Parameters
        ----------
        cfg : mapping
            Keys ``L`` and the class's :attr:`keys` (``type`` and ``tuner`` are ignored).
        n : int
            Number of coordinates of the plant.
        prefix : str
            Dotted prefix for error messages.

        Returns
        -------
        Controller
        """
        raise NotImplementedError


def check_keys(cfg: Mapping[str, Any], allowed: tuple[str, ...], prefix: str) -> None:
    """Raise :class:`ConfigError` naming the first key of ``cfg`` not in ``allowed``."""
    for key in cfg:
        if key not in allowed:
            raise ConfigError(f"{prefix}.{key}", "unknown key", ", ".join(sorted(allowed)))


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
            raise ConfigError(field, f"unknown value {value!r}",
                              "'model', a number, a list of n numbers or an n x n matrix")
        return "model"
    if isinstance(value, (list, tuple, np.ndarray)) and len(value) and isinstance(
            value[0], (list, tuple, np.ndarray)):
        rows = []
        if len(value) != n:
            raise ConfigError(field, f"matrix must have {n} rows, got {len(value)}")
        for i, row in enumerate(value):
            rows.append(per_dof(f"{field}[{i}]", list(row), n))
        mat = np.array(rows)
    else:
        diag = per_dof(field, value, n, positive=True)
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
        raise ConfigError(field, f"must have {n} entries (one per coordinate), "
                          f"got {arr.shape[0] if arr.ndim else 'a scalar'}")
    return arr


def positive(field: str, value: Any, unit: str = "") -> float:
    """Alias of :func:`uvms.validation.check_positive` with a dotted field."""
    return check_positive(field, value, unit)
