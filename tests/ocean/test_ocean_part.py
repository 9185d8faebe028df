"""The ocean environment part in the loop: the fast mode against the exact one, seeded reruns,
the shipped studies, the run folder's signals and bad input.

The oracle of the default ("interpolated") evaluation is the exact mode, which evaluates the
geometry, the waves' direct sum and the loads at every RK4 stage on the stage's own state.
"""

from __future__ import annotations

import copy
import pathlib
import subprocess
import sys

import numpy as np
import pytest

import uvms
from uvms.errors import ConfigError
from uvms.ocean.environment import ocean_begin, ocean_force, ocean_force_exact
from uvms.parts import BuildContext
from uvms.scenarios import load
from uvms.scenarios.schema import resolve

OCEAN = "paper-fig11-ocean"


def _ocean_part(name: str, evaluation: str):
    sc = load(name).to_dict()
    sc["waves"]["evaluation"] = evaluation
    _, setup = resolve(sc)
    return setup.system


def _force_errors(name: str, duration: float) -> tuple[np.ndarray, float]:
    """Per period, the largest |default − exact| force over the RK4 stage offsets, along a
    recorded run (the state between samples interpolated), and the largest exact force."""
    run = uvms.run({**load(name).to_dict(), "duration": duration})
    L = 0.007
    nsteps = run.t.shape[0] - 1
    parts = []
    for evaluation in ("interpolated", "exact"):
        system = _ocean_part(name, evaluation)
        env = system.environment
        ctx = BuildContext(
            n=4, names=run.names, L=L, nsteps=nsteps, seed=0, model=system.plant.model, substeps=4
        )
        parts.append((env.pack(ctx), env.initial_state(ctx)))
    (ep_f, es_f), (ep_e, es_e) = parts
    errors = np.zeros(nsteps)
    amplitude = 0.0
    h = L / 4
    for k in range(nsteps):
        q0, qd0 = run.q[k].copy(), run.qd[k].copy()
        ocean_begin(ep_f, es_f, k, k * L, L, q0, qd0)
        ocean_begin(ep_e, es_e, k, k * L, L, q0, qd0)
        for j in range(9):  # the stage offsets s = j h/2, on a state between the samples
            w = j * h / 2 / L
            q = (1 - w) * q0 + w * run.q[k + 1]
            qd = (1 - w) * qd0 + w * run.qd[k + 1]
            f_fast, f_exact = np.zeros(4), np.zeros(4)
            ocean_force(ep_f, es_f, k * L + w * L, w * L, q, qd, f_fast)
            ocean_force_exact(ep_e, es_e, k * L + w * L, w * L, q, qd, f_exact)
            errors[k] = max(errors[k], float(np.max(np.abs(f_fast - f_exact))))
            amplitude = max(amplitude, float(np.max(np.abs(f_exact))))
    return errors, amplitude


def test_interpolated_force_is_within_1e4_of_the_exact_one_along_a_run():
    """Along the waves-only study, at every RK4 stage offset after the start's transient,
    the default force is within 1e-4 of the force amplitude of the exact mode's (measured
    2.4e-5). During the first 0.3 s, where the joint accelerates at up to 880 rad/s², the
    linearisation of the drag in q̇ over a period is the larger error (measured 4e-3):
    docs/environment.md."""
    errors, amplitude = _force_errors("paper-fig11-waves", 3.0)
    assert amplitude > 100.0  # the waves' loads are kilonewtons on the paper's 1 m sphere
    settled = int(0.5 / 0.007)
    assert errors[settled:].max() <= 1e-4 * amplitude, (errors[settled:].max(), amplitude)


def test_both_evaluations_give_the_same_run_and_the_same_records():
    sc = {**load("paper-fig11-waves").to_dict(), "duration": 3.0}
    a = uvms.run(sc)
    b = uvms.run({**sc, "waves": {**sc["waves"], "evaluation": "exact"}})
    assert not a.diverged and not b.diverged
    # the start's transient (joint accelerations of hundreds of rad/s²) is where the modes
    # differ most: 6e-5 rad measured on the joint
    np.testing.assert_allclose(a.q, b.q, atol=2e-4)
    eta_a, eta_b = a.signals["environment.eta"], b.signals["environment.eta"]
    # the recorded elevation is the fast evaluator's, at the vehicle's predicted position
    np.testing.assert_allclose(eta_a, eta_b, atol=1e-3 * np.abs(eta_b).max())
    la, lb = a.signals["environment.load_z"], b.signals["environment.load_z"]
    settled = int(0.5 / 0.007)  # after the start's transient
    np.testing.assert_allclose(la[settled:], lb[settled:], atol=1e-4 * np.abs(lb).max())


def test_a_seeded_ocean_reruns_bitwise_and_another_seed_differs():
    sc = {**load(OCEAN).to_dict(), "duration": 2.0}
    a, b = uvms.run(sc), uvms.run(sc)
    for x, y in ((a.q, b.q), (a.tau, b.tau), (a.q_meas, b.q_meas), (a.tau_applied, b.tau_applied)):
        assert np.array_equal(x, y)
    assert a.signals.keys() == b.signals.keys()
    assert all(np.array_equal(a.signals[k], b.signals[k]) for k in a.signals)
    c = uvms.run({**sc, "seed": 1})
    assert not np.array_equal(a.signals["environment.eta"], c.signals["environment.eta"])
    assert not np.array_equal(a.signals["environment.current_x"], c.signals["environment.current_x"])


def test_the_shipped_studies_record_the_ocean_the_thrusters_and_the_measurements():
    r = uvms.run({**load(OCEAN).to_dict(), "duration": 4.0})
    assert not r.diverged
    sig = r.signals
    # the current: bounded to [0.3, 0.7] m/s along +x, at the vehicle
    assert np.all((sig["environment.current_x"] >= 0.3) & (sig["environment.current_x"] <= 0.7))
    # the delivered force is the thrusters' (not the command) and the metric is recorded
    assert not np.array_equal(r.tau_applied, r.tau)
    assert 0.0 <= r.metrics["saturated_fraction"] <= 1.0
    for name in ("surge-upper", "surge-lower", "heave-fore", "heave-aft"):
        assert f"actuator.thrust.{name}" in sig and f"actuator.thrust_command.{name}" in sig
    # noisy sensors: the measurement is not the state, by about its standard deviation
    dz = r.q_meas[:, 1] - r.q[:, 1]
    assert 0.0015 < np.std(dz) < 0.0025  # depth channel: 2 mm
    w = load("paper-fig11-waves").to_dict()
    waves = uvms.run({**w, "duration": 2.0})
    assert "environment.eta" in waves.signals and "actuator.saturated" not in waves.signals
    assert np.array_equal(waves.q_meas, waves.q)


def test_uvms_run_writes_and_reads_back_the_signals(tmp_path):
    out = tmp_path / "run"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "uvms",
            "run",
            "paper-fig11-waves",
            "--set",
            "duration=1",
            "--out",
            str(out),
            "--no-plots",
        ],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr
    from uvms.analysis.io import read_run

    data = read_run(out)
    assert "environment.eta" in data.signals and data.q_meas.shape == data.q.shape
    # a later run without signals into the same folder removes the stale file
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "uvms",
            "run",
            "paper-fig11-calibrated",
            "--set",
            "duration=0.1",
            "--out",
            str(out),
            "--no-plots",
        ],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr
    assert not (out / "signals.csv").exists()


BAD = [
    ({"waves": {"type": "jonswap", "tp": 0.0}}, "waves.tp"),
    ({"waves": {"type": "jonswap", "tp": -6.0}}, "waves.tp"),
    ({"waves": {"type": "jonswap", "hs": 0.0}}, "waves.hs"),
    ({"waves": {"type": "jonswap", "components": 0}}, "waves.components"),
    ({"waves": {"type": "jonswap", "gamma": 0.5}}, "waves.gamma"),
    ({"waves": {"type": "regular", "period": 0.0}}, "waves.period"),
    ({"waves": {"type": "swell"}}, "waves.type"),
    ({"waves": {"hs": 1.0}}, "waves.type"),
    ({"waves": {"type": "jonswap", "depth": 1.0, "surface_z": 2.0}}, "waves.depth"),
    ({"waves": {"type": "jonswap", "spreading": 0.5}}, "waves.spreading"),
    ({"waves": {"type": "jonswap", "evaluation": "fast"}}, "waves.evaluation"),
    ({"waves": {"type": "jonswap", "colour": 1}}, "waves.colour"),
    ({"current": {"type": "gauss-markov", "speed_time_constant": 0.0}}, "current.speed_time_constant"),
    ({"current": {"type": "constant", "speed": -1.0}}, "current.speed"),
    ({"morison": {"cd": 1.0}}, "morison"),
    ({"current": {"type": "constant"}, "morison": {"cd": -1.0}}, "morison.cd"),
    ({"sensors": {"depth": {"rate": 0.01}}}, "sensors.depth.rate"),
    ({"sensors": {"depth": {"rate": 1000.0}}}, "sensors.depth.rate"),
    (
        {"actuators": {"thruster": [{"name": "a", "position": [0, 0, 0], "direction": [1, 0, 0]}]}},
        "actuators.thruster",
    ),
    ({"actuators": {}, "actuator": {"type": "first-order"}}, "actuators"),
]


@pytest.mark.parametrize(("extra", "field"), BAD, ids=[f for _, f in BAD])
def test_bad_ocean_keys_are_refused_naming_them(extra, field):
    sc = copy.deepcopy(load("paper-fig11-calibrated").to_dict())
    sc["duration"] = 1.0
    sc.update(copy.deepcopy(extra))
    with pytest.raises(ConfigError) as info:
        load(sc)
    assert info.value.field == field or info.value.field.startswith(field + "["), str(info.value)


def test_bad_ocean_input_through_the_cli_is_one_line_and_writes_nothing(tmp_path):
    scen = tmp_path / "s.toml"
    text = pathlib.Path(str(load(OCEAN).source)).read_text(encoding="utf-8")
    scen.write_text(text.replace("tp = 6.0", "tp = 0.0"), encoding="utf-8")
    out = tmp_path / "out"
    proc = subprocess.run(
        [sys.executable, "-m", "uvms", "run", str(scen), "--out", str(out)], capture_output=True, text=True
    )
    assert proc.returncode == 2
    assert "waves.tp" in proc.stderr and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert not out.exists()
