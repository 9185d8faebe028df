"""Bad input to the models and to ``uvms model show``: one error line, exit 2, never a traceback.

Through the real CLI (``uvms.cli.main`` in-process): every case exits 2 with exactly one
stderr line ``uvms: error: <field>: ...`` naming the field, and prints nothing on stdout.
Description-level refusals (structurally singular ``M``, values out of their physical
range) are checked on the dataclasses directly, without any derivation; a few tiny DH
chains are derived symbolically to confirm that the refused descriptions are exactly the
singular ones.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from uvms.cli import _model as cli_model
from uvms.cli import main
from uvms.errors import ConfigError
from uvms.model import (
    DHLink,
    Mount,
    Paper4DOFParams,
    Paper8DOFParams,
    UVMSDescription,
    Vehicle,
    analysis,
    description,
    paper_4dof,
)


def _one_error_line(capsys, argv: list[str], field: str) -> str:
    assert main(argv) == 2
    cap = capsys.readouterr()
    assert cap.out == ""
    assert "Traceback" not in cap.err
    assert cap.err.count("\n") == 1 and cap.err.endswith("\n"), cap.err
    assert cap.err.startswith(f"uvms: error: {field}: "), cap.err
    return cap.err


# --------------------------------------------------------------------- the CLI
@pytest.mark.parametrize(
    ("args", "field", "text"),
    [
        # physical parameters: finite and within docs/model.md's ranges
        (["--set", "m_l=1e308"], "m_l", "out of range, got 1e+308 (allowed: (0, 1e+07] kg)"),
        (["--set", "m_v=1e8"], "m_v", "(allowed: (0, 1e+07] kg)"),
        (["--set", "l_l=1e4"], "l_l", "(allowed: (0, 1000] m)"),
        (["--set", "dia=1e300"], "dia", "out of range"),
        (["--set", "I_v=1e300"], "I_v", "(allowed: (0, 1e+13] kg m^2)"),
        (["--set", "rho=1e308"], "rho", "(allowed: [0, 20000] kg/m^3)"),
        (["--set", "g=1e9"], "g", "(allowed: [0, 100] m/s^2)"),
        (["--set", "E=2,2,1,1e300"], "E[3]", "(allowed: [0, 1e+13] kg m^2)"),
        (["--set", "F=5,5,1e300,1"], "F[2]", "(allowed: [0, 1e+09] kg m^2)"),
        (["--set", "E=2,2,1"], "E", "must have 4 entries"),
        (["--set", "m_l=nan"], "--set m_l", "must be finite"),
        (["--set", "m_l=inf"], "--set m_l", "must be finite"),
        (["--set", "m_l=-inf"], "--set m_l", "must be finite"),
        (["--set", "m_l="], "--set m_l", "is empty"),
        (["--set", "m_l=1,2"], "m_l", "must be a number"),
        (["--set", "m_l=1", "--set", "m_l=2"], "--set m_l", "given twice"),
        (["--set", "energy=1"], "--set energy", "use --energy"),
        (["--set", "=1"], "--set", "expected NAME=VALUE"),
        # values within the ranges whose M(q) is numerically singular: the analysis
        # reports the parameters, never a LinAlgError or NaN
        (["--set", "m_l=1e-300", "--set", "E=2,2,1,0"], "m_l, E", "M(q) is not positive definite"),
        (["--set", "l_l=1e-7", "--set", "E=2,2,1,0"], "l_l, E", "M(q) is not positive definite"),
        # --mbar
        (["--mbar", ""], "--mbar", "is empty"),
        (["--mbar", " "], "--mbar", "is empty"),
        (["--mbar", "1,2"], "--mbar", "has 2 values (allowed: 1 (gamma) or 4)"),
        (["--mbar", "0.7,0.7,0.1,0.1,0.1"], "--mbar", "has 5 values"),
        (["--mbar", "0.7,x,0.1,0.1"], "--mbar", "not a number: 'x'"),
        (["--mbar", "0.7,,0.1,0.1"], "--mbar", "not a number: ''"),
        (["--mbar", "nan"], "--mbar", "must be finite"),
        (["--mbar", "0.7,0.7,inf,0.1"], "--mbar", "must be finite"),
        (["--mbar", "0"], "--mbar", "out of range, got 0 (allowed: (0, 1e+13])"),
        (["--mbar", "0.7,0.7,0.1,-0.1"], "--mbar[3]", "out of range"),
        (["--mbar", "1e300"], "--mbar", "out of range"),
        # --samples: an integer in [1, 10^6], checked before anything is allocated
        (
            ["--samples", "1e12"],
            "--samples",
            "got 1000000000000, more than the limit 1000000 (allowed: integer in [1, 1000000])",
        ),
        (["--samples", "1000001"], "--samples", "more than the limit 1000000"),
        (["--samples", "0"], "--samples", "got 0, must be at least 1"),
        (["--samples", "-5"], "--samples", "must be at least 1"),
        (["--samples", "2.5"], "--samples", "must be an integer, got '2.5'"),
        (["--samples", "abc"], "--samples", "must be an integer"),
        (["--samples", "nan"], "--samples", "must be an integer"),
        (["--samples", "inf"], "--samples", "must be an integer"),
        # switches
        (["--energy", "foo"], "--energy", "unknown choice 'foo' (allowed: exact, literal)"),
        (["--restoring", "bar"], "--restoring", "unknown choice 'bar' (allowed: full, paper)"),
    ],
)
def test_model_show_bad_input_paper_4dof(capsys, args, field, text):
    err = _one_error_line(capsys, ["model", "show", "paper-4dof", *args], field)
    assert text in err


@pytest.mark.parametrize(
    ("args", "field"),
    [
        # refused by the parameter classes, before the (expensive) 8-DOF model is built
        (["--set", "m_l=1e308"], "m_l"),
        (["--set", "l_v=1e308"], "l_v"),
        (["--set", "c_d=1e6"], "c_d"),
        (["--set", "d_t=1e300"], "d_t"),
        (["--set", "a_l=1e9"], "l_l"),
        (["--set", "m_d=nan"], "--set m_d"),
        (["--set", "active=1"], "active"),
        (["--set", "gauss_points=0"], "gauss_points"),
        (["--samples", "1e12"], "--samples"),
        (["--mbar", ""], "--mbar"),
    ],
)
def test_model_show_bad_input_paper_8dof(capsys, args, field):
    _one_error_line(capsys, ["model", "show", "paper-8dof", *args], field)


@pytest.mark.parametrize(
    ("argv", "field"),
    [
        (["model", "show"], "model"),
        (["model", "show", "paper-5dof"], "model"),
        (["model"], "model"),
    ],
)
def test_model_command_bad_names(capsys, argv, field):
    _one_error_line(capsys, argv, field)


def test_samples_limit_is_stated_and_enforced_before_allocation(capsys):
    assert cli_model.MAX_SAMPLES == analysis.MAX_SAMPLES == 10**6
    with pytest.raises(SystemExit):
        main(["model", "show", "--help"])
    assert "at most 1000000" in " ".join(capsys.readouterr().out.split())
    assert analysis.check_samples(10**6) == 10**6
    m = paper_4dof()
    for bad in (10**6 + 1, 10**12, 0, 2.0, True):
        with pytest.raises(ConfigError) as info:
            analysis.mass_matrix_bounds(m, samples=bad)
        assert info.value.field == "samples"
    with pytest.raises(ConfigError, match="^M_bar: is empty"):
        analysis.tdc_condition(m, [], samples=4)


def test_analysis_reports_a_singular_mass_matrix_by_parameter():
    m = paper_4dof(m_l=1e-300, E=(2.0, 2.0, 1.0, 0.0))
    for call in (
        lambda: analysis.mass_matrix_bounds(m, samples=16),
        lambda: analysis.tdc_condition(m, 0.5, samples=16),
    ):
        with pytest.raises(ConfigError) as info:
            call()
        assert info.value.field == "m_l, E"
        assert "M(q) is not positive definite" in str(info.value)
        assert "\n" not in str(info.value)


def test_large_but_physical_values_still_work(capsys):
    assert (
        main(
            [
                "model",
                "show",
                "paper-4dof",
                "--samples",
                "64",
                "--set",
                "m_l=1e7",
                "--set",
                "l_l=1000",
                "--mbar",
                "1e13",
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert "VIOLATED" in out and "nan" not in out.lower()


# ----------------------------------------------------- descriptions, no derivation
def _rod(name: str, joint: str, **kw) -> DHLink:
    kw.setdefault("alpha", 0.0)
    return DHLink(name, joint, **kw)


@pytest.mark.parametrize(
    ("links", "kw", "field", "joints"),
    [
        # the last link is a rod along its own joint axis (a = 0, d != 0)
        ((_rod("k", "q1", a=0.0, d=1.0),), {}, "links[0]", "joint q1"),
        (
            (_rod("d", "q1", a=0.5, alpha=math.pi / 2), _rod("l", "q2", a=0.0, d=1.0)),
            {},
            "links[1]",
            "joint q2",
        ),
        (
            (_rod("d", "q1", a=0.5, alpha=math.pi / 2), _rod("l", "q2", a=0.0, d=-0.3)),
            {"active": ("x", "z", "pitch", "q1", "q2")},
            "links[1]",
            "joint q2",
        ),
        # numerically along its axis
        ((_rod("k", "q1", a=1e-9, d=1.0),), {}, "links[0]", "joint q1"),
        # a rod along its axis followed by a joint about the same axis: q1 - q2 moves nothing
        ((_rod("d", "q1", a=0.0, d=0.5, alpha=0.0), _rod("l", "q2", a=1.0)), {}, "links[0]", "joints q1, q2"),
        (
            (_rod("d", "q1", a=0.0, d=0.5, alpha=math.pi), _rod("l", "q2", a=1.0, d=0.2)),
            {},
            "links[0]",
            "joints q1, q2",
        ),
        # the joint between two collinear rods is locked at 90 degrees: both spin together
        (
            (
                _rod("d", "q1", a=0.0, d=1.0, alpha=math.pi / 4),
                _rod("l", "q2", a=1.0, d=1.0, theta0=math.pi / 2),
            ),
            {"active": ("z", "q1")},
            "links[0]",
            "joint q1",
        ),
    ],
)
def test_structurally_singular_descriptions_are_refused(links, kw, field, joints):
    with pytest.raises(ConfigError) as info:
        UVMSDescription(links=links, **kw)
    msg = str(info.value)
    assert info.value.field == field and "\n" not in msg
    assert msg.startswith(f"{field}: a rod along its own joint axis has no inertia about it")
    assert joints in msg and "M(q) would be singular" in msg
    assert "a > 0" in info.value.allowed


@pytest.mark.parametrize(
    ("links", "kw"),
    [
        ((_rod("k", "q1", a=0.0, d=1.0),), {"energy": "literal"}),  # Eq. 2: I_k q1d^2 > 0
        ((_rod("k", "q1", a=0.0, d=1.0),), {"active": ("x", "z", "pitch")}),  # joint locked
        ((_rod("k", "q1", a=1e-3, d=1.0),), {}),  # slanted, however little
        ((_rod("k", "q1", a=1.0, d=1.0),), {}),
        # a rod along its axis carrying a rod across it: q1 turns the second rod
        ((_rod("d", "q1", a=0.0, d=0.5, alpha=math.pi / 2), _rod("l", "q2", a=1.0)), {}),
        ((_rod("d", "q1", a=0.0, d=0.5, alpha=0.0), _rod("l", "q2", a=1.0)), {"active": ("x", "z", "q1")}),
        # the paper's arms, and the docs' example
        ((_rod("d", "q1", a=0.5, alpha=math.pi / 2), _rod("l", "q2", a=1.0, alpha=-math.pi / 2)), {}),
    ],
)
def test_regular_descriptions_are_accepted(links, kw):
    UVMSDescription(links=links, **kw)


def test_paper_models_are_accepted():
    Paper4DOFParams()
    Paper8DOFParams().description()
    Paper8DOFParams(energy="literal", active=("x", "z", "pitch", "q2")).description()
    UVMSDescription(
        links=(_rod("l", "joint", a=1.0, mass=20.0),),
        mount=Mount(direction=(1.0, 0.0, 0.0), rpy=(math.pi / 2, 0.0, 0.0)),
        active=("x", "z", "pitch", "joint"),
    )


@pytest.mark.parametrize(
    ("make", "field"),
    [
        (lambda: UVMSDescription(rho=0.0), "vehicle.inertia"),
        (lambda: UVMSDescription(rho=0.0, active=("x", "pitch")), "vehicle.inertia"),
        (lambda: UVMSDescription(rho=1e308), "rho"),
        (lambda: UVMSDescription(g=1e9), "g"),
        (lambda: UVMSDescription(active=1.0), "active"),
        (lambda: UVMSDescription(active="x"), "active"),
        (lambda: UVMSDescription(links=3), "links"),
        (lambda: UVMSDescription(links=DHLink("k", "q1", a=1.0, alpha=0.0)), "links"),
        (lambda: Vehicle(mass=1e308), "vehicle.mass"),
        (lambda: Vehicle(radius=1e4), "vehicle.radius"),
        (lambda: Vehicle(inertia=(1.0, 1.0, 1e300)), "vehicle.inertia[2]"),
        (lambda: Vehicle(inertia=(1.0, 0.0, 1.0)), "vehicle.inertia[1]"),
        (lambda: Vehicle(volume=1e300), "vehicle.volume"),
        (lambda: Vehicle(added_mass=(0, 0, 1e8, 0, 0, 0)), "vehicle.added_mass[2]"),
        (lambda: Vehicle(added_mass=(0, 0, 0, 0, 0, 1e300)), "vehicle.added_mass[5]"),
        (lambda: Vehicle(d_t=1e300), "vehicle.d_t"),
        (lambda: DHLink("k", "q1", a=1e9, alpha=0.0), "link[k].a"),
        (lambda: DHLink("k", "q1", a=1.0, d=-1e9, alpha=0.0), "link[k].d"),
        (lambda: DHLink("k", "q1", a=1.0, alpha=0.0, mass=1e308), "link[k].mass"),
        (lambda: DHLink("k", "q1", a=1.0, alpha=0.0, mass=0.0), "link[k].mass"),
        (lambda: DHLink("k", "q1", a=1.0, alpha=0.0, diameter=1e300), "link[k].diameter"),
        (lambda: DHLink("k", "q1", a=1.0, alpha=0.0, c_d=1e300), "link[k].c_d"),
        (lambda: DHLink("k", "q1", a=1.0, alpha=math.nan), "link[k].alpha"),
        (lambda: Paper4DOFParams(m_l=1e308), "m_l"),
        (lambda: Paper4DOFParams(E=(2, 2, 1e300, 1)), "E[2]"),
        (lambda: Paper8DOFParams(m_d=1e308), "m_d"),
        (lambda: Paper8DOFParams(rho=math.inf), "rho"),
        (lambda: paper_4dof().with_params(m_l=1e308), "m_l"),
    ],
)
def test_values_out_of_physical_range_are_refused(make, field):
    with pytest.raises(ConfigError) as info:
        make()
    assert info.value.field == field
    assert "\n" not in str(info.value)


def test_zero_inertia_vehicle_is_fine_when_it_cannot_rotate():
    UVMSDescription(rho=0.0, active=("x", "y", "z"))
    UVMSDescription(rho=0.0, vehicle=Vehicle(inertia=(1.0, 2.0, 3.0)))


# ------------------------------------ refused == singular, by the builder (tiny chains)
def _numeric_M(desc: UVMSDescription, rng: np.random.Generator) -> list[np.ndarray]:
    import sympy as sp

    from uvms.model.builder import derive

    sm = derive(desc)
    M = sm.expand(sm.M)
    vals = desc.runtime_values()
    M = M.subs({s: vals[s.name] for s in M.free_symbols if s.name in vals})
    qs = sorted(M.free_symbols, key=lambda s: s.name)
    f = sp.lambdify(qs, M, "numpy")
    return [np.array(f(*rng.uniform(-3.0, 3.0, len(qs))), dtype=float) for _ in range(4)]


@pytest.mark.parametrize(
    ("links", "kw"),
    [
        ((_rod("k", "q1", a=0.0, d=0.7),), {}),
        ((_rod("k", "q1", a=0.0, d=0.7),), {"energy": "literal"}),
        ((_rod("d", "q1", a=0.5, alpha=math.pi / 2), _rod("l", "q2", a=0.0, d=0.4)), {}),
        ((_rod("d", "q1", a=0.0, d=0.5, alpha=0.0), _rod("l", "q2", a=1.0)), {}),
        ((_rod("d", "q1", a=0.0, d=0.5, alpha=math.pi / 2), _rod("l", "q2", a=1.0)), {}),
        ((_rod("d", "q1", a=0.3, d=0.5, alpha=0.0), _rod("l", "q2", a=1.0)), {}),
    ],
)
def test_refused_descriptions_are_exactly_the_singular_ones(monkeypatch, links, kw):
    """Derive each tiny chain (vehicle heave + pitch + the joints) with the check turned off."""
    active = ("z", "pitch") + tuple(k.joint for k in links)
    vehicle = Vehicle(mass=50.0, radius=0.5, inertia=(2.0, 3.0, 4.0))
    mount = Mount(direction=(0.0, 0.6, 0.8), rpy=(0.2, 0.0, 0.0))

    def make():
        return UVMSDescription(vehicle=vehicle, links=links, mount=mount, active=active, gauss_points=1, **kw)

    try:
        make()
        refused = False
    except ConfigError:
        refused = True
    monkeypatch.setattr(description, "spinning_joints", lambda desc: None)
    Ms = _numeric_M(make(), np.random.default_rng(7))
    ratio = max(np.linalg.eigvalsh(M)[0] / np.linalg.eigvalsh(M)[-1] for M in Ms)
    assert (ratio < 1e-12) == refused, ratio
