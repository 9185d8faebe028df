"""Metrics tables, the time-delay-estimator analysis and the reproduction report."""

import math
import re

import numpy as np
import pytest
from cli_fakes import make_result

from uvms.analysis import report
from uvms.analysis.reproduce import build_report


def test_tde_analysis_matches_a_direct_simulation_of_discrete_tdc():
    """The report's recurrence for the acceleration error, checked on a linear plant
    ``M q̈ + N_k = τ`` driven by the TDC law of Eq. 28 (acceleration level, exact q̈)."""
    rng = np.random.default_rng(0)
    M = np.array([[5.0, 0.4], [0.4, 2.0]])
    M_bar = np.diag([0.5, 0.3])
    A = np.eye(2) - np.linalg.solve(M, M_bar)
    K = 400
    u = rng.normal(size=(K, 2))
    N = np.cumsum(rng.normal(size=(K, 2)), axis=0)
    tau_prev, qdd_prev, eps_prev = np.zeros(2), np.zeros(2), None
    for k in range(K):
        tau = tau_prev - M_bar @ qdd_prev + M_bar @ u[k]
        qdd = np.linalg.solve(M, tau - N[k])
        eps = u[k] - qdd
        if eps_prev is not None and k >= 2:
            predicted = A @ (eps_prev + u[k] - u[k - 1]) + np.linalg.solve(M, N[k] - N[k - 1])
            assert np.allclose(eps, predicted, atol=1e-9)
        tau_prev, qdd_prev, eps_prev = tau, qdd, eps

    a = report.tde_analysis(M, M_bar, L=0.002)
    lam = np.abs(np.linalg.eigvals(A))
    assert a["spectral_radius"] == pytest.approx(lam.max())
    assert a["eig_tau"][0] == pytest.approx(-0.002 / math.log(lam.max()))
    assert a["ratio"] == pytest.approx([0.1, 0.15])
    assert a["tau_approx"] == pytest.approx([0.02, 0.002 * 2.0 / 0.3])
    # the free error decays by e after tau/L samples
    eps = np.array([1.0, 0.0])
    steps = int(round(a["eig_tau"][0] / 0.002)) * 5
    for _ in range(steps):
        eps = A @ eps
    assert np.linalg.norm(eps) < 0.05


def test_tde_analysis_flags_m_bar_beyond_twice_m():
    M = np.diag([2.0, 2.0])
    a = report.tde_analysis(M, np.diag([5.0, 1.0]), 0.001)
    assert a["spectral_radius"] == pytest.approx(1.5)
    assert math.isinf(a["tau"][0]) and a["tau"][1] == pytest.approx(-0.001 / math.log(0.5))
    assert a["alpha"] == pytest.approx(2.0)


def test_m_bar_shapes():
    assert np.array_equal(report.m_bar_matrix(2.0, 3), 2 * np.eye(3))
    assert np.array_equal(report.m_bar_matrix([1, 2], 2), np.diag([1.0, 2.0]))
    assert report.m_bar_matrix([1, 2, 3], 2) is None and report.m_bar_matrix(None, 2) is None


def test_smc_claim_detected_on_an_fig9_like_run_and_not_on_a_tracking_run():
    measured, verdict = report.claim_smc(make_result("paper-fig9-smc", smc_like=True))
    assert verdict == "reproduced"
    assert any("temporary excursion between 2 and 5 s: yes" in m for m in measured)
    assert any("leaves its reference after 3 s: yes" in m for m in measured)
    measured, verdict = report.claim_smc(make_result(name="good", decay=4.0))
    assert verdict == "not reproduced"


def test_tracking_and_speed_claims():
    good, slow = make_result(name="good", decay=4.0), make_result(name="slow", decay=2.0)
    assert report.tracks(good)[0]
    bad = make_result(name="bad", decay=0.3)
    ok, failures = report.tracks(bad)
    assert not ok and any(f.startswith("pitch RMSE after transient") for f in failures)
    _, verdict = report.claim_tracks([("good", good), ("bad", bad)])
    assert verdict.startswith("reproduced only by some runs")
    measured, verdict = report.claim_slower([("good", good, "slow", slow)])
    assert verdict == "reproduced", measured
    div = make_result(name="div", diverge_at=5.0)
    assert not report.tracks(div)[0]
    assert report.status(div) == "diverged at t=5 s"


def test_metrics_table_and_summary_show_the_run_values():
    a, b = make_result(name="a", decay=1.0), make_result(name="b", decay=3.0)
    table = report.metrics_table([a, b], ["run-a", "run-b"])
    lines = table.splitlines()
    assert lines[0].split() == ["metric", "run-a", "run-b"]
    row = next(line for line in lines if line.startswith("rmse_after_transient_pitch"))
    values = [float(v) for v in row.split()[1:]]
    assert values == pytest.approx(
        [
            a.metrics["dofs"]["pitch"]["rmse_after_transient"],
            b.metrics["dofs"]["pitch"]["rmse_after_transient"],
        ],
        rel=1e-3,
    )
    text = report.summary(a, "a")
    assert text.splitlines()[0] == f"a: ok — {a.message}" and "pitch" in text


def test_report_is_computed_from_the_runs_and_self_contained(tmp_path):
    from uvms.analysis.plots import plot_run
    from uvms.model import paper_4dof

    runs = {
        "paper-fig9-smc": make_result("paper-fig9-smc", smc_like=True),
        "paper-fig10": make_result("paper-fig10", decay=0.5),
        "paper-fig10-calibrated": make_result("paper-fig10-calibrated", decay=3.0),
        "paper-fig11": make_result("paper-fig11", diverge_at=6.0),
    }
    figures = {}
    for name, r in runs.items():
        (tmp_path / name).mkdir()
        figures[name] = {p.stem: p for p in plot_run(r, tmp_path / name, formats=("png",))}
    paths = build_report(runs, tmp_path, figures, {"paper-tdc": "unknown scenario"})
    md = paths["markdown"].read_text()
    page = paths["html"].read_text()

    # measured values come from the runs
    rmse = runs["paper-fig10"].metrics["dofs"]["pitch"]["rmse_after_transient"]
    assert f"pitch {rmse:.3g} rad" in md
    assert f"diverged at t={runs['paper-fig11'].diverged_at:.4g} s" in md
    assert "not run: unknown scenario" in md
    # the estimator time constant comes from the model's M(q0): L·M33/M̄33
    M = paper_4dof().mass_matrix(np.zeros(4))
    lit, cal = (runs[n].scenario["controller"] for n in ("paper-fig10", "paper-fig10-calibrated"))
    L11 = runs["paper-fig11"].scenario["controller"]["L"]
    assert lit["M_bar"][2] == runs["paper-fig11"].scenario["controller"]["M_bar"][2]
    assert f"| pitch | {M[2, 2]:.4g} | {lit['M_bar'][2]:.4g} | " in md
    assert f"| {lit['L'] * M[2, 2] / lit['M_bar'][2]:.3g} |" in md
    assert f"| {L11 * M[2, 2] / lit['M_bar'][2]:.3g} |" in md
    # calibrated vs literal differences are derived from the scenarios
    assert lit["M_bar"] != cal["M_bar"]
    vec = "[{}]".format
    assert (
        f"`controller.M_bar` {vec(', '.join(f'{x:.4g}' for x in lit['M_bar']))} → "
        f"{vec(', '.join(f'{x:.4g}' for x in cal['M_bar']))}"
    ) in md
    for cid in ("C1", "C2", "C3", "C4", "C5"):
        assert f"### {cid}" in md and f"<h3>{cid}" in page
    # every image is embedded; nothing external is loaded
    srcs = re.findall(r'\bsrc="([^"]*)"', page)
    assert len(srcs) == sum(len(f) for f in figures.values())
    assert all(s.startswith("data:image/png;base64,") for s in srcs)
    assert "<link" not in page and "http://" not in page and "https://" not in page
    # markdown links the PNGs relative to the report
    assert "](paper-fig10/tracking.png)" in md
    # the page's block elements are balanced
    from html.parser import HTMLParser

    class Balance(HTMLParser):
        def __init__(self):
            super().__init__()
            self.stack = []

        def handle_starttag(self, tag, attrs):
            if tag in ("table", "tr", "td", "th", "ul", "li", "figure", "p", "h2", "h3", "pre"):
                self.stack.append(tag)

        def handle_endtag(self, tag):
            if tag in ("table", "tr", "td", "th", "ul", "li", "figure", "p", "h2", "h3", "pre"):
                assert self.stack and self.stack.pop() == tag, tag

    checker = Balance()
    checker.feed(page)
    assert checker.stack == []


def test_markdown_subset_to_html():
    from uvms.analysis.doc import markdown_to_html

    text = (
        "# Title\n\nSome `code` and **bold**\ncontinued.\n\n| a | b |\n|---|---|\n| 1 | x \\| y |\n\n"
        "```\nx < 1\n```\n\n* one\n  more\n* two\n"
    )
    page = markdown_to_html(text, shift=2)
    assert page.splitlines()[0] == "<h3>Title</h3>"
    assert "<p>Some <code>code</code> and <strong>bold</strong> continued.</p>" in page
    assert (
        "<table><thead><tr><th>a</th><th>b</th></tr></thead><tbody><tr><td>1</td>"
        "<td>x | y</td></tr></tbody></table>"
    ) in page
    assert "<pre><code>x &lt; 1</code></pre>" in page
    assert "<ul><li>one more</li><li>two</li></ul>" in page


def test_units_come_from_the_model_registry_also_for_runs_read_back(tmp_path):
    from types import SimpleNamespace

    from uvms.analysis import angular_flags, io, is_angular
    from uvms.model import MODELS

    res = make_result("paper-fig10", duration=1.0)
    assert angular_flags(res) == MODELS["paper-4dof"].angular == (False, False, True, True)
    io.write_run(res, tmp_path)
    assert angular_flags(io.read_run(tmp_path)) == MODELS["paper-4dof"].angular
    eight = MODELS["paper-8dof"]
    run8 = SimpleNamespace(names=eight.coordinates, scenario={"plant": {"model": "paper-8dof"}})
    assert angular_flags(run8) == eight.angular
    assert [report.unit(d, run8) for d in ("z", "yaw", "q2")] == ["m", "rad", "rad"]
    # no scenario: looked up over every registered model; unknown names are angles
    bare = SimpleNamespace(names=("x", "roll", "joint", "elbow"), scenario={})
    assert angular_flags(bare) == (False, True, True, True)
    assert is_angular("y") is False and report.unit("pitch") == "rad"
    assert report.threshold("x") == report.ACCEPTABLE_RMSE["linear"]


def test_model_for_builds_the_scenarios_plant_through_the_registry():
    from uvms.errors import ConfigError
    from uvms.model import paper_4dof

    q = np.array([0.1, -0.2, 0.3, 0.4])
    model = report.model_for({"plant": {"model": "paper-4dof", "m_l": 25.0, "q0": [0.0] * 4}})
    np.testing.assert_array_equal(model.mass_matrix(q), paper_4dof(m_l=25.0).mass_matrix(q))
    assert not np.allclose(model.mass_matrix(q), paper_4dof().mass_matrix(q))
    with pytest.raises(ConfigError, match=r"^plant\.model: unknown model 'paper-3dof'"):
        report.model_for({"plant": {"model": "paper-3dof"}})
    with pytest.raises(ConfigError, match=r"^plant: missing"):
        report.model_for({})
