"""``uvms.run(scenario, overrides) -> Result``: a scenario end to end, no file I/O, no plots."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from uvms.control import build_controller
from uvms.errors import ConfigError
from uvms.sim.simulator import Result, simulate

if TYPE_CHECKING:
    from uvms.scenarios import Scenario

_BASE_MODELS: dict[tuple, Any] = {}
_MODELS: dict[tuple, Any] = {}

#: Plant keys that select the model's structure (a different derivation), per model.
STRUCTURAL = {"paper-4dof": ("energy", "restoring"),
              "paper-8dof": ("energy", "restoring", "active", "gauss_points")}
_FACTORIES = {"paper-4dof": "paper_4dof", "paper-8dof": "paper_8dof"}


def _freeze(value: Any) -> Any:
    if isinstance(value, list):
        return tuple(_freeze(v) for v in value)
    return value


def resolve_model(plant: Mapping[str, Any]) -> Any:
    """The plant model of a resolved ``[plant]`` table, cached per process.

    Parameters
    ----------
    plant : mapping
        ``model``, structural options (``energy``, ``restoring``, ...) and parameter
        values (``q0``, ``qd0``, ``schedule`` are ignored).

    Returns
    -------
    Model
    """
    name = plant["model"]
    structural = STRUCTURAL.get(name, ())
    skip = ("model", "q0", "qd0", "schedule")
    struct = {k: _freeze(v) for k, v in plant.items() if k in structural}
    params = {k: _freeze(v) for k, v in plant.items() if k not in skip and k not in structural}
    key = (name, tuple(sorted(struct.items())), tuple(sorted(params.items())))
    hit = _MODELS.get(key)
    if hit is not None:
        return hit
    bkey = (name, tuple(sorted(struct.items())))
    try:
        base = _BASE_MODELS.get(bkey)
        if base is None:
            import uvms.model as um

            base = getattr(um, _FACTORIES[name])(**struct)
            _BASE_MODELS[bkey] = base
        model = base.with_params(**params) if params else base
    except ConfigError as exc:
        raise ConfigError(f"plant.{exc.field}", exc.problem, exc.allowed) from None
    _MODELS[key] = model
    return model


#: The paper's references (Eq. 33, READING.md §2) per coordinate name, rows (c, A, ω, ϕ, B, T).
PAPER_REFERENCE = {
    "x": (0.0, 1.0, 1.0, 0.0, 0.0, 0.0),             # x_d = sin t
    "z": (0.0, 1.0, 1.0, math.pi / 2, 0.0, 0.0),     # z_d = cos t
    "pitch": (0.0, 0.0, 0.0, 0.0, math.pi, 2.0),     # θ_d = π (1 − e^(−t/2))
    "joint": (0.0, 0.0, 0.0, 0.0, math.pi, 2.0),     # φ_d = π (1 − e^(−t/2))
    "q2": (0.0, 0.0, 0.0, 0.0, math.pi, 2.0),
}


def reference_rows(ref: Mapping[str, Any], names: Sequence[str]) -> np.ndarray:
    """Rows ``(c, A, ω, ϕ, B, T)`` of the reference for each coordinate.

    Parameters
    ----------
    ref : mapping
        Resolved ``[reference]`` table.
    names : sequence of str
        Coordinate names; with ``type = "paper"`` the ones without a paper
        reference are held at 0.

    Returns
    -------
    ndarray (n, 6)
    """
    n = len(names)
    if ref["type"] == "paper":
        return np.array([PAPER_REFERENCE.get(nm, (0.0,) * 6) for nm in names], dtype=float)
    cols = ("offset", "amplitude", "omega", "phase", "rise", "rise_time")
    return np.array([[ref[c][i] for c in cols] for i in range(n)], dtype=float)


def disturbance_rows(dist: Mapping[str, Any], n: int) -> np.ndarray | None:
    """Rows ``(a, f, ϕ)`` of ``Q_d`` (Eq. 36) or ``None``."""
    if dist["type"] == "none":
        return None
    out = np.zeros((n, 3))
    for j, key in enumerate(("amplitude", "frequency", "phase")):
        out[:, j] = np.broadcast_to(np.asarray(dist[key], dtype=float), (n,))
    return out


def run(scenario: str | Mapping[str, Any] | Scenario, overrides: Any = None, *,
        progress: Callable[[int, int], None] | None = None) -> Result:
    """Run one scenario and return its :class:`Result` (no file I/O, no plots).

    Parameters
    ----------
    scenario : str, path, dict or Scenario
        A shipped name (``"paper-fig10"``), a TOML path, a dict or a loaded scenario.
    overrides : mapping or sequence of "key=value", optional
        E.g. ``{"controller.L": 0.007}`` or ``["controller.L=0.007"]``.
    progress : callable, optional
        ``progress(done, total)`` called about 100 times during the run.

    Returns
    -------
    Result
        Divergence is reported in the result (``diverged``), never raised.
    """
    from uvms.scenarios import load  # here: uvms.scenarios imports uvms.sim.expr

    sc = load(scenario, overrides)
    d = sc.to_dict()
    model = resolve_model(d["plant"])
    controller = build_controller(d["controller"], model.n)
    schedules = d["plant"]["schedule"]
    for name in schedules:
        if name not in model.param_names:
            raise ConfigError(f"plant.schedule.{name}", "is not a runtime parameter of the model",
                              ", ".join(model.param_names))
    noise = d["noise"]
    noise_std = None if noise["type"] == "none" else (noise["q_std"], noise["qd_std"])
    simcfg = d["sim"]
    return simulate(
        model, controller, duration=d["duration"],
        reference=reference_rows(d["reference"], model.names),
        disturbance=disturbance_rows(d["disturbance"], model.n), schedules=schedules,
        q0=d["plant"]["q0"], qd0=d["plant"]["qd0"], noise_std=noise_std, seed=d["seed"],
        substeps=simcfg["substeps"], record_every=simcfg["record_every"],
        integrator=simcfg["integrator"], rtol=simcfg["rtol"], atol=simcfg["atol"],
        bound=simcfg["divergence_bound"], transient=d["metrics"]["transient"],
        settling_band=d["metrics"]["settling_band"], progress=progress, scenario=d)


__all__ = ["run", "resolve_model", "reference_rows", "disturbance_rows"]
