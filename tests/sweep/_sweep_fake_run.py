"""A deterministic stand-in for ``uvms.run`` used by the sweep tests.

It simulates a sampled-data PD loop on a unit-mass plant, ``m x'' = u + d``,
with the controller's gains scaled by ``controller.M_bar[0] / m`` and a zero-order
hold of period ``controller.L`` (explicit Euler at the control period, so large
``L`` times gain diverges, as a TDC loop does), and a disturbance drawn from the
scenario seed.  It honours the Result contract the sweep relies on:
``flat_metrics()``, ``diverged``, ``elapsed``, ``message`` and trace arrays.

Test hooks, all scenario keys:

- ``fake.fail`` (bool): raise ``ValueError`` (a run that errors);
- ``fake.crash_marker`` (path): if the file does not exist, create it and kill
  the worker process with ``os._exit`` — a worker dying on the first attempt only;
- ``fake.crash_always`` (bool): kill the worker process every time;
- ``fake.sleep`` (s): sleep before returning (to kill a sweep mid-way).

Loaded by file path (``"<this file>:run"``) so every worker process can import it.
"""

from __future__ import annotations

import copy
import math
import os
import time
from typing import Any

import numpy as np

from uvms import metrics
from uvms.errors import ConfigError

BASE: dict[str, Any] = {
    "name": "fake",
    "seed": 0,
    "duration": 1.0,
    "plant": {"m": 1.0},
    "controller": {"L": 0.01, "k_P": 5.0, "k_D": 4.0, "M_bar": [1.0, 1.0, 0.1, 0.1]},
    "disturbance": {"amplitude": 0.0},
    "fake": {"fail": False, "crash_marker": "", "crash_always": False, "sleep": 0.0},
}


def load(base: Any, overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """Resolve the fake scenario with dotted overrides, refusing unknown keys."""
    if base != "fake":
        raise ConfigError("base", f"unknown scenario {base!r}", "fake")
    data = copy.deepcopy(BASE)
    for key, value in (overrides or {}).items():
        node = data
        parts = key.split(".")
        for part in parts[:-1]:
            if not isinstance(node.get(part), dict):
                raise ConfigError(key, "unknown scenario key")
            node = node[part]
        if parts[-1] not in node:
            raise ConfigError(key, "unknown scenario key")
        node[parts[-1]] = value
    L = data["controller"]["L"]
    if not isinstance(L, (int, float)) or not L > 0:
        raise ConfigError("controller.L", f"must be > 0, got {L!r}", "(0, 1] s")
    return data


class FakeResult:
    """Just what the sweep needs from ``uvms.sim.Result``."""

    def __init__(self, t: np.ndarray, q: np.ndarray, diverged: bool, elapsed: float, message: str) -> None:
        self.names = ("x",)
        self.t = t
        self.q = q
        self.q_ref = np.zeros_like(q)
        self.diverged = diverged
        self.elapsed = elapsed
        self.message = message

    def flat_metrics(self) -> dict[str, float | bool | None]:
        # The package's definitions (uvms.metrics) over the samples recorded before
        # divergence, plus the final error.
        e = self.q[:, 0]
        finite = e[np.isfinite(e)]
        return {
            "rmse_x": float(metrics.rmse(finite)) if finite.size else None,
            "max_abs_error_x": float(metrics.max_abs_error(finite)) if finite.size else None,
            "final_x": float(e[-1]) if np.isfinite(e[-1]) else None,
            "diverged": self.diverged,
        }


def run(base: Any, overrides: dict[str, Any] | None = None) -> FakeResult:
    """Simulate the fake scenario (deterministic in its inputs)."""
    t0 = time.perf_counter()
    sc = load(base, overrides)
    hooks = sc["fake"]
    if hooks["fail"]:
        raise ValueError("fake failure requested")
    if hooks["crash_always"]:
        os._exit(18)
    marker = hooks["crash_marker"]
    if marker and not os.path.exists(marker):
        with open(marker, "w") as fh:
            fh.write("crashed once\n")
        os._exit(17)
    ctrl = sc["controller"]
    gain = float(ctrl["M_bar"][0]) / float(sc["plant"]["m"])
    L = float(ctrl["L"])
    steps = max(1, min(4000, int(round(sc["duration"] / L))))
    rng = np.random.default_rng(int(sc["seed"]))
    dist = rng.normal(0.0, 1.0, steps) * float(sc["disturbance"]["amplitude"])
    q = np.full((steps + 1, 1), np.nan)
    t = np.arange(steps + 1) * L
    x, v = 1.0, 0.0  # start off the reference 0
    q[0, 0] = x
    diverged, message = False, ""
    for k in range(steps):
        u = -gain * (ctrl["k_P"] * x + ctrl["k_D"] * v)
        x, v = x + L * v, v + L * (u + dist[k])
        if not (math.isfinite(x) and abs(x) < 1e3):
            diverged, message = True, f"|x| beyond 1e3 at t = {t[k + 1]:.3g} s"
            break
        q[k + 1, 0] = x
    if hooks["sleep"]:
        time.sleep(float(hooks["sleep"]))
    return FakeResult(t, q, diverged, time.perf_counter() - t0, message)
