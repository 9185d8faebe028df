"""``uvms model show`` end to end, and the Eq. 30 analysis behind it."""

from __future__ import annotations

import re
import subprocess
import sys

import numpy as np
import pytest

from uvms.cli import main
from uvms.errors import ConfigError
from uvms.model import model_by_name, paper_4dof
from uvms.model.analysis import mass_matrix_bounds, tdc_condition


def _number(pattern, text):
    return float(re.search(pattern, text).group(1))


def test_show_paper_4dof_end_to_end():
    proc = subprocess.run(
        [sys.executable, "-m", "uvms", "model", "show", "paper-4dof"], capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout
    assert "q = (x, z, pitch, joint)" in out
    assert re.search(r"m_l\s+= 20 kg", out) and re.search(r"I_v\s+= 1675.52", out)
    # M(0) row 1 and the bounds agree with the model evaluated here
    m = paper_4dof()
    M0 = m.mass_matrix(np.zeros(4))
    assert f"{M0[2, 2]:.6g}" in out
    alpha = _number(r"lower bound alpha \(Eq. 30\) = ([0-9.eE+-]+)", out)
    rng = np.random.default_rng(0)
    lam = [
        np.linalg.eigvalsh(m.mass_matrix(np.r_[0, 0, rng.uniform(-np.pi, np.pi, 2)]))[0] for _ in range(300)
    ]
    assert alpha <= min(lam) * (1 + 1e-9)
    assert alpha >= min(lam) * (1 - 1e-2)
    worst = _number(r"\|\|_2 = ([0-9.eE+-]+)", out)
    assert 0.999 < worst < 1.0 and "satisfied" in out


def test_show_8dof_with_mbar_and_overrides(capsys):
    assert main(["model", "show", "paper-8dof", "--mbar", "100", "--samples", "64", "--set", "m_l=25"]) == 0
    out = capsys.readouterr().out
    assert "q = (x, y, z, yaw, pitch, roll, q1, q2)" in out
    assert re.search(r"m_l\s+= 25 kg", out)
    assert "VIOLATED" in out  # 100 > 2 alpha


def test_tdc_condition_follows_eq30_for_scalar_mbar():
    """For M̄ = γI, ‖I − γM⁻¹‖ < 1 exactly when 0 < γ < 2 λ_min(M)."""
    m = paper_4dof()
    b = mass_matrix_bounds(m, samples=400)
    assert tdc_condition(m, 1.9 * b.alpha, samples=400).satisfied
    bad = tdc_condition(m, 2.1 * b.alpha, samples=400)
    assert not bad.satisfied and bad.worst == pytest.approx(2.1 - 1.0, rel=1e-9)
    np.testing.assert_allclose(bad.q_worst, b.q_alpha)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--mbar", "1,2"], "uvms: error: --mbar: has 2 values (allowed: 1 (gamma) or 4)"),
        (["--mbar", "0.7,x"], "uvms: error: --mbar: not a number: 'x'"),
        (["--set", "m_l=-3"], "uvms: error: m_l: out of range, got -3 (allowed: (0, 1e+07] kg)"),
        (["--set", "m_q=1"], "uvms: error: m_q: unknown parameter of paper-4dof"),
        (["--set", "m_l"], "uvms: error: --set: expected NAME=VALUE"),
        (["--samples", "0"], "uvms: error: --samples: got 0"),
    ],
)
def test_bad_cli_input_is_one_line_exit_2(argv, message, capsys):
    assert main(["model", "show", "paper-4dof", *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith(message) and err.count("\n") == 1


def test_model_by_name_rejects_unknown_names():
    with pytest.raises(ConfigError, match=r"^model: unknown model 'paper-5dof'"):
        model_by_name("paper-5dof")
    assert model_by_name("paper-4dof", m_l=22.0).p[1] == 22.0
