"""The CLI dispatcher: help, version, and user errors as one line with exit 2."""

import subprocess
import sys

from uvms.cli import build_parser, main
from uvms.errors import ConfigError


def test_version_and_help(capsys):
    try:
        main(["--version"])
    except SystemExit as exc:
        assert exc.code == 0
    assert "uvms 0.1.0" in capsys.readouterr().out
    assert main([]) == 2  # no command: help and status 2


def test_user_error_is_one_line_exit_2(capsys, monkeypatch):
    parser = build_parser()

    def boom(args):
        raise ConfigError("controller.L", "out of range, got -1", "(0, 0.1] s")

    # A throw-away sub-command whose handler raises a user error.
    monkeypatch.setattr("uvms.cli.build_parser", lambda: _with_boom(parser, boom))
    assert main(["boom"]) == 2
    err = capsys.readouterr().err
    assert err == "uvms: error: controller.L: out of range, got -1 (allowed: (0, 0.1] s)\n"


def _with_boom(parser, handler):
    sub = next(a for a in parser._actions if a.dest == "command")
    p = sub.add_parser("boom")
    p.set_defaults(func=handler)
    return parser


def test_python_dash_m_entry_point():
    proc = subprocess.run([sys.executable, "-m", "uvms", "--version"], capture_output=True, text=True)
    assert proc.returncode == 0 and proc.stdout.strip() == "uvms 0.1.0"
