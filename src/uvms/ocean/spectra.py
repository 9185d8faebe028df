"""Wave spectra, directional spreading and the linear dispersion relation (NumPy, setup time).

Everything here runs once per scenario, before the simulation loop; the loop evaluates the
components made from it with the compiled code of :mod:`uvms.ocean.waves`.

- :func:`pierson_moskowitz` and :func:`jonswap`: one-sided spectra ``S(ω)`` [m² s/rad] in the
  Hs/Tp form, the JONSWAP one normalised numerically (``m0 = Hs²/16`` to ~1e-14) or by the
  approximate factor ``A_γ = 1 - 0.287 ln γ``;
- :func:`energy_fraction`, :func:`energy_quantile` and :func:`band_centroid`: the cumulative
  energy ``F(ω) = m0(0..ω)/m0`` of a spectrum, its inverse and the energy centroid of a band,
  used by the equal-energy discretisation;
- :func:`spreading` and :func:`spreading_quantile`: the ``cos^{2s}((β-β0)/2)`` directional
  spreading and its inverse CDF (closed form, incomplete beta function);
- :func:`wave_number`: ``ω² = g k tanh(k h)`` solved by Newton's method.

Computation of the spectra's cumulative energy.  With ``x = ω/ωp`` and ``U(x) =
exp(-5/4 x⁻⁴)``, the Pierson-Moskowitz spectrum is ``S = Hs²/(16 ωp) U'(x)``: its energy
fraction is ``U(x)`` and its first moment has the closed form ``∫₀ˣ x U' dx = (5/4)^{1/4}
Γ(3/4) Q(3/4, 5/4 x⁻⁴)`` (``Q`` the regularised upper incomplete gamma function).  JONSWAP
multiplies ``U'`` by ``γ^r``; the excess ``(γ^r - 1) U'`` is non-zero only near the peak
(below 1e-21 outside ``0.3 < x < 3``), where it is integrated by Gauss-Legendre panels of
width 0.01 (10 nodes each, the σ switch at ``x = 1`` on a panel edge).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import special

from uvms.errors import ConfigError
from uvms.validation import Range, check_choice, check_vector

__all__ = [
    "HS",
    "TP",
    "GAMMA",
    "SPREADING_S",
    "DEPTH",
    "GRAVITY",
    "SPECTRA",
    "NORMALISATIONS",
    "pierson_moskowitz",
    "jonswap",
    "spectrum",
    "jonswap_normalisation",
    "spectrum_m0",
    "energy_fraction",
    "energy_quantile",
    "band_centroid",
    "spreading_constant",
    "spreading",
    "spreading_quantile",
    "wave_number",
    "OMEGA",
    "DISCRETISATIONS",
    "Q_LOW",
    "Q_HIGH",
    "MIN_BAND_ENERGY",
    "omega_band",
    "discretise",
]

#: Significant wave height: the largest measured are about 20 m.
HS = Range(low=0.0, low_open=True, high=50.0, unit="m", why="sea states up to twice the largest measured")
#: Peak period: from wave-tank scale to the longest swell.
TP = Range(low=0.1, high=100.0, unit="s", why="wave-tank waves to the longest swell")
#: JONSWAP peak enhancement (1: Pierson-Moskowitz; DNV-RP-C205 gives 1 to 7, up to 20 is tolerated).
GAMMA = Range(low=1.0, high=20.0, why="1 is Pierson-Moskowitz; field seas 1 to 7")
#: Spreading exponent s of cos^{2s}((β-β0)/2).
SPREADING_S = Range(low=1.0, high=1000.0, why="s >= 1 (wind sea ~ 1 to 10, swell up to ~ 100)")
#: Water depth.
DEPTH = Range(low=0.0, low_open=True, high=12000.0, unit="m", why="the deepest ocean is ~ 11 km")
#: Acceleration of gravity.
GRAVITY = Range(low=0.0, low_open=True, high=100.0, unit="m/s^2", why="Earth 9.81; other bodies allowed")

#: Spectrum names accepted by :func:`spectrum`.
SPECTRA = ("jonswap", "pm")
#: JONSWAP normalisations: numerical (exact m0) or the approximate factor 1 - 0.287 ln γ.
NORMALISATIONS = ("numerical", "approx")
#: One bound of ``omega_range``.
OMEGA = Range(low=0.0, low_open=True, high=1000.0, unit="rad/s", why="ripples are below ~ 400 rad/s")
#: Discretisation names of :func:`discretise`.
DISCRETISATIONS = ("equal-energy", "equal-dw")
#: Default band: between these quantiles of the spectrum's energy (0.2 % of m0 left out).
Q_LOW = 0.001
Q_HIGH = 0.999
#: A band holding less than this fraction of m0 is taken for a mistake (Hz for rad/s...).
MIN_BAND_ENERGY = 1e-6

# JONSWAP peak widths below and above the peak (Hasselmann et al. 1973)
SIGMA_BELOW = 0.07
SIGMA_ABOVE = 0.09

# the excess (γ^r - 1) U'(x) is below 1e-21 outside [X_LO, X_HI] for every γ <= 20
_X_LO = 0.3
_X_HI = 3.0
_EDGES = np.concatenate([np.linspace(_X_LO, 1.0, 71), np.linspace(1.0, _X_HI, 201)[1:]])
_GL_T, _GL_W = np.polynomial.legendre.leggauss(10)


def _check_array(field: str, value: ArrayLike) -> NDArray[np.float64]:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ConfigError(field, "must be an array of numbers") from None
    if not np.all(np.isfinite(arr)):
        raise ConfigError(field, "must be finite (found NaN or inf)")
    return arr


def _pm_density(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """``U'(x) = 5 x⁻⁵ exp(-5/4 x⁻⁴)``, 0 for ``x <= 0`` and where it underflows (no 0·inf)."""
    out = np.zeros_like(x)
    # below x = 0.2, 5/4 x^-4 > 781: the density is below 1e-336, zero in float64
    ok = x > 0.2
    xi = x[ok]
    out[ok] = 5.0 * xi**-5 * np.exp(-1.25 * xi**-4)
    return out


def _enhancement(x: NDArray[np.float64], gamma: float) -> NDArray[np.float64]:
    """The JONSWAP peak factor ``γ^r``, ``r = exp(-(x-1)²/(2σ²))``."""
    sigma = np.where(x <= 1.0, SIGMA_BELOW, SIGMA_ABOVE)
    r = np.exp(-((x - 1.0) ** 2) / (2.0 * sigma**2))
    result: NDArray[np.float64] = gamma**r
    return result


@functools.lru_cache(maxsize=64)
def _excess_table(gamma: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Cumulative ``∫ (γ^r - 1) U' dx`` and ``∫ x (γ^r - 1) U' dx`` at the panel edges."""
    a, b = _EDGES[:-1, None], _EDGES[1:, None]
    nodes = a + (b - a) * (_GL_T + 1.0) / 2.0
    h = (_enhancement(nodes, gamma) - 1.0) * _pm_density(nodes) * (b - a) / 2.0 * _GL_W
    zero = np.zeros(1)
    return np.concatenate([zero, np.cumsum(h.sum(axis=1))]), np.concatenate(
        [zero, np.cumsum((h * nodes).sum(axis=1))]
    )


def _excess(x: NDArray[np.float64], gamma: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``∫₀ˣ (γ^r - 1) U' dx`` and ``∫₀ˣ x (γ^r - 1) U' dx`` at the points ``x``."""
    cum0, cum1 = _excess_table(gamma)
    xc = np.clip(x, _X_LO, _X_HI)
    i = np.clip(np.searchsorted(_EDGES, xc, side="right") - 1, 0, _EDGES.size - 2)
    a = _EDGES[i]
    # the partial panel [a, x] lies inside one smooth panel: 10 Gauss nodes are exact to rounding
    nodes = a[..., None] + (xc - a)[..., None] * (_GL_T + 1.0) / 2.0
    h = (_enhancement(nodes, gamma) - 1.0) * _pm_density(nodes) * _GL_W * ((xc - a) / 2.0)[..., None]
    return cum0[i] + h.sum(axis=-1), cum1[i] + (h * nodes).sum(axis=-1)


def _check_sea(hs: float, tp: float, gamma: float) -> tuple[float, float, float]:
    return HS.check("waves.hs", hs), TP.check("waves.tp", tp), GAMMA.check("waves.gamma", gamma)


def jonswap_normalisation(gamma: float, normalisation: str = "numerical") -> float:
    """The factor ``A_γ`` that makes JONSWAP's ``m0`` equal ``Hs²/16``.

    Parameters
    ----------
    gamma : float
        Peak enhancement factor γ in [1, 20].
    normalisation : {"numerical", "approx"}
        ``"numerical"``: ``1/(1 + ∫(γ^r - 1) U' dx)``, exact to ~1e-14; ``"approx"``: the
        closed-form approximation ``1 - 0.287 ln γ`` (DNV-RP-C205, section 3.5): ``m0`` within
        2 % of ``Hs²/16`` for ``1 <= γ <= 7`` (0.24 % at 3.3, 1.8 % at 7), 39 % low at ``γ = 20``.

    Returns
    -------
    float
    """
    gamma = GAMMA.check("waves.gamma", gamma)
    check_choice("waves.normalisation", normalisation, NORMALISATIONS)
    if normalisation == "approx":
        return 1.0 - 0.287 * math.log(gamma)
    return 1.0 / (1.0 + float(_excess_table(gamma)[0][-1]))


def pierson_moskowitz(omega: ArrayLike, hs: float, tp: float) -> NDArray[np.float64]:
    """Pierson-Moskowitz spectrum in the Hs/Tp form (ITTC, Bretschneider).

    ``S(ω) = (5/16) Hs² ωp⁴ ω⁻⁵ exp(-5/4 (ωp/ω)⁴)``, ``ωp = 2π/Tp``; ``m0 = Hs²/16`` exactly.

    Parameters
    ----------
    omega : array_like
        Angular frequencies [rad/s]; ``S = 0`` for ``ω <= 0``.
    hs : float
        Significant wave height [m], in (0, 50].
    tp : float
        Peak period [s], in [0.1, 100].

    Returns
    -------
    numpy.ndarray
        ``S(ω)`` [m² s/rad], the shape of ``omega``.
    """
    hs, tp, _ = _check_sea(hs, tp, 1.0)
    omega_p = 2.0 * math.pi / tp
    x = _check_array("omega", omega) / omega_p
    return hs**2 / (16.0 * omega_p) * _pm_density(x)


def jonswap(
    omega: ArrayLike, hs: float, tp: float, gamma: float = 3.3, normalisation: str = "numerical"
) -> NDArray[np.float64]:
    """JONSWAP spectrum: Pierson-Moskowitz times the peak enhancement, normalised to ``Hs``.

    ``S(ω) = A_γ S_PM(ω) γ^r``, ``r = exp(-(ω-ωp)²/(2σ²ωp²))``, ``σ = 0.07`` for ``ω <= ωp``
    and 0.09 above (Hasselmann et al. 1973; DNV-RP-C205 section 3.5).

    Parameters
    ----------
    omega : array_like
        Angular frequencies [rad/s]; ``S = 0`` for ``ω <= 0``.
    hs : float
        Significant wave height [m], in (0, 50].
    tp : float
        Peak period [s], in [0.1, 100].
    gamma : float
        Peak enhancement factor in [1, 20] (1 gives Pierson-Moskowitz).
    normalisation : {"numerical", "approx"}
        How ``A_γ`` is found (see :func:`jonswap_normalisation`).

    Returns
    -------
    numpy.ndarray
        ``S(ω)`` [m² s/rad], the shape of ``omega``.
    """
    hs, tp, gamma = _check_sea(hs, tp, gamma)
    omega_p = 2.0 * math.pi / tp
    x = _check_array("omega", omega) / omega_p
    scale = jonswap_normalisation(gamma, normalisation) * hs**2 / (16.0 * omega_p)
    return scale * _pm_density(x) * _enhancement(x, gamma)


def spectrum(
    omega: ArrayLike,
    kind: str,
    hs: float,
    tp: float,
    gamma: float = 3.3,
    normalisation: str = "numerical",
) -> NDArray[np.float64]:
    """The spectrum named ``kind`` ("jonswap" or "pm"; ``gamma`` is ignored for "pm").

    Parameters
    ----------
    omega : array_like
        Angular frequencies [rad/s].
    kind : {"jonswap", "pm"}
        Spectrum name.
    hs : float
        Significant wave height [m].
    tp : float
        Peak period [s].
    gamma : float
        JONSWAP peak enhancement factor.
    normalisation : {"numerical", "approx"}
        JONSWAP normalisation.

    Returns
    -------
    numpy.ndarray
        ``S(ω)`` [m² s/rad].
    """
    if check_choice("waves.spectrum", kind, SPECTRA) == "pm":
        return pierson_moskowitz(omega, hs, tp)
    return jonswap(omega, hs, tp, gamma, normalisation)


def spectrum_m0(hs: float, gamma: float = 1.0, normalisation: str = "numerical") -> float:
    """The zeroth moment ``m0 = ∫ S dω`` [m²] of the spectrum as defined (``Hs²/16`` unless approximate).

    Parameters
    ----------
    hs : float
        Significant wave height [m].
    gamma : float
        Peak enhancement (1: Pierson-Moskowitz).
    normalisation : {"numerical", "approx"}
        JONSWAP normalisation.

    Returns
    -------
    float
    """
    hs = HS.check("waves.hs", hs)
    ratio = jonswap_normalisation(gamma, normalisation) / jonswap_normalisation(gamma, "numerical")
    return hs**2 / 16.0 * ratio


def energy_fraction(omega: ArrayLike, tp: float, gamma: float = 1.0) -> NDArray[np.float64]:
    """Fraction ``F(ω) = ∫₀^ω S dω' / m0`` of a JONSWAP (γ = 1: PM) spectrum's energy below ``ω``.

    Parameters
    ----------
    omega : array_like
        Angular frequencies [rad/s].
    tp : float
        Peak period [s].
    gamma : float
        Peak enhancement (the shape does not depend on ``Hs`` nor on the normalisation).

    Returns
    -------
    numpy.ndarray
        Values in [0, 1].
    """
    tp, gamma = TP.check("waves.tp", tp), GAMMA.check("waves.gamma", gamma)
    x = _check_array("omega", omega) * tp / (2.0 * math.pi)
    return _fraction_x(x, gamma)


def _u_of_x(x: NDArray[np.float64]) -> NDArray[np.float64]:
    with np.errstate(divide="ignore", over="ignore"):
        return np.where(x > 0.0, np.exp(-1.25 / np.where(x > 0.0, x, 1.0) ** 4), 0.0)


def _x_of_u(u: NDArray[np.float64]) -> NDArray[np.float64]:
    with np.errstate(divide="ignore"):
        return (1.25 / -np.log(u)) ** 0.25


def _fraction_x(x: NDArray[np.float64], gamma: float) -> NDArray[np.float64]:
    u = _u_of_x(x)
    if gamma == 1.0:
        return u
    total = 1.0 + _excess_table(gamma)[0][-1]
    result: NDArray[np.float64] = (u + _excess(x, gamma)[0]) / total
    return result


def _moment_x(x: NDArray[np.float64], gamma: float) -> NDArray[np.float64]:
    """``∫₀ˣ x' dF(x')``, the first moment of the energy fraction (in units of ωp)."""
    with np.errstate(divide="ignore", over="ignore"):
        v = 1.25 / np.where(x > 0.0, x, 1e-300) ** 4
    pm = 1.25**0.25 * special.gamma(0.75) * special.gammaincc(0.75, v)
    if gamma == 1.0:
        return np.asarray(pm, dtype=np.float64)
    cum0, _ = _excess_table(gamma)
    result: NDArray[np.float64] = (pm + _excess(x, gamma)[1]) / (1.0 + cum0[-1])
    return result


def energy_quantile(q: ArrayLike, tp: float, gamma: float = 1.0) -> NDArray[np.float64]:
    """The frequency ``ω`` [rad/s] below which the fraction ``q`` of the energy lies (``F⁻¹``).

    Solved in ``u = exp(-5/4 (ωp/ω)⁴)``, where ``dF/du = γ^r / (1 + excess)`` lies between
    two positive bounds: Newton's method kept inside a bisection bracket, to ``|ΔF| < 1e-15``.

    Parameters
    ----------
    q : array_like
        Energy fractions in (0, 1).
    tp : float
        Peak period [s].
    gamma : float
        Peak enhancement (1: Pierson-Moskowitz).

    Returns
    -------
    numpy.ndarray
        Frequencies [rad/s], the shape of ``q``.
    """
    tp, gamma = TP.check("waves.tp", tp), GAMMA.check("waves.gamma", gamma)
    target = _check_array("q", q)
    if np.any((target <= 0.0) | (target >= 1.0)):
        raise ConfigError("q", "must lie strictly between 0 and 1", "(0, 1)")
    omega_p = 2.0 * math.pi / tp
    if gamma == 1.0:
        return omega_p * _x_of_u(target)
    total = 1.0 + _excess_table(gamma)[0][-1]
    lo, hi = np.zeros_like(target), np.ones_like(target)
    u = target.copy()
    for _ in range(100):
        x = _x_of_u(u)
        f = (u + _excess(x, gamma)[0]) / total - target
        lo, hi = np.where(f < 0.0, u, lo), np.where(f > 0.0, u, hi)
        step = f * total / _enhancement(x, gamma)
        new = u - step
        # a Newton step outside the bracket is replaced by bisection
        out = (new <= lo) | (new >= hi)
        new = np.where(out, 0.5 * (lo + hi), new)
        if np.all(np.abs(f) < 1e-15) or np.all(new == u):
            break
        u = new
    return omega_p * _x_of_u(u)


def band_centroid(
    omega_lo: ArrayLike, omega_hi: ArrayLike, tp: float, gamma: float = 1.0
) -> NDArray[np.float64]:
    """Energy centroid ``∫ω S dω / ∫S dω`` [rad/s] of each band ``[omega_lo, omega_hi]``.

    Parameters
    ----------
    omega_lo, omega_hi : array_like
        Band edges [rad/s], ``0 < lo < hi``; bands holding no energy give NaN.
    tp : float
        Peak period [s].
    gamma : float
        Peak enhancement (1: Pierson-Moskowitz).

    Returns
    -------
    numpy.ndarray
    """
    tp, gamma = TP.check("waves.tp", tp), GAMMA.check("waves.gamma", gamma)
    omega_p = 2.0 * math.pi / tp
    xa = _check_array("omega_lo", omega_lo) / omega_p
    xb = _check_array("omega_hi", omega_hi) / omega_p
    energy = _fraction_x(xb, gamma) - _fraction_x(xa, gamma)
    with np.errstate(invalid="ignore", divide="ignore"):
        result: NDArray[np.float64] = omega_p * (_moment_x(xb, gamma) - _moment_x(xa, gamma)) / energy
    return np.where(energy > 0.0, result, np.nan)


def spreading_constant(s: float) -> float:
    """``C(s) = Γ(s+1) / (2√π Γ(s+1/2))``, which makes ``∫_{-π}^{π} C cos^{2s}(θ/2) dθ = 1``.

    Equal to ``Γ(s+1)² 2^{2s-1} / (π Γ(2s+1))`` by Legendre's duplication formula.

    Parameters
    ----------
    s : float
        Spreading exponent, in [1, 1000].

    Returns
    -------
    float
    """
    s = SPREADING_S.check("waves.spreading_s", s)
    return math.exp(math.lgamma(s + 1.0) - math.lgamma(s + 0.5)) / (2.0 * math.sqrt(math.pi))


def spreading(beta: ArrayLike, s: float, beta0: float = 0.0) -> NDArray[np.float64]:
    """Directional spreading ``D(β) = C(s) cos^{2s}((β - β0)/2)`` [1/rad] (Longuet-Higgins et al. 1963).

    Parameters
    ----------
    beta : array_like
        Propagation directions [rad].
    s : float
        Spreading exponent, in [1, 1000].
    beta0 : float
        Mean propagation direction [rad].

    Returns
    -------
    numpy.ndarray
    """
    c = spreading_constant(s)
    half = (_check_array("beta", beta) - beta0) / 2.0
    return c * np.cos(half) ** (2.0 * s)


def spreading_quantile(q: ArrayLike, s: float, beta0: float = 0.0) -> NDArray[np.float64]:
    """Inverse CDF of :func:`spreading`: the direction in ``β0 + [-π, π]`` below which ``q`` of it lies.

    ``∫₀^θ cos^{2s}(θ'/2) dθ' = B(1/2, s+1/2) I_{sin²(θ/2)}(1/2, s+1/2)`` (``v = sin²(θ'/2)``),
    so ``θ = ±2 arcsin √(I⁻¹(|2q - 1|; 1/2, s + 1/2))``.

    Parameters
    ----------
    q : array_like
        Fractions in [0, 1].
    s : float
        Spreading exponent, in [1, 1000].
    beta0 : float
        Mean propagation direction [rad].

    Returns
    -------
    numpy.ndarray
        Directions [rad].
    """
    s = SPREADING_S.check("waves.spreading_s", s)
    frac = _check_array("q", q)
    if np.any((frac < 0.0) | (frac > 1.0)):
        raise ConfigError("q", "must lie in [0, 1]", "[0, 1]")
    v = special.betaincinv(0.5, s + 0.5, np.abs(2.0 * frac - 1.0))
    return beta0 + np.sign(frac - 0.5) * 2.0 * np.arcsin(np.sqrt(v))


def wave_number(omega: ArrayLike, depth: float, g: float = 9.81) -> NDArray[np.float64]:
    """Wave number ``k`` [rad/m] of the linear dispersion relation ``ω² = g k tanh(k h)``.

    Newton's method on ``y tanh y = ω² h / g`` (``y = k h``) from the explicit approximation
    ``y ≈ x coth(x^{3/4})^{2/3}``, ``x = ω² h/g`` (Fenton & McKee 1990, error below 1.7 %);
    three or four steps reach rounding.

    Parameters
    ----------
    omega : array_like
        Angular frequencies [rad/s], > 0.
    depth : float
        Water depth h [m], in (0, 12000].
    g : float
        Acceleration of gravity [m/s²].

    Returns
    -------
    numpy.ndarray
        ``k``, the shape of ``omega``.
    """
    h = DEPTH.check("waves.depth", depth)
    g = GRAVITY.check("waves.g", g)
    w = _check_array("omega", omega)
    if np.any(w <= 0.0):
        raise ConfigError("omega", "must be > 0", "(0, inf) rad/s")
    x = w**2 * h / g
    y = x / np.tanh(x**0.75) ** (2.0 / 3.0)
    for _ in range(30):
        t = np.tanh(y)
        # sech² y = 4 e^{-2y} / (1 + e^{-2y})²: no overflow of cosh for deep water
        e = np.exp(-2.0 * y)
        step = (y * t - x) / (t + y * 4.0 * e / (1.0 + e) ** 2)
        y = y - step
        if np.all(np.abs(step) <= 1e-16 * y):
            break
    k: NDArray[np.float64] = y / h
    return k


def omega_band(
    omega_range: Sequence[float] | None, tp: float, gamma: float = 1.0
) -> tuple[float, float, float, float]:
    """The band to discretise and the energy fractions at its ends, ``(ω_lo, ω_hi, F(ω_lo), F(ω_hi))``.

    Parameters
    ----------
    omega_range : (float, float) or None
        ``[ω_lo, ω_hi]`` [rad/s]; ``None``: the quantiles :data:`Q_LOW` and :data:`Q_HIGH` of
        the energy (0.1 % and 99.9 %: 0.2 % of ``m0`` left out, ``Hs`` 0.1 % low).
    tp : float
        Peak period [s].
    gamma : float
        Peak enhancement (1: Pierson-Moskowitz).

    Returns
    -------
    tuple of float

    Raises
    ------
    ConfigError
        ``waves.omega_range`` not increasing, out of range, or holding less than
        :data:`MIN_BAND_ENERGY` of the energy.
    """
    if omega_range is None:
        lo, hi = energy_quantile(np.array([Q_LOW, Q_HIGH]), tp, gamma)
        return float(lo), float(hi), Q_LOW, Q_HIGH
    lo, hi = check_vector("waves.omega_range", omega_range, 2)
    lo, hi = OMEGA.check("waves.omega_range[0]", lo), OMEGA.check("waves.omega_range[1]", hi)
    if hi <= lo:
        raise ConfigError("waves.omega_range", f"must be increasing, got [{lo:g}, {hi:g}]", "0 < lo < hi")
    q_lo, q_hi = energy_fraction(np.array([lo, hi]), tp, gamma)
    if q_hi - q_lo < MIN_BAND_ENERGY:
        d_lo, d_hi = energy_quantile(np.array([Q_LOW, Q_HIGH]), tp, gamma)
        raise ConfigError(
            "waves.omega_range",
            f"[{lo:g}, {hi:g}] rad/s holds {q_hi - q_lo:.3g} of the spectrum's energy (less than "
            f"{MIN_BAND_ENERGY:g}; the peak is at {2 * math.pi / tp:.4g} rad/s)",
            f"a band holding energy, e.g. the default [{d_lo:.4g}, {d_hi:.4g}] rad/s",
        )
    return lo, hi, float(q_lo), float(q_hi)


def discretise(
    kind: str,
    hs: float,
    tp: float,
    gamma: float,
    n: int,
    method: str = "equal-energy",
    omega_range: Sequence[float] | None = None,
    normalisation: str = "numerical",
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Frequencies and amplitudes of ``n`` components representing a spectrum's band.

    Parameters
    ----------
    kind : {"jonswap", "pm"}
        Spectrum.
    hs, tp, gamma : float
        Significant wave height [m], peak period [s], peak enhancement (ignored for "pm").
    n : int
        Number of components (>= 1).
    method : {"equal-energy", "equal-dw"}
        ``"equal-energy"``: ``n`` bins holding ``1/n`` of the band's energy each, ``ω_j`` at
        the bin's energy centroid, ``a_j = √(2 m0_bin)``; ``"equal-dw"``: ``n`` bins of equal
        width ``Δω``, ``ω_j`` at the midpoints, ``a_j = √(2 S(ω_j) Δω)``.
    omega_range : (float, float) or None
        The band (see :func:`omega_band`).
    normalisation : {"numerical", "approx"}
        JONSWAP normalisation.

    Returns
    -------
    omega : numpy.ndarray
        ``(n,)`` [rad/s], increasing.
    amplitude : numpy.ndarray
        ``(n,)`` [m].
    """
    kind = check_choice("waves.spectrum", kind, SPECTRA)
    gamma = 1.0 if kind == "pm" else GAMMA.check("waves.gamma", gamma)
    check_choice("waves.discretisation", method, DISCRETISATIONS)
    lo, hi, q_lo, q_hi = omega_band(omega_range, tp, gamma)
    if method == "equal-energy":
        edges = np.empty(n + 1)
        edges[0], edges[-1] = lo, hi
        edges[1:-1] = energy_quantile(np.linspace(q_lo, q_hi, n + 1)[1:-1], tp, gamma)
        omega = band_centroid(edges[:-1], edges[1:], tp, gamma)
        m0 = spectrum_m0(hs, gamma, normalisation)
        amplitude = np.full(n, math.sqrt(2.0 * m0 * (q_hi - q_lo) / n))
    else:
        d_omega = (hi - lo) / n
        omega = np.asarray(lo + (np.arange(n) + 0.5) * d_omega, dtype=np.float64)
        amplitude = np.sqrt(2.0 * spectrum(omega, kind, hs, tp, gamma, normalisation) * d_omega)
    if not (np.all(np.isfinite(omega)) and np.sum(amplitude**2) > 0.0):
        raise ConfigError("waves.omega_range", "the discretised band holds no energy")
    return omega, amplitude
