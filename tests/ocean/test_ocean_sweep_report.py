"""The ocean in sweeps and in the report: the same table locally and on Dask, and the
robustness table's runs and section."""

from __future__ import annotations

import pandas as pd
import pytest

import uvms
from uvms.analysis.doc import Document
from uvms.analysis.ocean_studies import (
    ENVIRONMENT_TABLES,
    OCEAN_STUDIES,
    VARIANTS,
    ocean_section,
    robustness_scenarios,
)
from uvms.scenarios import load
from uvms.sweep import sweep


def _spec() -> dict:
    # seeds change the current's draws, the waves' phases and the sensors' noise
    return {
        "base": "paper-fig11-ocean",
        "seed": 5,
        "overrides": {"duration": 0.5},
        "random": {"n": 3, "current.speed": {"dist": "uniform", "low": 0.4, "high": 0.6}},
    }


@pytest.mark.slow  # six ocean runs and a Dask cluster: python -m pytest -m slow tests/ocean
def test_an_ocean_sweep_gives_the_same_table_locally_and_on_dask(tmp_path):
    pytest.importorskip("distributed")
    local = sweep(_spec(), tmp_path / "local", workers=1)
    dask = sweep(_spec(), tmp_path / "dask", dask_local=2, dask_processes=False, batch_size=1)
    keep = [c for c in local.columns if c not in ("time", "elapsed")]
    pd.testing.assert_frame_equal(local[keep].reset_index(drop=True), dask[keep].reset_index(drop=True))
    assert set(local["status"]) == {"ok"}
    # the seeds differ, and so do the runs
    assert local["rmse_x"].nunique() == 3


def test_robustness_runs_take_out_exactly_the_environment():
    ocean = load(OCEAN_STUDIES[0]).to_dict()
    runs = dict(robustness_scenarios(ocean))
    assert len(runs) == 2 * len(VARIANTS) - 1  # the proposed controller in the ocean is the study
    for name, sc in runs.items():
        calm = name.endswith("-calm")
        assert all((t in sc) != calm for t in ENVIRONMENT_TABLES), name
        assert sc["disturbance"] == ocean["disturbance"] and sc["plant"] == ocean["plant"]
    assert runs["robust-tdc-ocean"]["controller"]["type"] == "tdc"
    assert "tuner" not in runs["robust-no-tuner-ocean"]["controller"]
    assert runs["robust-proposed-calm"]["controller"] == ocean["controller"]
    for sc in runs.values():
        load(sc)  # every one is a valid scenario


@pytest.mark.slow  # compiles two more loops; CI's smoke runs the whole `uvms reproduce`
def test_the_ocean_section_reports_each_controller_with_and_without_the_environment():
    ocean = {**load(OCEAN_STUDIES[0]).to_dict(), "duration": 0.3}
    results = {OCEAN_STUDIES[0]: uvms.run(ocean)}
    for name, sc in robustness_scenarios(ocean):
        if name.startswith("robust-proposed") or name.startswith("robust-no-tuner"):
            results[name] = uvms.run(sc)
    doc = Document("t")
    ocean_section(
        doc, results, failures={"robust-tdc-calm": "skipped here", "robust-tdc-ocean": "skipped here"}
    )
    md = doc.to_markdown(".")
    assert "Robustness: each controller with and without the environment" in md
    lines = [ln for ln in md.splitlines() if ln.startswith("| TDC + TSM + PID with the fuzzy tuner")]
    assert [ln.split("|")[2].strip() for ln in lines] == ["calm", "ocean"]
    assert "skipped here" in md
    rmse = results[OCEAN_STUDIES[0]].metrics["dofs"]["z"]["rmse_after_transient"]
    assert rmse is None or f"{rmse:.3g}" in md
