"""Property-based fuzzing of ``uvms run`` on mutated shipped scenarios (issue 10).

Each case takes a shipped scenario, replaces one of its values (or adds one key) by a
hostile value -- a string, a list, a table, a boolean, zero, a negative, a huge or a tiny
number -- writes it as a TOML file and runs the real CLI in-process with a short duration.
Whatever the input, exactly one of these holds:

- exit status 2 with one line ``uvms: error: <key or file>: ...`` on stderr, and the output
  folder not created;
- exit status 0 with a complete run folder.

Never a traceback (an exception out of ``main`` fails the test), never another status.
Derandomized, so CI sees the same cases every time. Whether a run that succeeds was
nonsense is judged from the table of every key's range, in test_fuzz_keys.py.
"""

from __future__ import annotations

import copy
import tomllib

import pytest

hypothesis = pytest.importorskip("hypothesis")
pytestmark = pytest.mark.fuzz  # run last (tests/conftest.py)
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from uvms.analysis.io import dumps_toml  # noqa: E402
from uvms.cli import main  # noqa: E402
from uvms.scenarios import load  # noqa: E402

SHIPPED = ("paper-fig10-calibrated", "paper-fig11-calibrated", "paper-fig9-smc", "paper-tdc")
BASES = {name: load(name, {"duration": 0.02}).to_dict() for name in SHIPPED}
# Keys a mutation may add: real ones of other tables, and unknown ones.
EXTRA_KEYS = (
    ("controller", "wobble"),
    ("plant", "m_x"),
    ("sim", "substeps"),
    ("noise", "q_std"),
    ("actuator", "time_constant"),
    ("reference", "omega"),
)

NOT_NUMBERS = st.one_of(
    st.text(max_size=12),
    st.just("10"),
    st.just("１０"),
    st.just("nan"),
    st.booleans(),
    st.lists(st.integers(-3, 3), max_size=9),
    st.dictionaries(st.sampled_from(["a", "type", "x"]), st.integers(0, 3), max_size=2),
)
HOSTILE = st.one_of(
    st.text(max_size=12),
    st.just("10"),
    st.just("１０"),
    st.just("nan"),
    st.just("inf"),
    st.booleans(),
    st.just(0),
    st.just(-1),
    st.just(0.0),
    st.just(-1e-300),
    st.just(1e308),
    st.just(10**30),
    st.just(2**63),
    st.integers(-5, 5),
    st.floats(allow_nan=False, allow_infinity=False, width=64),
    st.lists(st.integers(-3, 3), max_size=9),
    st.lists(st.lists(st.just(1.0), max_size=5), max_size=5),
    st.dictionaries(st.sampled_from(["a", "type", "x"]), st.integers(0, 3), max_size=2),
)


def _leaves(d: dict, prefix: tuple = ()) -> list[tuple]:
    out = []
    for k, v in d.items():
        if isinstance(v, dict) and v:
            out += _leaves(v, (*prefix, k))
        else:
            out.append((*prefix, k))
    return out


def _set(d: dict, path: tuple, value) -> None:
    for k in path[:-1]:
        d = d.setdefault(k, {})
        if not isinstance(d, dict):
            return
    d[path[-1]] = value


@st.composite
def mutated(draw):
    base = copy.deepcopy(BASES[draw(st.sampled_from(SHIPPED))])
    paths = _leaves(base) + list(EXTRA_KEYS)
    path = draw(st.sampled_from(sorted(paths, key=str)))
    if path in (("duration",), ("controller", "L")):
        # how long a run takes: no number that would make a valid but long run
        value = draw(st.one_of(NOT_NUMBERS, st.sampled_from([0, -1, 1e308, 1e-300, 0.01])))
    else:
        value = draw(HOSTILE)
    _set(base, path, value)
    return base, ".".join(path), value


def _check(tmp_path, capsys, argv):
    out = tmp_path / "out"
    code = main([*argv, "--out", str(out), "--no-progress", "--no-plots"])
    err = capsys.readouterr().err
    assert "Traceback" not in err
    if code == 2:
        assert err.startswith("uvms: error: ") and err.count("\n") == 1, err
        assert not out.exists(), err
    else:
        assert code == 0, (code, err)
        assert (out / "timeseries.csv").is_file() and (out / "metrics.json").is_file()
    return code


SETTINGS = dict(
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)


def test_mutated_scenario_files(tmp_path_factory, capsys):
    codes: list[int] = []

    # The property runs inside the test, so the test can then check what the cases met:
    # under pytest-xdist each test runs whole on one worker.
    @settings(max_examples=120, **SETTINGS)
    @given(case=mutated())
    def prop(case):
        data, key, value = case
        tmp = tmp_path_factory.mktemp("case")
        try:
            text = dumps_toml(data)
            tomllib.loads(text)
        except Exception:  # noqa: BLE001 - not expressible as TOML: nothing to feed the CLI
            return
        path = tmp / "case.toml"
        path.write_text(text, encoding="utf-8")
        codes.append(_check(tmp, capsys, ["run", str(path)]))

    prop()
    assert codes.count(2) >= 20 and codes.count(0) >= 5, (codes.count(0), codes.count(2))


def test_garbage_set_values(tmp_path_factory, capsys):
    codes: list[int] = []
    keys = sorted({".".join(p) for b in BASES.values() for p in _leaves(b)} - {"duration", "controller.L"})
    texts = st.one_of(
        st.text(max_size=10),
        st.sampled_from(["[1, 2", "{a = 1}", "[[1], 2]", "1e999", "-0", "true", "''", "[]", "{}"]),
    )

    @settings(max_examples=60, **SETTINGS)
    @given(key=st.sampled_from(keys), text=texts)
    def prop(key, text):
        tmp = tmp_path_factory.mktemp("set")
        argv = ["run", "paper-fig10-calibrated", "--set", "duration=0.02", "--set", f"{key}={text}"]
        codes.append(_check(tmp, capsys, argv))

    prop()
    assert codes.count(2) >= 20, (codes.count(0), codes.count(2))
