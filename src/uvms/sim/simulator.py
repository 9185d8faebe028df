"""The simulator: a composed closed loop run over time, and its :class:`Result`.

A :class:`ClosedLoop` names one part of each kind (:mod:`uvms.parts`); the
simulator owns time: it fixes the control period ``L`` from the controller,
the number of periods ``N = round(duration / L)``, the RK4 sub-steps and the
recording rate (:class:`SimOptions`), packs every part for the run, binds the
parts' compiled functions to the loop (:mod:`uvms.sim.compose`) and runs it
(``uvms.sim.loop``, whose docstring gives the timeline of one period).

With ``integrator = "adaptive"`` the controller side runs in the same compiled
loop one sample at a time and the plant is integrated over each held period by
``scipy.integrate.solve_ivp`` (DOP853), for verification.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from uvms.control.base import Controller
from uvms.errors import ConfigError
from uvms.metrics import compute_metrics, flatten
from uvms.parts import BuildContext, Part
from uvms.sim.actuators import IdealActuator
from uvms.sim.compose import bind, no_features, no_kernel
from uvms.sim.environment import NoEnvironment, SineDisturbance
from uvms.sim.plant import Plant
from uvms.sim.references import PaperReference, RowsReference
from uvms.sim.sensors import ExactSensor
from uvms.validation import POSITIVE, Range, Spec

if TYPE_CHECKING:
    from uvms.control.tuner import Tuner

__all__ = ["MAX_PERIODS", "MAX_RUN_BYTES", "ClosedLoop", "Result", "SimOptions", "check_run_size", "simulate"]

INTEGRATORS = ("rk4", "adaptive")

#: Most control periods one run may have (a period costs about a microsecond of loop).
MAX_PERIODS = 10**9
#: Most memory the records (and pre-drawn noise) of one run may take [bytes]; docs/cli.md.
MAX_RUN_BYTES = 2 * 1024**3


def check_run_size(
    n: int,
    L: float,
    duration: float,
    record_every: int,
    noisy: bool = False,
    extra_columns: int = 0,
    draw_bytes: int = 0,
) -> int:
    """Refuse a run whose periods or records exceed the documented limits; return its periods.

    Parameters
    ----------
    n : int
        Number of coordinates.
    L : float
        Control period [s].
    duration : float
        Simulated time [s].
    record_every : int
        Recording decimation.
    noisy : bool
        Whether measurement noise is drawn for every period before the run.
    extra_columns : int
        Recorded state entries of the parts (``Part.record_columns``).
    draw_bytes : int
        Bytes the parts draw before the run besides the noise (a current's series, ...).

    Returns
    -------
    int
        ``N = round(duration / L)``.

    Raises
    ------
    ConfigError
        Naming ``duration``, with what the run would need and what to change.
    """
    periods = duration / L
    if not periods < MAX_PERIODS + 0.5:
        raise ConfigError(
            "duration",
            f"{duration:g} s at controller.L = {L:g} s is {periods:.3g} control periods",
            f"at most {MAX_PERIODS:.0e} periods: a shorter duration or a longer controller.L",
        )
    nsteps = int(round(periods))
    records = nsteps // record_every + 1
    need = records * 8 * (1 + 9 * n + extra_columns) + (8 * 2 * n * (nsteps + 1) if noisy else 0) + draw_bytes
    if need > MAX_RUN_BYTES:
        gib = need / 1024**3
        raise ConfigError(
            "duration",
            f"the run would hold {records} records of {n} coordinates"
            f"{' and its noise draws' if noisy else ''} ({gib:.1f} GiB)",
            f"at most {MAX_RUN_BYTES / 1024**3:g} GiB: raise sim.record_every or shorten the duration",
        )
    return nsteps


@dataclasses.dataclass
class Result:
    """Outcome of one run (the Simulation contract of docs/architecture.md).

    Parameters
    ----------
    names : tuple of str
        Coordinate names.
    t : ndarray (K,)
        Recorded sample times [s].
    q, qd, q_ref, qd_ref, tau : ndarray (K, n)
        True state, reference and the commanded torque held from each sample to the next.
    k_fuzz : ndarray (K, n)
        Tuner gains (NaN without a tuner).
    q_meas, qd_meas : ndarray (K, n)
        What the controller measured at each sample (equal to ``q``, ``qd`` with exact sensors).
    tau_applied : ndarray (K, n)
        The generalized force the actuators delivered at each sample (equal to ``tau`` with
        ideal actuators).
    signals : dict of str to ndarray (K,)
        The parts' recorded state entries, ``"<kind>.<column>"`` (``Part.record_columns``):
        thrust commands and delivered thrusts, the wave elevation and the current at the
        vehicle, ...
    metrics : dict
        See :func:`uvms.metrics.compute_metrics`.
    diverged : bool
        Whether the run stopped early on a non-finite or runaway state.
    diverged_at : float or None
        Time of the divergence [s].
    message : str
        Human-readable outcome.
    scenario : dict
        The resolved scenario (empty for :func:`simulate` called directly).
    elapsed : float
        Seconds spent in the simulation loop.
    """

    names: tuple[str, ...]
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    q_ref: np.ndarray
    qd_ref: np.ndarray
    tau: np.ndarray
    k_fuzz: np.ndarray
    metrics: dict[str, Any]
    diverged: bool
    diverged_at: float | None
    message: str
    scenario: dict[str, Any]
    elapsed: float
    q_meas: np.ndarray | None = None
    qd_meas: np.ndarray | None = None
    tau_applied: np.ndarray | None = None
    signals: dict[str, np.ndarray] = dataclasses.field(default_factory=dict)

    @property
    def e(self) -> np.ndarray:
        """Tracking error ``q_d − q`` (Eq. 19), shape (K, n)."""
        e: np.ndarray = self.q_ref - self.q
        return e

    def flat_metrics(self) -> dict[str, float | bool | None]:
        """Metrics as one flat dict, ``{"rmse_x": ..., "diverged": ...}`` (for sweeps).

        Returns
        -------
        dict
        """
        return flatten(self.metrics)


#: The seed of a run's random draws.
SEED = Range(kind="int", low=0, high=2**63 - 1, why="a seed of numpy's Generator (int64)")
#: The keys of a scenario's ``[sim]`` table: what :class:`SimOptions` checks them with.
SIM_SPECS: dict[str, Spec] = {
    "substeps": Spec(
        "number", Range(kind="int", low=1, high=1000), default=4, doc="RK4 steps per control period"
    ),
    "record_every": Spec(
        "number",
        Range(kind="int", low=1, high=MAX_PERIODS, why="no run has more periods (int64 in the loop)"),
        default=1,
        doc="record one control sample in record_every",
    ),
    "integrator": Spec(
        "choice", choices=INTEGRATORS, default="rk4", doc="fixed-step RK4, or DOP853 over each held period"
    ),
    "rtol": Spec(
        "number", Range(low=0.0, low_open=True, high=1.0), default=1e-10, doc="relative tolerance (adaptive)"
    ),
    "atol": Spec("number", Range(low=0.0, low_open=True), default=1e-12, doc="absolute tolerance (adaptive)"),
    "divergence_bound": Spec(
        "number",
        Range(low=0.0, low_open=True, unit="m or rad"),
        default=1000.0,
        doc="|q_i| beyond this is divergence",
    ),
}
#: The keys of a scenario's ``[metrics]`` table.
METRIC_SPECS: dict[str, Spec] = {
    "transient": Spec(
        "number",
        Range(low=0.0, unit="s", why="beyond the duration: no after-transient metrics"),
        default=5.0,
        doc="start of the after-transient metrics",
    ),
    "settling_band": Spec(
        "per_dof",
        POSITIVE,
        default=0.02,
        doc="band of the settling time: |e| within it, in the coordinate's unit (m or rad)",
    ),
}


@dataclasses.dataclass(frozen=True)
class SimOptions:
    """How the simulator advances and records a run, and how it scores it.

    Parameters
    ----------
    substeps : int
        RK4 steps per control period (1 … 1000).
    record_every : int
        Record one control sample in ``record_every`` (≥ 1).
    integrator : {"rk4", "adaptive"}
        ``"adaptive"``: ``solve_ivp`` (DOP853) over each held period, for verification.
    rtol, atol : float
        Tolerances of the adaptive integrator.
    divergence_bound : float
        ``|q_i| > divergence_bound`` counts as divergence.
    transient : float
        Start of the "after transient" metrics [s].
    settling_band : float or tuple of float
        Band of the settling time: ``|e|`` stays within it, in the coordinate's unit (m or rad).
    seed : int
        Seed of the run's random draws (sensor noise).
    """

    substeps: int = 4
    record_every: int = 1
    integrator: str = "rk4"
    rtol: float = 1e-10
    atol: float = 1e-12
    divergence_bound: float = 1e3
    transient: float = 0.0
    settling_band: float | tuple[float, ...] = 0.02
    seed: int = 0

    def __post_init__(self) -> None:
        # The one check of these values: the scenario's [sim] table is validated here too.
        set_ = object.__setattr__
        for key, spec in SIM_SPECS.items():
            set_(self, key, spec.check(f"sim.{key}", getattr(self, key)))
        set_(self, "transient", METRIC_SPECS["transient"].check("metrics.transient", self.transient))
        set_(self, "seed", SEED.check("seed", self.seed))


@dataclasses.dataclass(frozen=True)
class ClosedLoop:
    """One part of each kind, composed into a sampled-data closed loop.

    Parameters
    ----------
    plant : Plant or Model
        The plant (a model is wrapped in a :class:`~uvms.sim.plant.Plant` without schedules).
    controller : Controller
        The discrete controller; its period ``L`` is the loop's.
    reference : Part or array (n, 6)
        Default: the paper's references; an array gives the rows of
        ``uvms.sim.references.reference_eval``.
    tuner : Tuner, optional
        Computes the controller's gains each sample (the controller must be tunable).
    sensor : Part
        Default: exact measurement.
    actuator : Part
        Default: ideal (applied = commanded torque).
    environment : Part or array (n, 3)
        Default: none; an array gives the rows ``(a, f, ϕ)`` of a sine disturbance.
    """

    plant: Any
    controller: Controller
    reference: Any = None
    tuner: Tuner | None = None
    sensor: Part = dataclasses.field(default_factory=ExactSensor)
    actuator: Part = dataclasses.field(default_factory=IdealActuator)
    environment: Any = dataclasses.field(default_factory=NoEnvironment)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if not isinstance(self.plant, Plant):
            set_(self, "plant", Plant(model=self.plant))
        if self.reference is None:
            set_(self, "reference", PaperReference())
        elif not isinstance(self.reference, Part):
            set_(self, "reference", RowsReference(table=np.asarray(self.reference, float)))
        if self.environment is None:
            set_(self, "environment", NoEnvironment())
        elif not isinstance(self.environment, Part):
            rows = np.asarray(self.environment, dtype=float)
            if rows.ndim != 2 or rows.shape[1] != 3:
                raise ConfigError("disturbance", f"must have shape (n, 3), got {rows.shape}")
            set_(
                self, "environment", SineDisturbance(tuple(rows[:, 0]), tuple(rows[:, 1]), tuple(rows[:, 2]))
            )
        if not isinstance(self.controller, Controller):
            raise ConfigError("controller", f"must be a Controller, got {type(self.controller).__name__}")
        if self.tuner is not None and not self.controller.tunable:
            raise ConfigError(
                "controller.tuner", f"controller {self.controller.type_name!r} has no gains to tune"
            )
        for kind in ("reference", "sensor", "actuator", "environment"):
            part = getattr(self, kind)
            if getattr(part, "kind", None) != kind:
                raise ConfigError(kind, f"{type(part).__name__} is not a {kind} part")
        if self.tuner is not None and getattr(self.tuner, "kind", None) != "tuner":
            raise ConfigError("controller.tuner", f"{type(self.tuner).__name__} is not a tuner")

    @property
    def n(self) -> int:
        """Number of generalized coordinates."""
        n: int = self.plant.n
        return n

    def functions(self) -> dict[str, Callable[..., Any]]:
        """Every stage of the loop bound to this combination's compiled functions.

        Returns
        -------
        dict of str to numba dispatcher
        """
        fns: dict[str, Callable[..., Any]] = {"tuner_features": no_features, "tuner_kernel": no_kernel}
        for part in (
            self.plant,
            self.reference,
            self.sensor,
            self.tuner,
            self.controller,
            self.actuator,
            self.environment,
        ):
            if part is not None:
                fns.update(part.functions())
        return fns

    def flags(self) -> dict[str, Any]:
        """The loop's compile-time flags for this combination.

        Returns
        -------
        dict
        """
        return {
            "NEEDS_MODEL": bool(self.controller.needs_model),
            "HAS_TUNER": self.tuner is not None,
            "TUNER_FEATURES": int(getattr(self.tuner, "features", 1)),
            "TUNER_SHARED": self.tuner is None or not self.tuner.kernel_state,
        }

    def compiled(self) -> Any:
        """The bound loop module (compiled on its first call, then cached on disk).

        Returns
        -------
        module
        """
        return bind(self.functions(), self.flags())


def _state(part: Part, ctx: BuildContext) -> tuple[tuple[np.ndarray, ...], np.ndarray]:
    return part.pack(ctx), part.initial_state(ctx)


def simulate(
    system: ClosedLoop,
    duration: float,
    *,
    q0: Sequence[float] | None = None,
    qd0: Sequence[float] | None = None,
    options: SimOptions | None = None,
    progress: Callable[[int, int], None] | None = None,
    scenario: dict[str, Any] | None = None,
) -> Result:
    """Simulate a closed loop for ``duration`` seconds.

    Parameters
    ----------
    system : ClosedLoop
        The composed parts.
    duration : float
        Simulated time [s]; ``N = round(duration / L)`` control periods.
    q0, qd0 : sequence, optional
        Initial state (zeros).
    options : SimOptions, optional
        Integration, recording and metrics settings (defaults of :class:`SimOptions`).
    progress : callable, optional
        ``progress(done, total)`` in control samples, called about 100 times.
    scenario : dict, optional
        Stored in the result.

    Returns
    -------
    Result
        Divergence is a result (``diverged``), never an exception.
    """
    opt = options or SimOptions()
    n = system.n
    L = float(system.controller.L)
    nsteps = check_run_size(
        n, L, float(duration), int(opt.record_every), noisy=getattr(system.sensor, "draws_noise", False)
    )
    if nsteps < 1:
        raise ConfigError("duration", f"shorter than one control period ({L:g} s)")
    system.plant.check_schedules(float(duration), L, int(opt.substeps))
    ctx = BuildContext(
        n=n,
        names=tuple(system.plant.names),
        L=L,
        nsteps=nsteps,
        seed=int(opt.seed),
        model=system.plant.model,
        substeps=int(opt.substeps),
    )
    kinds = ("sensor", "actuator", "environment")
    columns = {kind: tuple(getattr(system, kind).record_columns(ctx)) for kind in kinds}
    draws = sum(int(getattr(getattr(system, kind), "draw_bytes", lambda c: 0)(ctx)) for kind in kinds)
    check_run_size(
        n,
        L,
        float(duration),
        int(opt.record_every),
        noisy=getattr(system.sensor, "draws_noise", False),
        extra_columns=sum(len(c) for c in columns.values()),
        draw_bytes=draws,
    )
    q = np.zeros(n) if q0 is None else np.array(q0, dtype=np.float64)
    qd = np.zeros(n) if qd0 is None else np.array(qd0, dtype=np.float64)
    if q.shape != (n,) or qd.shape != (n,):
        raise ConfigError("plant.q0", f"initial state must have {n} entries")
    plant = _state(system.plant, ctx)
    p_nom = system.plant.nominal_parameters(system.controller.nominal)
    controller = _state(system.controller, ctx)
    tuner: tuple[tuple[np.ndarray, ...], np.ndarray, tuple[Any, ...]]
    if system.tuner is not None:
        tp, ts = _state(system.tuner, ctx)
        tuner = (tp, ts, system.tuner.kernel_data(ctx))
    else:
        tuner = ((np.zeros(1),), np.zeros(1), (np.zeros(1),) * n)
    parts = dict(
        reference=_state(system.reference, ctx),
        sensor=_state(system.sensor, ctx),
        actuator=_state(system.actuator, ctx),
        environment=_state(system.environment, ctx),
    )
    K = nsteps // opt.record_every + 1
    rec = (
        np.full(K, np.nan),
        *(np.full((K, n), np.nan) for _ in range(9)),
        *(np.full((K, len(columns[kind])), np.nan) for kind in kinds),
    )
    tau = np.zeros(n)
    gain = np.ones(n)
    kf = np.full(n, np.nan)
    status = np.zeros(3)
    x = (q, qd, tau, gain, kf)
    mod = system.compiled()
    bound = float(opt.divergence_bound)

    def chunk(k0: int, k1: int, last: int, substeps: int) -> int:
        clock = (last, L, substeps, int(opt.record_every), bound)
        return int(
            mod.run_chunk(
                k0,
                k1,
                clock,
                x,
                plant,
                p_nom,
                parts["reference"],
                parts["sensor"],
                tuner,
                controller,
                parts["actuator"],
                parts["environment"],
                rec,
                status,
            )
        )

    # An empty call resolves the argument types and loads the compiled code (from
    # Numba's cache in a fresh process) before the clock starts: `elapsed` is the loop.
    chunk(0, 0, nsteps, int(opt.substeps))
    t0 = time.perf_counter()
    code = 0
    if opt.integrator == "rk4":
        step = nsteps + 1 if progress is None else max(1, (nsteps + 1) // 100)
        k = 0
        while k <= nsteps and code == 0:
            k1 = min(nsteps + 1, k + step)
            code = chunk(k, k1, nsteps, int(opt.substeps))
            k = k1
            if progress is not None:
                progress(min(k, nsteps + 1), nsteps + 1)
    else:
        code = _adaptive(mod, chunk, nsteps, L, x, plant, parts, status, bound, opt, progress)
    elapsed = time.perf_counter() - t0

    kept = int(status[2])
    diverged = code != 0
    diverged_at = float(status[1]) if diverged else None
    if code == 1:
        message = f"diverged: non-finite state or torque at t = {diverged_at:.4g} s"
    elif code == 2:
        message = f"diverged: |q| exceeded {bound:g} at t = {diverged_at:.4g} s"
    else:
        message = f"completed {duration:g} s ({nsteps} control periods of {L:g} s)"
    t_rec = rec[0][:kept].copy()
    out = [r[:kept].copy() for r in rec[1:]]
    signals = {
        f"{kind}.{col}": out[9 + j][:, c].copy()
        for j, kind in enumerate(kinds)
        for c, col in enumerate(columns[kind])
    }
    names = tuple(system.plant.names)
    band = opt.settling_band
    metrics = compute_metrics(
        t_rec,
        out[0],
        out[2],
        out[4],
        names,
        transient=opt.transient,
        period=L * opt.record_every,
        band=list(band) if isinstance(band, tuple) else band,
        diverged=diverged,
        diverged_at=diverged_at,
    )
    # the fraction of the recorded samples at which an actuator saturated (a part that
    # records a "saturated" column: the thrusters' allocation)
    if "actuator.saturated" in signals:
        flag = signals["actuator.saturated"]
        metrics["saturated_fraction"] = float(np.mean(flag > 0.5)) if flag.size else 0.0
    return Result(
        names=names,
        t=t_rec,
        q=out[0],
        qd=out[1],
        q_ref=out[2],
        qd_ref=out[3],
        tau=out[4],
        k_fuzz=out[5],
        metrics=metrics,
        diverged=diverged,
        diverged_at=diverged_at,
        message=message,
        scenario=dict(scenario or {}),
        elapsed=elapsed,
        q_meas=out[6],
        qd_meas=out[7],
        tau_applied=out[8],
        signals=signals,
    )


def _adaptive(
    mod: Any,
    chunk: Callable[[int, int, int, int], int],
    nsteps: int,
    L: float,
    x: tuple[np.ndarray, ...],
    plant: tuple[tuple[np.ndarray, ...], np.ndarray],
    parts: dict[str, tuple[tuple[np.ndarray, ...], np.ndarray]],
    status: np.ndarray,
    bound: float,
    opt: SimOptions,
    progress: Callable[[int, int], None] | None,
) -> int:
    """Verification path: the controller side in the compiled loop, the plant by solve_ivp."""
    from scipy.integrate import solve_ivp

    q, qd, tau = x[0], x[1], x[2]
    n = q.shape[0]
    taue = np.empty(n)
    acc = np.empty(n)
    actuator, environment = parts["actuator"], parts["environment"]
    t_start = [0.0]

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        mod.accel(t, t - t_start[0], y[:n].copy(), y[n:].copy(), tau, plant, actuator, environment, taue, acc)
        return np.concatenate([y[n:], acc])

    for k in range(nsteps + 1):
        # One control sample by the compiled loop itself: passing k as the last sample
        # measures, controls and records without a plant step.
        qk, qdk = q.copy(), qd.copy()
        code = chunk(k, k + 1, k, 1)
        if code != 0:
            return code
        if k == nsteps:
            break
        t_start[0] = k * L
        sol = solve_ivp(
            rhs,
            (k * L, (k + 1) * L),
            np.concatenate([qk, qdk]),
            method="DOP853",
            rtol=opt.rtol,
            atol=opt.atol,
        )
        q[:] = sol.y[:n, -1]
        qd[:] = sol.y[n:, -1]
        mod.actuator_commit(actuator[0], actuator[1], tau, L)
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd))):
            status[0], status[1] = 1.0, (k + 1) * L
            return 1
        if np.any(np.abs(q) > bound):
            status[0], status[1] = 2.0, (k + 1) * L
            return 2
        if progress is not None and k % max(1, nsteps // 100) == 0:
            progress(k + 1, nsteps + 1)
    return 0
