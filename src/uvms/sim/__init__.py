"""Sampled-data simulation of a closed loop composed of parts.

- :class:`ClosedLoop` — one part of each kind (plant, reference, sensor, tuner,
  controller, actuator, environment);
- :func:`simulate` — run it for a duration with :class:`SimOptions`;
- :class:`Result` — arrays, metrics and the divergence status of a run;
- the registries of the part kinds this package defines: :data:`REFERENCES`,
  :data:`SENSORS` (with the sensor channels of ``uvms.sim.sensor_channels``),
  :data:`ACTUATORS` (with the thrusters of ``uvms.sim.thrusters``),
  :data:`ENVIRONMENTS` (controllers and tuners are in :mod:`uvms.control`; the ocean is
  ``uvms.ocean``).

A scenario is run by :func:`uvms.run` (:mod:`uvms.runner`).
"""

from uvms.sim.actuator_lag import FirstOrderLag
from uvms.sim.actuators import ACTUATORS, IdealActuator
from uvms.sim.environment import ENVIRONMENTS, NoEnvironment, SineDisturbance
from uvms.sim.plant import Plant
from uvms.sim.references import REFERENCES, ComponentsReference, PaperReference, RowsReference, reference_rows
from uvms.sim.sensor_channels import Channel, ChannelSensor
from uvms.sim.sensors import SENSORS, ExactSensor, GaussianNoise
from uvms.sim.simulator import (
    MAX_PERIODS,
    MAX_RUN_BYTES,
    ClosedLoop,
    Result,
    SimOptions,
    check_run_size,
    simulate,
)
from uvms.sim.thrusters import Thrusters

__all__ = [
    "MAX_PERIODS",
    "MAX_RUN_BYTES",
    "check_run_size",
    "ACTUATORS",
    "ENVIRONMENTS",
    "REFERENCES",
    "SENSORS",
    "Channel",
    "ChannelSensor",
    "ClosedLoop",
    "ComponentsReference",
    "ExactSensor",
    "FirstOrderLag",
    "GaussianNoise",
    "IdealActuator",
    "NoEnvironment",
    "PaperReference",
    "Plant",
    "Result",
    "RowsReference",
    "SimOptions",
    "SineDisturbance",
    "Thrusters",
    "reference_rows",
    "simulate",
]
