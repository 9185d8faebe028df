"""Result-like stand-ins built from closed-form signals, for testing files, figures and reports
without the simulator.  The metrics are computed here independently of uvms.analysis.metrics
(plain NumPy, trapezoidal integrals) following the contract of docs/architecture.md."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uvms.errors import ConfigError

NAMES = ("x", "z", "pitch", "joint")


@dataclass
class FakeResult:
    names: tuple
    t: np.ndarray
    q: np.ndarray
    q_ref: np.ndarray
    tau: np.ndarray
    k_fuzz: np.ndarray
    metrics: dict
    scenario: dict
    diverged: bool = False
    diverged_at: float | None = None
    message: str = ""
    elapsed: float = 0.0
    qd: np.ndarray | None = None
    qd_ref: np.ndarray | None = None


def _trapz(y, t):
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t))) if t.size > 1 else 0.0


def contract_metrics(t, q, q_ref, tau, names, transient, diverged=False, diverged_at=None):
    """The per-dof metrics of the Result contract, computed plainly."""
    dofs = {}
    after = t >= transient
    for i, name in enumerate(names):
        e = q_ref[:, i] - q[:, i]
        band = 0.02 * max(1e-12, float(np.max(np.abs(e))))
        outside = np.nonzero(np.abs(e) > band)[0]
        settle = float(t[outside[-1] + 1]) if outside.size and outside[-1] + 1 < t.size else (
            0.0 if not outside.size else None)
        dofs[name] = {
            "rmse": math.sqrt(_trapz(e**2, t) / (t[-1] - t[0])),
            "iae": _trapz(np.abs(e), t),
            "ise": _trapz(e**2, t),
            "itae": _trapz(t * np.abs(e), t),
            "max_abs_error": float(np.max(np.abs(e))),
            "rmse_after_transient": math.sqrt(_trapz(e[after] ** 2, t[after]) / (t[-1] - transient)),
            "max_abs_error_after_transient": float(np.max(np.abs(e[after]))),
            "energy": _trapz(tau[:, i] ** 2, t),
            "total_variation": float(np.sum(np.abs(np.diff(tau[:, i])))),
            "settling_time": settle,
        }
    return {"dofs": dofs, "transient": transient, "diverged": diverged, "diverged_at": diverged_at}


def make_result(name="fake", duration=10.0, dt=0.01, fuzzy=True, smc_like=False,
                diverge_at=None, L=0.001, M_bar=(0.7, 0.7, 0.1, 0.1), decay=1.0):
    """A 4-DOF run: q approaches the paper's references with rate ``decay``.

    ``smc_like`` adds a pitch excursion on [2, 5] s and a joint drift after 3 s (what the
    paper's Fig. 9 shows); ``diverge_at`` truncates the record there and marks divergence.
    """
    t = np.arange(0.0, duration + dt / 2, dt)
    ref = np.stack([np.sin(t), np.cos(t), np.pi * (1 - np.exp(-t / 2)),
                    np.pi * (1 - np.exp(-t / 2))], axis=1)
    q = ref * (1 - np.exp(-decay * t))[:, None]
    if smc_like:
        bump = np.where((t >= 2) & (t <= 5), np.sin(np.pi * (t - 2) / 3) ** 2, 0.0)
        q[:, 2] += 1.5 * bump
        q[:, 3] -= np.where(t > 3, 0.4 * (t - 3), 0.0)
    tau = np.stack([np.cos(3 * t) * (1 + 5 * np.exp(-5 * t))] * 4, axis=1)
    k = (np.abs(np.sin(10 * t)) * np.exp(-t))[:, None] * np.ones(4) if fuzzy else np.full((t.size, 4), np.nan)
    diverged = diverge_at is not None
    if diverged:
        keep = t <= diverge_at + dt / 2
        t, ref, q, tau, k = t[keep], ref[keep], q[keep], tau[keep], k[keep]
    transient = 2.0 if duration > 2.0 else duration / 2
    metrics = contract_metrics(t, q, ref, tau, NAMES, transient, diverged,
                               float(t[-1]) if diverged else None)
    scenario = {"name": name, "description": "synthetic", "duration": duration, "seed": 1,
                "plant": {"model": "paper-4dof", "m_l": 20.0},
                "controller": {"type": "tdc-tsm-fuzzy" if fuzzy else "smc", "L": L,
                               "M_bar": list(M_bar), "k_D": 20.0, "k_P": 5.0},
                "disturbance": {"type": "none"}, "metrics": {"transient": transient}}
    return FakeResult(NAMES, t, q, ref, tau, k, metrics, scenario, diverged,
                      float(t[-1]) if diverged else None,
                      f"diverged at t={t[-1]:.3f} s" if diverged else "")


KNOWN = {"paper-fig9-smc": dict(fuzzy=False, smc_like=True),
         "paper-tdc": dict(fuzzy=False, decay=0.3),
         "paper-fig10": dict(decay=0.5),
         "paper-fig10-calibrated": dict(decay=3.0, M_bar=(100.0, 100.0, 1000.0, 5.0)),
         "paper-fig11": dict(L=0.007, diverge_at=6.0),
         "paper-fig11-calibrated": dict(L=0.007, decay=2.0, M_bar=(100.0, 100.0, 1000.0, 5.0))}


def fake_resolve(scenario, overrides):
    """Stand-in for the scenario loader: known names, ``duration`` and ``controller.L``."""
    if scenario not in KNOWN:
        raise ConfigError("scenario", f"unknown scenario {scenario!r}", ", ".join(KNOWN))
    out = {"name": scenario, "duration": 10.0, "controller": {"L": KNOWN[scenario].get("L", 0.001)}}
    for item in overrides:
        key, _, value = item.partition("=")
        if key not in ("duration", "controller.L"):
            raise ConfigError(key, "unknown key", "duration, controller.L")
        try:
            x = float(value)
        except ValueError:
            raise ConfigError(key, f"must be a number, got {value!r}") from None
        if x <= 0:
            raise ConfigError(key, f"out of range, got {x:g}", "(0, inf)")
        if key == "duration":
            out["duration"] = x
        else:
            out["controller"]["L"] = x
    return out


def fake_simulate(scenario, overrides, label="", progress=True):
    res = fake_resolve(scenario, overrides)
    opts = dict(KNOWN[scenario])
    opts["L"] = res["controller"]["L"]
    if opts.get("diverge_at") and opts["diverge_at"] >= res["duration"]:
        opts["diverge_at"] = res["duration"] * 0.6
    return make_result(scenario, duration=res["duration"], **opts)
