"""Scenario loading, validation and overrides: every bad input names its key."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uvms.errors import ConfigError, FileFormatError
from uvms.scenarios import available, load, parse_overrides
from uvms.sim.expr import compile_expression, eval_program

SHIPPED = (
    "paper-fig9-smc",
    "paper-fig10",
    "paper-fig11",
    "paper-tdc",
    "paper-fig10-calibrated",
    "paper-fig11-calibrated",
)


def test_shipped_scenarios_load_and_keep_contract_keys():
    assert set(SHIPPED) <= set(available())
    for name in SHIPPED:
        sc = load(name)
        d = sc.to_dict()
        assert d["name"] == name and sc.name == name
        for key in (
            "description",
            "duration",
            "seed",
            "plant.model",
            "controller.type",
            "controller.L",
            "disturbance.type",
            "sim.substeps",
            "sim.record_every",
            "metrics.transient",
        ):
            assert sc.get(key) is not None, (name, key)


def test_resolved_scenarios_reload_to_themselves():
    for name in SHIPPED:
        d = load(name).to_dict()
        assert load(d).to_dict() == d


def test_literal_values_of_the_paper():
    d = load("paper-fig10").to_dict()
    c = d["controller"]
    assert c["M_bar"] == [0.7, 0.7, 0.1, 0.1] and c["k_D"] == 20.0 and c["k_P"] == 5.0
    assert c["L"] == 0.001 and c["N1"] == 10.0 and c["N2"] == 10.0
    f11 = load("paper-fig11").to_dict()
    assert f11["controller"]["L"] == 0.007
    assert f11["plant"]["schedule"] == {"m_l": "20 + 5*cos(t)"}
    assert f11["disturbance"] == {"type": "sine", "amplitude": 1.0, "frequency": 4.0, "phase": 0.0}


def test_overrides_dict_and_strings_agree():
    a = load("paper-fig10", {"controller.L": 0.007, "controller.M_bar": [1, 1, 1, 1]})
    b = load("paper-fig10", ["controller.L=0.007", "controller.M_bar=[1, 1, 1, 1]"])
    assert a.to_dict() == b.to_dict()
    assert a.get("controller.L") == 0.007


def test_override_values_are_toml_literals_or_strings():
    assert parse_overrides(
        ["a.b=1", "a.c=1.5", "a.d=[1, 2]", 'a.e="x"', "a.f=tdc", "a.g=20 + 5*cos(t)", "a.h=true"]
    ) == {"a.b": 1, "a.c": 1.5, "a.d": [1, 2], "a.e": "x", "a.f": "tdc", "a.g": "20 + 5*cos(t)", "a.h": True}


def test_changing_controller_type_drops_foreign_keys():
    d = load("paper-fig10", ["controller.type=smc"]).to_dict()["controller"]
    assert d["type"] == "smc" and "M_bar" not in d and "N1" not in d
    d = load("paper-fig10", ["controller.type=tdc"]).to_dict()["controller"]
    assert "tuner" not in d and d["M_bar"] == [0.7, 0.7, 0.1, 0.1]


@pytest.mark.parametrize(
    "override, field",
    [
        ("controller.bogus=1", "controller.bogus"),
        ("controller.L=-0.001", "controller.L"),
        ('controller.L="fast"', "controller.L"),
        ("controller.k_D=[1, 2]", "controller.k_D"),
        ('controller.M_bar="diagonal"', "controller.M_bar"),
        ("controller.type=magic", "controller.type"),
        ("controller.tuner.type=neural", "controller.tuner.type"),
        ("controller.tuner.surface=cubic", "controller.tuner.surface"),
        ("controller.tuner.s_scale=0", "controller.tuner.s_scale"),
        ("sim.substeps=0", "sim.substeps"),
        ("sim.substeps=2.5", "sim.substeps"),
        ("sim.integrator=euler", "sim.integrator"),
        ("sim.unknown=1", "sim.unknown"),
        ("plant.m_l=-1", "plant.m_l"),
        ("plant.wings=2", "plant.wings"),
        ("plant.model=submarine", "plant.model"),
        ("plant.schedule.m_l=20 + os.system(1)", "plant.schedule.m_l"),
        ("plant.q0=[1, 2]", "plant.q0"),
        ("disturbance.type=storm", "disturbance.type"),
        ("disturbance.frequency=-1", "disturbance.frequency"),
        ("noise.type=gaussian", None),
        ("noise.q_std=-1", "noise.q_std"),
        ("metrics.transient=-1", "metrics.transient"),
        ("duration=0", "duration"),
        ("seed=1.5", "seed"),
        ("extra=1", "extra"),
        ("duration.sub=1", "duration"),
    ],
)
def test_bad_values_name_the_key(override, field):
    if field is None:  # valid: gaussian noise with default (zero) deviations
        load("paper-fig10", [override])
        return
    with pytest.raises(ConfigError) as info:
        load("paper-fig10", [override])
    assert str(info.value).startswith(field + ":"), str(info.value)
    assert "\n" not in str(info.value)


def test_tuner_on_untunable_controller_is_refused():
    with pytest.raises(ConfigError, match="controller.tuner"):
        load("paper-tdc", {"controller.tuner.type": "fuzzy"})


def test_bad_toml_file_names_path_and_line(tmp_path):
    p = tmp_path / "broken.toml"
    p.write_text('name = "x"\n[controller\ntype = "tdc"\n')
    with pytest.raises(FileFormatError) as info:
        load(str(p))
    assert str(info.value).startswith(f"{p}:2:")


def test_missing_scenario_lists_shipped_ones():
    with pytest.raises(ConfigError, match="paper-fig10"):
        load("no-such-scenario")


def test_file_and_dict_scenarios(tmp_path):
    p = tmp_path / "mine.toml"
    p.write_text('[controller]\ntype = "pid"\nK_P = [1, 2, 3, 4]\n')
    sc = load(str(p))
    assert sc.name == "mine" and sc.get("controller.K_P") == [1, 2, 3, 4]
    assert sc.get("plant.model") == "paper-4dof"
    sc2 = load({"name": "d", "controller": {"type": "ctc"}}, {"duration": 1.0})
    assert sc2.get("duration") == 1.0 and sc2.get("controller.model") == "full"


def test_a_runs_scenario_copy_with_versions_table_loads(tmp_path):
    """``uvms run`` writes scenario.toml with a [versions] table; Python can reload it."""
    from uvms.analysis.io import dumps_toml

    d = load("paper-fig10", {"controller.L": 0.002}).to_dict()
    p = tmp_path / "scenario.toml"
    p.write_text(dumps_toml({**d, "versions": {"uvms": "0.1.0", "numpy": "2"}}))
    again = load(str(p)).to_dict()
    assert again == d and "versions" not in again


def test_resolved_dict_holds_only_toml_types():
    def check(obj, path="") -> None:
        if isinstance(obj, dict):
            for k, v in obj.items():
                assert isinstance(k, str)
                check(v, f"{path}.{k}")
        elif isinstance(obj, list):
            for v in obj:
                check(v, path)
        else:
            assert type(obj) in (str, int, float, bool), (path, obj)

    for name in SHIPPED:
        check(load(name).to_dict())


@pytest.mark.parametrize(
    "text",
    [
        "20 + 5*cos(t)",
        "-t**2/3 + sqrt(abs(sin(pi*t)))",
        "exp(-t/2)*tanh(t) - log(1 + t)",
        "2*(t - 1)/(t + 3)",
    ],
)
def test_schedule_expressions_match_python(text):
    ops, consts = compile_expression(text, "f")
    stack = np.empty(32)
    env = {k: getattr(math, k) for k in ("cos", "sin", "sqrt", "exp", "tanh", "log", "pi")}
    env["abs"] = abs
    for t in (0.0, 0.3, 1.7, 9.9):
        assert eval_program(ops, consts, 0, ops.shape[0], t, stack) == pytest.approx(
            eval(text, env, {"t": t}), rel=1e-14
        )
