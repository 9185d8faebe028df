"""``uvms run / compare / reproduce`` end to end on real files, with a synthetic simulator
standing in for ``uvms.runner.run`` (closed-form signals with known behaviour: a Fig. 9-like SMC
run, a diverging literal Fig. 11 run...).  Only the physics is replaced: scenarios go through
the real loader and metrics through ``uvms.metrics``.  This pins the commands' file handling
and the report's logic independently of the physics; test_commands.py runs the real simulator."""

import json
import re

import numpy as np
import pytest
from cli_fakes import KNOWN, fake_run

import uvms.cli._run as cli_run
import uvms.runner
import uvms.scenarios
from uvms.cli import main


@pytest.fixture
def fake_sim(monkeypatch):
    monkeypatch.setattr(uvms.runner, "run", fake_run)


def _one_line_error(capsys, *words):
    captured = capsys.readouterr()
    err = captured.err
    assert err.startswith("uvms: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err
    for w in words:
        assert w in err
    return err


def test_run_writes_files_and_prints_summary(tmp_path, capsys, fake_sim):
    out = tmp_path / "out"
    assert main(["run", "paper-fig10", "--out", str(out), "--set", "duration=3", "--no-progress"]) == 0
    stdout = capsys.readouterr().out
    assert stdout.startswith("paper-fig10: ok")
    table = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1)
    assert table.shape == (301, 21)
    metrics = json.loads((out / "metrics.json").read_text())
    e_pitch = table[:, 11]
    assert metrics["dofs"]["pitch"]["max_abs_error"] == np.max(np.abs(e_pitch))
    for stem in ("tracking", "errors", "tau", "kfuzz"):
        assert (out / f"{stem}.png").stat().st_size > 0
        assert (out / f"{stem}.svg").stat().st_size > 0


def test_run_no_plots_writes_only_data(tmp_path, fake_sim):
    assert (
        main(
            [
                "run",
                "paper-fig10",
                "--out",
                str(tmp_path),
                "--set",
                "duration=1",
                "--no-plots",
                "--no-progress",
            ]
        )
        == 0
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["metrics.json", "scenario.toml", "timeseries.csv"]


def test_run_loads_the_scenario_once_and_runs_that(tmp_path, monkeypatch):
    loads, runs = [], []
    real_load = uvms.scenarios.load

    def counting_load(*args, **kwargs):
        sc = real_load(*args, **kwargs)
        loads.append(sc)
        return sc

    def recording_run(scenario, overrides=None, *, progress=None):
        runs.append((scenario, overrides))
        return fake_run(scenario, overrides, progress=progress)

    monkeypatch.setattr(uvms.scenarios, "load", counting_load)
    monkeypatch.setattr(uvms.runner, "run", recording_run)
    assert (
        main(
            [
                "run",
                "paper-fig10",
                "--out",
                str(tmp_path),
                "--set",
                "controller.L=0.002",
                "--set",
                "duration=1",
                "--no-plots",
                "--no-progress",
            ]
        )
        == 0
    )
    assert len(loads) == 1 and len(runs) == 1
    assert runs[0][0] is loads[0] and runs[0][1] is None  # the loaded scenario, as it is
    assert loads[0].get("controller.L") == 0.002 and loads[0].get("duration") == 1.0


@pytest.mark.parametrize(
    "argv, words",
    [
        (
            ["run", "no-such-scenario"],
            [
                "scenario: no shipped scenario or file named 'no-such-scenario' (allowed: "
                "bluerov2-alpha5-drop, bluerov2-alpha5-station, paper-8dof-helix, "
                "paper-8dof-helix-ocean, paper-fig10, "
            ],
        ),
        (["run", "paper-fig10", "--set", "duration"], ["--set: expected KEY=VALUE, got 'duration'"]),
        (["run", "paper-fig10", "--set", "duration=abc"], ["duration: must be a number, got a string 'abc'"]),
        (["run", "paper-fig10", "--set", "duration=-1"], ["duration: out of range, got -1 (allowed: (0, "]),
        (
            ["run", "paper-fig10", "--set", "controller.wobble=1"],
            ["controller.wobble: unknown key (allowed: L, M_bar, "],
        ),
        (["compare", "paper-fig10"], ["compare: needs at least two runs"]),
        (
            ["compare", "paper-fig10", "paper-fig99"],
            ["scenario: no shipped scenario or file named 'paper-fig99'"],
        ),
        (["reproduce", "--only", "fig99"], ["--only: unknown study 'fig99'"]),
        (["reproduce", "--set", "controller.L=0"], ["controller.L: out of range, got 0"]),
    ],
)
def test_user_errors_are_one_line_and_write_nothing(tmp_path, capsys, fake_sim, argv, words):
    out = tmp_path / "out"
    assert main(argv + ["--out", str(out)]) == 2
    _one_line_error(capsys, *words)
    assert not out.exists()


def test_unwritable_out_is_a_one_line_error(tmp_path, capsys, fake_sim):
    blocker = tmp_path / "file"
    blocker.write_text("keep me")
    assert main(["run", "paper-fig10", "--out", str(blocker / "sub"), "--no-progress"]) == 2
    _one_line_error(capsys, "--out: cannot write to")
    assert blocker.read_text() == "keep me"


def test_compare_run_folders_and_scenarios(tmp_path, capsys, fake_sim):
    for name in ("paper-fig10", "paper-fig10-calibrated"):
        assert (
            main(
                [
                    "run",
                    name,
                    "--out",
                    str(tmp_path / name),
                    "--set",
                    "duration=2",
                    "--no-plots",
                    "--no-progress",
                ]
            )
            == 0
        )
    capsys.readouterr()
    out = tmp_path / "cmp"
    assert (
        main(
            [
                "compare",
                str(tmp_path / "paper-fig10"),
                str(tmp_path / "paper-fig10-calibrated"),
                "paper-fig11",
                "--set",
                "duration=2",
                "--out",
                str(out),
                "--no-progress",
            ]
        )
        == 0
    )
    table = capsys.readouterr().out
    header = table.splitlines()[0].split()
    assert header == ["metric", "paper-fig10", "paper-fig10-calibrated", "paper-fig11"]
    assert "diverged at t=" in table  # the synthetic literal Fig. 11 diverges
    saved = json.loads((tmp_path / "paper-fig10" / "metrics.json").read_text())
    row = next(line for line in table.splitlines() if line.startswith("rmse_pitch "))
    assert float(row.split()[1]) == pytest.approx(saved["dofs"]["pitch"]["rmse"], rel=1e-3)
    assert (out / "compare.txt").read_text().startswith("metric")
    assert (out / "compare_tracking.png").stat().st_size > 0
    assert (out / "paper-fig11" / "timeseries.csv").is_file()  # the run made for the comparison


def test_compare_rejects_a_folder_that_is_not_a_run(tmp_path, capsys, fake_sim):
    (tmp_path / "empty").mkdir()
    assert main(["compare", str(tmp_path / "empty"), "paper-fig10"]) == 2
    _one_line_error(capsys, "not a uvms run folder")


def test_reproduce_writes_runs_and_report(tmp_path, capsys, fake_sim, monkeypatch):
    # A study whose scenario is not shipped (e.g. removed from the data folder) is
    # reported as "not run" with the loader's own message, not a user error.
    monkeypatch.setattr(cli_run, "REPRODUCE_RUNS", cli_run.REPRODUCE_RUNS + ("paper-fig12",))
    out = tmp_path / "rep"
    only = ["paper-fig9-smc", "paper-fig12", "paper-fig11", "paper-fig11-calibrated"]
    argv = ["reproduce", "--out", str(out), "--set", "duration=6", "--no-progress"]
    for name in only:
        argv += ["--only", name]
    assert main(argv) == 1  # a study could not be started: reported, status 1
    missing = (
        "scenario: no shipped scenario or file named 'paper-fig12' (allowed: "
        "bluerov2-alpha5-drop, bluerov2-alpha5-station, paper-8dof-helix, "
        "paper-8dof-helix-ocean, paper-fig10, "
    )
    assert f"paper-fig12: not run: {missing}" in capsys.readouterr().err
    for name in ("paper-fig9-smc", "paper-fig11", "paper-fig11-calibrated"):
        assert (out / name / "timeseries.csv").is_file(), name
        assert (out / name / "tracking.png").is_file(), name
    assert not (out / "paper-fig10").exists() and not (out / "paper-fig12").exists()
    md = (out / "report.md").read_text()
    page = (out / "report.html").read_text()
    ctrl = uvms.scenarios.load("paper-fig11").to_dict()["controller"]
    assert f"| `paper-fig11` | {ctrl['type']} | {ctrl['L']:.4g} |" in md
    fig11 = json.loads((out / "paper-fig11" / "metrics.json").read_text())
    at = fig11["diverged_at"]  # the synthetic literal Fig. 11 diverges at 0.6 T
    assert fig11["diverged"] and at == pytest.approx(KNOWN["paper-fig11"]["diverge_frac"] * 6, abs=ctrl["L"])
    assert f"diverged at t={at:.4g} s" in md
    assert f"not run: {missing}" in md
    assert "### C1 (Fig. 9)" in md and "**Verdict:** reproduced." in md  # Fig. 9-like SMC
    assert all(s.startswith("data:") for s in re.findall(r'src="([^"]*)"', page))
    assert page.count("<img") == 3 + 4 + 4 + 2  # run panels (SMC has no k_fuzz) + 2 overlays


def test_progress_callback_drives_the_bar(monkeypatch):
    """``simulate`` hands uvms.runner.run the loaded scenario and a progress(done, total)
    callback; the bar counts simulated seconds."""
    seen = {}

    def run(scenario, overrides=None, *, progress=None):
        for k in (0, 250, 1000) if progress is not None else ():
            progress(k, 1000)
        seen["scenario"], seen["bar"] = scenario, progress
        return "result"

    monkeypatch.setattr(uvms.runner, "run", run)
    sc = cli_run.load_scenario("paper-fig10", ["duration=4"])
    assert cli_run.simulate(sc, progress=True) == "result"
    assert seen["scenario"] is sc
    assert seen["bar"].done == pytest.approx(4.0)
    assert cli_run.simulate(sc, progress=False) == "result" and seen["bar"] is None
    bar = cli_run._Progress("x", 2.0, enabled=True)
    bar(0.5)  # a bare fraction is accepted too
    assert bar.done == pytest.approx(1.0)
    bar.close()
