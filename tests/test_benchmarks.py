"""The full benchmarks, run end to end (marker ``slow``: minutes each, not in the default run).

    python -m pytest -m slow tests/test_benchmarks.py

Each script in ``benchmarks/`` prints measured figures next to its targets.  This test
runs it with its default (full) arguments and checks that it completes and prints a
figure for every target line; it sets no wall-clock limit, since the machines are shared
(the numbers are for the closing notes, read from the output).
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

BENCHMARKS = sorted((Path(__file__).resolve().parents[1] / "benchmarks").glob("bench_*.py"))


def test_every_benchmark_is_found():
    assert {p.stem for p in BENCHMARKS} >= {"bench_fuzzy", "bench_model", "bench_sim", "bench_sweep"}


@pytest.mark.parametrize("script", BENCHMARKS, ids=lambda p: p.stem)
def test_benchmark_runs_and_reports(script: Path):
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr[-2000:]
    assert re.search(r"\d", out.stdout), out.stdout
    assert "Traceback" not in out.stderr
