"""Discrete-time controllers with period ``L`` and explicit state.

- :class:`TDC` — conventional time-delay control (Eq. 28–29);
- :class:`TDCTSMPID` — the proposed law (Eq. 31); wrapped in
  :class:`FuzzyGainTuner` it is the paper's TDC + TSM + fuzzy-tuned PID;
- :class:`SMC` — the sliding-mode baseline (READING.md §3);
- :class:`PID`, :class:`ComputedTorque` — references.

:func:`build_controller` makes one from a scenario's ``[controller]`` table;
:data:`REGISTRY` maps ``controller.type`` names to classes and :data:`TUNERS`
maps ``controller.tuner.type`` names to wrappers.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from uvms.control.base import REGISTRY, Controller
from uvms.control.classic import PID, SMC, ComputedTorque
from uvms.control.tdc import TDC, TDCTSMPID, tde_time_constant
from uvms.control.tuner import TUNERS, FuzzyGainTuner
from uvms.errors import ConfigError

__all__ = ["REGISTRY", "TUNERS", "Controller", "TDC", "TDCTSMPID", "SMC", "PID",
           "ComputedTorque", "FuzzyGainTuner", "build_controller", "tde_time_constant"]


def build_controller(cfg: Mapping[str, Any], n: int, prefix: str = "controller") -> Controller:
    """Build a (possibly tuned) controller from a scenario's ``[controller]`` table.

    Parameters
    ----------
    cfg : mapping
        ``type`` (a :data:`REGISTRY` name), ``L`` and the type's keys; optional
        ``tuner`` table with ``type`` (a :data:`TUNERS` name or ``"none"``).
    n : int
        Number of coordinates.
    prefix : str
        Dotted prefix for error messages.

    Returns
    -------
    Controller
    """
    kind = cfg.get("type")
    if kind not in REGISTRY:
        raise ConfigError(f"{prefix}.type", f"unknown controller {kind!r}",
                          ", ".join(sorted(REGISTRY)))
    ctrl = REGISTRY[kind].from_config(cfg, n, prefix)
    tuner = cfg.get("tuner")
    if tuner is None:
        return ctrl
    if not isinstance(tuner, Mapping):
        raise ConfigError(f"{prefix}.tuner", "must be a table", "[controller.tuner] with type")
    ttype = tuner.get("type", "none")
    if ttype == "none":
        return ctrl
    if ttype not in TUNERS:
        raise ConfigError(f"{prefix}.tuner.type", f"unknown tuner {ttype!r}",
                          ", ".join(["none", *sorted(TUNERS)]))
    return TUNERS[ttype].wrap(ctrl, tuner, n, f"{prefix}.tuner")
