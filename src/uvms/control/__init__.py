"""Discrete-time controllers with period ``L`` and explicit state.

- :class:`TDC` — conventional time-delay control (Eq. 28–29);
- :class:`TDCTSMPID` — the proposed law (Eq. 31); tuned by
  :class:`FuzzyGainTuner` it is the paper's TDC + TSM + fuzzy-tuned PID;
- :class:`SMC` — the sliding-mode baseline (READING.md §3);
- :class:`PID`, :class:`ComputedTorque` — references.

:func:`build_controller` makes one from a scenario's ``[controller]`` table and
:func:`build_tuner` its tuner; :data:`REGISTRY` maps ``controller.type`` names to
classes and :data:`TUNERS` maps ``controller.tuner.type`` names to tuner parts.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from uvms.control.base import REGISTRY, Controller
from uvms.control.classic import PID, SMC, ComputedTorque
from uvms.control.tdc import TDC, TDCTSMPID, tde_time_constant
from uvms.control.tuner import TUNERS, FuzzyGainTuner, Tuner
from uvms.errors import ConfigError

__all__ = [
    "REGISTRY",
    "TUNERS",
    "Controller",
    "TDC",
    "TDCTSMPID",
    "SMC",
    "PID",
    "ComputedTorque",
    "FuzzyGainTuner",
    "Tuner",
    "build_controller",
    "build_tuner",
    "tuner_type",
    "tde_time_constant",
]


def build_controller(cfg: Mapping[str, Any], n: int, prefix: str = "controller") -> Controller:
    """Build a controller from a scenario's ``[controller]`` table (its tuner aside).

    Parameters
    ----------
    cfg : mapping
        ``type`` (a :data:`REGISTRY` name), ``L`` and the type's keys; ``tuner``
        is ignored here (see :func:`build_tuner`).
    n : int
        Number of coordinates.
    prefix : str
        Dotted prefix for error messages.

    Returns
    -------
    Controller
    """
    return REGISTRY.get(cfg.get("type"), f"{prefix}.type").from_config(cfg, n, prefix)


def tuner_type(cfg: Mapping[str, Any], prefix: str = "controller") -> str:
    """The tuner type a ``[controller]`` table asks for (``"none"`` without one).

    Parameters
    ----------
    cfg : mapping
        The ``[controller]`` table.
    prefix : str
        Where the table is in the scenario, for error messages.

    Returns
    -------
    str
        ``"none"`` or a :data:`TUNERS` name.
    """
    tuner = cfg.get("tuner")
    if tuner is None:
        return "none"
    if not isinstance(tuner, Mapping):
        raise ConfigError(f"{prefix}.tuner", "must be a table", "[controller.tuner] with type")
    ttype: str = tuner.get("type", "none")  # a string once found in TUNERS below
    if ttype == "none":
        return "none"
    if ttype not in TUNERS:
        raise ConfigError(
            f"{prefix}.tuner.type", f"unknown tuner {ttype!r}", ", ".join(["none", *TUNERS.names()])
        )
    return ttype


def build_tuner(
    cfg: Mapping[str, Any], controller: Controller, n: int, prefix: str = "controller"
) -> Tuner | None:
    """Build the tuner of a ``[controller]`` table, or ``None``.

    Parameters
    ----------
    cfg : mapping
        The ``[controller]`` table; its ``tuner`` sub-table has ``type`` (a
        :data:`TUNERS` name or ``"none"``) and the tuner's keys.
    controller : Controller
        The controller it tunes (it must be tunable).
    n : int
        How many coordinates the plant has.
    prefix : str
        Where the table is in the scenario, for error messages (``"controller"``).

    Returns
    -------
    Tuner or None
        ``None`` when the table has no tuner or ``type = "none"``.
    """
    ttype = tuner_type(cfg, prefix)
    if ttype == "none":
        return None
    return TUNERS[ttype].from_config(cfg["tuner"], n, f"{prefix}.tuner", controller=controller)
