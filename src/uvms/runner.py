"""``uvms.run(scenario, overrides) -> Result``: a scenario end to end, no file I/O, no plots."""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from uvms.scenarios import Scenario, load
from uvms.sim import Result, simulate

__all__ = ["run"]


def run(
    scenario: str | os.PathLike[str] | Mapping[str, Any] | Scenario,
    overrides: Mapping[str, Any] | Sequence[str] | None = None,
    *,
    progress: Callable[[int, int], None] | None = None,
) -> Result:
    """Run one scenario and return its :class:`~uvms.sim.Result` (no file I/O, no plots).

    Parameters
    ----------
    scenario : str, path, dict or Scenario
        A shipped name (``"paper-fig10"``), a TOML path, a dict, or a scenario
        already loaded by :func:`uvms.scenarios.load` (used as it is: it is not
        loaded or validated again).
    overrides : mapping or sequence of "key=value", optional
        E.g. ``{"controller.L": 0.007}`` or ``["controller.L=0.007"]``.
    progress : callable, optional
        ``progress(done, total)`` called about 100 times during the run.

    Returns
    -------
    Result
        Divergence is reported in the result (``diverged``), never raised.
    """
    sc = load(scenario, overrides)
    setup = sc.setup
    return simulate(
        setup.system,
        setup.duration,
        q0=setup.q0,
        qd0=setup.qd0,
        options=setup.options,
        progress=progress,
        scenario=sc.to_dict(),
    )
