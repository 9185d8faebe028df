"""Result-like stand-ins built from closed-form signals, for testing files, figures and reports
without the simulator.

Only the physics is synthetic.  Each fake run carries a real resolved scenario
(``uvms.scenarios.load(name, overrides).to_dict()``: controller type, ``L``, ``M̄``,
transient, settling band are the shipped ones) and real metrics
(:func:`uvms.metrics.compute_metrics`, the definitions the simulator uses).  The signals
are closed forms with known behaviour: ``q`` approaches the paper's references (Eq. 33)
at rate ``decay``; a Fig. 9-like SMC run has a pitch excursion on [2, 5] s and a joint
drift after 3 s; a diverging run stops early.

:func:`fake_run` has the signature of :func:`uvms.runner.run`, so CLI tests monkeypatch
``uvms.runner.run`` with it and keep the real scenario loader.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uvms.metrics import compute_metrics
from uvms.model import MODELS
from uvms.scenarios import Scenario, load

MODEL = "paper-4dof"
NAMES = MODELS[MODEL].coordinates  # ("x", "z", "pitch", "joint")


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


def has_fuzzy_tuner(scenario: dict) -> bool:
    """Whether the scenario's controller is wrapped by the fuzzy gain tuner."""
    tuner = scenario["controller"].get("tuner")
    return isinstance(tuner, dict) and tuner.get("type") == "fuzzy"


def sample_period(scenario: dict, dt: float = 0.01) -> float:
    """Spacing of the fake record: a whole number of recorded control periods near ``dt``."""
    period = scenario["controller"]["L"] * scenario["sim"]["record_every"]
    return period * max(1, round(dt / period))


def result_from_scenario(
    scenario: dict,
    *,
    decay: float = 1.0,
    smc_like: bool = False,
    diverge_at: float | None = None,
    dt: float = 0.01,
) -> FakeResult:
    """A fake 4-DOF run of a resolved scenario dict (see the module docstring)."""
    assert scenario["plant"]["model"] == MODEL, scenario["plant"]["model"]
    step = sample_period(scenario, dt)
    t = np.arange(int(round(scenario["duration"] / step)) + 1) * step
    ref = np.stack([np.sin(t), np.cos(t), np.pi * (1 - np.exp(-t / 2)), np.pi * (1 - np.exp(-t / 2))], axis=1)
    q = ref * (1 - np.exp(-decay * t))[:, None]
    if smc_like:
        bump = np.where((t >= 2) & (t <= 5), np.sin(np.pi * (t - 2) / 3) ** 2, 0.0)
        q[:, 2] += 1.5 * bump
        q[:, 3] -= np.where(t > 3, 0.4 * (t - 3), 0.0)
    tau = np.stack([np.cos(3 * t) * (1 + 5 * np.exp(-5 * t))] * 4, axis=1)
    if has_fuzzy_tuner(scenario):
        k = (np.abs(np.sin(10 * t)) * np.exp(-t))[:, None] * np.ones(4)
    else:
        k = np.full((t.size, 4), np.nan)
    diverged = diverge_at is not None
    if diverged:
        keep = t <= diverge_at + step / 2
        t, ref, q, tau, k = t[keep], ref[keep], q[keep], tau[keep], k[keep]
    at = float(t[-1]) if diverged else None
    cfg = scenario["metrics"]
    metrics = compute_metrics(
        t,
        q,
        ref,
        tau,
        NAMES,
        transient=cfg["transient"],
        period=step,
        band=cfg["settling_band"],
        diverged=diverged,
        diverged_at=at,
    )
    message = (
        f"diverged: |q| exceeded 1000 at t = {at:.4g} s"
        if diverged
        else f"completed {scenario['duration']:g} s"
    )
    return FakeResult(NAMES, t, q, ref, tau, k, metrics, scenario, diverged, at, message)


def make_result(
    scenario: str = "paper-fig10",
    overrides: dict | None = None,
    *,
    name: str | None = None,
    duration: float | None = None,
    **signal,
) -> FakeResult:
    """A fake run of a shipped scenario; ``name`` and ``duration`` are overrides too."""
    overrides = dict(overrides or {})
    if name is not None:
        overrides["name"] = name
    if duration is not None:
        overrides["duration"] = duration
    return result_from_scenario(load(scenario, overrides).to_dict(), **signal)


#: Signal of each shipped scenario's fake run; ``diverge_frac``: diverges at that
#: fraction of the duration (the literal Fig. 11).
KNOWN = {
    "paper-fig9-smc": dict(smc_like=True),
    "paper-tdc": dict(decay=0.3),
    "paper-fig10": dict(decay=0.5),
    "paper-fig10-calibrated": dict(decay=3.0),
    "paper-fig11": dict(diverge_frac=0.6),
    "paper-fig11-calibrated": dict(decay=2.0),
}


def fake_run(scenario, overrides=None, *, progress=None) -> FakeResult:
    """Stand-in for :func:`uvms.runner.run`: the real loader, synthetic physics."""
    sc = scenario if isinstance(scenario, Scenario) and not overrides else load(scenario, overrides)
    d = sc.to_dict()
    opts = dict(KNOWN[d["name"]])
    frac = opts.pop("diverge_frac", None)
    if frac is not None:
        opts["diverge_at"] = frac * d["duration"]
    if progress is not None:
        for done in (0, 50, 100):
            progress(done, 100)
    return result_from_scenario(d, **opts)
