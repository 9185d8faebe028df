"""Small validators used by the frozen parameter dataclasses.

Each raises :class:`uvms.errors.ConfigError` naming the field, so that every
parameter object in the package reports bad input the same way.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from uvms.errors import ConfigError, FileFormatError

__all__ = ["check_real", "check_range", "check_positive", "check_nonnegative", "check_vector", "check_state",
           "per_dof", "check_choice", "check_int", "type_name", "decode_utf8"]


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
    """Return ``value`` as a finite float or raise :class:`ConfigError`.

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
    x = float(value)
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
    x = check_real(field, value)
    bad = (
        (low is not None and (x < low or (low_open and x == low)))
        or (high is not None and (x > high or (high_open and x == high)))
    )
    if bad:
        lo = "-inf" if low is None else f"{low:g}"
        hi = "inf" if high is None else f"{high:g}"
        lb = "(" if (low_open or low is None) else "["
        rb = ")" if (high_open or high is None) else "]"
        allowed = f"{lb}{lo}, {hi}{rb}" + (f" {unit}" if unit else "")
        raise ConfigError(field, f"out of range, got {x:g}", allowed)
    return x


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
    """Decode a file's bytes as UTF-8, or raise a :class:`FileFormatError` saying where not.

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
        raise FileFormatError(path, line, f"not UTF-8 text (byte 0x{data[exc.start]:02x} at "
                              f"column {col}, offset {exc.start}){hint}") from None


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
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ConfigError(field, f"must be an integer, got {value!r}",
                          f"[{low}, {high if high is not None else 'inf'}]")
    check_range(field, value, low, high)
    return int(value)
