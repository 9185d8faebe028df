"""Helpers of the sweep tests: where the stand-in run function is, table comparison."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

HERE = Path(__file__).resolve().parent
#: The stand-in run function and loader, by file path so any worker process can load them.
FAKE_RUN = f"{HERE / '_sweep_fake_run.py'}:run"
FAKE_LOAD = f"{HERE / '_sweep_fake_run.py'}:load"
#: Columns that legitimately differ between two executions of the same spec.
TIMING = ["time", "elapsed"]


def comparable(df: pd.DataFrame) -> pd.DataFrame:
    """The table without wall-clock columns, for bit-for-bit comparisons."""
    return df.drop(columns=[c for c in TIMING if c in df]).reset_index(drop=True)


def stability_spec(**extra) -> dict:
    """A small grid x Monte Carlo spec on the fake plant with a diverging corner."""
    spec = {
        "base": "fake",
        "seed": 11,
        "overrides": {"duration": 10.0},
        "grid": {"controller.L": [0.01, 0.05, 0.2], "controller.M_bar": {"scale": [0.5, 1.0, 4.0]}},
        "random": {"n": 4, "disturbance.amplitude": {"dist": "uniform", "low": 0.0, "high": 1.0}},
    }
    spec.update(extra)
    return spec
