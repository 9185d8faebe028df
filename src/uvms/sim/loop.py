"""The sampled-data closed loop: the one loop of uvms, composed of parts.

One control period ``[t_k, t_k + L)``, ``t_k = k L``, ``k = 0 .. nsteps``::

    sensor_measure(sp, ss, k, t, q, q̇, q_m, q̇_m)           true state -> measurement
    reference_eval(rp, t, q_d, q̇_d, q̈_d)                  reference at t_k
    [NEEDS_MODEL]  M̂(q_m), n̂ = Ĉ + D̂ + ĥ                  the controller's nominal model
    [HAS_TUNER]    tuner_features(tp, ts, k, t, L, q_m, q̇_m, q_d, q̇_d, x)
                   g_i = tuner_kernel(td[i], x[i])        one gain per coordinate
                   (td[0] for every i when the kernel has no state: TUNER_SHARED)
    controller_step(cp, cs, k, t, L, q_m, q̇_m, q_d, q̇_d, q̈_d, M̂, n̂, g, τ)
    actuator_begin(ap, as, k, t, L, q, q̇, τ)              periodic update: e.g. allocation
    environment_begin(ep, es, k, t, L, q, q̇)              periodic update: e.g. wave kinematics
    record every `record_every` samples (with the first entries of the sensor's, the
    actuator's and the environment's states: ``Part.record_columns``)
    plant over the period, τ held (zero-order hold): RK4 with `substeps` steps, and at
    every stage, at time t and s = t − t_k into the period, state (q, q̇):
        p[i] = schedule_i(t)                               the plant's parameter schedules
        actuator_output(ap, as, τ, s, q, q̇, τ_a)           commanded -> delivered force
        environment_force(ep, es, t, s, q, q̇, τ_a)         subtracts the environment's load
        forward_dynamics(q, q̇, τ_a, p, q̈)                 the model kernel
    actuator_commit(ap, as, τ, L)                          the actuator's state at t_k + L

Every stage name above is a module global bound to a part's compiled function.
This file is a real module; :mod:`uvms.sim.compose` imports a private copy of it
per combination of parts (its file name is a hash of this source, of the bound
functions and of everything they call), binds the globals before the first call,
and Numba compiles the copy once and caches it on disk.  A part is added by a new
module and a registry entry; this loop is not edited.

The stage functions of the parts that run at every RK4 stage are declared
``inline="always"`` and read only the arrays they need, so that a combination of
identity parts costs nothing; the flags are compile-time constants.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numba as nb
import numpy as np

from uvms.cache import numba_cache_depends_on
from uvms.sim.expr import eval_program

if TYPE_CHECKING:
    from collections.abc import Callable

# -- stage bindings (set by uvms.sim.compose before the first call) ------------------
#: Whether the controller needs its nominal model ``M̂(q)``, ``n̂(q, q̇)`` every sample.
NEEDS_MODEL = False
#: Whether a tuner computes the gains (otherwise they stay at one).
HAS_TUNER = False
#: Number of features per coordinate the tuner's kernel takes.
TUNER_FEATURES = 1
#: Whether every coordinate's kernel reads the same data (a kernel without state): a
#: constant index into the tuple of kernel data is cheaper than a variable one.
TUNER_SHARED = True
if TYPE_CHECKING:  # module-level numba.njit functions once bound (signatures above)
    reference_eval: Callable[..., None]
    sensor_measure: Callable[..., None]
    tuner_features: Callable[..., None]
    tuner_kernel: Callable[..., float]
    controller_step: Callable[..., None]
    actuator_begin: Callable[..., None]
    actuator_output: Callable[..., None]
    actuator_commit: Callable[..., None]
    environment_begin: Callable[..., None]
    environment_force: Callable[..., None]
    forward_dynamics: Callable[..., None]
    mass_matrix: Callable[..., None]
    coriolis: Callable[..., None]
    drag: Callable[..., None]
    restoring: Callable[..., None]
else:
    reference_eval = None
    sensor_measure = None
    tuner_features = None
    tuner_kernel = None
    controller_step = None
    actuator_begin = None
    actuator_output = None
    actuator_commit = None
    environment_begin = None
    environment_force = None
    forward_dynamics = None
    mass_matrix = None
    coriolis = None
    drag = None
    restoring = None

#: Names a combination must bind (:mod:`uvms.sim.compose` checks them).
STAGES = (
    "reference_eval",
    "sensor_measure",
    "tuner_features",
    "tuner_kernel",
    "controller_step",
    "actuator_begin",
    "actuator_output",
    "actuator_commit",
    "environment_begin",
    "environment_force",
    "forward_dynamics",
    "mass_matrix",
    "coriolis",
    "drag",
    "restoring",
)
FLAGS = ("NEEDS_MODEL", "HAS_TUNER", "TUNER_FEATURES", "TUNER_SHARED")


# the cached code of this module's functions contains the functions they call from these
numba_cache_depends_on(__file__, ("uvms.sim.expr",))


@nb.njit(cache=True)
def accel(
    t: float,
    s: float,
    q: np.ndarray,
    qd: np.ndarray,
    tau: np.ndarray,
    plant: tuple[tuple[np.ndarray, ...], np.ndarray],
    actuator: tuple[tuple[np.ndarray, ...], np.ndarray],
    environment: tuple[tuple[np.ndarray, ...], np.ndarray],
    taue: np.ndarray,
    out: np.ndarray,
) -> None:
    """Plant acceleration at time ``t`` (``s`` into the period) with ``tau`` commanded.

    The same stages as each RK4 stage of :func:`run_chunk`; used from Python by the
    adaptive (verification) integrator.

    Parameters
    ----------
    t, s : float
        Time [s] and time since the start of the control period [s].
    q, qd : ndarray (n,)
        State at which to evaluate.
    tau : ndarray (n,)
        Commanded torque, held over the period.
    plant, actuator, environment : tuple
        ``(params, state)`` of each part; the plant's params are ``(p, schedule
        index, bounds, ops, constants, scratch stack)`` (``uvms.sim.expr``).
    taue : ndarray (n,)
        Scratch: the torque acting on the plant.
    out : ndarray (n,)
        Receives ``q̈``.
    """
    p, sidx, sb, sops, sconst, stack = plant[0]
    for j in range(sidx.shape[0]):
        p[sidx[j]] = eval_program(sops, sconst, sb[j], sb[j + 1], t, stack)
    actuator_output(actuator[0], actuator[1], tau, s, q, qd, taue)
    environment_force(environment[0], environment[1], t, s, q, qd, taue)
    forward_dynamics(q, qd, taue, p, out)


@nb.njit(cache=True)
def run_chunk(
    k0: int,
    k1: int,
    clock: tuple[int, float, int, int, float],
    x: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    plant: tuple[tuple[np.ndarray, ...], np.ndarray],
    p_nom: np.ndarray,
    reference: tuple[tuple[np.ndarray, ...], np.ndarray],
    sensor: tuple[tuple[np.ndarray, ...], np.ndarray],
    tuner: tuple[tuple[np.ndarray, ...], np.ndarray, tuple[Any, ...]],
    controller: tuple[tuple[np.ndarray, ...], np.ndarray],
    actuator: tuple[tuple[np.ndarray, ...], np.ndarray],
    environment: tuple[tuple[np.ndarray, ...], np.ndarray],
    rec: tuple[np.ndarray, ...],
    status: np.ndarray,
) -> int:
    """Advance the closed loop over control samples ``k0 <= k < k1``.

    Parameters
    ----------
    k0, k1 : int
        Samples to run (``k = nsteps`` is the last sample; it is measured and
        recorded but not integrated past).
    clock : tuple
        ``(nsteps, L, substeps, record_every, bound)``.
    x : tuple
        ``(q, qd, tau, gain, kf)``: true state, held torque, gains, tuner output.
    plant : tuple
        ``(params, state)``; ``params = (p, schedule index, bounds, ops, constants,
        scratch stack)``: the runtime parameter vector and its schedules
        (:func:`uvms.sim.expr.pack_schedules`), evaluated at every RK4 stage.
    p_nom : ndarray
        Parameter vector of the controller's nominal model.
    reference, sensor, controller, actuator, environment : tuple
        ``(params, state)`` of each part.
    tuner : tuple
        ``(params, state, kernel_data)`` with one kernel data item per coordinate.
    rec : tuple
        ``(t, q, qd, q_ref, qd_ref, tau, kf, q_meas, qd_meas, tau_applied, sensor,
        actuator, environment)`` record arrays; the last three have one column per
        recorded state entry of their part (possibly none).
    status : ndarray (3,)
        ``[code, time of divergence, records written]``.

    Returns
    -------
    int
        0 running or done, 1 non-finite state or torque, 2 ``|q|`` beyond the bound.
    """
    nsteps, L, substeps, record_every, bound = clock
    q, qd, tau, gain, kf = x
    rp, _rs = reference
    sp, ss = sensor
    tp, ts, td = tuner
    td0 = td[0]  # bound once: taking it from the tuple at every call counts references
    cp, cs = controller
    rec_t, rec_q, rec_qd, rec_qr, rec_qdr, rec_tau, rec_kf, rec_qm, rec_qdm, rec_ta, rec_s, rec_a, rec_e = rec
    n_rs, n_ra, n_re = rec_s.shape[1], rec_a.shape[1], rec_e.shape[1]
    p, sidx, sb, sops, sconst, stack = plant[0]
    nsched = sidx.shape[0]
    ap, as_ = actuator
    ep, es = environment
    n = q.shape[0]
    qm = np.empty(n)
    qdm = np.empty(n)
    qr = np.empty(n)
    qdr = np.empty(n)
    qddr = np.empty(n)
    Mn = np.zeros((n, n))
    nn = np.zeros(n)
    w1 = np.empty(n)
    w2 = np.empty(n)
    w3 = np.empty(n)
    xin = np.zeros((n, TUNER_FEATURES))
    taue = np.empty(n)
    taua = np.empty(n)
    qs = np.empty(n)
    vs = np.empty(n)
    a1 = np.empty(n)
    a2 = np.empty(n)
    a3 = np.empty(n)
    a4 = np.empty(n)
    v1 = np.empty(n)
    v2 = np.empty(n)
    v3 = np.empty(n)
    h = L / substeps
    for k in range(k0, k1):
        t = k * L
        sensor_measure(sp, ss, k, t, q, qd, qm, qdm)
        reference_eval(rp, t, qr, qdr, qddr)
        if NEEDS_MODEL:
            mass_matrix(qm, p_nom, Mn)
            coriolis(qm, qdm, p_nom, w1)
            drag(qm, qdm, p_nom, w2)
            restoring(qm, p_nom, w3)
            for i in range(n):
                nn[i] = w1[i] + w2[i] + w3[i]
        if HAS_TUNER:
            tuner_features(tp, ts, k, t, L, qm, qdm, qr, qdr, xin)
            for i in range(n):
                if TUNER_SHARED:
                    kf[i] = tuner_kernel(td0, xin[i])
                else:
                    kf[i] = tuner_kernel(td[i], xin[i])
                gain[i] = kf[i]
        controller_step(cp, cs, k, t, L, qm, qdm, qr, qdr, qddr, Mn, nn, gain, tau)
        for i in range(n):
            if not math.isfinite(tau[i]):
                status[0] = 1.0
                status[1] = t
                return 1
        actuator_begin(ap, as_, k, t, L, q, qd, tau)
        environment_begin(ep, es, k, t, L, q, qd)
        if k % record_every == 0:
            r = k // record_every
            rec_t[r] = t
            actuator_output(ap, as_, tau, 0.0, q, qd, taua)
            for i in range(n):
                rec_q[r, i] = q[i]
                rec_qd[r, i] = qd[i]
                rec_qr[r, i] = qr[i]
                rec_qdr[r, i] = qdr[i]
                rec_tau[r, i] = tau[i]
                rec_kf[r, i] = kf[i]
                rec_qm[r, i] = qm[i]
                rec_qdm[r, i] = qdm[i]
                rec_ta[r, i] = taua[i]
            for i in range(n_rs):
                rec_s[r, i] = ss[i]
            for i in range(n_ra):
                rec_a[r, i] = as_[i]
            for i in range(n_re):
                rec_e[r, i] = es[i]
            status[2] = r + 1
        if k == nsteps:
            break
        # Plant: classical RK4 over `substeps` sub-steps with tau held (zero-order hold).
        # The plant's right-hand side (what `accel` computes) is written out at each
        # stage rather than called: a call, or an inlined function, that receives a
        # dozen arrays costs more in reference counting than a small plant's arithmetic
        # (measured: 5.3 ms against 10.4 ms for 10 000 periods of the 4-DOF TDC loop).
        for m in range(substeps):
            ts0 = t + m * h
            s0 = m * h
            for j in range(nsched):
                p[sidx[j]] = eval_program(sops, sconst, sb[j], sb[j + 1], ts0, stack)
            actuator_output(ap, as_, tau, s0, q, qd, taue)
            environment_force(ep, es, ts0, s0, q, qd, taue)
            forward_dynamics(q, qd, taue, p, a1)
            for i in range(n):
                v1[i] = qd[i]
                qs[i] = q[i] + 0.5 * h * v1[i]
                vs[i] = qd[i] + 0.5 * h * a1[i]
            for j in range(nsched):
                p[sidx[j]] = eval_program(sops, sconst, sb[j], sb[j + 1], ts0 + 0.5 * h, stack)
            actuator_output(ap, as_, tau, s0 + 0.5 * h, qs, vs, taue)
            environment_force(ep, es, ts0 + 0.5 * h, s0 + 0.5 * h, qs, vs, taue)
            forward_dynamics(qs, vs, taue, p, a2)
            for i in range(n):
                v2[i] = vs[i]
                qs[i] = q[i] + 0.5 * h * v2[i]
                vs[i] = qd[i] + 0.5 * h * a2[i]
            for j in range(nsched):
                p[sidx[j]] = eval_program(sops, sconst, sb[j], sb[j + 1], ts0 + 0.5 * h, stack)
            actuator_output(ap, as_, tau, s0 + 0.5 * h, qs, vs, taue)
            environment_force(ep, es, ts0 + 0.5 * h, s0 + 0.5 * h, qs, vs, taue)
            forward_dynamics(qs, vs, taue, p, a3)
            for i in range(n):
                v3[i] = vs[i]
                qs[i] = q[i] + h * v3[i]
                vs[i] = qd[i] + h * a3[i]
            for j in range(nsched):
                p[sidx[j]] = eval_program(sops, sconst, sb[j], sb[j + 1], ts0 + h, stack)
            actuator_output(ap, as_, tau, s0 + h, qs, vs, taue)
            environment_force(ep, es, ts0 + h, s0 + h, qs, vs, taue)
            forward_dynamics(qs, vs, taue, p, a4)
            for i in range(n):
                q[i] += h / 6.0 * (v1[i] + 2.0 * v2[i] + 2.0 * v3[i] + vs[i])
                qd[i] += h / 6.0 * (a1[i] + 2.0 * a2[i] + 2.0 * a3[i] + a4[i])
        actuator_commit(actuator[0], actuator[1], tau, L)
        for i in range(n):
            if not (math.isfinite(q[i]) and math.isfinite(qd[i])):
                status[0] = 1.0
                status[1] = t + L
                return 1
            if abs(q[i]) > bound:
                status[0] = 2.0
                status[1] = t + L
                return 2
    return 0
