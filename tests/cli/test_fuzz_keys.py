"""Fuzzing from the key table, FIS files and sweep specs, in-process (issue 10, default profile).

The cases and the judge are in fuzz_cases.py.  Here they run through ``uvms.cli.main``
in this process, derandomized, with runs of 0.02 s on the part combinations of the
shipped scenarios (those the rest of the suite compiles); values outside a key's range
may switch part types, since they must be refused before anything is compiled.  The
long profile (test_fuzz_long.py, marker ``slow``) runs every generator in
subprocesses.
"""

from __future__ import annotations

import pytest

hypothesis = pytest.importorskip("hypothesis")
pytestmark = pytest.mark.fuzz  # run last (tests/conftest.py)
from fuzz_cases import fis_cases, judge, key_cases, runnable_rows, set_cases, sweep_cases  # noqa: E402
from hypothesis import HealthCheck, given, settings  # noqa: E402

from uvms.cli import main  # noqa: E402
from uvms.scenarios.keys import key_table  # noqa: E402

OUTCOMES: list[tuple[str, str]] = []
FOUR_DOF = [r for r in key_table() if dict(r.when).get("plant.model") != "paper-8dof"]
SETTINGS = dict(
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)


def _run(case, tmp_path_factory, capsys, kind):
    tmp = tmp_path_factory.mktemp("case")
    argv = case.resolved(tmp)
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's usage errors
        code = exc.code
    err = capsys.readouterr().err
    OUTCOMES.append((kind, judge(case, code, err, tmp)))


@settings(max_examples=100, **SETTINGS)
@given(case=key_cases(FOUR_DOF, allow_inside=False))
def test_values_outside_the_table_are_refused_by_the_cli(tmp_path_factory, capsys, case):
    _run(case, tmp_path_factory, capsys, "outside")


@settings(max_examples=60, **SETTINGS)
@given(case=key_cases(runnable_rows(), switch_types=False))
def test_values_of_the_table_run_or_are_refused_cleanly(tmp_path_factory, capsys, case):
    _run(case, tmp_path_factory, capsys, "table")


@settings(max_examples=30, **SETTINGS)
@given(case=set_cases())
def test_set_text_is_a_value_or_refused(tmp_path_factory, capsys, case):
    _run(case, tmp_path_factory, capsys, "set")


@settings(max_examples=60, **SETTINGS)
@given(case=fis_cases())
def test_mutated_fis_files(tmp_path_factory, capsys, case):
    _run(case, tmp_path_factory, capsys, "fis")


@settings(max_examples=40, **SETTINGS)
@given(case=sweep_cases())
def test_mutated_sweep_specs(tmp_path_factory, capsys, case):
    _run(case, tmp_path_factory, capsys, "sweep")


def test_the_fuzzing_met_both_outcomes():
    """Runs after the properties above (same module): each kind met refusals, some ran."""
    kinds = {k for k, _ in OUTCOMES}
    if kinds != {"outside", "table", "set", "fis", "sweep"}:  # under xdist: split up
        pytest.skip("run with all the properties above, in this process")
    for kind in kinds:
        refused = sum(1 for k, o in OUTCOMES if k == kind and o == "refused")
        assert refused >= 5, kind
    assert sum(1 for k, o in OUTCOMES if k == "table" and o == "ran") >= 10
    assert sum(1 for k, o in OUTCOMES if k == "fis" and o == "ran") >= 5
    assert all(o == "refused" for k, o in OUTCOMES if k == "outside")
