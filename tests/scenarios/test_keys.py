"""The key table (issue 10): one declaration per key, and the validators keep to it.

For every row of :func:`uvms.scenarios.keys.key_table`, every value that
:func:`~uvms.scenarios.keys.outside` draws from the row's declaration (beyond a bound,
at an open bound, NaN, inf, a wrong type, a wrong length, an unknown choice) must be
refused by :func:`uvms.scenarios.load` with a :class:`ConfigError` naming that key,
and every value of :func:`~uvms.scenarios.keys.inside` must be accepted unless another
key's constraint refuses it (named in the error).  So a range stated in the table is
the range a run accepts, and a table that stated a wider or narrower one fails here.
"""

from __future__ import annotations

import json
import pathlib

import pytest

from uvms.cli import main
from uvms.control import REGISTRY, TUNERS
from uvms.errors import ConfigError
from uvms.model import MODELS
from uvms.scenarios import load
from uvms.scenarios.keys import inside, key_table, outside, table_json, table_markdown
from uvms.scenarios.schema import PART_TABLES
from uvms.validation import Range, Spec

ROOT = pathlib.Path(__file__).resolve().parents[2]
ROWS = key_table()
BASE4 = load("paper-fig10-calibrated", {"duration": 1.0}).to_dict()
BASE8 = {"duration": 1.0, "plant": {"model": "paper-8dof"}, "controller": {"type": "pid"}}
# Values inside a key's own range that a constraint between keys refuses, with the reason.
CROSS_KEY = {
    # the 8-DOF vehicle's inertia is Eq. 3's, (8/15) pi rho l_v^5: zero without water
    ("plant.rho", "paper-8dof"): "is zero by Eq. 3",
    ("plant.schedule.rho", "paper-8dof"): "is zero by Eq. 3",
}


#: Thruster keys need a model with thrusters (the paper's models have none).
THRUSTER_MODEL = "bluerov2-heavy-alpha5"
# an upper bound of the current must exceed its lower bound (whose default is the range's end)
for _k in ("speed_max", "heading_max", "elevation_max"):
    CROSS_KEY[(f"current.{_k}", "")] = "must be greater than"
CROSS_KEY[("current.profile.z_bed", "")] = "must lie below z_ref"
# a sensor channel's rate must be at least 1/duration: the smallest values of its range fail it
for _ch in ("position", "depth", "attitude", "velocity", "joints", "joint_rates"):
    CROSS_KEY[(f"noise.{_ch}.rate", "")] = "slower than 1/duration"


def _case(row):
    when = dict(row.when)
    model = when.get("plant.model", "")
    if when.get("actuator.type") == "thrusters":
        model = THRUSTER_MODEL
    over = {k: v for k, v in row.when if k != "plant.model"}
    if model in ("", "paper-4dof"):
        return BASE4, over, 4, model
    # every other model on a PID controller (no model-specific gains)
    base = {**BASE8, "plant": {"model": model}}
    return base, over, MODELS[model].build({}).n, model


def _ids(row):
    return row.key + "".join(f"[{v}]" for _, v in row.when)


@pytest.mark.parametrize("row", ROWS, ids=_ids)
def test_values_outside_a_keys_range_are_refused_naming_it(row):
    base, over, n, _ = _case(row)
    values = outside(row.spec, n)
    assert values
    for value in values:
        with pytest.raises(ConfigError) as info:
            load(base, {**over, row.key: value})
        field = info.value.field
        assert field == row.key or field.startswith(row.key + "["), (value, str(info.value))


@pytest.mark.parametrize("row", ROWS, ids=_ids)
def test_values_inside_a_keys_range_are_accepted(row):
    base, over, n, model = _case(row)
    values = inside(row.spec, n)
    if row.key == "plant.model":
        pytest.skip("switching the model changes every per-coordinate key")
    entry = MODELS.get(model)
    if entry is not None and row.key.removeprefix("plant.") in entry.structural:
        # Another structural value derives and compiles another model (a minute for the
        # 8-DOF): its validator, the parameter class, is asked directly.
        key = row.key.removeprefix("plant.")
        for value in values:
            entry.params(**{key: tuple(value) if isinstance(value, list) else value})
        return
    accepted = 0
    for value in values:
        try:
            load(base, {**over, row.key: value})
            accepted += 1
        except ConfigError as exc:
            reason = CROSS_KEY.get((row.key, model))
            other_key = exc.field != row.key and not exc.field.startswith(row.key + "[")
            # the duration is also bounded by the run's memory and by one control period
            run_size = row.key == "duration" and ("records" in exc.problem or "control period" in exc.problem)
            assert other_key or run_size or (reason and reason in exc.problem), (row.key, value, str(exc))
    assert accepted >= 1 or not values, row.key


def test_every_part_key_is_declared_and_listed():
    listed = {(r.key, r.when) for r in ROWS}
    for table, (registry, _) in {
        **PART_TABLES,
        "controller": (REGISTRY, None),
        "controller.tuner": (TUNERS, None),
    }.items():
        for name, cls in registry.items():
            for key in cls.keys:
                when = ((f"{table}.type", name),)
                assert (f"{table}.{key}", when) in listed, (table, name, key)
    # The schema's defaults are the table's.
    scen = load("paper-tdc").to_dict()
    for row in ROWS:
        if not row.when and row.spec.default is not None and "." in row.key:
            table, key = row.key.split(".", 1)
            if table in ("sim", "metrics") and key in scen[table]:
                assert load({"controller": {"type": "tdc"}}).to_dict()[table][key] == row.spec.default, (
                    row.key
                )


def test_ranges_reviewed_against_physics():
    """Masses, lengths, periods and tolerances are > 0; densities, drags, gains >= 0."""
    by_key = {}
    for r in ROWS:
        by_key.setdefault(r.key, []).append(r.spec)

    def rng(key):
        spec = by_key[key][0]
        assert isinstance(spec.range, Range), key
        return spec.range

    for key in (
        "plant.m_v",
        "plant.m_l",
        "plant.l_v",
        "plant.l_l",
        "controller.L",
        "duration",
        "sim.rtol",
        "sim.atol",
        "actuator.time_constant",
        "controller.phi",
        "controller.lambda1",
        "sim.divergence_bound",
    ):
        r = rng(key)
        assert r.low == 0.0 and r.low_open, key
    for key in (
        "plant.rho",
        "plant.g",
        "controller.k_D",
        "controller.k_P",
        "controller.N1",
        "noise.q_std",
        "disturbance.frequency",
        "metrics.transient",
    ):
        r = rng(key)
        assert r.low == 0.0 and not r.low_open, key
    assert rng("controller.L").high == 1.0 and rng("sim.substeps").kind == "int"
    assert rng("seed").high == 2**63 - 1


def test_table_as_json_and_through_the_cli(capsys):
    rows = json.loads(table_json())
    assert len(rows) == len(ROWS) and rows[0]["key"] == "name"
    assert main(["keys", "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == rows
    assert main(["keys"]) == 0
    assert capsys.readouterr().out == table_markdown()


def test_docs_key_table_is_the_generated_one():
    """docs/keys.md holds `uvms keys` output between markers; regenerate it when this fails."""
    text = (ROOT / "docs" / "keys.md").read_text(encoding="utf-8")
    start, end = "<!-- uvms keys: begin -->\n", "<!-- uvms keys: end -->"
    assert start in text and end in text
    body = text.split(start, 1)[1].split(end, 1)[0]
    assert body == table_markdown(), "docs/keys.md is stale: python -m uvms.scenarios.keys docs/keys.md"


def test_spec_refuses_unknown_shape():
    with pytest.raises(TypeError):
        Spec("nonsense").check("k", 1)
    with pytest.raises(ConfigError, match=r"^k: out of range, got 3 \(allowed: \[0, 2\] integer\)"):
        Range(kind="int", low=0, high=2).check("k", 3)
    with pytest.raises(ConfigError, match="must be an integer"):
        Range(kind="int", low=0, high=2).check("k", 1.0)
    # exact integer comparison at the int64 bound
    with pytest.raises(ConfigError):
        Range(kind="int", low=0, high=2**63 - 1).check("seed", 2**63)


def test_a_boolean_is_refused_after_the_number_it_equals_was_built():
    """True == 1: the model cache must not hand back the m_v = 1 model for m_v = true."""
    load(BASE4, {"plant.m_v": 1.0})
    with pytest.raises(ConfigError, match=r"^plant.m_v: must be a number, got a boolean True"):
        load(BASE4, {"plant.m_v": True})
