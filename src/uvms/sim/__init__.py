"""Sampled-data simulation: the closed loop, :class:`Result` and :func:`run`.

- :func:`run` — a scenario (name, path or dict, with overrides) end to end;
- :func:`simulate` — the loop for any plant and controller objects;
- :class:`Result` — arrays, metrics and the divergence status of a run.
"""

from uvms.sim.run import run
from uvms.sim.simulator import Result, nominal_parameters, simulate

__all__ = ["Result", "run", "simulate", "nominal_parameters"]
