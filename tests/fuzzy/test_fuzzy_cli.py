"""``uvms fuzzy eval`` and ``uvms fuzzy plot`` end to end, on real files."""

from __future__ import annotations

import subprocess
import sys

import pytest

from uvms.cli import main
from uvms.fuzzy import paper_fis, save_fis


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "uvms", *args], capture_output=True, text=True, timeout=600)


def test_eval_paper_in_a_real_process():
    res = run("fuzzy", "eval", "paper", "--input", "s=0.2", "--input", "sdot=-0.1")
    assert res.returncode == 0, res.stderr
    name, value = res.stdout.strip().split(" = ")
    assert name == "k_fuzz"
    assert float(value) == paper_fis().evaluate(0.2, -0.1)


@pytest.mark.parametrize("ext", ["fis", "fll"])
def test_eval_file_with_overrides(tmp_path, capsys, ext):
    path = save_fis(paper_fis(), tmp_path / f"p.{ext}")
    assert main(["fuzzy", "eval", str(path), "-i", "s=-0.95", "-i", "sdot=0.7", "--defuzzifier", "lom"]) == 0
    out = capsys.readouterr().out
    assert out.strip() == f"k_fuzz = {paper_fis(defuzzifier='lom').evaluate(-0.95, 0.7):.17g}"
    assert main(["fuzzy", "eval", str(path), "-i", "s=0.2", "-i", "sdot=0.3", "--mode", "matlab"]) == 0
    out = capsys.readouterr().out
    assert float(out.split(" = ")[1]) == paper_fis(mode="matlab").evaluate(0.2, 0.3)


@pytest.mark.parametrize(
    "args, message",
    [
        (["-i", "s=0.2"], "inputs: missing sdot"),
        (["-i", "s=abc", "-i", "sdot=0"], "--input s: not a number"),
        (["-i", "s0.2"], "--input: expected NAME=VALUE"),
        (["-i", "s=0.1", "-i", "sdot=0", "-i", "z=1"], "unknown input 'z'"),
        (["-i", "s=inf", "-i", "sdot=0"], "must be finite"),
    ],
)
def test_eval_bad_input_is_one_line_error(capsys, args, message):
    assert main(["fuzzy", "eval", "paper", *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith("uvms: error: ") and message in err
    assert err.count("\n") == 1


def test_eval_malformed_file_reports_line(tmp_path, capsys):
    bad = tmp_path / "bad.fis"
    bad.write_text(save_fis(paper_fis(), tmp_path / "ok.fis").read_text().replace("'trimf'", "'trinf'", 1))
    assert main(["fuzzy", "eval", str(bad), "-i", "s=0", "-i", "sdot=0"]) == 2
    err = capsys.readouterr().err
    assert f"{bad}:19: unknown membership function type 'trinf'" in err


def test_plot_paper_writes_png_and_svg(tmp_path):
    out = tmp_path / "figs"
    res = run("fuzzy", "plot", "paper", "--out", str(out), "--resolution", "21")
    assert res.returncode == 0, res.stderr
    names = sorted(p.name for p in out.iterdir())
    expected = sorted(
        f"{stem}.{ext}" for stem in ("mf_s", "mf_sdot", "mf_k_fuzz", "surface") for ext in ("png", "svg")
    )
    assert names == expected
    for p in out.glob("*.png"):
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 5000
    for p in out.glob("*.svg"):
        text = p.read_text()
        assert "<svg" in text and "</svg>" in text
    assert len(res.stdout.splitlines()) == 8


def test_plot_bad_resolution(tmp_path, capsys):
    assert main(["fuzzy", "plot", "paper", "--out", str(tmp_path), "--resolution", "1"]) == 2
    assert "--resolution" in capsys.readouterr().err
