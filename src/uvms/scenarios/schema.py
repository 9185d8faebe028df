"""Validation and defaults of scenario tables, and the setup they describe.

:func:`resolve` takes the raw nested dict (a TOML file with overrides applied),
checks every key and value, fills the defaults and returns the resolved dict
(what ``Scenario.to_dict()`` returns) together with the :class:`Setup` it
describes: the plant model built through :data:`uvms.model.MODELS` and one part
of each kind built through its registry, ready to simulate.  Errors are
:class:`uvms.errors.ConfigError` naming the dotted key.

Which table holds which kind of part, and the registry that knows its types:

=============== =========== ==============================================
table           kind        registry
=============== =========== ==============================================
``[plant]``     plant       :data:`uvms.model.MODELS`
``[reference]`` reference   :data:`uvms.sim.REFERENCES`
``[controller]`` controller :data:`uvms.control.REGISTRY`
``[controller.tuner]`` tuner :data:`uvms.control.TUNERS`
``[noise]``     sensor      :data:`uvms.sim.SENSORS`
``[actuator]``  actuator    :data:`uvms.sim.ACTUATORS`
``[disturbance]`` environment :data:`uvms.sim.ENVIRONMENTS`
``[current]``,  environment ``uvms.ocean.environment.Ocean`` (with the
``[waves]``,                ``[disturbance]``, when given)
``[morison]``
=============== =========== ==============================================

``[actuators]`` and ``[sensors]`` are the tables of the thrusters
(``type = "thrusters"``, the default there) and of the sensor channels
(``type = "channels"``): the same parts as ``[actuator]`` and ``[noise]`` with those
types, under the names the environment's documentation uses (docs/environment.md); a
scenario gives one table of each pair.
"""

from __future__ import annotations

import copy
import dataclasses
from typing import TYPE_CHECKING, Any

from uvms.control import REGISTRY, TUNERS, build_controller, build_tuner, tuner_type
from uvms.errors import ConfigError
from uvms.model import MODELS, model_entry
from uvms.parts import Registry
from uvms.sim import ACTUATORS, ENVIRONMENTS, REFERENCES, SENSORS, ClosedLoop, Plant, SimOptions
from uvms.sim.simulator import METRIC_SPECS, SEED, SIM_SPECS, check_run_size
from uvms.validation import Range, Spec

if TYPE_CHECKING:
    from uvms.control import Controller
    from uvms.control.tuner import Tuner
    from uvms.parts import Part

TOP_KEYS = (
    "name",
    "description",
    "duration",
    "seed",
    "plant",
    "reference",
    "controller",
    "disturbance",
    "noise",
    "actuator",
    "actuators",
    "sensors",
    "current",
    "waves",
    "morison",
    "sim",
    "metrics",
)
#: Tables that alias a part table with another default type: alias -> (table, default type).
ALIASES = {"actuators": ("actuator", "thrusters"), "sensors": ("noise", "channels")}
#: The ocean's tables (any of them makes the environment the ocean).
OCEAN_TABLES = ("current", "waves", "morison")

#: Tables holding one part each: table -> (registry, default type).
PART_TABLES: dict[str, tuple[Registry[Any], str]] = {
    "reference": (REFERENCES, "paper"),
    "disturbance": (ENVIRONMENTS, "none"),
    "noise": (SENSORS, "none"),
    "actuator": (ACTUATORS, "ideal"),
}

#: Largest duration of a run [s] (11.6 days of simulated time).
MAX_DURATION = 1e6
#: The top-level keys (the tables aside): what :func:`resolve` checks them with.
TOP_SPECS: dict[str, Spec] = {
    "name": Spec("text", default="scenario", doc="the run's name (the file stem when loaded)"),
    "description": Spec("text", default="", doc="free text"),
    "duration": Spec(
        "number",
        Range(
            low=0.0,
            low_open=True,
            high=MAX_DURATION,
            unit="s",
            why="simulated time; at least one control period",
        ),
        default=10.0,
        doc="simulated time",
    ),
    "seed": Spec("number", SEED, default=0, doc="seed of the run's random draws"),
}

#: The ``[plant]`` keys every model has (its parameters: ``ModelEntry.key_specs``).
PLANT_SPECS: dict[str, Spec] = {
    "model": Spec(
        "choice",
        choices=tuple(MODELS),
        default="paper-4dof",
        doc="the plant model: a registered name, or a vehicle file (.toml, docs/vehicle-files.md)",
    ),
    "q0": Spec("per_dof", Range(unit="m or rad"), default=0.0, doc="initial position"),
    "qd0": Spec("per_dof", Range(unit="m/s or rad/s"), default=0.0, doc="initial velocity"),
}

DEFAULTS: dict[str, Any] = {
    **{k: s.default for k, s in TOP_SPECS.items() if k != "name"},
    "sim": {k: s.default for k, s in SIM_SPECS.items()},
    "metrics": {k: s.default for k, s in METRIC_SPECS.items()},
}


@dataclasses.dataclass(frozen=True)
class Setup:
    """Everything a run needs, built once from a resolved scenario.

    Parameters
    ----------
    system : ClosedLoop
        The composed parts.
    duration : float
        Simulated time [s].
    q0, qd0 : tuple of float
        Initial state.
    options : SimOptions
        Integration, recording and metrics settings.
    """

    system: ClosedLoop
    duration: float
    q0: tuple[float, ...]
    qd0: tuple[float, ...]
    options: SimOptions


def _table(raw: dict[str, Any], key: str) -> dict[str, Any]:
    value = raw.get(key, {})
    if not isinstance(value, dict):
        raise ConfigError(key, f"must be a table, got {value!r}", f"[{key}]")
    return value


def _keys(table: dict[str, Any], allowed: tuple[str, ...] | list[str], prefix: str) -> None:
    for k in table:
        if k not in allowed:
            raise ConfigError(f"{prefix}.{k}" if prefix else k, "unknown key", ", ".join(sorted(allowed)))


def _plant(raw: dict[str, Any]) -> tuple[dict[str, Any], Plant]:
    plant = copy.deepcopy(_table(raw, "plant"))
    entry = model_entry(plant.get("model", PLANT_SPECS["model"].default))
    plant["model"] = entry.name
    _keys(plant, ["model", "q0", "qd0", "schedule", *entry.parameter_keys], "plant")
    sched = plant.get("schedule", {})
    if not isinstance(sched, dict):
        raise ConfigError("plant.schedule", 'must be a table of parameter = "expression in t"')
    model = entry.build(plant)
    for key in ("q0", "qd0"):
        plant[key] = list(PLANT_SPECS[key].check(f"plant.{key}", plant.get(key, 0.0), model.n))
    plant["schedule"] = dict(sched)
    return plant, Plant(model=model, schedules=plant["schedule"])


def _part_table(raw: dict[str, Any], table: str, n: int) -> tuple[dict[str, Any], Part]:
    registry, default = PART_TABLES[table]
    cfg = {"type": default, **_table(raw, table)}
    cls = registry.get(cfg["type"], f"{table}.type")
    resolved = cls.resolve(cfg, n, table)
    return resolved, cls.from_config(resolved, n, table)


def _aliased_part(raw: dict[str, Any], alias: str, n: int) -> tuple[str, dict[str, Any], Part]:
    """The part of ``[alias]`` when given (``[actuators]``, ``[sensors]``), else of its table."""
    table, default = ALIASES[alias]
    if alias not in raw:
        return (table, *_part_table(raw, table, n))
    # a resolved scenario holds every table: the plain one at its default type is no conflict
    if table in raw and raw[table] not in ({}, {"type": PART_TABLES[table][1]}):
        raise ConfigError(alias, f"and [{table}] are both given", "one of them (the same part)")
    registry, _ = PART_TABLES[table]
    cfg = {"type": default, **_table(raw, alias)}
    cls = registry.get(cfg["type"], f"{alias}.type")
    resolved = cls.resolve(cfg, n, alias)
    return alias, resolved, cls.from_config(resolved, n, alias)


def _ocean(raw: dict[str, Any], out: dict[str, Any], disturbance: Part) -> Part:
    """The ocean environment of ``[current]``, ``[waves]`` and ``[morison]`` (with ``Q_d``)."""
    from uvms.ocean.current import CurrentSpec
    from uvms.ocean.environment import MORISON_SPECS, Ocean, Waves

    cur = wav = None
    if "current" in raw:
        cur = CurrentSpec.from_config(_table(raw, "current"), "current")
        out["current"] = cur.to_dict()
    if "waves" in raw:
        wav = Waves.from_config(_table(raw, "waves"), "waves")
        out["waves"] = dict(wav.table)
    mor = {**{k: s.default for k, s in MORISON_SPECS.items()}, **_table(raw, "morison")}
    _keys(mor, tuple(MORISON_SPECS), "morison")
    mor = {k: MORISON_SPECS[k].check(f"morison.{k}", v) for k, v in mor.items()}
    if "morison" in raw:
        out["morison"] = mor
    if cur is None and wav is None:
        raise ConfigError("morison", "is given without a flow to act with", "a [current] or [waves] table")
    return Ocean(current=cur, waves=wav, cd=mor["cd"], ca=mor["ca"], disturbance=disturbance)


def _sim(raw: dict[str, Any]) -> dict[str, Any]:
    d = {**DEFAULTS["sim"], **_table(raw, "sim")}
    _keys(d, tuple(DEFAULTS["sim"]), "sim")
    checked = SimOptions(**d)  # validates and normalises every value
    return {k: getattr(checked, k) for k in DEFAULTS["sim"]}


def _metrics(raw: dict[str, Any], n: int) -> dict[str, Any]:
    d = {**DEFAULTS["metrics"], **_table(raw, "metrics")}
    _keys(d, tuple(DEFAULTS["metrics"]), "metrics")
    # A transient beyond the duration is allowed: the after-transient metrics are then None.
    d["transient"] = METRIC_SPECS["transient"].check("metrics.transient", d["transient"])
    band = METRIC_SPECS["settling_band"].check("metrics.settling_band", d["settling_band"], n)
    d["settling_band"] = list(band) if isinstance(d["settling_band"], list) else band[0]
    return d


def _controller(raw: dict[str, Any], n: int) -> tuple[dict[str, Any], Controller, Tuner | None]:
    c = copy.deepcopy(_table(raw, "controller"))
    cls = REGISTRY.get(c.get("type"), "controller.type")
    resolved = cls.resolve(c, n, "controller")
    controller = build_controller(resolved, n)
    if "tuner" in c:
        ttype = tuner_type(c)
        resolved["tuner"] = (
            c["tuner"]
            if ttype == "none"
            else TUNERS[ttype].resolve(c["tuner"], n, "controller.tuner", controller=controller)
        )
    tuner = build_tuner(resolved, controller, n)
    return resolved, controller, tuner


def resolve(raw: dict[str, Any]) -> tuple[dict[str, Any], Setup]:
    """Validate a raw scenario dict; return it with every default filled in, and its setup.

    Parameters
    ----------
    raw : dict
        Parsed TOML (or a dict given by the user), overrides applied.

    Returns
    -------
    dict
        The resolved scenario (TOML-serialisable).
    Setup
        The model and parts it describes.
    """
    if not isinstance(raw, dict):
        raise ConfigError("scenario", f"must be a table, got {type(raw).__name__}")
    _keys(raw, TOP_KEYS, "")
    out: dict[str, Any] = {}
    for key, spec in TOP_SPECS.items():
        out[key] = spec.check(key, raw.get(key, spec.default))
    if not out["name"]:
        raise ConfigError("name", "must be a non-empty string, got ''")
    out["plant"], plant = _plant(raw)
    n = plant.n
    out["reference"], reference = _part_table(raw, "reference", n)
    out["controller"], controller, tuner = _controller(raw, n)
    out["disturbance"], environment = _part_table(raw, "disturbance", n)
    if any(t in raw for t in OCEAN_TABLES):
        environment = _ocean(raw, out, environment)
    sensor_table, out_sensor, sensor = _aliased_part(raw, "sensors", n)
    out[sensor_table] = out_sensor
    actuator_table, out_actuator, actuator = _aliased_part(raw, "actuators", n)
    out[actuator_table] = out_actuator
    out["sim"] = _sim(raw)
    out["metrics"] = _metrics(raw, n)
    L = float(out["controller"]["L"])
    if out["duration"] < L:
        raise ConfigError(
            "duration", f"shorter than one control period ({L:g} s)", f"[{L:g}, {MAX_DURATION:g}] s"
        )
    # Refused here, before anything is written, rather than when the run allocates.
    check_run_size(
        n, L, out["duration"], out["sim"]["record_every"], noisy=getattr(sensor, "draws_noise", False)
    )
    plant.check_schedules(out["duration"], L, out["sim"]["substeps"])
    # the parts against the model, the period and the duration (a sensor's rate, thrusters)
    ocean_prefix = next((t for t in OCEAN_TABLES if t in raw), "disturbance")
    for part, prefix in (
        (reference, "reference"),
        (sensor, sensor_table),
        (actuator, actuator_table),
        (environment, ocean_prefix),
    ):
        part.check_setup(plant.model, L, out["duration"], prefix)
    system = ClosedLoop(
        plant=plant,
        controller=controller,
        reference=reference,
        tuner=tuner,
        sensor=sensor,
        actuator=actuator,
        environment=environment,
    )
    simcfg, met = out["sim"], out["metrics"]
    band = met["settling_band"]
    options = SimOptions(
        substeps=simcfg["substeps"],
        record_every=simcfg["record_every"],
        integrator=simcfg["integrator"],
        rtol=simcfg["rtol"],
        atol=simcfg["atol"],
        divergence_bound=simcfg["divergence_bound"],
        transient=met["transient"],
        settling_band=tuple(band) if isinstance(band, list) else band,
        seed=out["seed"],
    )
    setup = Setup(
        system=system,
        duration=out["duration"],
        q0=tuple(out["plant"]["q0"]),
        qd0=tuple(out["plant"]["qd0"]),
        options=options,
    )
    return out, setup
