"""Fixtures of the sweep tests."""

from __future__ import annotations

import _sweep_fake_run
import pytest
from _sweep_helpers import FAKE_RUN


@pytest.fixture
def fake():
    """Keyword arguments selecting the stand-in run function and loader."""
    return {"run_fn": FAKE_RUN, "loader": _sweep_fake_run.load}
