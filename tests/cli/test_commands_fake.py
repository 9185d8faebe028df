"""``uvms run / compare / reproduce`` end to end on real files, with a synthetic simulator
standing in for ``uvms.run`` (closed-form signals with known behaviour: a Fig. 9-like SMC run,
a diverging literal Fig. 11 run...).  This pins the commands' file handling and the report's
logic independently of the physics; test_commands.py runs the real simulator."""

import json
import re

import numpy as np
import pytest
from cli_fakes import fake_resolve, fake_simulate

import uvms.cli._run as cli_run
from uvms.cli import main


@pytest.fixture
def fake_sim(monkeypatch):
    monkeypatch.setattr(cli_run, "resolve", fake_resolve)
    monkeypatch.setattr(cli_run, "SIMULATE", fake_simulate)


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
    assert main(["run", "paper-fig10", "--out", str(out), "--set", "duration=3",
                 "--no-progress"]) == 0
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
    assert main(["run", "paper-fig10", "--out", str(tmp_path), "--set", "duration=1",
                 "--no-plots", "--no-progress"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["metrics.json", "scenario.toml",
                                                           "timeseries.csv"]


@pytest.mark.parametrize("argv, words", [
    (["run", "no-such-scenario"], ["scenario: unknown scenario 'no-such-scenario'"]),
    (["run", "paper-fig10", "--set", "duration"], ["--set: expected KEY=VALUE, got 'duration'"]),
    (["run", "paper-fig10", "--set", "duration=abc"], ["duration: must be a number"]),
    (["run", "paper-fig10", "--set", "duration=-1"], ["duration: out of range", "allowed"]),
    (["compare", "paper-fig10"], ["compare: needs at least two runs"]),
    (["reproduce", "--only", "fig99"], ["--only: unknown study 'fig99'"]),
])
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
        assert main(["run", name, "--out", str(tmp_path / name), "--set", "duration=2",
                     "--no-plots", "--no-progress"]) == 0
    capsys.readouterr()
    out = tmp_path / "cmp"
    assert main(["compare", str(tmp_path / "paper-fig10"), str(tmp_path / "paper-fig10-calibrated"),
                 "paper-fig11", "--set", "duration=2", "--out", str(out), "--no-progress"]) == 0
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
    def resolve_without_tdc(scenario, overrides):
        if scenario == "paper-tdc":
            raise cli_run.ConfigError("scenario", "no shipped scenario named 'paper-tdc'")
        return fake_resolve(scenario, overrides)

    monkeypatch.setattr(cli_run, "resolve", resolve_without_tdc)
    out = tmp_path / "rep"
    only = ["paper-fig9-smc", "paper-tdc", "paper-fig11", "paper-fig11-calibrated"]
    argv = ["reproduce", "--out", str(out), "--set", "duration=6", "--no-progress"]
    for name in only:
        argv += ["--only", name]
    assert main(argv) == 1  # a study could not be started: reported, status 1
    assert "paper-tdc: not run" in capsys.readouterr().err
    for name in ("paper-fig9-smc", "paper-fig11", "paper-fig11-calibrated"):
        assert (out / name / "timeseries.csv").is_file(), name
        assert (out / name / "tracking.png").is_file(), name
    assert not (out / "paper-fig10").exists()
    md = (out / "report.md").read_text()
    page = (out / "report.html").read_text()
    assert "| `paper-fig11` | tdc-tsm-fuzzy | 0.007 |" in md
    assert "diverged at t=3.6 s" in md  # the synthetic literal Fig. 11 diverges at 0.6 T
    assert "not run: scenario: no shipped scenario named 'paper-tdc'" in md
    assert "### C1 (Fig. 9)" in md and "**Verdict:** reproduced." in md  # Fig. 9-like SMC
    assert all(s.startswith("data:") for s in re.findall(r'src="([^"]*)"', page))
    assert page.count("<img") == 3 + 4 + 4 + 2  # run panels (SMC has no k_fuzz) + 2 overlays


def test_progress_callback_drives_the_bar(monkeypatch):
    """``simulate`` hands uvms.run a progress(done, total) callback; the bar counts
    simulated seconds."""
    import uvms.sim

    seen = {}

    def run(scenario, overrides=None, *, progress=None):
        for k in (0, 250, 1000):
            progress(k, 1000)
        seen["bar"] = progress
        return "result"

    monkeypatch.setattr(uvms.sim, "run", run)
    monkeypatch.setattr(cli_run, "resolve", lambda s, o: {"duration": 4.0})
    assert cli_run.simulate("paper-fig10", [], progress=True) == "result"
    assert seen["bar"].done == pytest.approx(4.0)
    bar = cli_run._Progress("x", 2.0, enabled=True)
    bar(0.5)  # a bare fraction is accepted too
    assert bar.done == pytest.approx(1.0)
    bar.close()
