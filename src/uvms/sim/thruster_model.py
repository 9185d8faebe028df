"""The thrusters' physics: their geometry on the vehicle and their dynamics over one period.

:class:`Geometry` holds the thrusters (position and unit direction in the vehicle body frame)
and the roles of the model's coordinates (vehicle, arm, others); its
:meth:`~Geometry.allocation_matrix` is ``G(q) = A(q)ᵀ B`` (:mod:`uvms.sim.allocation`).

:func:`thrust_table` gives the thrust each thruster delivers at the RK4 stage offsets
``s_j = j h/2`` of a control period, from its state at the period start and its command ``u``
(after the deadband, ``|u| < deadband`` -> 0):

- ``"none"``: ``T = u``;
- ``"first-order"``: ``T_c Ṫ = u − T``, solved exactly;
- ``"yoerger"`` (Yoerger, Cooke & Slotine 1990): ``Ω̇ = β V − α Ω|Ω|``, ``T = C_t Ω|Ω|``, with
  the input ``V = α u / (β C_t)`` that makes the steady thrust ``u``:
  ``Ω̇ = α (u / C_t − Ω|Ω|)``;
- ``"bessa"`` (the motor model of Bessa, Dutra & Kreuzer 2013):
  ``J Ω̇ = (K_t/R_m) V − K_v1 Ω − K_v2 Ω|Ω|``, ``T = C_t Ω|Ω|``, with the voltage
  ``V = (R_m/K_t)(K_v1 Ω_u + K_v2 Ω_u|Ω_u|)``, ``Ω_u|Ω_u| = u / C_t``.

The rotor models are integrated by RK4 on the stage grid, each half stage cut into ``nsub``
steps of at most a quarter of the rotor's fastest time constant (:func:`rotor_substeps`).
A rate limit ``|Ṫ| ≤ rate_limit`` holds exactly for ``"none"`` and ``"first-order"`` (a ramp,
then the lag) and through ``|Ω̇| ≤ rate_limit / (2 C_t |Ω|)`` for the rotor models; the
delivered thrust stays within the bounds.
"""

from __future__ import annotations

import dataclasses
import math

import numba as nb
import numpy as np

from uvms.cache import numba_cache_depends_on
from uvms.model.chain import Thruster
from uvms.sim.allocation import PRISMATIC, REVOLUTE, allocation_matrix, vehicle_jacobian, wrench_matrix

__all__ = ["DYNAMICS", "Geometry", "rotor_speed", "rotor_substeps", "thrust_table"]

#: Thruster dynamics by scenario name, with the integer the compiled code takes.
DYNAMICS = {"none": 0, "first-order": 1, "yoerger": 2, "bessa": 3}
_NONE, _FIRST, _YOERGER, _BESSA = 0, 1, 2, 3
# A rotor model's RK4 step is at most this fraction of its fastest time constant.
RK4_STEP = 0.25
# More RK4 steps than this per half RK4 stage: the rotor is too fast for the control period.
MAX_SUBSTEPS = 1000
# ints of the packed parameters
I_NV, I_NT, I_NARM, I_NPASS, I_NSTAGE, I_DYN, I_METHOD, I_NSUB = range(8)
# reals of the packed parameters
R_HH, R_TC, R_RATE, R_DEADBAND, R_ALPHA, R_CT, R_J, R_KV1, R_KV2 = range(9)


# the cached code of this module's functions is kept in the uvms cache, named by content
numba_cache_depends_on(__file__, ())


@nb.njit(cache=True, inline="always")
def _first_order(x0: float, u: float, s: float, tc: float, rate: float) -> float:
    """``T(s)`` of ``tc Ṫ = u − T`` from ``T(0) = x0``, with ``|Ṫ| ≤ rate`` (``rate <= 0``: none).

    The rate limit holds while ``|u − T| > rate tc``: a ramp until then, the exponential after.
    """
    e0 = x0 - u
    if rate <= 0.0 or abs(e0) <= rate * tc:
        return u + e0 * math.exp(-s / tc)
    sign = 1.0 if e0 > 0.0 else -1.0
    s1 = (abs(e0) - rate * tc) / rate
    if s <= s1:
        return x0 - sign * rate * s
    return u + sign * rate * tc * math.exp(-(s - s1) / tc)


@nb.njit(cache=True, inline="always")
def _rotor_rate(w: float, u: float, dyn: int, reals: np.ndarray) -> float:
    """``Ω̇`` of the rotor models for the thrust command ``u``, rate limit included."""
    ct = float(reals[R_CT])
    if dyn == _YOERGER:
        f = reals[R_ALPHA] * (u / ct - w * abs(w))
    else:
        wu = math.copysign(math.sqrt(abs(u) / ct), u)
        f = (reals[R_KV1] * (wu - w) + reals[R_KV2] * (u / ct - w * abs(w))) / reals[R_J]
    rate = reals[R_RATE]
    if rate > 0.0 and w != 0.0:
        lim = rate / (2.0 * ct * abs(w))  # |Ṫ| = 2 C_t |Ω| |Ω̇|
        f = min(max(f, -lim), lim)
    return float(f)


@nb.njit(cache=True)
def thrust_table(
    ints: np.ndarray,
    reals: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    cmd: np.ndarray,
    x0: np.ndarray,
    x1: np.ndarray,
    table: np.ndarray,
) -> None:
    """Delivered thrust at the stage offsets ``s_j = j h/2`` of one period, and the end state.

    Parameters
    ----------
    ints, reals : ndarray
        The part's packed integers and reals.
    lo, hi : ndarray (m,)
        Thrust bounds [N].
    cmd : ndarray (m,)
        Thrust commands [N] (the allocation's).
    x0 : ndarray (m,)
        Thruster state at the period start: the thrust [N], or the rotor rate ``Ω`` [rad/s].
    x1 : ndarray (m,)
        Out: the state at the period end.
    table : ndarray (2 substeps + 1, m)
        Out: ``T(s_j)`` [N].
    """
    m = ints[I_NT]
    nstage = ints[I_NSTAGE]
    dyn = ints[I_DYN]
    nsub = ints[I_NSUB]
    hh = reals[R_HH]
    rate = reals[R_RATE]
    ct = reals[R_CT]
    # the first-order lag without a rate limit, by powers of one decay: one exp per period
    decay = math.exp(-hh / reals[R_TC]) if dyn == _FIRST and rate <= 0.0 else 0.0
    for j in range(m):
        u = cmd[j]
        if abs(u) < reals[R_DEADBAND]:
            u = 0.0
        if dyn == _FIRST and rate <= 0.0:
            f = 1.0
            for i in range(nstage):
                table[i, j] = min(max(u + (x0[j] - u) * f, lo[j]), hi[j])
                f *= decay
            x1[j] = table[nstage - 1, j]
            continue
        if dyn in (_NONE, _FIRST):
            for i in range(nstage):
                s = i * hh
                if dyn == _FIRST:
                    T = _first_order(x0[j], u, s, reals[R_TC], rate)
                elif rate > 0.0:
                    T = x0[j] + min(max(u - x0[j], -rate * s), rate * s)
                else:
                    T = u
                table[i, j] = min(max(T, lo[j]), hi[j])
            x1[j] = table[nstage - 1, j]
            continue
        # the rotor models: RK4 with `nsub` steps per half stage
        w = x0[j]
        table[0, j] = min(max(ct * w * abs(w), lo[j]), hi[j])
        dt = hh / nsub
        for i in range(1, nstage):
            for _ in range(nsub):
                k1 = _rotor_rate(w, u, dyn, reals)
                k2 = _rotor_rate(w + 0.5 * dt * k1, u, dyn, reals)
                k3 = _rotor_rate(w + 0.5 * dt * k2, u, dyn, reals)
                k4 = _rotor_rate(w + dt * k3, u, dyn, reals)
                w += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            table[i, j] = min(max(ct * w * abs(w), lo[j]), hi[j])
        x1[j] = w


def rotor_speed(dynamics: str, thrust: float, params: dict[str, float]) -> float:
    """A rotor model's fastest rate ``|∂Ω̇/∂Ω|`` up to ``thrust`` [1/s]; 0 without a rotor.

    Parameters
    ----------
    dynamics : str
        A name of :data:`DYNAMICS`.
    thrust : float
        The largest thrust magnitude [N].
    params : dict
        ``yoerger_alpha``, ``thrust_coefficient``, ``rotor_inertia``, ``rotor_linear_damping``,
        ``rotor_quadratic_damping``.

    Returns
    -------
    float
    """
    if dynamics not in ("yoerger", "bessa"):
        return 0.0
    w = math.sqrt(thrust / params["thrust_coefficient"])
    if dynamics == "yoerger":
        return 2.0 * params["yoerger_alpha"] * w
    return (params["rotor_linear_damping"] + 2.0 * params["rotor_quadratic_damping"] * w) / params[
        "rotor_inertia"
    ]


def rotor_substeps(rate: float, half_stage: float) -> int:
    """RK4 steps per half stage for a rotor whose fastest rate is ``rate`` [1/s].

    Parameters
    ----------
    rate : float
        :func:`rotor_speed`.
    half_stage : float
        ``h/2`` [s].

    Returns
    -------
    int
        At least 1; each step at most ``RK4_STEP / rate``.
    """
    return max(1, math.ceil(rate * half_stage / RK4_STEP))


@dataclasses.dataclass(frozen=True)
class Geometry:
    """The thrusters and coordinates of one model, as the part uses them.

    Parameters
    ----------
    thrusters : tuple of Thruster
        Geometry (body frame).
    vehicle : tuple of (int, str, tuple)
        Per vehicle joint in chain order: index in the model's coordinates, joint type, axis.
    arm : tuple of int
        Indices of the arm's coordinates.
    passed : tuple of int
        Indices of the coordinates that get their command unchanged.
    """

    thrusters: tuple[Thruster, ...]
    vehicle: tuple[tuple[int, str, tuple[float, float, float]], ...]
    arm: tuple[int, ...]
    passed: tuple[int, ...]

    def wrenches(self) -> np.ndarray:
        """``B`` (6, m): :func:`uvms.sim.allocation.wrench_matrix` of the thrusters."""
        if not self.thrusters:
            return np.zeros((6, 0))
        return wrench_matrix([t.position for t in self.thrusters], [t.direction for t in self.thrusters])

    def allocation_matrix(self, q: np.ndarray) -> np.ndarray:
        """``G(q) = A(q)ᵀ B`` (nv, m), computed by the compiled functions.

        Parameters
        ----------
        q : array_like (n,)
            Generalized coordinates.

        Returns
        -------
        numpy.ndarray (nv, m)
        """
        vidx, vtype, vaxis = self.packed_vehicle()
        nv = len(self.vehicle)
        A = np.zeros((6, max(nv, 1)))
        G = np.zeros((max(nv, 1), max(len(self.thrusters), 1)))
        vehicle_jacobian(np.asarray(q, dtype=np.float64), vidx, vtype, vaxis, np.zeros((max(nv, 1), 3, 3)), A)
        B = self.wrenches()
        allocation_matrix(A[:, :nv], np.ascontiguousarray(B), G)
        return G[:nv, : B.shape[1]]

    def packed_vehicle(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(vidx, vtype, vaxis)`` for :func:`uvms.sim.allocation.vehicle_jacobian`."""
        vidx = np.array([v[0] for v in self.vehicle], dtype=np.int64)
        vtype = np.array(
            [REVOLUTE if v[1] == "revolute" else PRISMATIC for v in self.vehicle], dtype=np.int64
        )
        vaxis = np.array([v[2] for v in self.vehicle], dtype=np.float64).reshape(-1, 3)
        return vidx, vtype, np.ascontiguousarray(vaxis)
