"""Spec values beyond machine ranges (issue 10, class 7): ``sweep check`` refuses them.

Everything ``sweep run`` would fail on is refused by ``uvms sweep check`` first, in one
line naming the key, with exit status 2: draws that overflow (uniform over
[-1e308, 1e308], a normal law of huge std), log-uniform bounds beyond the floats,
``choice`` weights whose sum overflows, and grids or run counts beyond the limits —
before the grid's values are allocated.
"""

from __future__ import annotations

import resource
import time

import pytest
from _sweep_helpers import FAKE_LOAD, FAKE_RUN

from uvms.cli import main
from uvms.sweep import spec as spec_module

FAKE_ARGS = ["--run-fn", FAKE_RUN, "--loader", FAKE_LOAD]


def _check(tmp_path, capsys, body: str) -> tuple[int, str]:
    path = tmp_path / "spec.toml"
    path.write_text('base = "fake"\n' + body)
    rc = main(["sweep", "check", str(path), *FAKE_ARGS])
    cap = capsys.readouterr()
    return rc, cap.err


REFUSED = {
    "uniform-span": (
        '[random]\nn = 2\n"plant.m" = { dist = "uniform", low = -1e308, high = 1e308 }\n',
        (
            "uvms: error: random.plant.m: high - low overflows (1e+308 - -1e+308): draws would not be "
            "finite (allowed: high - low below 1.798e+308)"
        ),
    ),
    "normal-std": (
        '[random]\nn = 2\n"plant.m" = { dist = "normal", mean = 0.0, std = 1e307 }\n',
        "uvms: error: random.plant.m.std: too large for finite draws",
    ),
    "normal-mean": (
        '[random]\nn = 2\n"plant.m" = { dist = "normal", mean = 1.7e308, std = 1e306 }\n',
        "uvms: error: random.plant.m.std: too large for finite draws",
    ),
    "log-uniform-inf": (
        '[random]\nn = 2\n"plant.m" = { dist = "log-uniform", low = 1.0, high = 1e400 }\n',
        "uvms: error: random.plant.m.high: must be a finite number, got inf",
    ),
    "log-uniform-zero": (
        '[random]\nn = 2\n"plant.m" = { dist = "log-uniform", low = 1e-400, high = 1.0 }\n',
        "uvms: error: random.plant.m.low: must be > 0 for log-uniform",
    ),
    "choice-sum": (
        '[random]\nn = 2\n"plant.m" = { dist = "choice", values = [1.0, 2.0], weights = [1e308, 1e308] }\n',
        (
            "uvms: error: random.plant.m.weights: sum overflows to inf (allowed: weights >= 0 with a "
            "finite positive sum"
        ),
    ),
    "choice-inf": (
        '[random]\nn = 2\n"plant.m" = { dist = "choice", values = [1.0, 2.0], weights = [inf, 1.0] }\n',
        "uvms: error: random.plant.m.weights[0]: must be a finite number, got inf",
    ),
    "choice-zero": (
        '[random]\nn = 2\n"plant.m" = { dist = "choice", values = [1.0, 2.0], weights = [0.0, 0.0] }\n',
        "uvms: error: random.plant.m.weights: must be >= 0 with a positive sum",
    ),
    "linspace-num": (
        '[grid]\n"plant.m" = { linspace = [1.0, 2.0, 1000000000000] }\n',
        (
            "uvms: error: grid.plant.m.linspace[2]: 1000000000000 points on one axis, more than the "
            "limit (allowed: integer in [1, 1000000])"
        ),
    ),
    "logspace-num": (
        '[grid]\n"plant.m" = { logspace = [1.0, 2.0, 1000001] }\n',
        "uvms: error: grid.plant.m.logspace[2]: 1000001 points on one axis",
    ),
    "linspace-span": (
        '[grid]\n"plant.m" = { linspace = [-1e308, 1e308, 3] }\n',
        "uvms: error: grid.plant.m.linspace: stop - start overflows",
    ),
    "grid-total": (
        (
            '[grid]\n"plant.m" = { linspace = [1.0, 2.0, 1000000] }\n'
            '"controller.L" = { logspace = [0.001, 0.01, 1000000] }\n'
        ),
        (
            "uvms: error: grid: describes 1000000000000 runs (grid.plant.m[1000000] x "
            "grid.controller.L[1000000] x random.n 1), more than the limit (allowed: at most 10000000 runs)"
        ),
    ),
    "grid-times-n": (
        '[grid]\n"plant.m" = { linspace = [1.0, 2.0, 1000] }\n[random]\nn = 100000\n',
        (
            "uvms: error: grid: describes 100000000 runs (grid.plant.m[1000] x random.n 100000), more "
            "than the limit (allowed: at most 10000000 runs)"
        ),
    ),
    "n": (
        "[random]\nn = 100000000\n",
        "uvms: error: random.n: out of range, got 100000000 (allowed: integer in [1, 10000000])",
    ),
    "traces": (
        "traces = [" + ", ".join(["0"] * 10001) + "]\n[random]\nn = 5\n",
        "uvms: error: traces: 10001 run ids, more than the limit (allowed: at most 10000 traced runs)",
    ),
}


@pytest.mark.parametrize("kind", list(REFUSED))
def test_check_refuses_values_beyond_machine_ranges(tmp_path, capsys, kind):
    body, message = REFUSED[kind]
    rc, err = _check(tmp_path, capsys, body)
    assert rc == 2
    assert err.startswith(message), err
    assert err.count("\n") == 1 and "Traceback" not in err and "Warning" not in err


@pytest.mark.parametrize("kind", ["uniform-span", "choice-sum", "grid-total"])
def test_run_refuses_them_too_and_writes_nothing(tmp_path, capsys, kind):
    body, message = REFUSED[kind]
    path = tmp_path / "spec.toml"
    path.write_text('base = "fake"\n' + body)
    out = tmp_path / "out"
    assert main(["sweep", "run", str(path), "--out", str(out), "--no-progress", *FAKE_ARGS]) == 2
    err = capsys.readouterr().err
    assert err.startswith(message) and err.count("\n") == 1
    assert not out.exists()


def test_huge_grid_is_refused_before_allocating(tmp_path, capsys):
    # 10^15 points on each of two axes: generating them would exhaust memory.
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t0 = time.perf_counter()
    rc, err = _check(
        tmp_path,
        capsys,
        '[grid]\n"plant.m" = { linspace = [1.0, 2.0, 1000000000000000] }\n'
        '"controller.L" = { linspace = [0.001, 0.01, 1000000000000000] }\n',
    )
    assert rc == 2 and "grid.plant.m.linspace[2]: 1000000000000000 points on one axis" in err
    # Under the per-axis limit but over the total: refused before any value is generated.
    rc, err = _check(
        tmp_path,
        capsys,
        '[grid]\n"plant.m" = { linspace = [1.0, 2.0, 1000000] }\n'
        '"controller.L" = { linspace = [0.001, 0.01, 1000000] }\n'
        '"plant.m_x" = { linspace = [0.001, 0.01, 1000000] }\n',
    )
    assert rc == 2 and "grid: describes 1000000000000000000 runs" in err
    assert time.perf_counter() - t0 < 5
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before < 200_000  # KiB: no 10^6-value lists


def test_values_within_the_limits_still_pass_and_run(tmp_path, capsys):
    body = (
        '[grid]\n"controller.L" = { linspace = [0.01, 0.02, 2] }\n[random]\nn = 3\n'
        '"plant.m" = { dist = "uniform", low = -1e307, high = 1e307 }\n'
        '"disturbance.amplitude" = { dist = "normal", mean = 0.0, std = 1e300 }\n'
        '"controller.k_P" = { dist = "log-uniform", low = 1e-300, high = 1.7976931348623157e308 }\n'
        '"controller.k_D" = { dist = "choice", values = [1.0, 2.0], weights = [1e307, 1e307] }\n'
    )
    path = tmp_path / "spec.toml"
    path.write_text('base = "fake"\n' + body)
    assert main(["sweep", "check", str(path), *FAKE_ARGS]) == 0
    assert "valid; 6 runs" in capsys.readouterr().out
    # What check accepts, run runs: every run gets a row (extreme values may diverge).
    out = tmp_path / "out"
    assert (
        main(["sweep", "run", str(path), "--out", str(out), "--workers", "1", "--no-progress", *FAKE_ARGS])
        == 0
    )
    cap = capsys.readouterr()
    assert "6/6 runs" in cap.out and "Traceback" not in cap.err


def test_limits_are_the_documented_ones():
    assert spec_module.MAX_RUNS == 10_000_000
    assert spec_module.MAX_AXIS == 1_000_000
    assert spec_module.MAX_SAMPLES == 10_000_000
    assert spec_module.MAX_CHOICES == 1_000_000
    assert spec_module.MAX_TRACES == 10_000


@pytest.mark.parametrize(
    "option, value, message",
    [
        (
            "--workers",
            "1000000",
            "uvms: error: --workers: out of range, got 1000000 (allowed: integer in [1, 1024])",
        ),
        (
            "--dask-local",
            "5000",
            "uvms: error: --dask-local: out of range, got 5000 (allowed: integer in [1, 1024])",
        ),
        (
            "--batch-size",
            "100000000000",
            ("uvms: error: batch_size: out of range, got 100000000000 (allowed: integer in [1, 10000000])"),
        ),
        (
            "--chunk-rows",
            "10000000000",
            ("uvms: error: chunk_rows: out of range, got 10000000000 (allowed: integer in [1, 1000000])"),
        ),
        (
            "--max-retries",
            "1000",
            "uvms: error: max_retries: out of range, got 1000 (allowed: integer in [0, 100])",
        ),
        (
            "--flush-seconds",
            "nan",
            "uvms: error: flush_seconds: out of range, got nan "
            "(allowed: seconds >= 0; inf writes parts by --chunk-rows only)",
        ),
        (
            "--flush-seconds",
            "-1",
            "uvms: error: flush_seconds: out of range, got -1.0 "
            "(allowed: seconds >= 0; inf writes parts by --chunk-rows only)",
        ),
    ],
)
def test_run_options_beyond_their_limits_are_refused_before_anything_starts(
    tmp_path, capsys, option, value, message
):
    path = tmp_path / "spec.toml"
    path.write_text('base = "fake"\n[random]\nn = 2\n')
    out = tmp_path / "out"
    # --workers 1000000 used to fork until the machine gave up: now refused at once.
    assert (
        main(["sweep", "run", str(path), "--out", str(out), "--no-progress", option, value, *FAKE_ARGS]) == 2
    )
    assert capsys.readouterr().err == message + "\n"
    assert not out.exists()
