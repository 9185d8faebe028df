"""Small validators used by the frozen parameter dataclasses.

Each raises :class:`uvms.errors.ConfigError` naming the field, so that every
parameter object in the package reports bad input the same way.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from uvms.errors import ConfigError, FileFormatError

__all__ = [
    "Range",
    "Spec",
    "REAL",
    "POSITIVE",
    "NONNEGATIVE",
    "check_real",
    "check_range",
    "check_positive",
    "check_nonnegative",
    "check_vector",
    "check_state",
    "per_dof",
    "check_choice",
    "check_int",
    "type_name",
    "decode_utf8",
]


def type_name(value: object) -> str:
    """How a value's type reads in an error message: "a string", "a table", "a list"...

    Parameters
    ----------
    value : object
        Any value of a parsed scenario.

    Returns
    -------
    str
    """
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, Mapping):
        return "a table"
    if isinstance(value, (list, tuple)):
        return "a list"
    if isinstance(value, numbers.Real):
        return "a number"
    return f"a {type(value).__name__}"


def check_real(field: str, value: object) -> float:
    """Return ``value`` as a finite float or raise :class:`~uvms.errors.ConfigError`.

    Parameters
    ----------
    field : str
        Name used in the error message.
    value : object
        The value to check.

    Returns
    -------
    float
        The value as a float.
    """
    # TOML's types are the contract: a string is not a number, even one that reads as one.
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ConfigError(field, f"must be a number, got {type_name(value)} {value!r}")
    try:
        x = float(value)
    except OverflowError:  # an integer beyond the float range
        x = math.inf
    if not math.isfinite(x):
        raise ConfigError(field, f"must be finite, got {value!r}")
    return x


def check_range(
    field: str,
    value: object,
    low: float | None = None,
    high: float | None = None,
    *,
    low_open: bool = False,
    high_open: bool = False,
    unit: str = "",
) -> float:
    """Check that a number lies in an interval and return it as a float.

    Parameters
    ----------
    field : str
        Name used in the error message.
    value : object
        The value to check.
    low, high : float or None
        Bounds; ``None`` means unbounded on that side.
    low_open, high_open : bool
        Whether the bound itself is excluded.
    unit : str
        Unit shown in the error message.

    Returns
    -------
    float
        The value as a float.
    """
    checked: float = Range(low=low, high=high, low_open=low_open, high_open=high_open, unit=unit).check(
        field, value
    )
    return checked


def check_positive(field: str, value: object, unit: str = "") -> float:
    """Check ``value > 0`` and return it as a float.

    Parameters
    ----------
    field : str
        Name used in the error message.
    value : object
        The value to check.
    unit : str
        Unit shown in the error message.

    Returns
    -------
    float
        The value as a float.
    """
    return check_range(field, value, 0.0, None, low_open=True, unit=unit)


def check_nonnegative(field: str, value: object, unit: str = "") -> float:
    """Check ``value >= 0`` and return it as a float.

    Parameters
    ----------
    field : str
        Name used in the error message.
    value : object
        The value to check.
    unit : str
        Unit shown in the error message.

    Returns
    -------
    float
        The value as a float.
    """
    return check_range(field, value, 0.0, None, unit=unit)


def check_vector(
    field: str, value: object, length: int | None = None, *, nonnegative: bool = False
) -> tuple[float, ...]:
    """Check a finite 1-D sequence of numbers and return it as a tuple.

    Parameters
    ----------
    field : str
        Name used in the error message.
    value : object
        A sequence or 1-D array.
    length : int, optional
        Required length.
    nonnegative : bool
        Require every entry to be ``>= 0``.

    Returns
    -------
    tuple of float
    """
    if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)):
        raise ConfigError(field, f"must be a list of numbers, got {value!r}")
    arr = np.asarray(value, dtype=object)
    if arr.ndim != 1:
        raise ConfigError(field, f"must be 1-D, got shape {arr.shape}")
    if length is not None and arr.shape[0] != length:
        raise ConfigError(field, f"must have {length} entries, got {arr.shape[0]}")
    out = tuple(check_real(f"{field}[{i}]", v) for i, v in enumerate(arr))
    if nonnegative:
        for i, v in enumerate(out):
            if v < 0:
                raise ConfigError(f"{field}[{i}]", f"must be >= 0, got {v:g}")
    return out


def check_state(field: str, value: object, n: int) -> np.ndarray:
    """Check a finite state vector of length ``n`` and return it as float64.

    Parameters
    ----------
    field : str
        Name used in the error message (``"q"``, ``"qd"``, ``"tau"``…).
    value : object
        Array-like of shape ``(n,)``.
    n : int
        Required length.

    Returns
    -------
    numpy.ndarray
        A contiguous float64 copy.
    """
    try:
        arr = np.ascontiguousarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ConfigError(field, f"must be an array of {n} numbers") from None
    if arr.shape != (n,):
        raise ConfigError(field, f"must have shape ({n},), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ConfigError(field, "must be finite (found NaN or inf)")
    return arr


def per_dof(field: str, value: Any, n: int, *, rng: Range | None = None) -> tuple[float, ...]:
    """Broadcast a scalar or check a list of ``n`` numbers.

    Parameters
    ----------
    field : str
        Dotted key used in error messages (``"controller.k_D"``).
    value : float or sequence of float
        One value for every coordinate, or one per coordinate.
    n : int
        Number of coordinates.
    rng : Range, optional
        Require every value in this range (:data:`POSITIVE`, ...); default: any finite number.

    Returns
    -------
    tuple of float
    """
    if isinstance(value, (list, tuple, np.ndarray)):
        if len(value) != n:
            raise ConfigError(
                field,
                f"must have {n} entries (one per coordinate), got {len(value)}",
                f"a number or a list of {n} numbers",
            )
        vals = tuple(check_real(f"{field}[{i}]", v) for i, v in enumerate(value))
    else:
        vals = (check_real(field, value),) * n
    scalar = not isinstance(value, (list, tuple, np.ndarray))
    if rng is not None:
        for i, v in enumerate(vals):
            rng.check(field if scalar else f"{field}[{i}]", v)
    return vals


def check_choice(field: str, value: object, choices: Sequence[str]) -> str:
    """Check that ``value`` is one of the strings ``choices``.

    Parameters
    ----------
    field : str
        Dotted key for the error message.
    value : object
        The value.
    choices : sequence of str
        The accepted values.

    Returns
    -------
    str
        ``value``.

    Raises
    ------
    ConfigError
        ``"<field>: unknown choice <value> (allowed: ...)"``.
    """
    if not isinstance(value, str) or value not in choices:
        raise ConfigError(field, f"unknown choice {value!r}", ", ".join(choices))
    return value


def decode_utf8(data: bytes, path: str, hint: str = "", *, bom: bool = False) -> str:
    """Decode a file's bytes as UTF-8, or raise a :class:`~uvms.errors.FileFormatError` saying where not.

    Parameters
    ----------
    data : bytes
        The file's contents.
    path : str
        The file, as shown in the message.
    hint : str
        Appended to the message (what the user can do).
    bom : bool
        Skip a leading byte-order mark.

    Returns
    -------
    str

    Raises
    ------
    FileFormatError
        ``"<path>:<line>: not UTF-8 text (byte 0x.. at column c, offset o)<hint>"``.
    """
    try:
        return data.decode("utf-8-sig" if bom else "utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        col = exc.start - (data.rfind(b"\n", 0, exc.start) + 1) + 1
        raise FileFormatError(
            path,
            line,
            f"not UTF-8 text (byte 0x{data[exc.start]:02x} at column {col}, offset {exc.start}){hint}",
        ) from None


def check_int(field: str, value: object, low: int, high: int | None = None) -> int:
    """Check that ``value`` is an integer (not a boolean, not a float) in ``[low, high]``.

    Parameters
    ----------
    field : str
        Name used in the error message.
    value : object
        The value to check.
    low : int
        Smallest value allowed.
    high : int or None
        Largest value allowed (``None``: unbounded).

    Returns
    -------
    int
    """
    return Range(kind="int", low=low, high=high).check(field, value)  # type: ignore[no-any-return]


@dataclasses.dataclass(frozen=True)
class Range:
    """The type and interval of one number: what a validator checks and the key table lists.

    One declaration per key: the validator calls :meth:`check`, the key table
    (``uvms.scenarios.keys.key_table``) and the fuzz tests read the bounds.

    Parameters
    ----------
    kind : {"real", "int"}
        A finite float, or an integer (a float such as ``2.0`` is refused).
    low, high : float or None
        Bounds; ``None`` means unbounded on that side.
    low_open, high_open : bool
        Whether the bound itself is excluded.
    unit : str
        Unit, shown in messages.
    why : str
        The physical or machine reason for the bounds (reviewed with the table).

    Examples
    --------
    >>> Range(low=0.0, low_open=True, high=1e7, unit="kg").allowed()
    '(0, 1e+07] kg'
    """

    kind: str = "real"
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    unit: str = ""
    why: str = ""

    def check(self, field: str, value: object) -> Any:
        """Return ``value`` as a float (or int) if it lies in the range, else raise.

        Parameters
        ----------
        field : str
            Dotted key for the error message.
        value : object
            The value (a boolean or a string is refused).

        Returns
        -------
        float or int

        Raises
        ------
        ConfigError
            Naming ``field``, the value and :meth:`allowed`.
        """
        if self.kind == "int":
            if isinstance(value, bool) or not isinstance(value, numbers.Integral):
                raise ConfigError(
                    field, f"must be an integer, got {type_name(value)} {value!r}", self.allowed()
                )
            i = int(value)
            # compared as integers: 2**63 - 1 and 2**63 are one float
            if not self.contains(i):
                raise ConfigError(field, f"out of range, got {i}", self.allowed())
            return i
        x = check_real(field, value)
        if not self.contains(x):
            raise ConfigError(field, f"out of range, got {x:g}", self.allowed())
        return x

    def contains(self, x: float) -> bool:
        """Whether the number ``x`` lies in the range."""
        if self.low is not None and (x < self.low or (self.low_open and x == self.low)):
            return False
        return not (self.high is not None and (x > self.high or (self.high_open and x == self.high)))

    def allowed(self) -> str:
        """The range as it reads in messages and docs: ``"(0, 1e+07] kg"``."""
        lo = "-inf" if self.low is None else f"{self.low:g}"
        hi = "inf" if self.high is None else f"{self.high:g}"
        lb = "(" if (self.low_open or self.low is None) else "["
        rb = ")" if (self.high_open or self.high is None) else "]"
        text = f"{lb}{lo}, {hi}{rb}" + (" integer" if self.kind == "int" else "")
        return text + (f" {self.unit}" if self.unit else "")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (bounds as numbers or ``None``)."""
        return dataclasses.asdict(self)


#: Any finite number.
REAL = Range()
#: A finite number ``> 0``.
POSITIVE = Range(low=0.0, low_open=True)
#: A finite number ``>= 0``.
NONNEGATIVE = Range(low=0.0)

#: What a key holds, for :class:`Spec` (the key table explains each in words).
SHAPES = {
    "number": "one number",
    "per_dof": "a number for every coordinate, or a list of n numbers",
    "list": "a list of numbers, one range per entry",
    "choice": "one of the listed strings",
    "boolean": "true or false",
    "text": "a string",
    "coordinates": "a list of coordinate names",
    "expression": "a string: an expression in t whose values must lie in the range",
    "fis": "'paper' or the path of a .fis or .fll file",
    "M_bar": "'model', a number or list of n numbers > 0, or a symmetric positive definite n x n matrix",
}


@dataclasses.dataclass(frozen=True)
class Spec:
    """The declaration of one scenario key: its shape, range, choices and default.

    Parameters
    ----------
    shape : str
        One of ``SHAPES``.
    range : Range or tuple of Range or None
        The numbers' range (``"list"``: one per entry).
    choices : tuple of str
        Allowed strings (``"choice"``).
    default : object
        Value used when the key is absent (``None``: required, or computed).
    doc : str
        One line for the key table.
    """

    shape: str
    range: Range | tuple[Range, ...] | None = None
    choices: tuple[str, ...] = ()
    default: Any = None
    doc: str = ""

    def check(self, field: str, value: object, n: int = 1) -> Any:
        """Check a value of the shapes ``number``, ``per_dof``, ``list``, ``choice``, ``text``.

        Parameters
        ----------
        field : str
            Dotted key for the error message.
        value : object
            The value.
        n : int
            Number of coordinates (``per_dof``).

        Returns
        -------
        float, int, tuple of float or str
        """
        if self.shape == "number":
            return self.range.check(field, value)  # type: ignore[union-attr]
        if self.shape == "per_dof":
            return per_dof(field, value, n, rng=self.range)  # type: ignore[arg-type]
        if self.shape == "list":
            ranges = self.range
            assert isinstance(ranges, tuple)
            v = check_vector(field, value, len(ranges))
            return tuple(r.check(f"{field}[{i}]", x) for i, (x, r) in enumerate(zip(v, ranges, strict=True)))
        if self.shape == "choice":
            return check_choice(field, value, self.choices)
        if self.shape == "boolean":
            if not isinstance(value, bool):
                raise ConfigError(
                    field, f"must be true or false, got {type_name(value)} {value!r}", "true, false"
                )
            return value
        if self.shape == "text":
            if not isinstance(value, str):
                raise ConfigError(field, f"must be a string, got {type_name(value)} {value!r}")
            return value
        raise TypeError(f"Spec.check does not know shape {self.shape!r}")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        rng = self.range
        return {
            "shape": self.shape,
            "means": SHAPES[self.shape],
            "range": (
                None
                if rng is None
                else [r.to_dict() for r in rng]
                if isinstance(rng, tuple)
                else rng.to_dict()
            ),
            "allowed": self.allowed(),
            "choices": list(self.choices),
            "default": self.default,
            "doc": self.doc,
        }

    def allowed(self) -> str:
        """The allowed values in words."""
        rng = self.range
        if self.shape == "choice":
            return ", ".join(self.choices)
        if rng is None or self.shape in ("M_bar", "fis", "coordinates"):
            return SHAPES[self.shape]
        if isinstance(rng, tuple):
            return "[" + ", ".join(r.allowed() for r in rng) + "]"
        return rng.allowed()
