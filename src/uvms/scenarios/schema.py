"""Validation and defaults of scenario tables (the keys listed in docs/simulation.md).

:func:`resolve` takes the raw nested dict (a TOML file with overrides applied),
checks every key and value, fills the defaults and returns the resolved dict
that :func:`uvms.run` consumes and ``Scenario.to_dict()`` returns.  Errors are
:class:`uvms.errors.ConfigError` naming the dotted key.
"""

from __future__ import annotations

import copy
import dataclasses
from typing import Any

from uvms.control import REGISTRY, TUNERS, build_controller
from uvms.errors import ConfigError
from uvms.sim.expr import compile_expression
from uvms.validation import check_range

#: Plant models a scenario may name: plant.model -> (number of coordinates, names).
MODELS: dict[str, tuple[int, tuple[str, ...]]] = {
    "paper-4dof": (4, ("x", "z", "pitch", "joint")),
    "paper-8dof": (8, ("x", "y", "z", "yaw", "pitch", "roll", "q1", "q2")),
}

TOP_KEYS = ("name", "description", "duration", "seed", "plant", "reference", "controller",
            "disturbance", "noise", "sim", "metrics")
REFERENCE_TYPES = ("paper", "components")
REFERENCE_COMPONENTS = {"offset": 0.0, "amplitude": 0.0, "omega": 0.0, "phase": 0.0,
                        "rise": 0.0, "rise_time": 0.0}
DISTURBANCE_TYPES = ("none", "sine")
NOISE_TYPES = ("none", "gaussian")
INTEGRATORS = ("rk4", "adaptive")

DEFAULTS: dict[str, Any] = {
    "description": "",
    "duration": 10.0,
    "seed": 0,
    "reference": {"type": "paper"},
    "disturbance": {"type": "none"},
    "noise": {"type": "none"},
    "sim": {"substeps": 4, "record_every": 1, "integrator": "rk4", "rtol": 1e-10,
            "atol": 1e-12, "divergence_bound": 1000.0},
    "metrics": {"transient": 5.0, "settling_band": 0.02},
}


def _table(raw: dict, key: str) -> dict:
    value = raw.get(key, {})
    if not isinstance(value, dict):
        raise ConfigError(key, f"must be a table, got {value!r}", f"[{key}]")
    return value


def _keys(table: dict, allowed: tuple[str, ...] | list[str], prefix: str) -> None:
    for k in table:
        if k not in allowed:
            raise ConfigError(f"{prefix}.{k}" if prefix else k, "unknown key",
                              ", ".join(sorted(allowed)))


def _choice(field: str, value: Any, choices: tuple[str, ...]) -> str:
    if value not in choices:
        raise ConfigError(field, f"unknown value {value!r}", ", ".join(choices))
    return value


def _int(field: str, value: Any, low: int, high: int | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ConfigError(field, f"must be an integer, got {value!r}",
                          f"[{low}, {high if high is not None else 'inf'}]")
    check_range(field, value, low, high)
    return int(value)


def _plant_fields(model: str) -> tuple[Any, list[str], tuple[str, ...]]:
    """Parameter dataclass of a known model, its field names and its structural keys."""
    if model == "paper-4dof":
        from uvms.model import Paper4DOFParams

        return (Paper4DOFParams, [f.name for f in dataclasses.fields(Paper4DOFParams)],
                ("energy", "restoring"))
    from uvms.model import Paper8DOFParams

    return Paper8DOFParams, [f.name for f in dataclasses.fields(Paper8DOFParams)], ()


def _plant(raw: dict) -> dict:
    plant = copy.deepcopy(_table(raw, "plant"))
    model = plant.get("model", "paper-4dof")
    _choice("plant.model", model, tuple(MODELS))
    plant["model"] = model
    n = MODELS[model][0]
    params_cls, fields, structural = _plant_fields(model)
    _keys(plant, ["model", "q0", "qd0", "schedule", *fields, *structural], "plant")
    choices = {"energy": ("exact", "literal"), "restoring": ("full", "paper")}
    for key in structural:
        if key in plant:
            _choice(f"plant.{key}", plant[key], choices[key])
    for key in ("q0", "qd0"):
        if key in plant:
            from uvms.control.base import per_dof

            plant[key] = list(per_dof(f"plant.{key}", plant[key], n))
        else:
            plant[key] = [0.0] * n
    sched = plant.get("schedule", {})
    if not isinstance(sched, dict):
        raise ConfigError("plant.schedule", "must be a table of parameter = \"expression in t\"")
    for name, text in sched.items():
        compile_expression(text, f"plant.schedule.{name}")
    plant["schedule"] = dict(sched)
    kw = {k: v for k, v in plant.items() if k in fields}
    try:
        params_cls(**kw)
    except ConfigError as exc:
        raise ConfigError(f"plant.{exc.field}", exc.problem, exc.allowed) from None
    except TypeError as exc:  # e.g. a list where a number is expected
        raise ConfigError("plant", str(exc)) from None
    return plant


def _reference(raw: dict, n: int) -> dict:
    ref = {**DEFAULTS["reference"], **_table(raw, "reference")}
    kind = _choice("reference.type", ref["type"], REFERENCE_TYPES)
    if kind == "paper":
        _keys(ref, ("type",), "reference")
        return ref
    _keys(ref, ("type", *REFERENCE_COMPONENTS), "reference")
    from uvms.control.base import per_dof

    out: dict[str, Any] = {"type": kind}
    for key, default in REFERENCE_COMPONENTS.items():
        out[key] = list(per_dof(f"reference.{key}", ref.get(key, default), n))
    return out


def _disturbance(raw: dict, n: int) -> dict:
    d = {**DEFAULTS["disturbance"], **_table(raw, "disturbance")}
    kind = _choice("disturbance.type", d["type"], DISTURBANCE_TYPES)
    if kind == "none":
        _keys(d, ("type",), "disturbance")
        return {"type": "none"}
    _keys(d, ("type", "amplitude", "frequency", "phase"), "disturbance")
    from uvms.control.base import per_dof

    out = {"type": kind}
    for key, default in (("amplitude", 1.0), ("frequency", 4.0), ("phase", 0.0)):
        vals = per_dof(f"disturbance.{key}", d.get(key, default), n,
                       nonnegative=key == "frequency")
        out[key] = vals[0] if len(set(vals)) == 1 and not isinstance(d.get(key), list) \
            else list(vals)
    return out


def _noise(raw: dict, n: int) -> dict:
    d = {**DEFAULTS["noise"], **_table(raw, "noise")}
    kind = _choice("noise.type", d["type"], NOISE_TYPES)
    if kind == "none":
        _keys(d, ("type",), "noise")
        return {"type": "none"}
    _keys(d, ("type", "q_std", "qd_std"), "noise")
    from uvms.control.base import per_dof

    out = {"type": kind}
    for key in ("q_std", "qd_std"):
        vals = per_dof(f"noise.{key}", d.get(key, 0.0), n, nonnegative=True)
        out[key] = list(vals) if isinstance(d.get(key), list) else vals[0]
    return out


def _sim(raw: dict) -> dict:
    d = {**DEFAULTS["sim"], **_table(raw, "sim")}
    _keys(d, tuple(DEFAULTS["sim"]), "sim")
    d["substeps"] = _int("sim.substeps", d["substeps"], 1, 1000)
    d["record_every"] = _int("sim.record_every", d["record_every"], 1)
    d["integrator"] = _choice("sim.integrator", d["integrator"], INTEGRATORS)
    d["rtol"] = check_range("sim.rtol", d["rtol"], 0.0, 1.0, low_open=True)
    d["atol"] = check_range("sim.atol", d["atol"], 0.0, None, low_open=True)
    d["divergence_bound"] = check_range("sim.divergence_bound", d["divergence_bound"], 0.0,
                                        None, low_open=True)
    return d


def _metrics(raw: dict, n: int, duration: float) -> dict:
    d = {**DEFAULTS["metrics"], **_table(raw, "metrics")}
    _keys(d, tuple(DEFAULTS["metrics"]), "metrics")
    # A transient beyond the duration is allowed: the after-transient metrics are then None.
    d["transient"] = check_range("metrics.transient", d["transient"], 0.0, None, unit="s")
    from uvms.control.base import per_dof

    band = per_dof("metrics.settling_band", d["settling_band"], n, positive=True)
    d["settling_band"] = list(band) if isinstance(d["settling_band"], list) else band[0]
    return d


def _controller(raw: dict, n: int) -> dict:
    c = copy.deepcopy(_table(raw, "controller"))
    kind = c.get("type")
    if kind not in REGISTRY:
        raise ConfigError("controller.type", f"unknown controller {kind!r}",
                          ", ".join(sorted(REGISTRY)))
    cls = REGISTRY[kind]
    resolved = {"type": kind, **cls.defaults, **{k: v for k, v in c.items() if k != "tuner"}}
    tuner = c.get("tuner")
    if tuner is not None:
        if not isinstance(tuner, dict):
            raise ConfigError("controller.tuner", "must be a table", "[controller.tuner]")
        ttype = tuner.get("type", "none")
        if ttype != "none" and ttype in TUNERS:
            tuner = {**TUNERS[ttype].defaults, **tuner}
        resolved["tuner"] = tuner
    build_controller(resolved, n)  # validates every value, names the key
    return resolved


def resolve(raw: dict) -> dict:
    """Validate a raw scenario dict and return it with every default filled in.

    Parameters
    ----------
    raw : dict
        Parsed TOML (or a dict given by the user), overrides applied.

    Returns
    -------
    dict
        The resolved scenario.
    """
    if not isinstance(raw, dict):
        raise ConfigError("scenario", f"must be a table, got {type(raw).__name__}")
    _keys(raw, TOP_KEYS, "")
    out: dict[str, Any] = {}
    name = raw.get("name", "scenario")
    if not isinstance(name, str) or not name:
        raise ConfigError("name", f"must be a non-empty string, got {name!r}")
    out["name"] = name
    desc = raw.get("description", DEFAULTS["description"])
    if not isinstance(desc, str):
        raise ConfigError("description", f"must be a string, got {desc!r}")
    out["description"] = desc
    out["duration"] = check_range("duration", raw.get("duration", DEFAULTS["duration"]), 0.0,
                                  1e6, low_open=True, unit="s")
    out["seed"] = _int("seed", raw.get("seed", DEFAULTS["seed"]), 0, 2**63 - 1)
    out["plant"] = _plant(raw)
    n = MODELS[out["plant"]["model"]][0]
    out["reference"] = _reference(raw, n)
    out["controller"] = _controller(raw, n)
    out["disturbance"] = _disturbance(raw, n)
    out["noise"] = _noise(raw, n)
    out["sim"] = _sim(raw)
    out["metrics"] = _metrics(raw, n, out["duration"])
    L = float(out["controller"]["L"])
    if out["duration"] < L:
        raise ConfigError("duration", f"shorter than one control period ({L:g} s)",
                          f"[{L:g}, 1e6] s")
    return out
