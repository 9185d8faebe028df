"""Run output files: TOML writer, CSV/JSON/TOML round trip, atomic writes, folder checks."""

import json
import math
import tomllib

import numpy as np
import pytest
from cli_fakes import make_result

from uvms.analysis import io
from uvms.errors import ConfigError, FileFormatError


def test_toml_writer_round_trips_through_tomllib():
    doc = {
        "name": 'quote " backslash \\ newline \n tab \t unicode θ',
        "duration": 10.0,
        "tiny": 1e-300,
        "third": 1 / 3,
        "neg_zero": -0.0,
        "big": 1e300,
        "seed": 7,
        "flag": True,
        "off": False,
        "nan": math.nan,
        "inf": -math.inf,
        "plant": {"model": "paper-4dof", "m_l": 20.0, "schedule": {"m_l": "20 + 5*cos(t)"}},
        "controller": {
            "M_bar": [0.7, 0.7, 0.1, 0.1],
            "gains": [[1, 2], [3, 4]],
            "np": np.float64(2.5),
            "npint": np.int64(3),
            "arr": np.array([1.5, 2.5]),
        },
        "empty": {},
        "weird key": {"a.b": 1},
        "skipped": None,
    }
    back = tomllib.loads(io.dumps_toml(doc))
    expected = {k: v for k, v in doc.items() if k != "skipped"}
    assert math.isnan(back.pop("nan"))
    expected.pop("nan")
    expected["controller"] = dict(expected["controller"], np=2.5, npint=3, arr=[1.5, 2.5])
    assert back == expected
    assert math.copysign(1.0, back["neg_zero"]) == -1.0
    assert back["third"] == 1 / 3  # shortest repr round-trips exactly


def test_toml_writer_rejects_unsupported_values_naming_the_field():
    with pytest.raises(ConfigError, match=r"^plant\.model: cannot be written to TOML"):
        io.dumps_toml({"plant": {"model": object()}})


def test_write_and_read_run_round_trip(tmp_path):
    res = make_result(name="roundtrip", duration=3.0, dt=0.01)
    paths = io.write_run(res, tmp_path / "run")
    assert set(paths) == {"timeseries", "metrics", "scenario"}

    header = (tmp_path / "run" / "timeseries.csv").read_text().splitlines()[0].split(",")
    names = ("x", "z", "pitch", "joint")
    assert header == (
        ["t"]
        + [f"q_{n}" for n in names]
        + [f"q_ref_{n}" for n in names]
        + [f"e_{n}" for n in names]
        + [f"tau_{n}" for n in names]
        + [f"kfuzz_{n}" for n in names]
    )
    back = io.read_run(tmp_path / "run")
    assert back.names == names
    assert back.t.shape == res.t.shape == (301,)
    # 17 significant digits: the arrays come back bit for bit.
    for attr in ("t", "q", "q_ref", "tau", "k_fuzz"):
        assert np.array_equal(getattr(back, attr), getattr(res, attr)), attr
    table = np.loadtxt(tmp_path / "run" / "timeseries.csv", delimiter=",", skiprows=1)
    assert np.array_equal(table[:, 9:13], res.q_ref - res.q)  # e_<dof> = q_ref - q

    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert metrics["dofs"] == json.loads(json.dumps(res.metrics["dofs"]))
    assert metrics["diverged"] is False and metrics["diverged_at"] is None
    assert metrics["message"] == res.message == "completed 3 s"
    assert back.metrics == metrics and back.diverged is False

    scen = tomllib.loads((tmp_path / "run" / "scenario.toml").read_text())
    assert set(scen["versions"]) == {"python", "uvms", "numpy", "scipy", "numba", "matplotlib"}
    assert scen["versions"]["numpy"] == np.__version__
    assert back.versions == scen["versions"]
    assert back.scenario == res.scenario  # versions are split off on reading
    assert back.label == "roundtrip"


def test_kfuzz_is_nan_without_fuzzy_tuner_and_nan_metrics_become_null(tmp_path):
    res = make_result("paper-tdc", name="nofuzz", duration=1.0)
    res.metrics["dofs"]["x"]["settling_time"] = math.nan
    io.write_run(res, tmp_path)
    back = io.read_run(tmp_path)
    assert np.isnan(back.k_fuzz).all()
    text = (tmp_path / "metrics.json").read_text()
    assert "NaN" not in text
    assert json.loads(text)["dofs"]["x"]["settling_time"] is None


def test_diverged_run_is_written_with_its_time(tmp_path):
    res = make_result(name="div", duration=10.0, diverge_at=4.0)
    io.write_run(res, tmp_path)
    back = io.read_run(tmp_path)
    assert back.diverged and back.diverged_at == pytest.approx(4.0)
    assert back.t[-1] == pytest.approx(4.0)
    assert back.message == res.message and back.message.startswith("diverged")


def test_failed_write_keeps_previous_file_and_leaves_no_temporary(tmp_path, monkeypatch):
    res = make_result(name="first", duration=1.0)
    io.write_run(res, tmp_path)
    before = (tmp_path / "timeseries.csv").read_bytes()

    def broken_savetxt(fname, *args, **kwargs):
        with open(fname, "w") as fh:
            fh.write("t,q_x\n1,")  # half a file, then a crash
        raise OSError("disk full")

    monkeypatch.setattr(io.np, "savetxt", broken_savetxt)
    with pytest.raises(OSError, match="disk full"):
        io.write_run(make_result(name="second", duration=2.0), tmp_path)
    assert (tmp_path / "timeseries.csv").read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["metrics.json", "scenario.toml", "timeseries.csv"]


def test_written_files_have_ordinary_permissions(tmp_path):
    io.write_run(make_result(name="perm", duration=1.0), tmp_path)
    mode = (tmp_path / "metrics.json").stat().st_mode & 0o777
    assert mode & 0o044  # readable by others (mkstemp alone would give 0600)


def test_prepare_out_dir_errors_are_one_line(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(ConfigError, match=r"^--out: .*exists and is not a directory"):
        io.prepare_out_dir(blocker)
    with pytest.raises(ConfigError, match=r"^--out: cannot write to") as info:
        io.prepare_out_dir(blocker / "sub")
    assert "\n" not in str(info.value)


def test_read_run_rejects_missing_and_malformed_files(tmp_path):
    with pytest.raises(FileFormatError, match="not a uvms run folder: timeseries.csv missing"):
        io.read_run(tmp_path)
    io.write_run(make_result(name="ok", duration=1.0), tmp_path)
    (tmp_path / "timeseries.csv").write_text("time,q_x\n0,1\n")
    with pytest.raises(FileFormatError, match=r"timeseries\.csv:1: header must start"):
        io.read_run(tmp_path)
    (tmp_path / "timeseries.csv").write_text("t,q_x,q_ref_x,e_x,tau_x,kfuzz_x\n0,1,2,abc,4,5\n")
    with pytest.raises(FileFormatError, match="not a numeric table"):
        io.read_run(tmp_path)
