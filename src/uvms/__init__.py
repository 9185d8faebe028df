"""uvms: Underwater Vehicle-Manipulator System simulation and control.

The top-level names a user needs are imported lazily so that ``import uvms``
stays fast and does not compile anything:

- :func:`uvms.run` — run one scenario and return a :class:`uvms.sim.Result`;
- ``uvms.sweep(spec)`` — run a Monte Carlo / grid sweep and return a DataFrame
  (the sub-package :mod:`uvms.sweep`, callable as its :func:`~uvms.sweep.sweep`).
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

__version__ = "0.1.0"

_LAZY = {
    "run": ("uvms.runner", "run"),
    "sweep": ("uvms.sweep", "sweep"),
}

__all__ = ["__version__", "run", "sweep"]


def __getattr__(name: str) -> Any:
    if name == "sweep":
        # The sub-package itself, which is callable as its sweep function: once imported,
        # Python binds ``uvms.sweep`` to the module anyway, so the name means one object
        # from the first access on (``uvms.sweep(spec)`` and ``uvms.sweep.load_spec``).
        return import_module("uvms.sweep")
    if name in _LAZY:
        module, attr = _LAZY[name]
        return getattr(import_module(module), attr)
    raise AttributeError(f"module 'uvms' has no attribute {name!r}")
