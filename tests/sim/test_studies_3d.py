"""The 3-D studies beyond the paper: the reference's rate component, the three shipped
scenarios (``paper-8dof-helix``, ``bluerov2-alpha5-station``, ``bluerov2-alpha5-drop``) and
their section of the reproduction report."""

from __future__ import annotations

import math

import numpy as np
import pytest

import uvms
import uvms.scenarios
from uvms.analysis.report import m_bar_matrix, model_for
from uvms.analysis.studies import AFTER, SETTLED
from uvms.errors import ConfigError
from uvms.parts import BuildContext
from uvms.sim import ComponentsReference, RowsReference
from uvms.sim.references import PAPER_REFERENCE, ROW_WIDTH, reference_eval

STUDIES = ("paper-8dof-helix", "bluerov2-alpha5-station", "bluerov2-alpha5-drop")
DROP_AT = 10.0  # s, the release time of bluerov2-alpha5-drop's schedule


def _eval(part, names, t):
    rp = part.pack(BuildContext(len(names), tuple(names), 0.001, 1, 0))
    q, qd, qdd = (np.zeros(len(names)) for _ in range(3))
    reference_eval(rp, float(t), q, qd, qdd)
    return q, qd, qdd


def test_rate_component_against_its_closed_form():
    # one coordinate per kind of term, the rate with and without the others
    comps = {
        "offset": (0.3, -1.0, 0.0, 2.0),
        "amplitude": (0.0, 0.5, 0.0, 1.5),
        "omega": (0.0, 2.0, 0.0, 0.7),
        "phase": (0.0, 0.4, 0.0, -1.0),
        "rise": (0.0, 0.0, 0.8, 0.2),
        "rise_time": (0.0, 0.0, 1.5, 3.0),
        "rate": (0.25, 0.0, -0.1, 0.6),
    }
    part = ComponentsReference(**comps)
    names = ("a", "b", "c", "d")
    c, a, w, ph, b, T, r = (np.array(comps[k]) for k in comps)
    for t in (0.0, 0.37, 2.0, 11.5):
        q, qd, qdd = _eval(part, names, t)
        ex = np.where(T > 0, np.exp(-t / np.where(T > 0, T, 1.0)), 0.0)
        Ts = np.where(T > 0, T, 1.0)
        np.testing.assert_allclose(
            q, c + a * np.sin(w * t + ph) + np.where(T > 0, b * (1 - ex), 0) + r * t, atol=1e-14
        )
        np.testing.assert_allclose(
            qd, a * w * np.cos(w * t + ph) + np.where(T > 0, b / Ts * ex, 0) + r, atol=1e-14
        )
        np.testing.assert_allclose(
            qdd, -a * w**2 * np.sin(w * t + ph) - np.where(T > 0, b / Ts**2 * ex, 0), atol=1e-14
        )
        # and the derivatives are those of q (central differences, step 1e-4: error ~1e-8)
        h = 1e-4
        if t > 0:
            qp, qdp, _ = _eval(part, names, t + h)
            qm, qdm, _ = _eval(part, names, t - h)
            np.testing.assert_allclose((qp - qm) / (2 * h), qd, atol=1e-7)
            np.testing.assert_allclose((qdp - qdm) / (2 * h), qdd, atol=1e-7)
    # a pure ramp: q = r t exactly, q̇ = r, q̈ = 0
    ramp = ComponentsReference(rate=(0.125,))
    q, qd, qdd = _eval(ramp, ("x",), 8.0)
    assert (q[0], qd[0], qdd[0]) == (1.0, 0.125, 0.0)


def test_rate_defaults_and_the_older_six_column_rows():
    names = tuple(PAPER_REFERENCE)
    assert all(len(row) == ROW_WIDTH and row[6] == 0.0 for row in PAPER_REFERENCE.values())
    # ComponentsReference built without the rate (code written before it) has rate 0
    old = ComponentsReference(offset=(1.0, 2.0), amplitude=(0.5, 0.0), omega=(1.0, 0.0))
    assert old.rows(("x", "z"))[:, 6].tolist() == [0.0, 0.0]
    # rows of six columns are read with rate 0; seven columns keep theirs
    six = np.array([[0.0, 1.0, 1.0, 0.0, 0.0, 0.0]] * len(names))
    seven = np.hstack([six, np.full((len(names), 1), 0.5)])
    t = 1.25
    q6, _, _ = _eval(RowsReference(table=six), names, t)
    q7, qd7, _ = _eval(RowsReference(table=seven), names, t)
    np.testing.assert_allclose(q7 - q6, 0.5 * t, atol=1e-15)
    np.testing.assert_allclose(qd7, math.cos(t) + 0.5, atol=1e-15)
    with pytest.raises(ConfigError, match=r"^reference: must have shape \(5, 7\)"):
        RowsReference(table=np.zeros((5, 4))).pack(BuildContext(5, names, 0.001, 1, 0))


def test_rate_is_a_scenario_key():
    sc = uvms.scenarios.load(
        "paper-fig10-calibrated", {"reference.type": "components", "reference.rate": [0.1, 0.0, 0.0, 0.2]}
    ).to_dict()
    assert sc["reference"]["rate"] == [0.1, 0.0, 0.0, 0.2]
    assert (
        uvms.scenarios.load("paper-fig10-calibrated", {"reference.type": "components"}).to_dict()[
            "reference"
        ]["rate"]
        == [0.0] * 4
    )
    with pytest.raises(ConfigError, match=r"^reference\.rate"):
        uvms.scenarios.load(
            "paper-fig10-calibrated", {"reference.type": "components", "reference.rate": [1, 2]}
        )


@pytest.mark.parametrize("name", STUDIES)
def test_study_loads_starts_on_its_reference_and_respects_the_joint_limits(name):
    sc = uvms.scenarios.load(name)
    d = sc.to_dict()
    model = model_for(d)
    setup = sc.setup
    n = model.n
    assert d["controller"]["type"] == "tdc-tsm-pid" and d["controller"]["tuner"]["type"] == "fuzzy"
    assert m_bar_matrix(d["controller"]["M_bar"], n) is not None
    ref = setup.system.reference
    q, qd, _ = _eval(ref, model.names, 0.0)
    np.testing.assert_allclose(setup.q0, q, atol=1e-12)  # the files start on the reference
    np.testing.assert_allclose(setup.qd0, qd, atol=1e-12)
    limits = {b.coordinate: b.limits for b in getattr(model.params, "bodies", ()) if b.limits}
    for t in np.linspace(0.0, setup.duration, 201):
        q, _, _ = _eval(ref, model.names, t)
        for k, (lo, hi) in limits.items():
            assert lo <= q[model.names.index(k)] <= hi, (k, t)
    # the N/M_bar of the calibrated design: 10/0.7 on translations, 10/0.1 on angles
    ratio = np.asarray(d["controller"]["N1"]) / np.asarray(d["controller"]["M_bar"])
    np.testing.assert_allclose(ratio, [10 / 0.7] * 3 + [100.0] * (n - 3), rtol=1e-5)


def test_helix_reference_is_a_helix_with_yaw_along_its_tangent():
    sc = uvms.scenarios.load("paper-8dof-helix")
    names = sc.setup.system.plant.model.names
    for t in (0.0, 3.3, 7.5, 12.0):
        q, qd, _ = _eval(sc.setup.system.reference, names, t)
        x, y, z, yaw = (q[names.index(k)] for k in ("x", "y", "z", "yaw"))
        assert math.hypot(x, y) == pytest.approx(2.0, abs=1e-12)
        assert z == pytest.approx(0.1 * t, abs=1e-12)
        vx, vy = qd[names.index("x")], qd[names.index("y")]
        heading = math.atan2(vy, vx)
        assert math.remainder(yaw - heading, 2 * math.pi) == pytest.approx(0.0, abs=1e-12)
    joints = np.array([_eval(sc.setup.system.reference, names, t)[0][-2:] for t in np.linspace(0, 20, 101)])
    assert np.ptp(joints, axis=0).min() > 0.5  # both joints move


@pytest.fixture(scope="module")
def short_runs():
    return {name: uvms.run(name, {"duration": 1.0, "metrics.transient": 0.5}) for name in STUDIES}


@pytest.mark.parametrize("name", STUDIES)
def test_a_short_run_of_each_study_is_finite(short_runs, name):
    r = short_runs[name]
    assert not r.diverged and r.t[-1] == pytest.approx(1.0)
    assert np.isfinite(r.q).all() and np.isfinite(r.tau).all() and np.isfinite(r.k_fuzz).all()


def test_the_helix_is_tracked(short_runs):
    """The start-up error is the net buoyancy acting until the estimator has learnt it.

    For k < 2 the TDC law applies no torque and then forgets its estimation error with the
    time constant ``T = L M_zz / M̄_zz`` (docs/calibration.md, §2), so the sphere's net
    buoyancy ``h_z`` (40 kN) accelerates the vehicle at ``h_z / M_zz`` for about ``T``: a
    heave error of the order of ``½ (h_z / M_zz) T²``, 2.6 cm here.  After ten such time
    constants the sliding terms have removed most of it: over [0.5, 1] s every error is
    below a quarter of that estimate in heave and below 1 mm or 1 mrad elsewhere (the
    helix moves at 1.26 m/s and turns at 0.63 rad/s).
    """
    r = short_runs["paper-8dof-helix"]
    model = model_for(r.scenario)
    names = r.names
    iz = names.index("z")
    M = model.mass_matrix(r.q[0])
    h = model.restoring(r.q[0])
    T = r.scenario["controller"]["L"] * M[iz, iz] / r.scenario["controller"]["M_bar"][iz]
    estimate = 0.5 * abs(h[iz]) / M[iz, iz] * T**2
    e = np.abs(r.e)
    assert 0.5 * estimate < e[:, iz].max() < 2 * estimate
    late = r.t >= 0.5
    assert e[late, iz].max() < 0.25 * estimate
    others = [i for i in range(len(names)) if i != iz]
    assert e[np.ix_(late, others)].max() < 1e-3


def test_the_drop_changes_payload_mass_at_the_scheduled_time():
    from uvms.sim.expr import compile_expression, eval_on_grid

    drop = uvms.scenarios.load("bluerov2-alpha5-drop").to_dict()
    text = drop["plant"]["schedule"]["payload_mass"]
    ops, consts = compile_expression(text, "plant.schedule.payload_mass")
    m = eval_on_grid(ops, consts, np.array([0.0, 9.9, DROP_AT, 10.1, 20.0]))
    np.testing.assert_allclose(m, [0.5, 0.5, 0.25, 0.0, 0.0], atol=1e-8)
    station = uvms.scenarios.load("bluerov2-alpha5-station").to_dict()
    assert {k: v for k, v in drop.items() if k not in ("name", "description", "plant")} == {
        k: v for k, v in station.items() if k not in ("name", "description", "plant")
    }
    model = model_for(station)
    assert model.p[model.param_index("payload_mass")] == 0.5  # the station run carries it throughout

    # In the loop: the two runs are the same until the release, and differ after it by the
    # payload's weight in the heave force the controller applies (its volume is 0).
    end = DROP_AT + AFTER  # long enough for the report's window after the step
    a = uvms.run("bluerov2-alpha5-drop", {"duration": end})
    b = uvms.run("bluerov2-alpha5-station", {"duration": end})
    before = a.t < DROP_AT - 0.1
    np.testing.assert_array_equal(a.q[before], b.q[before])
    after = a.t > DROP_AT
    assert np.abs(a.q[after] - b.q[after]).max() > 1e-6
    iz = a.names.index("z")
    settled = (a.t >= DROP_AT + 0.5) & (a.t <= end)
    g = model.p[model.param_index("g")]
    assert np.mean(a.tau[settled, iz] - b.tau[settled, iz]) == pytest.approx(-0.5 * g, abs=0.05)

    # the report finds the step and states the same numbers
    from uvms.analysis.doc import Document
    from uvms.analysis.studies import schedule_steps, studies_section

    (step,) = schedule_steps(a.scenario, a.t)
    assert step.param == "payload_mass" and (step.before, step.after) == (0.5, 0.0)
    assert step.time == pytest.approx(DROP_AT, abs=0.0015)
    doc = Document("t")
    studies_section(doc, {"bluerov2-alpha5-drop": a, "bluerov2-alpha5-station": b}, failures={"x": "gone"})
    text = doc.to_markdown(".")
    assert "## 3-D studies (beyond the paper)" in text and "not run: gone" in text
    window = (a.t >= DROP_AT + SETTLED[0]) & (a.t <= DROP_AT + SETTLED[1])
    diff = np.mean(a.tau[window, iz] - b.tau[window, iz])
    assert f"minus `bluerov2-alpha5-station`'s: {diff:.4g} N" in text
    assert f"(after − before)·g = {-0.5 * g:.4g} N" in text


def test_reproduce_runs_the_studies_in_their_own_section(short_runs, tmp_path):
    from uvms.analysis.ocean_studies import OCEAN_STUDIES
    from uvms.analysis.reproduce import PAPER_RUNS, REPRODUCE_RUNS, build_report
    from uvms.analysis.studies import STUDIES_3D

    assert STUDIES_3D == STUDIES and REPRODUCE_RUNS == PAPER_RUNS + STUDIES + OCEAN_STUDIES
    paths = build_report(dict(short_runs), tmp_path, animations=False)
    md = paths["markdown"].read_text()
    section = md[md.index("## 3-D studies (beyond the paper)") :]
    assert "## Runs" in md[: md.index("## 3-D studies")]  # the paper's sections stay before it
    for name, r in short_runs.items():
        assert f"### `{name}` — ok" in section
        worst = max(r.metrics["dofs"][d]["rmse_after_transient"] for d in r.names)
        row = next(line for line in section.splitlines() if line.startswith(f"| `{name}` | `"))
        assert f"| ok | {worst:.3g} |" in row
    assert "Station keeping" in section and "| paper-8dof-helix" not in md[: md.index("## 3-D studies")]
