"""Bad scenario input through the real CLI (issue 10): one line naming the field, exit 2,
nothing written, never a traceback.

One test per class of the issue that lives in the scenario loader, the runner or ``uvms
run``: files that are not UTF-8, wrong shapes, sizes and counts beyond the documented
limits, schedules outside their parameter's range, matrix forms of M̄, values beyond
machine ranges, output paths, and strings where numbers are expected.
"""

from __future__ import annotations

import pytest

from uvms.cli import main

SCENARIO = """name = "bad"
duration = 0.02
[plant]
model = "paper-4dof"
[controller]
type = "tdc"
L = 0.001
M_bar = [0.7, 0.7, 0.1, 0.1]
"""


def refused(capsys, tmp_path, argv, *words):
    """Run ``uvms run ... --out tmp/out``: exit 2, one ``uvms: error:`` line, no folder."""
    out = tmp_path / "out"
    code = main([*argv, "--out", str(out), "--no-progress", "--no-plots"])
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.startswith("uvms: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err
    for w in words:
        assert w in err, err
    assert not out.exists()
    return err


def scenario(tmp_path, text: str = SCENARIO, name: str = "s.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return str(path)


def test_a_scenario_that_is_not_utf8(tmp_path, capsys):
    path = tmp_path / "latin1.toml"
    path.write_bytes(SCENARIO.encode() + b'description = "caf\xe9"\n')
    refused(capsys, tmp_path, ["run", str(path)], f"{path}:9: not UTF-8 text")


@pytest.mark.parametrize(
    "override, words",
    [
        ('controller.type=["tdc"]', ["controller.type: unknown controller ['tdc']"]),
        ("controller.tuner.type={a=1}", ["controller.tuner.type: unknown tuner {'a': 1}"]),
        (
            "controller.M_bar=[[1, 0, 0, 0], 5, [0, 0, 1, 0], [0, 0, 0, 1]]",
            ["controller.M_bar[1]: must be a row of 4 numbers, got a number 5"],
        ),
        ("plant.q0={a=1}", ["plant.q0: must be a number, got a table"]),
        ("reference.type=[1]", ["reference.type: unknown reference [1]"]),
    ],
)
def test_wrong_shapes(tmp_path, capsys, override, words):
    refused(capsys, tmp_path, ["run", scenario(tmp_path), "--set", override], *words)


def test_wrong_shapes_in_a_file(tmp_path, capsys):
    text = SCENARIO.replace('type = "tdc"', 'type = ["tdc"]')
    refused(capsys, tmp_path, ["run", scenario(tmp_path, text)], "controller.type: unknown")


@pytest.mark.parametrize(
    "overrides, words",
    [
        (
            ["duration=1000000.0"],
            ["duration: the run would hold 1000000001 records", "GiB", "raise sim.record_every"],
        ),
        (["controller.L=1e-9"], ["duration: the run would hold 20000001 records"]),
        (["controller.L=1e-12"], ["duration: 0.02 s at controller.L = 1e-12 s is 2e+10 control"]),
        (["controller.L=1e-300"], ["control periods (allowed: at most 1e+09 periods"]),
        (["sim.record_every=1e20"], ["sim.record_every: must be an integer"]),
        (["sim.record_every=9000000000000000000"], ["sim.record_every: out of range"]),
        (
            ["duration=1000000.0", "noise.type=gaussian", "noise.q_std=0.1", "sim.record_every=1000000"],
            ["and its noise draws"],
        ),
    ],
)
def test_runs_beyond_the_documented_size(tmp_path, capsys, overrides, words):
    argv = ["run", scenario(tmp_path)]
    for o in overrides:
        argv += ["--set", o]
    refused(capsys, tmp_path, argv, *words)


@pytest.mark.parametrize(
    "key, expr, words",
    [
        ("m_l", "-5", ["plant.schedule.m_l: out of range, got -5 at t = 0 s"]),
        ("m_l", "0", ["plant.schedule.m_l: out of range, got 0"]),
        ("m_l", "0*t - 1", ["plant.schedule.m_l: out of range, got -1"]),
        ("m_l", "20 - 2000*t", ["plant.schedule.m_l: out of range, got -20 at t = 0.02 s"]),
        ("m_l", "sqrt(-1)", ["plant.schedule.m_l: is nan"]),
        ("m_l", "log(0*t)", ["plant.schedule.m_l: is -inf"]),
        ("m_l", "1e400", ["plant.schedule.m_l: is inf"]),
        ("m_l", "1/0", ["plant.schedule.m_l: is inf"]),
        ("E1", "-1", ["plant.schedule.E1: out of range, got -1 at t = 0 s (allowed: [0, 1e+07] kg)"]),
        ("m_l", "+".join(["t"] * 3000), ["plant.schedule.m_l: expression of 5999 characters"]),
        ("nope", "1 + t", ["plant.schedule.nope: is not a runtime parameter"]),
    ],
)
def test_schedules_obey_their_parameter_range(tmp_path, capsys, key, expr, words):
    refused(capsys, tmp_path, ["run", scenario(tmp_path), "--set", f'plant.schedule.{key}="{expr}"'], *words)


def test_a_valid_schedule_still_runs(tmp_path, capsys):
    out = tmp_path / "ok"
    assert (
        main(
            [
                "run",
                scenario(tmp_path),
                "--set",
                'plant.schedule.m_l="20 + 5*cos(t)"',
                "--out",
                str(out),
                "--no-progress",
                "--no-plots",
            ]
        )
        == 0
    )
    assert (out / "timeseries.csv").is_file()


@pytest.mark.parametrize(
    "matrix, words",
    [
        ("[[0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]]", ["positive definite"]),
        ("[[1, 0, 0, 0], [0, -1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]", ["positive definite"]),
        ("[[1, 0.5, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]", ["must be symmetric"]),
    ],
)
def test_matrix_mbar_must_be_symmetric_positive_definite(tmp_path, capsys, matrix, words):
    refused(
        capsys,
        tmp_path,
        ["run", scenario(tmp_path), "--set", f"controller.M_bar={matrix}"],
        "controller.M_bar: matrix",
        *words,
    )


@pytest.mark.parametrize(
    "text, words",
    [
        ('duration = "10"', ["duration: must be a number, got a string '10'"]),
        ('duration = "１０"', ["duration: must be a number, got a string"]),
    ],
)
def test_strings_are_not_numbers(tmp_path, capsys, text, words):
    refused(capsys, tmp_path, ["run", scenario(tmp_path, SCENARIO.replace("duration = 0.02", text))], *words)


def test_quoted_number_in_a_list_names_the_entry(tmp_path, capsys):
    text = SCENARIO.replace("[0.7, 0.7, 0.1, 0.1]", '[0.7, "0.7", 0.1, 0.1]')
    refused(
        capsys,
        tmp_path,
        ["run", scenario(tmp_path, text)],
        "controller.M_bar[1]: must be a number, got a string '0.7'",
    )


def test_empty_and_file_output_paths(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    path = scenario(tmp_path)
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main(["run", path, "--out", "", "--no-progress", "--no-plots"]) == 2
    assert capsys.readouterr().err == "uvms: error: --out: empty path (allowed: a folder path)\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    (tmp_path / "afile").write_text("keep me")
    assert main(["run", path, "--out", "afile", "--no-progress", "--no-plots"]) == 2
    assert "is not a directory" in capsys.readouterr().err
    assert (tmp_path / "afile").read_text() == "keep me"
