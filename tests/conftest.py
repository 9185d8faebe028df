"""Suite-wide ordering: the fuzz tests run last.

Their cases call every command, so on a fresh checkout the first of them would pay the
one-time Numba compilation of kernels the concern's own suites compile anyway (70 s
of fuzzy kernels on the 2-core CI machine); run last, they measure their own cost.
"""

from __future__ import annotations

import pytest


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Move tests marked ``fuzz`` to the end, keeping the order within each group."""
    items.sort(key=lambda item: item.get_closest_marker("fuzz") is not None)
