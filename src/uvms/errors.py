"""Exceptions shared by every part of uvms.

Every error a user can cause (a bad parameter, a malformed file, a bad ``--set``
value) is raised as a :class:`UVMSError` subclass whose message is one line that
names the offending field and, where there is one, the allowed range.  The CLI
prints that line and exits with status 2 instead of showing a traceback.
"""

from __future__ import annotations

__all__ = ["UVMSError", "ConfigError", "FileFormatError"]


class UVMSError(Exception):
    """Base class of every user-facing uvms error."""


class ConfigError(UVMSError, ValueError):
    """A parameter, scenario value or specification entry is invalid.

    Parameters
    ----------
    field : str
        Dotted name of the offending field, e.g. ``"controller.L"``.
    problem : str
        What is wrong, e.g. ``"must be > 0"``.
    allowed : str, optional
        The allowed range or set of values, e.g. ``"(0, 0.1] s"``.
    """

    def __init__(self, field: str, problem: str, allowed: str | None = None) -> None:
        self.field = field
        self.problem = problem
        self.allowed = allowed
        message = f"{field}: {problem}"
        if allowed:
            message += f" (allowed: {allowed})"
        super().__init__(message)


class FileFormatError(UVMSError, ValueError):
    """A file (FIS, FLL, TOML, …) cannot be parsed.

    Parameters
    ----------
    path : str
        The file's path (or ``"<string>"``).
    line : int or None
        1-based line number of the problem, when known.
    problem : str
        What is wrong.
    """

    def __init__(self, path: str, line: int | None, problem: str) -> None:
        self.path = path
        self.line = line
        self.problem = problem
        where = f"{path}:{line}" if line is not None else path
        super().__init__(f"{where}: {problem}")
