"""Where uvms keeps derived and compiled artefacts between processes, and their keys.

The folder is ``$UVMS_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/uvms``, else
``~/.cache/uvms``, then one sub-folder per installed uvms version.  Everything in
it can be deleted at any time: it is rebuilt on demand (model derivations,
generated Numba modules, sampled tables).

Nothing in it can go stale.  Every artefact is named by a key
(:func:`cache_key`) that hashes everything it was made from: the versions of
uvms, Python, Numba, llvmlite, NumPy and SymPy, the inputs of the generator
(the generated source itself, or a structure description) and the SHA-256 of
every source file the artefact depends on.  Editing one of those files, or
upgrading a library, gives new names; the old files are simply no longer read.

Generated modules go through :func:`load_generated`; generated data (pickles,
arrays) through :func:`load_data`.  A file that is damaged or unreadable
(truncated, another library's pickle, ...) is made again, never reported as a
traceback.

Numba's own cache of a package module's ``njit(cache=True)`` functions is
checked against that module's source only, although the compiled code contains
the functions it calls from other modules, and is kept next to the source;
:func:`numba_cache_depends_on` adds those modules' digests to the check and
keeps the compiled code in this cache, named by content, so that every install
of the same sources shares it.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.metadata
import importlib.util
import json
import os
import sys
import tempfile
import threading
from collections.abc import Callable, Sequence
from pathlib import Path
from types import ModuleType
from typing import Any, TypeVar, Union

from uvms.fileio import import_generated, write_bytes_atomic, write_text_atomic

__all__ = [
    "cache_dir",
    "cache_key",
    "file_digest",
    "load_data",
    "load_generated",
    "numba_cache_depends_on",
    "toolchain",
    "uvms_version",
]

#: A dependency of a cached artefact: a module, a dotted module name (resolved to its
#: source file without importing it) or a path.
Dep = Union[ModuleType, str, "os.PathLike[str]"]

T = TypeVar("T")

#: Distributions whose versions are part of every key.
_DISTRIBUTIONS = ("uvms", "numba", "llvmlite", "numpy", "sympy")

#: Last line of every generated module: the SHA-256 of the lines above it.
_SEAL = "# uvms-cache sha256 "


@functools.cache
def uvms_version() -> str:
    """The installed uvms version (the distribution's metadata).

    Returns
    -------
    str
        ``importlib.metadata.version("uvms")``; when uvms runs from a source
        tree that is not installed, the package's ``__version__``.
    """
    try:
        return importlib.metadata.version("uvms")
    except importlib.metadata.PackageNotFoundError:
        # ``uvms`` itself is always imported before ``uvms.cache`` is
        return str(getattr(sys.modules.get("uvms"), "__version__", "0+unknown"))


@functools.cache
def toolchain() -> tuple[tuple[str, str], ...]:
    """Versions of Python and of the libraries that every key depends on.

    Returns
    -------
    tuple of (str, str)
        ``(name, version)`` pairs; a library that is not installed is
        ``"absent"``.  Read from the distributions' metadata (nothing is
        imported).
    """
    out = [("python", f"{sys.implementation.cache_tag} {sys.version.split()[0]}")]
    for dist in _DISTRIBUTIONS:
        if dist == "uvms":
            out.append((dist, uvms_version()))
            continue
        try:
            out.append((dist, importlib.metadata.version(dist)))
        except importlib.metadata.PackageNotFoundError:
            out.append((dist, "absent"))
    return tuple(out)


def cache_dir(*parts: str) -> Path:
    """Return (and create) a folder inside the uvms cache.

    Parameters
    ----------
    *parts : str
        Sub-folder names, e.g. ``cache_dir("models")``.

    Returns
    -------
    pathlib.Path
        The folder, inside ``v<installed uvms version>``, so that two installed
        versions never share a folder.
    """
    root = os.environ.get("UVMS_CACHE_DIR")
    if root:
        base = Path(root)
    else:
        xdg = os.environ.get("XDG_CACHE_HOME")
        base = (Path(xdg) if xdg else Path.home() / ".cache") / "uvms"
    path = base / f"v{uvms_version()}"
    for p in parts:
        path = path / p
    path.mkdir(parents=True, exist_ok=True)
    return path


@functools.lru_cache(maxsize=256)
def _digest_of(path: str, mtime_ns: int, size: int) -> str:
    # the stat fields are part of the memo key: an edited file is read again
    with open(path, "rb") as fh:
        return hashlib.sha256(fh.read()).hexdigest()


def file_digest(path: str | os.PathLike[str]) -> str:
    """SHA-256 of a file's contents, as 64 hexadecimal digits.

    Parameters
    ----------
    path : path-like
        The file; memoised per process by real path, modification time and size, so
        an edited file is read again.

    Returns
    -------
    str
    """
    real = os.path.realpath(os.fspath(path))
    st = os.stat(real)
    return _digest_of(real, st.st_mtime_ns, st.st_size)


def _dep_path(dep: Dep) -> str:
    """The source file a dependency stands for (a module is not imported to find it)."""
    if isinstance(dep, ModuleType):
        path: str | None = getattr(dep, "__file__", None)
        if not path:
            raise ValueError(f"module {dep.__name__} has no source file to digest")
        return path
    if isinstance(dep, str) and not dep.endswith(".py") and "/" not in dep and os.sep not in dep:
        spec = importlib.util.find_spec(dep)
        if spec is None or not spec.origin or not os.path.exists(spec.origin):
            raise ValueError(f"cannot find the source file of module {dep!r}")
        return spec.origin
    return os.fspath(dep)


def _dep_digests(deps: Sequence[Dep]) -> list[str]:
    return sorted({file_digest(_dep_path(d)) for d in deps})


def cache_key(*parts: Any, deps: Sequence[Dep] = ()) -> str:
    """The key of an artefact made from ``parts`` by the code in ``deps``.

    Parameters
    ----------
    *parts : JSON-serialisable
        What the artefact is made from (a kind name, a structure description,
        a generated source, a content digest, a number of points, ...).
        Dictionaries are hashed with sorted keys; lists and tuples alike.
    deps : sequence of module, str or path
        Source files whose code makes or evaluates the artefact: modules, dotted
        module names (``"uvms.model.builder"``, found without importing them)
        or paths.  Their contents are digested (SHA-256).

    Returns
    -------
    str
        20 hexadecimal digits, which also depend on :func:`toolchain`.
    """
    h = hashlib.sha256()

    def feed(obj: Any) -> None:
        blob = json.dumps(obj, sort_keys=True, separators=(",", ":"), ensure_ascii=False).encode()
        h.update(len(blob).to_bytes(8, "little"))
        h.update(blob)

    feed(["toolchain", toolchain()])
    feed(["deps", _dep_digests(deps)])
    for part in parts:
        feed(part)
    return h.hexdigest()[:20]


def _sealed(source: str) -> str:
    body = source if source.endswith("\n") else source + "\n"
    return body + _SEAL + hashlib.sha256(body.encode()).hexdigest() + "\n"


def _intact(path: Path) -> bool:
    """Whether ``path`` is a complete generated module (its seal matches its text)."""
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeError):
        return False
    body, _, last = text[:-1].rpartition("\n")
    return (
        text.endswith("\n")
        and last.startswith(_SEAL)
        and last[len(_SEAL) :] == hashlib.sha256((body + "\n").encode()).hexdigest()
    )


_LOADED: dict[str, ModuleType] = {}
_LOCK = threading.RLock()


def load_generated(
    kind: str,
    source: str | Callable[[], str],
    deps: Sequence[Dep] = (),
    *,
    key: str | None = None,
    name_prefix: str | None = None,
    preset: dict[str, object] | None = None,
    check: Callable[[ModuleType], bool] | None = None,
) -> ModuleType:
    """Write a generated module into the cache (if absent) and import it, once per process.

    The module is ``cache_dir(kind)/<name_prefix>_<key>.py``, imported under the
    name ``<name_prefix>_<key>`` and registered in ``sys.modules`` (Numba's
    cache finds a function's module by name).  The same key always gives the
    same path, so Numba's own cache of its ``njit(cache=True)`` functions is
    found again by the next process.

    Parameters
    ----------
    kind : str
        Cache sub-folder, e.g. ``"models"``, ``"fuzzy"``, ``"sim"``.
    source : str or callable
        The generated source, or ``source() -> str`` called only when the file
        has to be written (a derivation that is expensive); a callable needs
        ``key``.
    deps : sequence of module, str or path
        Source files the generated code calls or inlines (see :func:`cache_key`);
        their digests are part of the key.  Not used when ``key`` is given.
    key : str, optional
        The key, made by the caller with :func:`cache_key` from everything the
        source depends on; default ``cache_key(kind, source, deps=deps)``.
    name_prefix : str, optional
        Module name prefix; default ``"uvms_" + kind``.
    preset : dict, optional
        Globals set on the module before its code runs (see
        :func:`uvms.fileio.import_generated`).
    check : callable, optional
        ``check(module) -> bool``: whether an imported module is complete; a
        module that fails it is written again.

    Returns
    -------
    module
        The imported module (the same object on later calls in this process).

    Raises
    ------
    ImportError
        If a freshly written module still does not import (a generator bug).
    """
    if key is None:
        if not isinstance(source, str):
            raise TypeError("load_generated: a source made on demand needs a key")
        key = cache_key(kind, source, deps=deps)
    elif deps:
        raise TypeError("load_generated: with a key, the dependencies belong in the key")
    name = f"{name_prefix or 'uvms_' + kind}_{key}"
    with _LOCK:
        hit = _LOADED.get(name)
        if hit is not None:
            return hit
        path = cache_dir(kind) / f"{name}.py"

        def write() -> None:
            text = source if isinstance(source, str) else source()
            write_text_atomic(path, _sealed(text))
            # bytecode of a damaged file with the same size and mtime would be trusted
            Path(importlib.util.cache_from_source(os.fspath(path))).unlink(missing_ok=True)

        fresh = False
        if not _intact(path):
            write()
            fresh = True
        for attempt in (1, 2):
            try:
                mod = import_generated(path, name, preset=preset)
                if check is not None and not check(mod):
                    raise ImportError(f"generated module {path} is incomplete")
                break
            except Exception as exc:
                # a damaged or foreign file: forget it, write it again, import again
                sys.modules.pop(name, None)
                if fresh or attempt == 2:
                    raise ImportError(f"cannot import generated module {path}: {exc}") from exc
                write()
                fresh = True
        _LOADED[name] = mod
        return mod


def load_data(
    path: str | os.PathLike[str],
    make: Callable[[], T],
    *,
    dump: Callable[[T], bytes],
    load: Callable[[bytes], T],
) -> T:
    """Read generated data from the cache, or make it and write it.

    Parameters
    ----------
    path : path-like
        The file, named with a :func:`cache_key` of what the data is made from.
    make : callable
        ``make() -> value``, called when the file is absent or unreadable.
    dump : callable
        ``dump(value) -> bytes``, the file's contents (written atomically).
    load : callable
        ``load(bytes) -> value``; any exception it raises (a damaged file, a
        pickle of another library version, a value of the wrong type) means
        "make it again".

    Returns
    -------
    object
        The loaded or newly made value.
    """
    path = Path(path)
    try:
        return load(path.read_bytes())
    except Exception:  # absent, damaged or foreign: make it again
        pass
    value = make()
    write_bytes_atomic(path, dump(value))
    return value


_NUMBA_DEPS: dict[str, tuple[Dep, ...]] = {}
_NUMBA_HOOK: list[bool] = []
_NUMBA_FOLDERS: dict[tuple[str, str, tuple[str, ...]], str | None] = {}


def numba_cache_depends_on(module_file: str | os.PathLike[str], deps: Sequence[Dep]) -> bool:
    """Keep Numba's on-disk cache of a module's functions in the uvms cache, keyed by content.

    Called at the top of a module, before its decorators run.  Two things change
    for every ``njit(cache=True)`` function defined in ``module_file``:

    - Numba reuses a cached function while the file that defines it is
      unchanged, although the compiled code also contains the functions it
      calls (and inlines) from other modules.  The digests of ``deps`` join the
      freshness stamp: an edit of a dependency recompiles them.
    - Numba keeps the compiled code next to the source, in a folder named by the
      source's path.  It is kept instead in ``cache_dir("numba")``, in a folder
      named by :func:`cache_key` of the module's source and of ``deps``: two
      installs of the same sources (the editable checkout, a wheel's venv, a
      notebook kernel) share one compilation, and a read-only install still
      caches.

    Parameters
    ----------
    module_file : path-like
        The calling module's ``__file__``.
    deps : sequence of module, str or path
        The modules whose functions it calls (see :func:`cache_key`); may be
        empty.

    Returns
    -------
    bool
        Whether Numba accepted the hook (``False`` with a Numba without the
        cache-locator list, or with ``NUMBA_CACHE_LOCATOR_CLASSES`` set: then
        Numba's own locators apply, as without this function).
    """
    for dep in deps:  # a misspelt dependency fails here, not silently at compile time
        _dep_path(dep)
    _NUMBA_DEPS[os.path.realpath(os.fspath(module_file))] = tuple(deps)
    if not _NUMBA_HOOK:
        _NUMBA_HOOK.append(_install_numba_locator())
    return _NUMBA_HOOK[0]


def _numba_folder(py_file: str, module: str, deps: Sequence[Dep]) -> str | None:
    """The content-addressed folder of a module's compiled functions, or None if unwritable."""
    stem = Path(py_file).stem
    key = cache_key("numba", module, deps=(py_file, *deps))
    try:
        folder = cache_dir("numba", f"{stem}-{key}")
        # as Numba's own locators do: a folder that cannot take a file is no cache
        tempfile.TemporaryFile(dir=folder).close()
    except OSError:
        return None
    return str(folder)


def _install_numba_locator() -> bool:
    """Put a locator in front of Numba's: content-addressed folder and stamp."""
    try:
        from numba.core import caching, config
    except ImportError:  # pragma: no cover - Numba is a dependency
        return False
    found = getattr(getattr(caching, "CacheImpl", None), "_locator_classes", None)
    if not isinstance(found, list) or getattr(config, "CACHE_LOCATOR_CLASSES", None):
        return False  # pragma: no cover - another Numba
    classes: list[Any] = found
    base_class = getattr(caching, "_CacheLocator", object)

    class ContentLocator(base_class):  # type: ignore[misc, valid-type]
        """Numba's locator for a registered file: folder and stamp named by content only.

        Nothing here depends on where the file is: the stamp is the SHA-256 of the file
        and of its dependencies (not a modification time, as Numba before 0.68 used), and
        the disambiguator is the function's first line, as Numba's own.
        """

        def __init__(self, folder: str, stamp: tuple[str, ...], lineno: int) -> None:
            self._folder = folder
            self._stamp = stamp
            self._lineno = lineno

        def ensure_cache_path(self) -> None:
            os.makedirs(self._folder, exist_ok=True)

        def get_cache_path(self) -> str:
            return self._folder

        def get_source_stamp(self) -> Any:
            return ("uvms-content", self._stamp)

        def get_disambiguator(self) -> str:
            return str(self._lineno)

        @classmethod
        def from_function(cls, py_func: Any, py_file: str) -> Any:
            real = os.path.realpath(py_file)
            deps = _NUMBA_DEPS.get(real)
            if deps is None:
                return None  # not a registered module: Numba's own locators
            try:
                stamp = (file_digest(real), *_dep_digests(deps))
                # one folder per module and content, not one key and probe file per function
                memo = (real, str(py_func.__module__), stamp)
                if memo not in _NUMBA_FOLDERS:
                    _NUMBA_FOLDERS[memo] = _numba_folder(real, memo[1], deps)
                folder = _NUMBA_FOLDERS[memo]
            except (OSError, ValueError):  # pragma: no cover - a dependency gone
                return None
            if folder is None:
                return None  # no writable uvms cache: Numba's own locators
            return cls(folder, stamp, py_func.__code__.co_firstlineno)

    classes.insert(0, ContentLocator)
    return True
