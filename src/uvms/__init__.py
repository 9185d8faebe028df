"""uvms: Underwater Vehicle-Manipulator System simulation and control.

The top-level names a user needs are imported lazily so that ``import uvms``
stays fast and does not compile anything:

- :func:`uvms.run` — run one scenario and return a :class:`uvms.sim.Result`;
- :func:`uvms.sweep` — run a Monte Carlo / grid sweep and return a DataFrame.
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
    if name in _LAZY:
        module, attr = _LAZY[name]
        return getattr(import_module(module), attr)
    raise AttributeError(f"module 'uvms' has no attribute {name!r}")
