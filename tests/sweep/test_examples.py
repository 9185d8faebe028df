"""The example sweep specs shipped in examples/ stay valid as the package changes."""

from pathlib import Path

import pytest

from uvms.cli import main

EXAMPLES = sorted((Path(__file__).resolve().parents[2] / "examples").glob("*.toml"))


def test_there_are_examples():
    assert len(EXAMPLES) >= 2


@pytest.mark.parametrize("spec", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_spec_is_valid(spec, capsys):
    assert main(["sweep", "check", str(spec)]) == 0
    out = capsys.readouterr().out
    assert "valid;" in out and " runs " in out
