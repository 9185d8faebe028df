"""Atomic file writes and imports of generated modules, shared by all of uvms.

A file is written to a temporary name in its destination folder and moved onto
the destination with :func:`os.replace`, so a reader (or a process killed half-way)
sees either the old file or the complete new one, never a half-written one.
"""

from __future__ import annotations

import importlib.util
import os
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from types import ModuleType

__all__ = ["atomic_path", "write_text_atomic", "write_bytes_atomic", "import_generated"]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success move it onto ``path``.

    On an exception the temporary file is removed and ``path`` is untouched.

    Parameters
    ----------
    path : path-like
        Final destination; its folder must exist.

    Yields
    ------
    pathlib.Path
        The temporary file to write (it exists, empty).
    """
    dest = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=".tmp", dir=dest.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        # mkstemp creates the file 0600; give it the permissions a plain open() would.
        os.chmod(tmp_path, 0o666 & ~_umask())
        os.replace(tmp_path, dest)
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise


def write_text_atomic(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` to ``path`` atomically, as UTF-8, line ends as given (``\\n``).

    Parameters
    ----------
    path : path-like
        Destination; see :func:`write_bytes_atomic`.
    text : str
        Contents; no newline translation, on any platform.

    Returns
    -------
    pathlib.Path
    """
    return write_bytes_atomic(path, text.encode("utf-8"))


def write_bytes_atomic(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically.

    Parameters
    ----------
    path : path-like
        Destination (its folder must exist).
    data : bytes
        Contents.

    Returns
    -------
    pathlib.Path
        The destination.
    """
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)


def import_generated(
    path: str | os.PathLike[str], module_name: str, preset: dict[str, object] | None = None
) -> ModuleType:
    """Import (once per process) a generated Python module from ``path``.

    The model, the fuzzy engine and the simulator generate Numba modules into the
    cache folder.  Numba rebuilds a cached function's environment by importing its
    module *by name*, so the module is registered in ``sys.modules`` under
    ``module_name`` before it runs.

    Parameters
    ----------
    path : path-like
        The generated ``.py`` file.
    module_name : str
        Name under which it is registered in ``sys.modules``.
    preset : dict, optional
        Globals set on the module before its code runs (objects the generated code
        refers to but does not import).

    Returns
    -------
    module
        The imported module (the one already registered, on a second call).
    """
    mod = sys.modules.get(module_name)
    if mod is not None:
        return mod
    spec = importlib.util.spec_from_file_location(module_name, os.fspath(path))
    if spec is None or spec.loader is None:  # pragma: no cover - defensive
        raise ImportError(f"cannot import generated module {path}")
    mod = importlib.util.module_from_spec(spec)
    for key, value in (preset or {}).items():
        setattr(mod, key, value)
    sys.modules[module_name] = mod
    try:
        spec.loader.exec_module(mod)
    except BaseException:
        del sys.modules[module_name]
        raise
    return mod
