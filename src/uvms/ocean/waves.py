"""Linear (Airy) waves: regular waves, irregular seas and their kinematics at world points.

A sea is a :class:`WaveComponents`: ``N`` linear components of amplitude ``a``, angular
frequency ``ω``, wave number ``k`` (``ω² = g k tanh(k h)``), propagation direction ``β``
(from +x towards +y) and phase ``φ``.  At a world point ``(x, y, z)``, ``ζ = z - z_surface``::

    θ = k (x cos β + y sin β) - ω t + φ,          η = Σ a cos θ
    u_h = Σ a ω F_c(ζ) cos θ (cos β, sin β),      w = Σ a ω F_s(ζ) sin θ
    ∂u_h/∂t = Σ a ω² F_c sin θ (cos β, sin β),    ∂w/∂t = -Σ a ω² F_s cos θ
    F_c = cosh(k(ζ+h)) / sinh(kh),                F_s = sinh(k(ζ+h)) / sinh(kh)

The depth factors are evaluated as ``e^{kζ} (1 ± e^{-2k(ζ+h)}) / (1 - e^{-2kh})``: every
exponent is <= 0, so deep water (``kh`` up to 1e4) cannot overflow.  Points above the mean
surface use ``ζ = 0`` (no stretching); points below the sea bed are clamped to it.

Two evaluators run inside the simulation loop (compiled with Numba, on the arrays of
:func:`pack`): :func:`wave_exact`, the direct sum, and :func:`fast_eval`, which keeps the
phasors ``e^{-iωt}``, ``e^{i(k·x+φ)}`` and the depth exponentials of every point and
component and advances them by recurrence (see :func:`fast_eval`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import NamedTuple

import numba as nb
import numpy as np
from numpy.typing import ArrayLike, NDArray

from uvms.cache import numba_cache_depends_on
from uvms.errors import ConfigError
from uvms.ocean import spectra
from uvms.validation import NONNEGATIVE, REAL, Range, check_choice, check_vector

__all__ = [
    "HEIGHT",
    "PERIOD",
    "N_COMPONENTS",
    "WaveComponents",
    "regular_wave",
    "irregular_sea",
    "elevation",
    "kinematics",
    "MorisonForce",
    "morison_vertical_cylinder",
    "pack",
    "wave_exact",
    "wave_elevation",
    "fast_state",
    "fast_eval",
    "ANCHOR_CALLS",
    "TAYLOR_LIMIT",
]

# the compiled code is kept in the uvms cache, in a folder named by this file's content
numba_cache_depends_on(__file__, ())

#: Regular wave height H = 2a.
HEIGHT = Range(low=0.0, low_open=True, high=100.0, unit="m", why="linear theory; breaking is not checked")
#: Regular wave period.
PERIOD = Range(low=0.1, high=1000.0, unit="s", why="wave-tank waves to tides")
#: Number of components of an irregular sea.
N_COMPONENTS = Range(kind="int", low=1, high=4096, why="cost grows as N per point and call")


def _float_array(field: str, value: ArrayLike) -> NDArray[np.float64]:
    try:
        arr = np.array(value, dtype=np.float64, ndmin=1)
    except (TypeError, ValueError):
        raise ConfigError(field, "must be an array of numbers") from None
    if arr.ndim != 1 or not np.all(np.isfinite(arr)):
        raise ConfigError(field, "must be a 1-D array of finite numbers")
    arr = np.ascontiguousarray(arr)
    arr.flags.writeable = False  # the dataclass is frozen: so are its arrays
    return arr


@dataclasses.dataclass(frozen=True, eq=False)
class WaveComponents:
    """The linear components of a sea (float64 contiguous read-only arrays of one length N).

    Parameters
    ----------
    amplitude : numpy.ndarray
        Amplitudes ``a`` [m], >= 0.
    omega : numpy.ndarray
        Angular frequencies ``ω`` [rad/s], > 0.
    k : numpy.ndarray
        Wave numbers [rad/m]; checked against ``ω² = g k tanh(k h)`` (relative 1e-9).
    heading : numpy.ndarray
        Propagation directions ``β`` [rad], from +x towards +y.
    phase : numpy.ndarray
        Phases ``φ`` [rad].
    depth : float
        Water depth ``h`` [m].
    z_surface : float
        World ``z`` of the mean free surface [m] (z is up).
    g : float
        Acceleration of gravity [m/s²].
    """

    amplitude: NDArray[np.float64]
    omega: NDArray[np.float64]
    k: NDArray[np.float64]
    heading: NDArray[np.float64]
    phase: NDArray[np.float64]
    depth: float
    z_surface: float = 0.0
    g: float = 9.81

    def __post_init__(self) -> None:
        names = ("amplitude", "omega", "k", "heading", "phase")
        for name in names:
            object.__setattr__(self, name, _float_array(f"waves.{name}", getattr(self, name)))
        n = self.amplitude.size
        if n == 0:
            raise ConfigError("waves.amplitude", "must hold at least one component")
        for name in names:
            if getattr(self, name).size != n:
                raise ConfigError(f"waves.{name}", f"must have {n} entries (as amplitude)")
        object.__setattr__(self, "depth", spectra.DEPTH.check("waves.depth", self.depth))
        object.__setattr__(self, "z_surface", REAL.check("waves.z_surface", self.z_surface))
        object.__setattr__(self, "g", spectra.GRAVITY.check("waves.g", self.g))
        if np.any(self.amplitude < 0.0):
            raise ConfigError("waves.amplitude", "must be >= 0")
        if np.any(self.omega <= 0.0) or np.any(self.k <= 0.0):
            raise ConfigError("waves.omega", "omega and k must be > 0")
        residual = np.abs(self.g * self.k * np.tanh(self.k * self.depth) - self.omega**2)
        if np.any(residual > 1e-9 * self.omega**2):
            raise ConfigError("waves.k", "does not satisfy omega^2 = g k tanh(k depth)")

    @property
    def n(self) -> int:
        """Number of components."""
        return int(self.amplitude.size)

    @property
    def m0(self) -> float:
        """Variance of the elevation ``Σ a²/2`` [m²] (``Hs = 4 √m0``)."""
        return float(np.sum(self.amplitude**2) / 2.0)


def regular_wave(
    height: float,
    period: float,
    depth: float,
    heading: float = 0.0,
    phase: float = 0.0,
    z_surface: float = 0.0,
    g: float = 9.81,
) -> WaveComponents:
    """One Airy wave of height ``H`` (amplitude ``H/2``) and period ``T``.

    Parameters
    ----------
    height : float
        Crest-to-trough height [m], in (0, 100].
    period : float
        Period [s], in [0.1, 1000].
    depth : float
        Water depth [m].
    heading : float
        Propagation direction [rad], from +x towards +y.
    phase : float
        Phase φ [rad]: ``η(0, 0, 0) = a cos φ``.
    z_surface : float
        World z of the mean free surface [m].
    g : float
        Acceleration of gravity [m/s²].

    Returns
    -------
    WaveComponents
    """
    height = HEIGHT.check("waves.height", height)
    period = PERIOD.check("waves.period", period)
    omega = np.array([2.0 * math.pi / period])
    return WaveComponents(
        amplitude=np.array([height / 2.0]),
        omega=omega,
        k=spectra.wave_number(omega, depth, g),
        heading=np.array([REAL.check("waves.heading", heading)]),
        phase=np.array([REAL.check("waves.phase", phase)]),
        depth=depth,
        z_surface=z_surface,
        g=g,
    )


def irregular_sea(
    spectrum: str = "jonswap",
    *,
    hs: float,
    tp: float,
    depth: float,
    gamma: float = 3.3,
    n: int = 64,
    discretisation: str = "equal-energy",
    spreading_s: float | None = None,
    heading: float = 0.0,
    seed: int = 0,
    z_surface: float = 0.0,
    g: float = 9.81,
    omega_range: Sequence[float] | None = None,
    normalisation: str = "numerical",
) -> WaveComponents:
    """An irregular sea of ``n`` components drawn from a spectrum (single summation).

    Parameters
    ----------
    spectrum : {"jonswap", "pm"}
        Spectrum (:func:`uvms.ocean.spectra.jonswap`, :func:`~uvms.ocean.spectra.pierson_moskowitz`).
    hs : float
        Significant wave height [m].
    tp : float
        Peak period [s].
    depth : float
        Water depth [m].
    gamma : float
        JONSWAP peak enhancement in [1, 20] (ignored for "pm").
    n : int
        Number of components, in [1, 4096].
    discretisation : {"equal-energy", "equal-dw"}
        ``"equal-energy"``: ``n`` bins of equal energy, ``ω_j`` at each bin's energy centroid,
        ``a_j = √(2 m0_bin)``; ``"equal-dw"``: ``n`` bins of equal width, ``ω_j`` at the
        midpoints, ``a_j = √(2 S(ω_j) Δω)`` (the sea repeats after ``2π/Δω``).
    spreading_s : float or None
        Exponent ``s >= 1`` of the ``cos^{2s}`` spreading; ``None``: long-crested.
    heading : float
        Mean propagation direction β0 [rad].
    seed : int
        Seed of ``numpy.random.default_rng``: the phases (uniform in [0, 2π)), then the
        directions (stratified inverse-CDF draws: ``q_j = (π_j + U_j)/n``, ``π`` a random
        permutation, so each direction is a draw from ``D`` and together they cover it).
    z_surface : float
        World z of the mean free surface [m].
    g : float
        Acceleration of gravity [m/s²].
    omega_range : (float, float) or None
        Band [rad/s]; default: between the 0.1 % and 99.9 % quantiles of the energy.
    normalisation : {"numerical", "approx"}
        JONSWAP normalisation (:func:`uvms.ocean.spectra.jonswap_normalisation`).

    Returns
    -------
    WaveComponents
        ``Σ a²/2`` is the band's energy (``0.998 Hs²/16`` for the default band).

    Raises
    ------
    ConfigError
        A bad input (fields ``waves.*``), or a band that holds no energy.
    """
    kind = check_choice("waves.spectrum", spectrum, spectra.SPECTRA)
    hs = spectra.HS.check("waves.hs", hs)
    tp = spectra.TP.check("waves.tp", tp)
    gamma = 1.0 if kind == "pm" else spectra.GAMMA.check("waves.gamma", gamma)
    n = N_COMPONENTS.check("waves.n", n)
    method = check_choice("waves.discretisation", discretisation, spectra.DISCRETISATIONS)
    check_choice("waves.normalisation", normalisation, spectra.NORMALISATIONS)
    heading = REAL.check("waves.heading", heading)
    seed = Range(kind="int", low=0, high=2**63 - 1).check("waves.seed", seed)
    s = None if spreading_s is None else spectra.SPREADING_S.check("waves.spreading_s", spreading_s)
    spectra.DEPTH.check("waves.depth", depth)
    omega, amplitude = spectra.discretise(kind, hs, tp, gamma, n, method, omega_range, normalisation)
    rng = np.random.default_rng(seed)
    phase = rng.uniform(0.0, 2.0 * math.pi, n)
    if s is None:
        directions = np.full(n, heading)
    else:
        q = (rng.permutation(n) + rng.uniform(0.0, 1.0, n)) / n
        directions = spectra.spreading_quantile(q, s, heading)
    return WaveComponents(
        amplitude=amplitude,
        omega=omega,
        k=spectra.wave_number(omega, depth, g),
        heading=directions,
        phase=phase,
        depth=depth,
        z_surface=z_surface,
        g=g,
    )


def _depth_factors(
    k: NDArray[np.float64], zeta: NDArray[np.float64], depth: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``F_c, F_s`` with exponentials of non-positive arguments only (``ζ`` clamped to ``[-h, 0]``)."""
    zeta = np.clip(zeta, -depth, 0.0)
    e = np.exp(k * zeta)
    den = -np.expm1(-2.0 * k * depth)
    below = np.expm1(-2.0 * k * (zeta + depth))
    return e * (2.0 + below) / den, -e * below / den


def _phase(
    w: WaveComponents, x: NDArray[np.float64], y: NDArray[np.float64], t: ArrayLike
) -> NDArray[np.float64]:
    """``θ`` of every component (last axis) at the broadcast points."""
    kx, ky = w.k * np.cos(w.heading), w.k * np.sin(w.heading)
    tt = np.asarray(t, dtype=np.float64)[..., None]
    result: NDArray[np.float64] = x[..., None] * kx + y[..., None] * ky - w.omega * tt + w.phase
    return result


def elevation(w: WaveComponents, x: ArrayLike, y: ArrayLike, t: ArrayLike) -> NDArray[np.float64]:
    """Free-surface elevation ``η`` [m] above the mean surface ``z_surface``.

    Parameters
    ----------
    w : WaveComponents
        The sea.
    x, y : array_like
        Horizontal world coordinates [m] (broadcast together with ``t``).
    t : array_like
        Time [s].

    Returns
    -------
    numpy.ndarray
        ``η``, the broadcast shape of ``x``, ``y`` and ``t``.
    """
    xb, yb, tb = np.broadcast_arrays(*(np.asarray(v, dtype=np.float64) for v in (x, y, t)))
    result: NDArray[np.float64] = np.sum(w.amplitude * np.cos(_phase(w, xb, yb, tb)), axis=-1)
    return result


def kinematics(
    w: WaveComponents, points: ArrayLike, t: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Water velocity and local acceleration ``∂u/∂t`` at world points (NumPy reference).

    Parameters
    ----------
    w : WaveComponents
        The sea.
    points : array_like
        World points, shape ``(P, 3)`` [m].
    t : float
        Time [s].

    Returns
    -------
    u : numpy.ndarray
        Velocities ``(P, 3)`` [m/s].
    a : numpy.ndarray
        Local accelerations ``(P, 3)`` [m/s²].
    """
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    theta = _phase(w, pts[:, 0], pts[:, 1], float(t))
    fc, fs = _depth_factors(w.k, (pts[:, 2] - w.z_surface)[:, None], w.depth)
    c, s = np.cos(theta), np.sin(theta)
    aw, aw2 = w.amplitude * w.omega, w.amplitude * w.omega**2
    cb, sb = np.cos(w.heading), np.sin(w.heading)
    horizontal, vertical = aw * fc * c, aw * fs * s
    u = np.stack([horizontal @ cb, horizontal @ sb, vertical.sum(axis=1)], axis=1)
    horizontal, vertical = aw2 * fc * s, -aw2 * fs * c
    a = np.stack([horizontal @ cb, horizontal @ sb, vertical.sum(axis=1)], axis=1)
    return u, a


class MorisonForce(NamedTuple):
    """Horizontal Morison force on a cylinder, world frame, shape ``(3,)`` each [N] (z is 0).

    Parameters
    ----------
    inertia : numpy.ndarray
        ``∫ ρ C_M (π D²/4) ∂u/∂t dz``.
    drag : numpy.ndarray
        ``∫ ½ ρ C_D D |u| u dz``.
    total : numpy.ndarray
        Their sum.
    """

    inertia: NDArray[np.float64]
    drag: NDArray[np.float64]
    total: NDArray[np.float64]


def morison_vertical_cylinder(
    w: WaveComponents,
    D: float,
    cd: float,
    cm: float,
    z_bottom: float,
    z_top: float,
    x: Sequence[float],
    t: float,
    rho: float = 1025.0,
) -> MorisonForce:
    """Morison force on a FIXED vertical cylinder between two world depths (NumPy reference).

    Strip loads ``ρ C_M (πD²/4) ∂u_h/∂t + ½ ρ C_D D |u_h| u_h`` integrated over
    ``[z_bottom, z_top]`` clamped to the water column (no stretching above the mean
    surface), by Gauss-Legendre on panels at most ``1/k_max`` long (16 nodes each).

    Parameters
    ----------
    w : WaveComponents
        The sea.
    D : float
        Diameter [m], > 0.
    cd, cm : float
        Drag and inertia coefficients (``C_M = 1 + C_a``), >= 0.
    z_bottom, z_top : float
        World z of the cylinder's ends [m], ``z_bottom < z_top``.
    x : (float, float)
        World (x, y) of the cylinder's axis [m].
    t : float
        Time [s].
    rho : float
        Water density [kg/m³].

    Returns
    -------
    MorisonForce
    """
    D = Range(low=0.0, low_open=True, high=1000.0, unit="m").check("morison.D", D)
    cd, cm = NONNEGATIVE.check("morison.cd", cd), NONNEGATIVE.check("morison.cm", cm)
    rho = Range(low=0.0, low_open=True, high=2000.0, unit="kg/m^3").check("morison.rho", rho)
    z_bottom, z_top = REAL.check("morison.z_bottom", z_bottom), REAL.check("morison.z_top", z_top)
    if z_top <= z_bottom:
        raise ConfigError("morison.z_top", "must be above z_bottom")
    xy = check_vector("morison.x", x, 2)
    lo = max(z_bottom - w.z_surface, -w.depth)
    hi = min(z_top - w.z_surface, 0.0)
    zero = np.zeros(3)
    if hi <= lo:
        return MorisonForce(zero, zero.copy(), zero.copy())
    panels = int(min(max(math.ceil(float(np.max(w.k)) * (hi - lo)), 1), 4096))
    nodes, weights = np.polynomial.legendre.leggauss(16)
    edges = np.linspace(lo, hi, panels + 1)
    half = (edges[1:] - edges[:-1])[:, None] / 2.0
    zeta = ((edges[:-1, None] + edges[1:, None]) / 2.0 + half * nodes).ravel()
    weight = (half * weights).ravel()
    pts = np.column_stack([np.full(zeta.size, xy[0]), np.full(zeta.size, xy[1]), zeta + w.z_surface])
    u, a = kinematics(w, pts, t)
    u[:, 2] = 0.0
    a[:, 2] = 0.0
    inertia = rho * cm * math.pi * D**2 / 4.0 * (weight @ a)
    speed = np.linalg.norm(u, axis=1)
    drag = 0.5 * rho * cd * D * (weight @ (speed[:, None] * u))
    return MorisonForce(inertia, drag, inertia + drag)


# -- compiled evaluators ---------------------------------------------------------------------
# rows of the coefficient array C (one column per component)
_OMEGA, _K, _KX, _KY, _PHASE, _CDEN, _AW, _AWC, _AWS, _AW2, _AW2C, _AW2S, _STEP_R, _STEP_I, _A = range(15)
_ROWS = 15
# entries of the scalar array
_DEPTH, _ZSURF, _G, _L, _KMAX = range(5)

#: Every phasor is recomputed exactly after at most this many recurrence steps.
ANCHOR_CALLS = 256
#: Largest ``k |Δx|`` (and ``k |Δz|``) advanced by the Taylor series; above it, exact recompute.
TAYLOR_LIMIT = 0.05
# exponentials below e^-600 are set to 0: no subnormal arithmetic (each step changes them by
# at most e^{±0.05}, so 256 steps stay above 1e-267)
_EXP_FLOOR = -600.0
# a time step is "exactly L" up to the rounding of t = n L (a few ulps of t)
_TIME_ULPS = 4.0 * 2.220446049250313e-16
# fastmath without nnan/ninf/afn: reassociation lets the component sums vectorise
_FAST = {"nsz", "arcp", "contract", "reassoc"}


def pack(w: WaveComponents, L: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The arrays the compiled evaluators take: ``(C, S)``.

    Parameters
    ----------
    w : WaveComponents
        The sea.
    L : float
        The time step [s] of :func:`fast_eval`'s recurrence (the control period), > 0.

    Returns
    -------
    C : numpy.ndarray
        ``(15, N)`` per-component coefficients (ω, k, k cos β, k sin β, φ, 1/(1 - e^{-2kh}),
        a ω, a ω cos β, a ω sin β, a ω², a ω² cos β, a ω² sin β, cos ωL, -sin ωL, a).
    S : numpy.ndarray
        ``(depth, z_surface, g, L, k_max)``.
    """
    L = Range(low=0.0, low_open=True, high=1e4, unit="s").check("L", L)
    cb, sb = np.cos(w.heading), np.sin(w.heading)
    aw, aw2 = w.amplitude * w.omega, w.amplitude * w.omega**2
    rows = [w.omega, w.k, w.k * cb, w.k * sb, w.phase, 1.0 / -np.expm1(-2.0 * w.k * w.depth)]
    rows += [aw, aw * cb, aw * sb, aw2, aw2 * cb, aw2 * sb]
    rows += [np.cos(w.omega * L), -np.sin(w.omega * L), w.amplitude]
    coefficients = np.ascontiguousarray(np.stack(rows), dtype=np.float64)
    scalars = np.array([w.depth, w.z_surface, w.g, L, float(np.max(w.k))])
    return coefficients, scalars


@nb.njit(cache=True, inline="always")
def _exp_floor(x: float) -> float:
    return math.exp(x) if x > _EXP_FLOOR else 0.0


@nb.njit(cache=True, inline="always")
def _clamped_zeta(z: float, S: np.ndarray) -> float:
    zeta: float = min(max(z - S[_ZSURF], -S[_DEPTH]), 0.0)
    return zeta


@nb.njit(cache=True, fastmath=_FAST)
def wave_exact(
    wp: tuple[np.ndarray, np.ndarray], pts: np.ndarray, t: float, u: np.ndarray, a: np.ndarray
) -> None:
    """Velocity ``u`` and local acceleration ``a`` (each ``(P, 3)``) at world points: the direct sum.

    Parameters
    ----------
    wp : tuple of numpy.ndarray
        :func:`pack`'s arrays.
    pts : numpy.ndarray
        World points ``(P, 3)`` [m].
    t : float
        Time [s].
    u, a : numpy.ndarray
        Outputs ``(P, 3)``.
    """
    C, S = wp
    h = S[_DEPTH]
    for p in range(pts.shape[0]):
        zeta = _clamped_zeta(pts[p, 2], S)
        ux = uy = uz = ax = ay = az = 0.0
        for j in range(C.shape[1]):
            k = C[_K, j]
            theta = C[_KX, j] * pts[p, 0] + C[_KY, j] * pts[p, 1] - C[_OMEGA, j] * t + C[_PHASE, j]
            c, s = math.cos(theta), math.sin(theta)
            e, q = _exp_floor(k * zeta), _exp_floor(-k * (zeta + 2.0 * h))
            fc, fs = (e + q) * C[_CDEN, j], (e - q) * C[_CDEN, j]
            ux += C[_AWC, j] * fc * c
            uy += C[_AWS, j] * fc * c
            uz += C[_AW, j] * fs * s
            ax += C[_AW2C, j] * fc * s
            ay += C[_AW2S, j] * fc * s
            az -= C[_AW2, j] * fs * c
        u[p, 0], u[p, 1], u[p, 2] = ux, uy, uz
        a[p, 0], a[p, 1], a[p, 2] = ax, ay, az


@nb.njit(cache=True)
def wave_elevation(wp: tuple[np.ndarray, np.ndarray], x: float, y: float, t: float) -> float:
    """Elevation ``η`` [m] of the free surface above ``z_surface`` at ``(x, y)``: the direct sum.

    Parameters
    ----------
    wp : tuple of numpy.ndarray
        :func:`pack`'s arrays.
    x, y : float
        Horizontal world coordinates [m].
    t : float
        Time [s].

    Returns
    -------
    float
    """
    C = wp[0]
    eta = 0.0
    for j in range(C.shape[1]):
        eta += C[_A, j] * math.cos(C[_KX, j] * x + C[_KY, j] * y - C[_OMEGA, j] * t + C[_PHASE, j])
    return eta


# layout of the fast state (rows of a (3 + 5P, max(N, 5)) array)
_T_LAST, _T_COUNT, _T_VALID, _NPTS = range(4)  # row 0
_PX, _PY, _PZETA, _PCOUNT, _PVALID = range(5)  # the first row of each point's five


@nb.njit(cache=True)
def fast_state(wp: tuple[np.ndarray, np.ndarray], P: int) -> np.ndarray:
    """The working state of :func:`fast_eval` for ``P`` points (its only allocation).

    Parameters
    ----------
    wp : tuple of numpy.ndarray
        :func:`pack`'s arrays.
    P : int
        Number of points of every later call.

    Returns
    -------
    numpy.ndarray
        ``(3 + 5P, max(N, 5))`` float64: row 0 the time header, rows 1-2 ``e^{-iωt}``, then
        per point a header (position, call count) and the rows ``e^{i(k·x+φ)}`` (two),
        ``F_c``, ``F_s``.  Nothing is valid yet: the first call computes everything exactly.
    """
    st = np.zeros((3 + 5 * P, max(wp[0].shape[1], 5)))
    st[0, _NPTS] = P
    return st


@nb.njit(cache=True, fastmath=_FAST)
def _time_phasors(C: np.ndarray, S: np.ndarray, st: np.ndarray, t: float) -> None:
    """``e^{-iωt}``: one recurrence step when ``t`` advanced by ``L``, else exact."""
    head, tr, ti = st[0], st[1], st[2]
    L = S[_L]
    step = (t - head[_T_LAST]) - L
    if head[_T_VALID] != 0.0 and head[_T_COUNT] < ANCHOR_CALLS and abs(step) <= _TIME_ULPS * max(abs(t), L):
        for j in range(C.shape[1]):
            r = tr[j] * C[_STEP_R, j] - ti[j] * C[_STEP_I, j]
            ti[j] = tr[j] * C[_STEP_I, j] + ti[j] * C[_STEP_R, j]
            tr[j] = r
        head[_T_COUNT] += 1.0
    else:
        for j in range(C.shape[1]):
            tr[j], ti[j] = math.cos(C[_OMEGA, j] * t), -math.sin(C[_OMEGA, j] * t)
        head[_T_COUNT] = 0.0
    head[_T_LAST], head[_T_VALID] = t, 1.0


@nb.njit(cache=True)
def _anchor(
    C: np.ndarray,
    S: np.ndarray,
    xr: np.ndarray,
    xi: np.ndarray,
    fc: np.ndarray,
    fs: np.ndarray,
    x: float,
    y: float,
    zeta: float,
) -> None:
    """Exact ``e^{i(k·x+φ)}``, ``F_c`` and ``F_s`` of one point."""
    h = S[_DEPTH]
    for j in range(C.shape[1]):
        ang = C[_KX, j] * x + C[_KY, j] * y + C[_PHASE, j]
        xr[j], xi[j] = math.cos(ang), math.sin(ang)
        e, q = _exp_floor(C[_K, j] * zeta), _exp_floor(-C[_K, j] * (zeta + 2.0 * h))
        fc[j], fs[j] = (e + q) * C[_CDEN, j], (e - q) * C[_CDEN, j]


# The two loops below are functions of their own, not inlined: alone, each vectorises; fused
# into fast_eval, LLVM's run-time alias checks of the many state rows fail and it runs scalar
# (measured: 1.9 µs instead of 1.0 µs for 64 components and 5 points).
@nb.njit(cache=True, fastmath=_FAST)
def _advance(
    C: np.ndarray,
    xr: np.ndarray,
    xi: np.ndarray,
    fc: np.ndarray,
    fs: np.ndarray,
    dx: float,
    dy: float,
    dz: float,
) -> None:
    """Multiply ``e^{i(k·x+φ)}`` by ``e^{ik·Δx}`` and turn ``(F_c, F_s)`` by ``kΔζ`` (Taylor, degree 6)."""
    for j in range(C.shape[1]):
        al = C[_KX, j] * dx + C[_KY, j] * dy
        be = C[_K, j] * dz
        a2, b2 = al * al, be * be
        # cos, sin, cosh, sinh: the even and odd parts of the two exponential series
        cos_a = 1.0 - a2 * (0.5 - a2 * (1.0 / 24.0 - a2 * (1.0 / 720.0)))
        sin_a = al * (1.0 - a2 * (1.0 / 6.0 - a2 * (1.0 / 120.0)))
        cosh_b = 1.0 + b2 * (0.5 + b2 * (1.0 / 24.0 + b2 * (1.0 / 720.0)))
        sinh_b = be * (1.0 + b2 * (1.0 / 6.0 + b2 * (1.0 / 120.0)))
        r = xr[j] * cos_a - xi[j] * sin_a
        xi[j] = xr[j] * sin_a + xi[j] * cos_a
        xr[j] = r
        # cosh(u + b) = cosh u cosh b + sinh u sinh b, sinh(u + b) = sinh u cosh b + cosh u sinh b
        f = fc[j] * cosh_b + fs[j] * sinh_b
        fs[j] = fs[j] * cosh_b + fc[j] * sinh_b
        fc[j] = f


@nb.njit(cache=True, fastmath=_FAST)
def _accumulate(
    C: np.ndarray,
    tr: np.ndarray,
    ti: np.ndarray,
    xr: np.ndarray,
    xi: np.ndarray,
    fc: np.ndarray,
    fs: np.ndarray,
    u: np.ndarray,
    a: np.ndarray,
    p: int,
) -> None:
    """The sums of :func:`wave_exact` from the phasors of one point (row ``p`` of ``u`` and ``a``)."""
    ux = uy = uz = ax = ay = az = 0.0
    for j in range(C.shape[1]):
        # e^{iθ} = e^{i(k·x+φ)} e^{-iωt}
        c = xr[j] * tr[j] - xi[j] * ti[j]
        s = xr[j] * ti[j] + xi[j] * tr[j]
        ux += C[_AWC, j] * fc[j] * c
        uy += C[_AWS, j] * fc[j] * c
        uz += C[_AW, j] * fs[j] * s
        ax += C[_AW2C, j] * fc[j] * s
        ay += C[_AW2S, j] * fc[j] * s
        az -= C[_AW2, j] * fs[j] * c
    u[p, 0], u[p, 1], u[p, 2] = ux, uy, uz
    a[p, 0], a[p, 1], a[p, 2] = ax, ay, az


@nb.njit(cache=True)
def fast_eval(
    wp: tuple[np.ndarray, np.ndarray], st: np.ndarray, pts: np.ndarray, t: float, u: np.ndarray, a: np.ndarray
) -> None:
    """:func:`wave_exact`'s outputs from phasors advanced by recurrence (no allocation).

    - ``e^{-iωt}`` is multiplied by ``e^{-iωL}`` when ``t`` is the last call's time plus ``L``
      (to four ulps of ``t``), and recomputed exactly otherwise and after 256 steps;
    - per point and component, ``e^{i(k·x+φ)}`` is multiplied by ``e^{ik·Δx}`` and the pair
      ``(F_c, F_s)`` turned by the hyperbolic rotation of ``kΔζ``, from the degree-6 Taylor
      series (truncation below ``0.05⁷/7! = 1.6e-13``), when ``k_max |Δx_h|`` and
      ``k_max |Δζ|`` are at most 0.05 (``Δ`` from the point's last call); they are recomputed
      exactly otherwise, on the first call and after 256 calls of the point (staggered
      between points, so that the exact work spreads over the calls).

    Parameters
    ----------
    wp : tuple of numpy.ndarray
        :func:`pack`'s arrays.
    st : numpy.ndarray
        :func:`fast_state`'s array, for the same number of points.
    pts : numpy.ndarray
        World points ``(P, 3)`` [m].
    t : float
        Time [s].
    u, a : numpy.ndarray
        Outputs ``(P, 3)``: velocity [m/s] and local acceleration [m/s²].
    """
    C, S = wp
    npts = pts.shape[0]
    if st[0, _NPTS] != npts:
        raise ValueError("fast_eval: the state was made for another number of points")
    _time_phasors(C, S, st, t)
    kmax = S[_KMAX]
    for p in range(npts):
        head = st[3 + 5 * p]
        xr, xi, fc, fs = st[4 + 5 * p], st[5 + 5 * p], st[6 + 5 * p], st[7 + 5 * p]
        x, y = pts[p, 0], pts[p, 1]
        zeta = _clamped_zeta(pts[p, 2], S)
        dx, dy, dz = x - head[_PX], y - head[_PY], zeta - head[_PZETA]
        reach = kmax * max(math.sqrt(dx * dx + dy * dy), abs(dz))
        if head[_PVALID] == 0.0 or head[_PCOUNT] >= ANCHOR_CALLS or reach > TAYLOR_LIMIT:
            _anchor(C, S, xr, xi, fc, fs, x, y, zeta)
            head[_PCOUNT] = float((p * ANCHOR_CALLS) // npts)
            head[_PVALID] = 1.0
        else:
            if reach > 0.0:
                _advance(C, xr, xi, fc, fs, dx, dy, dz)
            head[_PCOUNT] += 1.0
        head[_PX], head[_PY], head[_PZETA] = x, y, zeta
        _accumulate(C, st[1], st[2], xr, xi, fc, fs, u, a, p)


@nb.njit(cache=True, fastmath=_FAST)
def fast_elevation(wp: tuple[np.ndarray, np.ndarray], st: np.ndarray, p: int) -> float:
    """Elevation ``η`` [m] at point ``p``'s horizontal position and time of the last :func:`fast_eval`.

    From the evaluator's own phasors, ``Σ a Re(e^{i(k·x+φ)} e^{-iωt})``: no trigonometry.

    Parameters
    ----------
    wp : tuple of numpy.ndarray
        :func:`pack`'s arrays.
    st : numpy.ndarray
        :func:`fast_state`, after at least one :func:`fast_eval`.
    p : int
        Point index.

    Returns
    -------
    float
    """
    C = wp[0]
    tr, ti = st[1], st[2]
    xr, xi = st[4 + 5 * p], st[5 + 5 * p]
    acc = 0.0
    for j in range(C.shape[1]):
        acc += C[_A, j] * (xr[j] * tr[j] - xi[j] * ti[j])
    return acc
