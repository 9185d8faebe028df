"""``uvms run / compare / reproduce`` end to end with the real simulator, on real files.

Durations are shortened with ``--set duration=...`` to keep the folder fast; the physics
itself is tested in tests/sim."""

import json
import math
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from uvms.cli import main

UVMS = str(Path(sys.executable).with_name("uvms"))  # the installed console script
NAMES = ("x", "z", "pitch", "joint")


def _one_line_error(text, *words):
    assert text.startswith("uvms: error: ") and text.count("\n") == 1, text
    assert "Traceback" not in text
    for w in words:
        assert w in text, text


def _trapz(y, t):
    """Trapezoid rule, written out (the error integrals of uvms.metrics)."""
    return float(np.sum((y[1:] + y[:-1]) / 2 * np.diff(t)))


def _zoh_energy(tau, t, last_hold):
    """Left rectangles of a zero-order-held torque: each sample held until the next one,
    the last one for one recorded control period (the torque integrals of uvms.metrics)."""
    widths = np.append(np.diff(t), last_hold)
    return float(np.sum(tau**2 * widths))


def _settling_time(t, e, band):
    """First sample time from which |e| <= band to the end of the record (None: never)."""
    inside = np.abs(e) <= band
    if not inside[-1]:
        return None
    k = len(e)
    while k > 0 and inside[k - 1]:
        k -= 1
    return float(t[k])


TIGHT = dict(rel=1e-12, abs=1e-300)  # the CSV holds the recorded floats exactly (%.17g)


@pytest.fixture(scope="module")
def fig10_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("fig10")
    assert (
        main(
            [
                "run",
                "paper-fig10",
                "--out",
                str(out),
                "--set",
                "duration=1.0",
                "--set",
                "metrics.transient=0.4",
                "--set",
                "metrics.settling_band=0.05",
                "--no-progress",
            ]
        )
        == 0
    )
    return out


def test_run_files_are_consistent(fig10_run):
    out = fig10_run
    scen = tomllib.loads((out / "scenario.toml").read_text())
    assert scen["name"] == "paper-fig10" and scen["duration"] == 1.0  # the --set value
    assert set(scen["versions"]) >= {"uvms", "numpy", "scipy", "numba", "python"}
    header = (out / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert header == (["t"] + [f"{p}{n}" for p in ("q_", "q_ref_", "e_", "tau_", "kfuzz_") for n in NAMES])
    table = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1)
    L, every = scen["controller"]["L"], scen["sim"]["record_every"]
    steps = round(scen["duration"] / L)
    assert table.shape[0] in (steps // every + 1, steps // every)
    t = table[:, 0]
    assert t[0] == 0.0 and np.allclose(np.diff(t), L * every)
    q, q_ref, e, tau, k = (table[:, 1 + 4 * g : 5 + 4 * g] for g in range(5))
    assert np.array_equal(e, q_ref - q)
    assert np.isfinite(k).all() and (k >= 0).all() and (k <= 1).all()  # fuzzy gains on [0, 1]

    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["diverged"] is False and metrics["diverged_at"] is None
    transient, band = scen["metrics"]["transient"], scen["metrics"]["settling_band"]
    assert metrics["transient"] == transient == 0.4
    after = t >= transient
    assert 0 < after.sum() < t.size
    for i, dof in enumerate(NAMES):
        m = metrics["dofs"][dof]
        ei, taui = e[:, i], tau[:, i]
        assert set(m) == {
            "rmse",
            "iae",
            "ise",
            "itae",
            "max_abs_error",
            "rmse_after_transient",
            "max_abs_error_after_transient",
            "energy",
            "total_variation",
            "settling_time",
        }
        assert m["max_abs_error"] == np.max(np.abs(ei))
        assert m["max_abs_error_after_transient"] == np.max(np.abs(ei[after]))
        assert m["rmse"] == pytest.approx(math.sqrt(np.mean(ei**2)), **TIGHT)
        assert m["rmse_after_transient"] == pytest.approx(math.sqrt(np.mean(ei[after] ** 2)), **TIGHT)
        assert m["iae"] == pytest.approx(_trapz(np.abs(ei), t), **TIGHT)
        assert m["ise"] == pytest.approx(_trapz(ei**2, t), **TIGHT)
        assert m["itae"] == pytest.approx(_trapz(t * np.abs(ei), t), **TIGHT)
        assert m["energy"] == pytest.approx(_zoh_energy(taui, t, L * every), **TIGHT)
        assert m["total_variation"] == pytest.approx(np.sum(np.abs(np.diff(taui))), **TIGHT)
        band_i = band[i] if isinstance(band, list) else band
        assert m["settling_time"] == _settling_time(t, ei, band_i)
    settled = [metrics["dofs"][d]["settling_time"] for d in NAMES]
    assert any(s is not None and s > t[0] for s in settled), settled  # the band is exercised
    for stem in ("tracking", "errors", "tau", "kfuzz"):
        assert (out / f"{stem}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert b"<svg" in (out / f"{stem}.svg").read_bytes()[:2000]


def test_a_runs_scenario_copy_reruns_bit_for_bit(fig10_run, tmp_path):
    assert (
        main(["run", str(fig10_run / "scenario.toml"), "--out", str(tmp_path), "--no-plots", "--no-progress"])
        == 0
    )
    assert (tmp_path / "timeseries.csv").read_bytes() == (fig10_run / "timeseries.csv").read_bytes()


def test_console_script_runs_and_reports_errors(tmp_path):
    out = tmp_path / "smc"
    proc = subprocess.run(
        [UVMS, "run", "paper-fig9-smc", "--out", str(out), "--set", "duration=0.5", "--no-plots"],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("paper-fig9-smc: ")
    assert np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1).shape[1] == 21
    proc = subprocess.run(
        [UVMS, "run", "no-such-scenario", "--out", str(tmp_path / "x")], capture_output=True, text=True
    )
    assert proc.returncode == 2
    _one_line_error(proc.stderr, "no-such-scenario")
    assert not (tmp_path / "x").exists()


@pytest.mark.parametrize(
    "sets, words",
    [
        (["controller.L=-0.001"], ["controller.L"]),
        (["controller.bogus=1"], ["controller.bogus"]),
        (["duration=abc"], ["duration"]),
        (["duration"], ["--set: expected KEY=VALUE"]),
    ],
)
def test_bad_set_values_name_the_key(tmp_path, capsys, sets, words):
    argv = ["run", "paper-fig10", "--out", str(tmp_path / "out"), "--no-progress"]
    for s in sets:
        argv += ["--set", s]
    assert main(argv) == 2
    _one_line_error(capsys.readouterr().err, *words)
    assert not (tmp_path / "out").exists()


def test_bad_scenario_files(tmp_path, capsys):
    broken = tmp_path / "broken.toml"
    broken.write_text('name = "b"\nduration = = 3\n')
    assert main(["run", str(broken), "--out", str(tmp_path / "o1")]) == 2
    _one_line_error(capsys.readouterr().err, "broken.toml")
    unknown = tmp_path / "unknown.toml"
    unknown.write_text(
        'name = "u"\n[plant]\nmodel = "paper-4dof"\n[controller]\ntype = "pid"\nL = 0.001\nwobble = 3\n'
    )
    assert main(["run", str(unknown), "--out", str(tmp_path / "o2")]) == 2
    _one_line_error(capsys.readouterr().err, "controller.wobble")
    assert not (tmp_path / "o1").exists() and not (tmp_path / "o2").exists()


def test_reproduce_bad_set_is_a_user_error(tmp_path, capsys):
    out = tmp_path / "rep"
    assert main(["reproduce", "--out", str(out), "--set", "duration=-1", "--no-progress"]) == 2
    _one_line_error(capsys.readouterr().err, "duration")
    assert not out.exists()


def test_unwritable_out(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("keep")
    assert main(["run", "paper-fig10", "--out", str(blocker), "--no-progress"]) == 2
    _one_line_error(capsys.readouterr().err, "--out")
    assert blocker.read_text() == "keep"


def test_compare_real_runs(fig10_run, tmp_path, capsys):
    out = tmp_path / "cmp"
    assert (
        main(
            [
                "compare",
                str(fig10_run),
                "paper-tdc",
                "--set",
                "duration=1.0",
                "--out",
                str(out),
                "--no-progress",
            ]
        )
        == 0
    )
    text = capsys.readouterr().out
    assert text.splitlines()[0].split() == ["metric", "paper-fig10", "paper-tdc"]
    saved = json.loads((fig10_run / "metrics.json").read_text())
    row = next(line for line in text.splitlines() if line.startswith("rmse_z "))
    assert float(row.split()[1]) == pytest.approx(saved["dofs"]["z"]["rmse"], rel=1e-3)
    tdc = json.loads((out / "paper-tdc" / "metrics.json").read_text())
    assert float(row.split()[2]) == pytest.approx(tdc["dofs"]["z"]["rmse"], rel=1e-3)
    for stem in ("compare_tracking", "compare_errors", "compare_tau"):
        assert (out / f"{stem}.png").stat().st_size > 0 and (out / f"{stem}.svg").stat().st_size > 0


def test_reproduce_short(tmp_path, capsys):
    out = tmp_path / "rep"
    status = main(["reproduce", "--out", str(out), "--set", "duration=1.0", "--no-progress"])
    printed = capsys.readouterr()
    assert status == 0, printed.err
    from uvms.analysis.reproduce import L_ABLATION, REPRODUCE_RUNS

    md = (out / "report.md").read_text()
    page = (out / "report.html").read_text()
    for name in REPRODUCE_RUNS + (L_ABLATION[0],):
        assert (out / name / "timeseries.csv").is_file(), name
        metrics = json.loads((out / name / "metrics.json").read_text())
        assert f"`{name}`" in md
        if metrics["diverged"]:
            assert f"diverged at t={metrics['diverged_at']:.4g} s" in md
    for cid in ("C1", "C2", "C3", "C4", "C5"):
        assert f"### {cid}" in md
    assert "How M̄ and L set the time-delay estimator's convergence" in md
    srcs = re.findall(r'\bsrc="([^"]*)"', page)
    assert srcs and all(s.startswith("data:image/png;base64,") for s in srcs)
    assert "<link" not in page and "<script" not in page
