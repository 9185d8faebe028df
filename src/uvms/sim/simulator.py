"""The sampled-data closed loop: plant, zero-order hold, controller at period ``L``.

Timeline of one run (``N = round(duration / L)`` control periods)::

    for k = 0 .. N:
        t_k = k L
        measure (q, q̇) at t_k  (exact, or + Gaussian noise drawn from the seed)
        reference q_d, q̇_d, q̈_d at t_k
        [tuner: gain = k_fuzz(s, ṡ)]         controller: τ_k = step(...)
        record every `record_every` samples
        integrate the plant over [t_k, t_k + L] with τ_k held:
            RK4 with `substeps` steps (default), or solve_ivp (verification)
            parameter schedules and Q_d(t) evaluated at every RK4 stage

The RK4 path runs in one compiled function per combination of plant, controller
and tuner (:mod:`uvms.sim.codegen`); it allocates only once per call.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from uvms.analysis.metrics import compute_metrics, flatten
from uvms.control.base import Controller
from uvms.errors import ConfigError
from uvms.sim.codegen import loop_module
from uvms.sim.expr import STACK, compile_expression, pack_schedules

#: Names of plant parameters that the "rigid" nominal model zeroes (hydrodynamic terms).
HYDRO_PREFIXES = ("E", "F", "A")
HYDRO_NAMES = ("rho", "c_d", "cd_d", "cd_l", "d_t", "d1", "d2")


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
        True state, reference and the torque held from each sample to the next.
    k_fuzz : ndarray (K, n)
        Fuzzy gains (NaN without a fuzzy tuner).
    metrics : dict
        See :func:`uvms.analysis.metrics.compute_metrics`.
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
    metrics: dict
    diverged: bool
    diverged_at: float | None
    message: str
    scenario: dict
    elapsed: float

    @property
    def e(self) -> np.ndarray:
        """Tracking error ``q_d − q`` (Eq. 19), shape (K, n)."""
        return self.q_ref - self.q

    def flat_metrics(self) -> dict[str, float | bool | None]:
        """Metrics as one flat dict, ``{"rmse_x": ..., "diverged": ...}`` (for sweeps)."""
        return flatten(self.metrics)


def nominal_parameters(plant: Any, kind: str) -> np.ndarray:
    """Parameter vector of the controller's nominal model.

    Parameters
    ----------
    plant : Model
        The plant.
    kind : {"full", "rigid"}
        ``"full"``: the plant's parameters (without schedules); ``"rigid"``:
        added mass (``E*`` of the 4-DOF model, ``A*`` of the 8-DOF model), drag
        (``F*``, ``c_d``, ``cd_*``, ``d_t``, ``d1``, ``d2``) and buoyancy (``rho``)
        set to zero, keeping the rigid-body inertia (``I_v``, ``I_x``… are
        runtime parameters evaluated from Eq. 3 before this).

    Returns
    -------
    ndarray
    """
    p = np.array(plant.p, dtype=np.float64)
    if kind == "rigid":
        for i, name in enumerate(plant.param_names):
            if name in HYDRO_NAMES or (name[:1] in HYDRO_PREFIXES and name[1:].isdigit()):
                p[i] = 0.0
    return p


def _rows(field: str, value: Any, n: int, width: int) -> np.ndarray:
    arr = np.ascontiguousarray(value, dtype=np.float64)
    if arr.shape != (n, width):
        raise ConfigError(field, f"must have shape ({n}, {width}), got {arr.shape}")
    return arr


def simulate(plant: Any, controller: Controller, *, duration: float, reference: Any,
             disturbance: Any = None, schedules: dict[str, str] | None = None,
             q0: Sequence[float] | None = None, qd0: Sequence[float] | None = None,
             noise_std: tuple[Any, Any] | None = None, seed: int = 0, substeps: int = 4,
             record_every: int = 1, integrator: str = "rk4", rtol: float = 1e-10,
             atol: float = 1e-12, bound: float = 1e3, transient: float = 0.0,
             settling_band: float | Sequence[float] = 0.02,
             progress: Callable[[int, int], None] | None = None,
             scenario: dict | None = None) -> Result:
    """Simulate the sampled-data closed loop of ``plant`` and ``controller``.

    Parameters
    ----------
    plant : Model
        ``kernels``, ``p``, ``n``, ``names``, ``param_names``, ``param_index``
        (a :class:`uvms.model.Model` or anything shaped like it).
    controller : Controller
        Discrete controller (possibly wrapped by a tuner) with period ``L``.
    duration : float
        Simulated time [s]; ``N = round(duration / L)`` periods.
    reference : array (n, 6)
        Rows ``(c, A, ω, ϕ, B, T)`` of :func:`uvms.sim.helpers.reference`.
    disturbance : array (n, 3), optional
        Rows ``(a, f [Hz], ϕ)`` of ``Q_d = a sin(2π f t + ϕ)`` (Eq. 36).
    schedules : dict, optional
        Runtime parameter name -> expression in ``t`` (plant only).
    q0, qd0 : sequence, optional
        Initial state (zeros).
    noise_std : (q_std, qd_std), optional
        Standard deviations of Gaussian measurement noise (per coordinate or scalar).
    seed : int
        Seed of the noise.
    substeps : int
        RK4 steps per control period.
    record_every : int
        Record one control sample in ``record_every``.
    integrator : {"rk4", "adaptive"}
        ``"adaptive"`` integrates each held period with ``scipy.integrate.solve_ivp``
        (DOP853) in Python, for verification.
    rtol, atol : float
        Tolerances of the adaptive integrator.
    bound : float
        ``|q_i| > bound`` counts as divergence.
    transient : float
        Start of the "after transient" metrics [s].
    settling_band : float or sequence
        Band of the settling time.
    progress : callable, optional
        ``progress(done, total)`` called after each chunk of control samples.
    scenario : dict, optional
        Stored in the result.

    Returns
    -------
    Result
    """
    n = plant.n
    L = float(controller.L)
    nsteps = int(round(duration / L))
    if nsteps < 1:
        raise ConfigError("duration", f"shorter than one control period ({L:g} s)")
    ref = _rows("reference", reference, n, 6)
    dist = np.zeros((n, 3)) if disturbance is None else _rows("disturbance", disturbance, n, 3)
    items = []
    for name, text in (schedules or {}).items():
        ops, consts = compile_expression(text, f"plant.schedule.{name}")
        items.append((plant.param_index(name), ops, consts))
    sidx, sb, sops, sconst = pack_schedules(items)

    q = np.zeros(n) if q0 is None else np.array(q0, dtype=np.float64)
    qd = np.zeros(n) if qd0 is None else np.array(qd0, dtype=np.float64)
    p_work = np.array(plant.p, dtype=np.float64)
    p_nom = nominal_parameters(plant, controller.nominal)

    cp = controller.pack(n)
    cs = np.zeros(controller.state_size(n))
    tuner = controller.tuner_parts()
    if tuner is not None:
        tp = tuner.tuner_pack(n)
        ts = np.zeros(tuner.tuner_state_size(n))
        fis = tuner.compiled_fis()
        if hasattr(fis, "reset"):
            fis.reset()  # the kernel's no-fire "hold" state must not leak between runs
        fis_fn, fis_data = fis.fn, fis.data
    else:
        tp, ts, fis_fn, fis_data = (np.zeros(1),), np.zeros(1), None, (np.zeros(1),)
    if noise_std is not None and (np.any(np.asarray(noise_std[0]) > 0)
                                  or np.any(np.asarray(noise_std[1]) > 0)):
        rng = np.random.default_rng(seed)
        std = np.concatenate([np.broadcast_to(np.asarray(noise_std[0], float), (n,)),
                              np.broadcast_to(np.asarray(noise_std[1], float), (n,))])
        noise = rng.standard_normal((nsteps + 1, 2 * n)) * std
    else:
        noise = np.zeros((0, 2 * n))

    K = nsteps // record_every + 1
    rec = {k: np.full((K, n), np.nan) for k in ("q", "qd", "qr", "qdr", "tau", "kf")}
    rec_t = np.full(K, np.nan)
    tau = np.zeros(n)
    gain = np.ones(n)
    kf = np.full(n, np.nan)
    status = np.zeros(3)
    kern = plant.kernels
    fns = {"_fd": kern.forward_dynamics, "_ctrl": controller.step_function(),
           "_mass": None, "_cor": None, "_drag": None, "_rest": None, "_tin": None,
           "_fis": None}
    if controller.needs_model:
        fns.update(_mass=kern.mass_matrix, _cor=kern.coriolis, _drag=kern.drag,
                   _rest=kern.restoring)
    if tuner is not None:
        fns.update(_tin=tuner.inputs_function(), _fis=fis_fn)
    mod = loop_module(fns, controller.needs_model, tuner is not None)
    args_tail = (p_work, p_nom, sidx, sb, sops, sconst, ref, dist, cp, cs, tp, ts, fis_data,
                 noise, rec_t, rec["q"], rec["qd"], rec["qr"], rec["qdr"], rec["tau"],
                 rec["kf"])

    # An empty call resolves the argument types and loads the compiled code (from
    # Numba's cache in a fresh process) before the clock starts: `elapsed` is the loop.
    mod.sim_chunk(0, 0, nsteps, L, int(substeps), int(record_every), float(bound), q, qd, tau,
                  gain, kf, status, *args_tail)
    t0 = time.perf_counter()
    code = 0
    if integrator == "rk4":
        chunk = nsteps + 1 if progress is None else max(1, (nsteps + 1) // 100)
        k = 0
        while k <= nsteps and code == 0:
            k1 = min(nsteps + 1, k + chunk)
            code = mod.sim_chunk(k, k1, nsteps, L, int(substeps), int(record_every),
                                 float(bound), q, qd, tau, gain, kf, status, *args_tail)
            k = k1
            if progress is not None:
                progress(min(k, nsteps + 1), nsteps + 1)
    elif integrator == "adaptive":
        code = _adaptive(mod, plant, controller, tuner, nsteps, L, int(record_every),
                         float(bound), q, qd, tau, gain, kf, status, fis_fn, args_tail,
                         rtol, atol, progress)
    else:
        raise ConfigError("sim.integrator", f"unknown integrator {integrator!r}",
                          "rk4, adaptive")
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
    t_rec = rec_t[:kept].copy()
    out = {k: v[:kept].copy() for k, v in rec.items()}
    metrics = compute_metrics(t_rec, out["q"], out["qr"], out["tau"], plant.names,
                              transient=transient, period=L * record_every,
                              band=settling_band, diverged=diverged, diverged_at=diverged_at)
    return Result(names=tuple(plant.names), t=t_rec, q=out["q"], qd=out["qd"],
                  q_ref=out["qr"], qd_ref=out["qdr"], tau=out["tau"], k_fuzz=out["kf"],
                  metrics=metrics, diverged=diverged, diverged_at=diverged_at,
                  message=message, scenario=dict(scenario or {}), elapsed=elapsed)


def _adaptive(mod: Any, plant: Any, controller: Controller, tuner: Any, nsteps: int,
              L: float, record_every: int, bound: float, q: np.ndarray, qd: np.ndarray,
              tau: np.ndarray, gain: np.ndarray, kf: np.ndarray, status: np.ndarray,
              fis_fn: Any, args_tail: tuple, rtol: float, atol: float,
              progress: Callable[[int, int], None] | None) -> int:
    """Verification path: the controller part of the compiled loop, the plant by solve_ivp."""
    from scipy.integrate import solve_ivp

    (p_work, p_nom, sidx, sb, sops, sconst, ref, dist, cp, cs, tp, ts, fis_data, noise,
     rec_t, rq, rqd, rqr, rqdr, rtau, rkf) = args_tail
    n = q.shape[0]
    stack = np.empty(STACK)
    taue = np.empty(n)
    acc = np.empty(n)

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        mod.accel(t, y[:n].copy(), y[n:].copy(), tau, p_work, sidx, sb, sops, sconst, stack,
                  dist, taue, acc)
        return np.concatenate([y[n:], acc])

    for k in range(nsteps + 1):
        # One control sample by the compiled loop itself (k0 = k, k1 = k + 1, no plant step
        # because k == nsteps is passed as the last sample).
        qk, qdk = q.copy(), qd.copy()
        code = mod.sim_chunk(k, k + 1, k, L, 1, record_every, bound, q, qd, tau, gain, kf,
                             status, *args_tail)
        if code != 0:
            return code
        if k == nsteps:
            break
        sol = solve_ivp(rhs, (k * L, (k + 1) * L), np.concatenate([qk, qdk]),
                        method="DOP853", rtol=rtol, atol=atol)
        q[:] = sol.y[:n, -1]
        qd[:] = sol.y[n:, -1]
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd))):
            status[0], status[1] = 1.0, (k + 1) * L
            return 1
        if np.any(np.abs(q) > bound):
            status[0], status[1] = 2.0, (k + 1) * L
            return 2
        if progress is not None and k % max(1, nsteps // 100) == 0:
            progress(k + 1, nsteps + 1)
    return 0


__all__ = ["Result", "simulate", "nominal_parameters"]
