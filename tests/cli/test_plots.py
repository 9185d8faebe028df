"""Paper-style figures and overlays: files exist, are valid PNG/SVG and are reproducible."""

import xml.etree.ElementTree as ET

from cli_fakes import make_result

from uvms.analysis import io, plots

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _check_png_svg(path_stem):
    png = path_stem.with_suffix(".png").read_bytes()
    assert png.startswith(PNG_MAGIC) and len(png) > 5000
    root = ET.parse(path_stem.with_suffix(".svg")).getroot()
    assert root.tag.endswith("svg")


def test_run_figures_follow_the_paper_panels(tmp_path):
    res = make_result(name="fig", duration=4.0)
    written = plots.plot_run(res, tmp_path, title="fig")
    assert sorted(p.name for p in written) == sorted(
        f"{s}.{f}" for s in ("tracking", "errors", "tau", "kfuzz") for f in ("png", "svg")
    )
    for stem in ("tracking", "errors", "tau", "kfuzz"):
        _check_png_svg(tmp_path / stem)
    figs = plots.run_figures(res)
    # one sub-plot per degree of freedom, titled by the model's names
    titles = [ax.get_title() for ax in figs["tracking"].axes if ax.get_visible()]
    assert titles == ["surge x", "heave z", "pitch θ", "joint φ"]
    assert figs["errors"].axes[0].get_ylabel() == "e [m]"
    assert figs["tau"].axes[2].get_ylabel() == "τ [N·m]"
    # the tracking panel draws reference and actual from the run's arrays
    line_ref, line_q = figs["tracking"].axes[2].get_lines()[:2]
    assert (line_ref.get_ydata() == res.q_ref[:, 2]).all()
    assert (line_q.get_ydata() == res.q[:, 2]).all()


def test_no_fuzzy_panel_without_fuzzy_gains(tmp_path):
    written = plots.plot_run(make_result("paper-fig9-smc", duration=2.0), tmp_path)
    assert {p.stem for p in written} == {"tracking", "errors", "tau"}


def test_figures_are_byte_identical_on_rerun(tmp_path):
    res = make_result(name="same", duration=2.0)
    (tmp_path / "a").mkdir()
    plots.plot_run(res, tmp_path / "a")
    (tmp_path / "b").mkdir()
    plots.plot_run(res, tmp_path / "b")
    for name in ("tracking.png", "tracking.svg", "kfuzz.svg"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()


def test_figures_of_a_diverged_run_read_back_from_disk(tmp_path):
    io.write_run(make_result(name="div", duration=10.0, diverge_at=3.0), tmp_path)
    run = io.read_run(tmp_path)
    written = plots.plot_run(run, tmp_path)
    assert written and all(p.stat().st_size > 0 for p in written)
    figs = plots.run_figures(run)
    # the divergence time is marked on every sub-plot
    ax = figs["errors"].axes[0]
    assert any("diverged at t=3" in t.get_text() for t in ax.texts)


def test_compare_overlays_every_run(tmp_path):
    runs = [
        make_result(name="a", duration=2.0),
        make_result(name="b", duration=2.0, decay=3.0),
        make_result("paper-tdc", name="c", duration=2.0),
    ]
    written = plots.plot_compare(runs, ["a", "b", "c"], tmp_path)
    assert {p.name for p in written} >= {
        "compare_tracking.png",
        "compare_tracking.svg",
        "compare_errors.png",
        "compare_kfuzz.svg",
    }
    for stem in ("compare_tracking", "compare_errors", "compare_tau", "compare_kfuzz"):
        _check_png_svg(tmp_path / stem)
