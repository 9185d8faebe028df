"""Bind a combination of parts to the loop of ``uvms.sim.loop``.

Numba caches a function on disk only if it does not receive other jitted
functions as arguments (measured with numba 0.68: every process adds a new cache
entry and recompiles).  So the loop calls the parts' compiled functions as
*module globals*: for each combination, a private copy of ``loop.py`` is written
to the uvms cache folder, imported, and its stage globals are bound to the parts'
functions before the first call.  The copy's file name is the hash of the loop's
source, of the binding (every function's module, name and source digest) and of
the source files of everything those functions call, found by walking their
globals.  So editing any of them gives a new file and a fresh compile, and an
unchanged combination loads the machine code from Numba's cache.
"""

from __future__ import annotations

import inspect
import types
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numba as nb

from uvms.cache import load_generated, numba_cache_depends_on
from uvms.sim import loop as _loop

if TYPE_CHECKING:
    from typing import Protocol, TypeGuard

    import numpy as np

    class _Dispatcher(Protocol):
        """What this module uses of a Numba dispatcher."""

        py_func: Callable[..., Any]

        def __call__(self, *args: Any) -> Any: ...


__all__ = ["bind", "dependencies", "no_features", "no_kernel"]


# the cached code of this module's functions contains the functions they call from these
numba_cache_depends_on(__file__, ("uvms.sim.loop", "uvms.sim.expr"))


@nb.njit(cache=True, inline="always")
def no_features(
    tp: tuple[np.ndarray, ...],
    ts: np.ndarray,
    k: int,
    t: float,
    L: float,
    q: np.ndarray,
    qd: np.ndarray,
    qr: np.ndarray,
    qdr: np.ndarray,
    xin: np.ndarray,
) -> None:
    """No tuner: no features."""
    return


@nb.njit(cache=True, inline="always")
def no_kernel(data: Any, x: np.ndarray) -> float:
    """No tuner: not called (``HAS_TUNER`` is false)."""
    return 1.0


def _is_dispatcher(obj: Any) -> TypeGuard[_Dispatcher]:
    return hasattr(obj, "py_func") and hasattr(obj, "targetoptions")


def _code_names(code: types.CodeType) -> set[str]:
    names = set(code.co_names)
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            names |= _code_names(const)
    return names


def dependencies(fn: Callable[..., Any]) -> list[str]:
    """Source files of a compiled function and of every compiled function it calls.

    The walk follows the global names the function's code uses, including
    ``module.function`` attribute access, recursively.

    Parameters
    ----------
    fn : numba dispatcher
        A module-level ``numba.njit`` function.

    Returns
    -------
    list of str
        Sorted file paths.
    """
    seen: set[int] = set()
    files: set[str] = set()
    todo = [fn]
    while todo:
        f = todo.pop()
        if id(f) in seen:
            continue
        seen.add(id(f))
        py = getattr(f, "py_func", f)
        try:
            files.add(str(Path(inspect.getfile(py)).resolve()))
        except TypeError:  # pragma: no cover - a builtin
            continue
        glb = getattr(py, "__globals__", {})
        names = _code_names(py.__code__)
        for name in names:
            obj = glb.get(name)
            if _is_dispatcher(obj):
                todo.append(obj)
            elif isinstance(obj, types.ModuleType):
                for attr in names:
                    sub = getattr(obj, attr, None)
                    if _is_dispatcher(sub):
                        todo.append(sub)
    return sorted(files)


_BOUND: dict[tuple[Any, ...], types.ModuleType] = {}


def bind(functions: Mapping[str, Callable[..., Any]], flags: Mapping[str, Any]) -> types.ModuleType:
    """The loop module for one combination of compiled functions and flags.

    Parameters
    ----------
    functions : mapping
        Every name of :data:`uvms.sim.loop.STAGES` -> a module-level ``numba.njit``
        function with that stage's signature.
    flags : mapping
        Every name of :data:`uvms.sim.loop.FLAGS` -> its value (compile-time constants).

    Returns
    -------
    module
        A copy of ``uvms.sim.loop`` with the stages bound (``run_chunk``, ``accel``).
    """
    missing = [s for s in _loop.STAGES if s not in functions]
    extra = [s for s in functions if s not in _loop.STAGES]
    if missing or extra or set(flags) != set(_loop.FLAGS):
        raise ValueError(f"bad binding: missing {missing}, unknown {extra}, flags {sorted(flags)}")
    memo = (tuple((s, id(functions[s])) for s in _loop.STAGES), tuple((f, flags[f]) for f in _loop.FLAGS))
    hit = _BOUND.get(memo)
    if hit is not None:
        return hit
    deps: set[str] = {str(Path(_loop.__file__).resolve())}
    lines = []
    for stage in _loop.STAGES:
        fn = functions[stage]
        if _is_dispatcher(fn):
            py = fn.py_func
        else:
            raise TypeError(f"stage {stage}: {fn!r} is not a numba.njit function")
        lines.append(f"# {stage} = {py.__module__}.{py.__qualname__}")
        deps.update(dependencies(fn))
    lines += [f"# {flag} = {flags[flag]!r}" for flag in _loop.FLAGS]
    source = Path(_loop.__file__).read_text(encoding="utf-8")
    source = (
        "# A copy of uvms/sim/loop.py bound to one combination of parts by\n"
        "# uvms.sim.compose (generated; do not edit).\n" + "\n".join(lines) + "\n" + source
    )
    module = load_generated("sim", source, sorted(deps), name_prefix="uvms_loop")
    for stage in _loop.STAGES:
        setattr(module, stage, functions[stage])
    for flag in _loop.FLAGS:
        setattr(module, flag, flags[flag])
    _BOUND[memo] = module
    return module
