"""The ``"ocean"`` environment part: a current and waves acting on the vehicle and the arm.

Scenario tables (docs/environment.md)::

    [current]          uvms.ocean.current: constant or Gauss–Markov, with a depth profile
    [waves]            regular Airy waves or an irregular sea (JONSWAP, Pierson–Moskowitz)
    [morison]          coefficients for strips without their own (the paper 4-DOF's link)
    [disturbance]      the paper's Q_d (Eq. 36), kept and added when given

The water's velocity at a point is the current (its series at the control samples,
linear between them, times the depth profile) plus the waves' particle velocity; its
acceleration is the current's rate over the period plus the waves' local acceleration.
Loads are computed by :mod:`uvms.ocean._loads` at the vehicle's origin and at every
strip Gauss point of the model's chain (``uvms.model.kinematics.chain_of``), at every RK4
stage, on the stage's state.

Wave kinematics are evaluated in one of two ways (``waves.evaluation``):

- ``"interpolated"`` (default): once per control period, at the end of the period for
  the points' predicted positions ``x + ẋ L`` (the start values are the previous period's
  end values), by the fast evaluator of :mod:`uvms.ocean.waves` (phasor recurrences and
  incremental spatial factors), and linearly interpolated across the RK4 stages; the
  interpolation error is about ``(ω_max L)² / 8`` of the amplitude;
- ``"exact"``: the direct sum at every stage, at the stage's point positions (the
  reference the default is tested against).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any, ClassVar

import numba as nb
import numpy as np

from uvms.cache import numba_cache_depends_on
from uvms.errors import ConfigError
from uvms.model import _rnea as K
from uvms.model.chain import ChainSystem, pack
from uvms.ocean import _loads, current, spectra, waves
from uvms.ocean._loads import flow_state, geometry, load_rates, stage_loads
from uvms.ocean.current import profile_factor
from uvms.ocean.waves import fast_elevation, fast_eval, wave_elevation, wave_exact
from uvms.parts import BuildContext, check_keys
from uvms.sim.environment import Environment, NoEnvironment, SineDisturbance
from uvms.validation import Range, Spec

__all__ = ["MORISON_SPECS", "WAVE_SPECS", "WAVE_TYPES", "Ocean", "Waves", "flow_geometry", "wave_keys"]

numba_cache_depends_on(
    __file__, ("uvms.ocean._loads", "uvms.ocean.waves", "uvms.ocean.current", "uvms.sim.environment")
)

#: ``waves.type`` values.
WAVE_TYPES = ("regular", "jonswap", "pierson-moskowitz")
_ANGLE = Range(low=-2.0 * math.pi, high=2.0 * math.pi, unit="rad", why="one turn either way")
#: Keys of ``[waves]``: every type (``type``, the water and the evaluation) ...
WAVE_SPECS: dict[str, Spec] = {
    "type": Spec("choice", choices=WAVE_TYPES, doc="wave model (required)"),
    "depth": Spec(
        "number",
        spectra.DEPTH,
        default=100.0,
        doc="water depth h (mean surface to sea bed)",
    ),
    "surface_z": Spec(
        "number",
        Range(low=-12000.0, high=12000.0, unit="m"),
        default=0.0,
        doc="world z of the mean free surface (the vehicle's z = 0 sits this far below it)",
    ),
    "heading": Spec("number", _ANGLE, default=0.0, doc="(mean) direction the waves travel to, from +x to +y"),
    "evaluation": Spec(
        "choice",
        choices=("interpolated", "exact"),
        default="interpolated",
        doc="kinematics once per window, interpolated (fast), or the direct sum at every RK4 stage",
    ),
    "interval": Spec(
        "number",
        Range(low=0.0, high=1.0, unit="s", why="interpolation error about (omega_max interval)^2 / 8"),
        default=0.0,
        doc="length of the interpolation window, rounded to whole control periods (0: one period)",
    ),
}
#: ... the regular wave's ...
REGULAR_SPECS: dict[str, Spec] = {
    "height": Spec("number", waves.HEIGHT, default=1.0, doc="H = 2a"),
    "period": Spec("number", waves.PERIOD, default=6.0, doc="T"),
    "phase": Spec("number", _ANGLE, default=0.0, doc="phase at the origin at t = 0"),
}
#: ... and the irregular seas'.
SEA_SPECS: dict[str, Spec] = {
    "hs": Spec(
        "number", Range(low=0.0, low_open=True, high=30.0, unit="m"), default=1.0, doc="significant height"
    ),
    "tp": Spec("number", spectra.TP, default=6.0, doc="peak period"),
    "components": Spec(
        "number",
        waves.N_COMPONENTS,
        default=64,
        doc="number of wave components N",
    ),
    "discretisation": Spec(
        "choice",
        choices=("equal-energy", "equal-dw"),
        default="equal-energy",
        doc="how the N frequencies are chosen",
    ),
    "spreading": Spec(
        "number",
        Range(low=1.0, high=100.0, why="s of cos^2s((β - β0)/2); wind seas about 1 to 10, swell higher"),
        doc="directional spreading exponent s around the heading (absent: long-crested along it)",
    ),
}
JONSWAP_SPECS: dict[str, Spec] = {
    "gamma": Spec(
        "number", Range(low=1.0, high=20.0, why="peak enhancement; 1 is Pierson-Moskowitz"), default=3.3
    )
}
#: Keys of ``[morison]``: coefficients of the strips whose model gives no drag coefficient.
MORISON_SPECS: dict[str, Spec] = {
    "cd": Spec(
        "number",
        Range(low=0.0, high=10.0),
        default=1.2,
        doc="cross-flow drag coefficient C_D (smooth circular cylinder, subcritical Re)",
    ),
    "ca": Spec(
        "number",
        Range(low=0.0, high=10.0),
        default=1.0,
        doc="added-mass coefficient C_a (circular cylinder, potential flow); C_M = 1 + C_a",
    ),
}


def wave_keys(typ: str) -> dict[str, Spec]:
    """Every key of a ``[waves]`` table of type ``typ``."""
    if typ == "regular":
        return {**WAVE_SPECS, **REGULAR_SPECS}
    if typ == "jonswap":
        return {**WAVE_SPECS, **SEA_SPECS, **JONSWAP_SPECS}
    return {**WAVE_SPECS, **SEA_SPECS}


@dataclasses.dataclass(frozen=True)
class Waves:
    """A validated ``[waves]`` table.

    Parameters
    ----------
    table : dict
        The resolved table (every key of its type, defaults filled in).
    """

    table: dict[str, Any]

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any], prefix: str = "waves") -> Waves:
        """Check a ``[waves]`` table.

        Parameters
        ----------
        cfg : mapping
            The table.
        prefix : str
            Dotted name for messages.

        Returns
        -------
        Waves
        """
        if not isinstance(cfg, Mapping):
            raise ConfigError(prefix, f"must be a table, got {cfg!r}")
        if "type" not in cfg:
            raise ConfigError(f"{prefix}.type", "is missing", ", ".join(WAVE_TYPES))
        typ = WAVE_SPECS["type"].check(f"{prefix}.type", cfg["type"])
        specs = wave_keys(typ)
        check_keys(cfg, tuple(specs), prefix)
        out: dict[str, Any] = {"type": typ}
        for key, spec in specs.items():
            if key == "type" or (spec.default is None and key not in cfg):
                continue  # an optional key without a default (the spreading)
            out[key] = spec.check(f"{prefix}.{key}", cfg.get(key, spec.default))
        made = cls(out)
        made.components(0)  # the spectrum and its discretisation are checked here
        return made

    def components(self, seed: int) -> Any:
        """The wave components (``uvms.ocean.waves.WaveComponents``) for a run's seed."""
        t = self.table
        common = {"depth": t["depth"], "heading": t["heading"], "z_surface": t["surface_z"]}
        if t["type"] == "regular":
            return waves.regular_wave(t["height"], t["period"], phase=t["phase"], **common)
        spectrum = "jonswap" if t["type"] == "jonswap" else "pm"
        return waves.irregular_sea(
            spectrum=spectrum,
            hs=t["hs"],
            tp=t["tp"],
            gamma=t.get("gamma", 1.0),
            n=t["components"],
            discretisation=t["discretisation"],
            spreading_s=t.get("spreading"),
            seed=seed,
            **common,
        )


def flow_geometry(system: ChainSystem, cd: float, ca: float) -> tuple[np.ndarray, np.ndarray]:
    """The packed chain and the Morison table of the flow points of a system.

    Every strip's diameter ``d`` and length share ``Δl`` come from packing the system
    again with unit coefficients (the packing folds fixed bodies and places the Gauss
    points; doing it once more keeps the two tables aligned point by point).

    Parameters
    ----------
    system : ChainSystem
        The model's chain.
    cd, ca : float
        Drag and added-mass coefficients for strips whose model has ``C_D = 0``
        (``C_a`` is used for every strip: the chain keeps the body-acceleration part).

    Returns
    -------
    g : ndarray
        :func:`uvms.model.chain.pack` of the system.
    mor : ndarray (P, 2)
        Row 0 the vehicle (unused); per strip point ``½ ρ C_D d Δl`` and
        ``(1 + C_a) ρ π d²/4 Δl``.
    """
    g = pack(system)[0]

    def with_strips(cd_: float | None, d_: float | None) -> np.ndarray:
        bodies = tuple(
            dataclasses.replace(
                b,
                strips=tuple(
                    dataclasses.replace(
                        s,
                        drag_coefficient=s.drag_coefficient if cd_ is None else cd_,
                        diameter=s.diameter if d_ is None else d_,
                    )
                    for s in b.strips
                ),
            )
            for b in system.bodies
        )
        return pack(dataclasses.replace(system, bodies=bodies))[0]

    g1 = with_strips(1.0, None)  # ½ d Δl per point
    g2 = with_strips(1.0, 1.0)  # ½ Δl
    npts = int(g[K.H_NPTS])
    p0 = int(g[K.H_POINTS])
    mor = np.zeros((npts + 1, _loads.MROW))
    rho = float(system.rho)
    for s in range(npts):
        c = p0 + s * K.PREC + K.S_K
        k_model, k1, k2 = g[c], g1[c], g2[c]
        dl = 2.0 * k2
        d = k1 / k2 if k2 > 0 else 0.0
        cd_model = k_model / k1 if k1 > 0 else 0.0
        mor[s + 1, _loads.M_DRAG] = 0.5 * rho * (cd_model if cd_model > 0 else cd) * d * dl
        mor[s + 1, _loads.M_INERTIA] = (1.0 + ca) * rho * math.pi * d * d / 4.0 * dl
    return g, mor


# -- compiled stages -----------------------------------------------------------------
# ep = (g, mor, W, JB, zero, A, B, Z, veh, gen, wp, wst, cser, pp, flags, sine rows, sine
#       active, U, UD, Uw, Aw, pts, fac, qe, G, Kq)
# flags: [has waves, exact, has current, P, n, has sine, L, periods per window M, then the
#         disturbance's (a, f, ϕ) per coordinate]
F_WAVES, F_EXACT, F_CURRENT, F_P, F_N, F_SINE, F_L, F_M = 0, 1, 2, 3, 4, 5, 6, 7
#: the disturbance's rows (a, f, ϕ) per coordinate follow the flags
F_ROWS = 8

#: Recorded entries of the state: eta, the water's velocity and the current at the vehicle,
#: then the flow's generalized force (n); the rest is :func:`_state_offsets`'.
ES_ETA, ES_U, ES_C, ES_LOAD = 0, 1, 4, 7


@nb.njit(cache=True, inline="always")
def _sine(flags: np.ndarray, t: float, tau: np.ndarray) -> None:
    """``tau_i −= a_i sin(2π f_i t + ϕ_i)`` (Eq. 36) with the rows packed after the flags.

    Read from the flags' own array: taking the sine part's arrays out of ``ep`` would cost
    the stage more than all its arithmetic.
    """
    for i in range(tau.shape[0]):
        r = F_ROWS + 3 * i
        tau[i] -= flags[r] * math.sin(2.0 * math.pi * flags[r + 1] * t + flags[r + 2])


@nb.njit(cache=True, inline="always")
def _state_offsets(n: int, P: int) -> tuple[int, int, int, int, int, int, int, int, int, int]:
    """The state's blocks after the records: the window's load Q_0 (n), its change to the
    window's end Q_1 − Q_0 (n), the rates it was linearised at (n), ∂Q/∂q̇ (n²), the waves'
    start and end velocity and acceleration (P × 3 each), the window (its first period, start
    time, length, and the elevation at both ends) and the current over it (3 + 3)."""
    oQ0 = ES_LOAD + n
    oDQ = oQ0 + n
    oQD = oDQ + n
    oK = oQD + n
    u0 = oK + n * n
    a0 = u0 + 3 * P
    u1 = a0 + 3 * P
    a1 = u1 + 3 * P
    ow = a1 + 3 * P
    oc = ow + 5
    return oQ0, oDQ, oQD, oK, u0, a0, u1, a1, ow, oc


def state_length(n: int, P: int) -> int:
    """Length of the ocean's discrete state for ``n`` coordinates and ``P`` flow points."""
    return ES_LOAD + 4 * n + n * n + 12 * P + 11


@nb.njit(cache=True, inline="always")
def ocean_begin(
    ep: tuple[Any, ...], es: np.ndarray, k: int, t: float, L: float, q: np.ndarray, qd: np.ndarray
) -> None:
    """Once per period: at a window's first period the geometry at its start and predicted
    end, the flow there, the window's load, its change and its rate Jacobian; the records.

    A window is ``waves.interval`` long (``M`` periods, one by default); exact mode: one
    period, everything again at every stage.
    """
    g, mor, W, JB, zero, A, B, Z, veh, gen, wp, wst, cser, pp, flags = ep[:15]
    _rows, _act, U, UD, Uw, Aw, pts, fac, qe, G, Kq = ep[15:]
    P = int(flags[F_P])
    n = int(flags[F_N])
    M = int(flags[F_M])
    oXb = _loads._block(n, P)[4]
    oQ0, oDQ, oQD, oK, u0, a0, u1, a1, ow, oc = _state_offsets(n, P)
    exact = flags[F_EXACT] != 0.0
    waves_on = flags[F_WAVES] != 0.0
    inside = not exact and k % M != 0 and es[ow] == k - k % M
    if inside:
        # within a window: only the records, from the window's own interpolation (the water's
        # velocity at the vehicle, point 0, as _ambient has it)
        tau_w = t - es[ow + 1]
        w = tau_w / es[ow + 2]
        es[ES_ETA] = es[ow + 3] + w * (es[ow + 4] - es[ow + 3])
        for m in range(3):
            um = 0.0
            if waves_on:
                um = es[u0 + m] + w * (es[u1 + m] - es[u0 + m])
            if flags[F_CURRENT] != 0.0:
                um += fac[0] * (es[oc + m] + tau_w * es[oc + 3 + m])
            es[ES_U + m] = um
            es[ES_C + m] = fac[0] * (es[oc + m] + (t - es[ow + 1]) * es[oc + 3 + m])
        for a in range(n):
            acc = es[oQ0 + a] + w * es[oDQ + a]
            for b in range(n):
                acc += es[oK + a * n + b] * (qd[b] - es[oQD + b])
            es[ES_LOAD + a] = acc
        return
    H = L if exact else M * L
    continuing = k > 0 and es[ow] == k - M  # the last window ended here: its end values hold
    es[ow] = k
    es[ow + 1] = t
    es[ow + 2] = H
    geometry(q, g, W, JB, zero, A)
    # the current: sample k to the window's end, linear in between
    if flags[F_CURRENT] != 0.0:
        k1 = min(k + M, cser.shape[0] - 1)
        for m in range(3):
            es[oc + m] = cser[k, m]
            es[oc + 3 + m] = (cser[k1, m] - cser[k, m]) / H
        for j in range(P):
            fac[j] = profile_factor(pp, A[oXb + 3 * j + 2])
    if not exact:
        for i in range(n):
            qe[i] = q[i] + H * qd[i]
        geometry(qe, g, W, JB, zero, B)
        if waves_on:
            if not continuing:
                for j in range(P):
                    for m in range(3):
                        pts[j, m] = A[oXb + 3 * j + m]
                fast_eval(wp, wst, pts, t, Uw, Aw)
                for j in range(P):
                    for m in range(3):
                        es[u1 + 3 * j + m] = Uw[j, m]
                        es[a1 + 3 * j + m] = Aw[j, m]
            # the evaluator's phasors are those of t at the vehicle: its elevation, free
            es[ow + 3] = fast_elevation(wp, wst, 0)
            for j in range(P):
                for m in range(3):
                    es[u0 + 3 * j + m] = es[u1 + 3 * j + m]
                    es[a0 + 3 * j + m] = es[a1 + 3 * j + m]
                    pts[j, m] = B[oXb + 3 * j + m]
            fast_eval(wp, wst, pts, t + H, Uw, Aw)
            es[ow + 4] = fast_elevation(wp, wst, 0)
            for j in range(P):
                for m in range(3):
                    es[u1 + 3 * j + m] = Uw[j, m]
                    es[a1 + 3 * j + m] = Aw[j, m]
        # the load at the end (rates held), then at the start with its rate Jacobian
        _ambient(es, flags, B, wp, pts, U, UD, fac, t + H)
        for i in range(n):
            qe[i] = 0.0
        stage_loads(qd, B, Z, 0.0, mor, veh, gen, U, UD, G, qe)
        for i in range(n):
            es[oDQ + i] = qe[i]
    else:
        es[ow + 3] = wave_elevation(wp, A[oXb], A[oXb + 1], t) if waves_on else 0.0
    _ambient(es, flags, A, wp, pts, U, UD, fac, t)
    for i in range(n):
        qe[i] = 0.0
    stage_loads(qd, A, Z, 0.0, mor, veh, gen, U, UD, G, qe)
    for i in range(n):
        es[oQ0 + i] = qe[i]
        es[ES_LOAD + i] = qe[i]
        es[oDQ + i] = es[oDQ + i] - qe[i] if not exact else 0.0
        es[oQD + i] = qd[i]
    if not exact:
        load_rates(qd, A, mor, veh, gen, U, G, Kq)
        for a in range(n):
            for b in range(n):
                es[oK + a * n + b] = Kq[a, b]
    # records at t_k: the elevation above the vehicle, the water's velocity and the current
    es[ES_ETA] = es[ow + 3] if waves_on else 0.0
    for m in range(3):
        es[ES_U + m] = U[0, m]
        es[ES_C + m] = fac[0] * es[oc + m] if flags[F_CURRENT] != 0.0 else 0.0


@nb.njit(cache=True, inline="always")
def _ambient(
    es: np.ndarray,
    flags: np.ndarray,
    A: np.ndarray,
    wp: tuple[np.ndarray, np.ndarray],
    pts: np.ndarray,
    U: np.ndarray,
    UD: np.ndarray,
    fac: np.ndarray,
    t: float,
) -> None:
    """The water's velocity ``U`` and acceleration ``UD`` at the flow points at time ``t``.

    Exact mode: the waves' direct sum at the block's points; interpolated: the window's
    start and end values, linear in time.  The current is linear over the window.
    """
    P = int(flags[F_P])
    n = int(flags[F_N])
    _oQ0, _oDQ, _oQD, _oK, u0, a0, u1, a1, ow, oc = _state_offsets(n, P)
    tau = t - es[ow + 1]
    w = tau / es[ow + 2]
    if flags[F_WAVES] != 0.0:
        if flags[F_EXACT] != 0.0:
            oXb = _loads._block(n, P)[4]
            for j in range(P):
                for m in range(3):
                    pts[j, m] = A[oXb + 3 * j + m]
            wave_exact(wp, pts, t, U, UD)
        else:
            for j in range(P):
                for m in range(3):
                    U[j, m] = es[u0 + 3 * j + m] + w * (es[u1 + 3 * j + m] - es[u0 + 3 * j + m])
                    UD[j, m] = es[a0 + 3 * j + m] + w * (es[a1 + 3 * j + m] - es[a0 + 3 * j + m])
    else:
        for j in range(P):
            for m in range(3):
                U[j, m] = 0.0
                UD[j, m] = 0.0
    if flags[F_CURRENT] != 0.0:
        for j in range(P):
            f = fac[j]
            for m in range(3):
                U[j, m] += f * (es[oc + m] + tau * es[oc + 3 + m])
                UD[j, m] += f * es[oc + 3 + m]


@nb.njit(cache=True, inline="always")
def ocean_force(
    ep: tuple[Any, ...], es: np.ndarray, t: float, s: float, q: np.ndarray, qd: np.ndarray, tau: np.ndarray
) -> None:
    """At every RK4 stage: ``tau += Q_flow`` (and ``−= Q_d`` of Eq. 36 when given).

    ``Q_0 + w (Q_1 − Q_0) + ∂Q/∂q̇ (q̇ − q̇_0)`` with ``w`` the time into the window over its
    length (the exact mode is :func:`ocean_force_exact`).
    """
    # Items of ep are taken where they are used: each array taken costs a reference count,
    # and this stage needs none but the flags (a call that passes ep on, even one never
    # made, costs ten times this stage: the exact mode is its own function).
    flags = ep[14]
    n = qd.shape[0]
    if flags[F_SINE] != 0.0:
        _sine(flags, t, tau)
    oQ0, oDQ, oQD, oK, _u0, _a0, _u1, _a1, ow, _oc = _state_offsets(n, int(flags[F_P]))
    w = (t - es[ow + 1]) / es[ow + 2]
    for a in range(n):
        acc = es[oQ0 + a] + w * es[oDQ + a]
        for b in range(n):
            acc += es[oK + a * n + b] * (qd[b] - es[oQD + b])
        tau[a] += acc


@nb.njit(cache=True)
def ocean_force_exact(
    ep: tuple[Any, ...], es: np.ndarray, t: float, s: float, q: np.ndarray, qd: np.ndarray, tau: np.ndarray
) -> None:
    """The exact mode's stage: geometry, waves and loads on the stage's own state (and Q_d)."""
    g, mor, W, JB, zero, A, _B, Z, veh, gen, wp, _wst, _cser, pp, flags = ep[:15]
    _rows, _act, U, UD, _Uw, _Aw, pts, fac, _qe, G, _Kq = ep[15:]
    if flags[F_SINE] != 0.0:
        _sine(flags, t, tau)
    n = qd.shape[0]
    geometry(q, g, W, JB, zero, A)
    if flags[F_CURRENT] != 0.0:
        P = int(flags[F_P])
        oXb = _loads._block(n, P)[4]
        for j in range(P):
            fac[j] = profile_factor(pp, A[oXb + 3 * j + 2])
    _ambient(es, flags, A, wp, pts, U, UD, fac, t)
    stage_loads(qd, A, Z, 0.0, mor, veh, gen, U, UD, G, tau)


@dataclasses.dataclass(frozen=True)
class Ocean(Environment):
    """The ocean: a current, waves and (optionally) the paper's ``Q_d``.

    Parameters
    ----------
    current : CurrentSpec or None
        ``[current]``.
    waves : Waves or None
        ``[waves]``.
    cd, ca : float
        ``[morison]`` coefficients for strips without their own.
    disturbance : Environment
        ``[disturbance]``: none, or the paper's sine (Eq. 36), added to the flow's loads.
    """

    type_name: ClassVar[str] = "ocean"
    begin: ClassVar[Any] = ocean_begin
    force: ClassVar[Any] = ocean_force
    force_exact: ClassVar[Any] = ocean_force_exact

    current: current.CurrentSpec | None = None
    waves: Waves | None = None
    cd: float = 1.2
    ca: float = 1.0
    disturbance: Any = dataclasses.field(default_factory=NoEnvironment)

    def window(self, L: float) -> int:
        """Control periods per evaluation window: ``waves.interval / L`` rounded, at least 1."""
        if self.waves is None or self.waves.table["evaluation"] == "exact":
            return 1
        return max(1, round(float(self.waves.table.get("interval", 0.0)) / L))

    def functions(self) -> dict[str, Any]:
        """The stages; the exact mode binds its own force function (see :func:`ocean_force`)."""
        exact = self.waves is not None and self.waves.table["evaluation"] == "exact"
        return {
            "environment_begin": ocean_begin,
            "environment_force": ocean_force_exact if exact else ocean_force,
        }

    def _points(self, model: Any) -> tuple[np.ndarray, np.ndarray]:
        from uvms.model.kinematics import chain_of

        return flow_geometry(chain_of(model), self.cd, self.ca)

    def check_setup(self, model: Any, L: float, duration: float, prefix: str) -> None:
        """The sea bed lies below every flow point of the model at ``q = 0``."""
        if self.waves is None:
            return
        g, mor = self._points(model)
        W = _loads.workspace(g, mor.shape[0])
        n = model.n
        flow_state(np.zeros(n), np.zeros(n), g, W)
        zmin = float(_loads.points(W, g)[0][:, 2].min())
        t = self.waves.table
        bed = t["surface_z"] - t["depth"]
        if not bed < zmin:
            raise ConfigError(
                "waves.depth",
                f"puts the sea bed at z = {bed:g} m, not below the vehicle and arm "
                f"(lowest point z = {zmin:g} m)",
                f"> {t['surface_z'] - zmin:g} m with waves.surface_z = {t['surface_z']:g} m",
            )

    def record_columns(self, ctx: BuildContext) -> tuple[str, ...]:
        """``eta``, the water's velocity and the current at the vehicle, the flow's force."""
        return (
            "eta",
            "u_x",
            "u_y",
            "u_z",
            "current_x",
            "current_y",
            "current_z",
            *(f"load_{c}" for c in ctx.names),
        )

    def state_size(self, n: int) -> int:  # the point count is the model's: see initial_state
        return 1

    def initial_state(self, ctx: BuildContext) -> np.ndarray:
        """Zeros: records, wave start and end values at every point, the current's period."""
        P = self._points(ctx.model)[1].shape[0]
        return np.zeros(state_length(ctx.n, P))

    def draw_bytes(self, ctx: BuildContext) -> int:
        """Bytes of the current's series drawn before the loop."""
        return current.memory_bytes(ctx.nsteps) if self.current is not None else 0

    def pack(self, ctx: BuildContext) -> tuple[Any, ...]:
        """The chain, the Morison table, workspaces, the waves, the current's series."""
        g, mor = self._points(ctx.model)
        P = mor.shape[0]
        n = ctx.n
        nb_ = _loads.sizes(g)[0]
        size = _loads.block_size(n, P)
        veh, gen = _loads.vehicle_table(g)
        if self.waves is not None:
            comps = self.waves.components(ctx.seed)
        else:  # a placeholder the compiled code is typed on (flags say: no waves)
            comps = waves.regular_wave(1e-9, 10.0, depth=100.0)
        wp = waves.pack(comps, ctx.L)
        if self.current is not None:
            cser = current.series(self.current, ctx.nsteps, ctx.L, ctx.seed)
            pp = current.profile_pack(self.current)
        else:
            cser = np.zeros((1, 3))
            pp = current.profile_pack(current.CurrentProfile())
        sine = self.disturbance
        if isinstance(sine, SineDisturbance):
            rows, act = sine.pack(ctx)
        else:
            rows, act = np.zeros((n, 3)), np.zeros(1)
        flags = np.array(
            [
                1.0 if self.waves is not None else 0.0,
                1.0 if self.waves is not None and self.waves.table["evaluation"] == "exact" else 0.0,
                1.0 if self.current is not None else 0.0,
                float(P),
                float(n),
                1.0 if act[0] != 0.0 else 0.0,
                float(ctx.L),
                float(self.window(ctx.L)),
                *np.asarray(rows, dtype=np.float64).ravel(),
            ]
        )
        return (
            g,
            mor,
            _loads.workspace(g, P),
            np.zeros((nb_, 6, n)),
            np.zeros(n),
            np.zeros(size),
            np.zeros(size),
            np.zeros(size),
            veh,
            gen,
            wp,
            waves.fast_state(wp, P),
            np.ascontiguousarray(cser),
            pp,
            flags,
            rows,
            act,
            np.zeros((P, 3)),
            np.zeros((P, 3)),
            np.zeros((P, 3)),
            np.zeros((P, 3)),
            np.zeros((P, 3)),
            np.ones(P),
            np.zeros(n),
            np.zeros(size + 6 * n + 48),
            np.zeros((n, n)),
        )
