"""Wave spectra, spreading, dispersion and discretisation against closed forms and references.

References independent of the code under test: ``scipy.integrate.quad`` for every moment
and cumulative energy, ``scipy.optimize`` for the peak and the dispersion roots, and the
spectra of ``wavespectra`` (4.9), which are written in frequency ``f`` [Hz] with Phillips'
constant ``α`` instead of ``Hs``::

    E(f) = α g² (2π)⁻⁴ f⁻⁵ exp(-5/4 (f/fp)⁻⁴) γ^r      (wavespectra, g = 9.80665)
    S(ω) = A_γ (5/16) Hs² ωp⁴ ω⁻⁵ exp(-5/4 (ωp/ω)⁴) γ^r  (uvms)

With ``E(f) df = S(ω) dω``, ``E(f) = 2π S(2πf)``; the two agree when
``α = A_γ (5/16) Hs² ωp⁴ / g²``.  With ``hs=`` instead, wavespectra rescales by its own
integration over the frequency grid it is given, so only the shape (a constant ratio)
can be compared at 1e-6: the constant is 1 to that grid integration's accuracy.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate, optimize, special

from uvms.errors import ConfigError
from uvms.ocean import spectra

HS, TP = 2.5, 9.0
WP = 2.0 * math.pi / TP
GAMMAS = [1.0, 2.0, 3.3, 7.0, 20.0]


def quad(f, a, b, points=None):
    """A tight adaptive quadrature (the reference integral)."""
    value, _ = integrate.quad(f, a, b, points=points, limit=500, epsabs=0.0, epsrel=1e-12)
    return value


def shape(w, gamma):
    """The unnormalised JONSWAP of the literature, written out with ``math`` (the reference)."""
    if w <= 0.2 * WP:
        return 0.0
    sigma = 0.07 if w <= WP else 0.09
    r = math.exp(-((w - WP) ** 2) / (2 * sigma**2 * WP**2))
    return 5 / 16 * HS**2 * WP**4 * w**-5 * math.exp(-1.25 * (WP / w) ** 4) * gamma**r


def full_integral(f):
    """``∫₀^∞ f dω``, split at the peak and mapped to infinity by quad."""
    return quad(f, 0.0, WP) + quad(f, WP, 3 * WP) + quad(f, 3 * WP, np.inf)


def reference(gamma):
    """The reference spectrum normalised by quadrature to ``m0 = Hs²/16``."""
    scale = HS**2 / 16 / full_integral(lambda w: shape(w, gamma))
    return lambda w: scale * shape(w, gamma)


def m0_by_quad(gamma, normalisation="numerical"):
    """``∫₀^∞ S dω`` of the code under test."""
    return full_integral(lambda w: spectra.jonswap(np.array([w]), HS, TP, gamma, normalisation)[0])


def test_pierson_moskowitz_m0_is_hs2_over_16():
    def s(w):
        return spectra.pierson_moskowitz(np.array([w]), HS, TP)[0]

    m0 = quad(s, 0.0, WP) + quad(s, WP, np.inf)
    assert m0 == pytest.approx(HS**2 / 16, rel=1e-10)


@pytest.mark.parametrize("gamma", GAMMAS)
def test_jonswap_numerical_normalisation_gives_hs2_over_16(gamma):
    assert m0_by_quad(gamma) == pytest.approx(HS**2 / 16, rel=1e-6)
    assert spectra.spectrum_m0(HS, gamma) == HS**2 / 16


@pytest.mark.parametrize("gamma", GAMMAS)
def test_jonswap_is_the_formula_of_the_literature(gamma):
    ref = reference(gamma)
    w = np.linspace(0.3, 4.0, 200) * WP
    assert np.allclose(spectra.jonswap(w, HS, TP, gamma), [ref(x) for x in w], rtol=1e-9, atol=0.0)


def test_jonswap_approximate_factor_is_within_two_percent_for_gamma_up_to_7():
    # DNV-RP-C205's A_γ = 1 - 0.287 ln γ: measured here within 2 % on 1 <= γ <= 7 and far
    # off at γ = 20 (39 % low), which is why the numerical normalisation is the default
    errors = {}
    for gamma in [1.0, 1.5, 2.0, 3.3, 5.0, 7.0, 20.0]:
        errors[gamma] = m0_by_quad(gamma, "approx") / (HS**2 / 16) - 1.0
        assert spectra.spectrum_m0(HS, gamma, "approx") == pytest.approx(HS**2 / 16 * (1 + errors[gamma]))
    assert max(abs(errors[g]) for g in errors if g <= 7.0) < 0.02
    assert abs(errors[3.3]) < 0.003
    assert errors[20.0] < -0.3


@pytest.mark.parametrize("gamma", GAMMAS)
def test_peak_is_at_two_pi_over_tp(gamma):
    res = optimize.minimize_scalar(
        lambda w: -spectra.jonswap(np.array([w]), HS, TP, gamma)[0],
        bounds=(0.8 * WP, 1.2 * WP),
        method="bounded",
        options={"xatol": 1e-10},
    )
    assert res.x == pytest.approx(WP, rel=1e-6)


@pytest.mark.parametrize("gamma", [1.0, 3.3, 7.0])
def test_jonswap_matches_wavespectra(gamma):
    frequency = pytest.importorskip("wavespectra.construct.frequency")
    freq = np.linspace(0.02, 1.0, 400)
    fp = 1.0 / TP
    ours = 2.0 * math.pi * spectra.jonswap(2.0 * math.pi * freq, HS, TP, gamma)
    alpha = spectra.jonswap_normalisation(gamma) * 5.0 / 16.0 * HS**2 * WP**4 / frequency.g**2
    theirs = frequency.jonswap(freq, fp, alpha=alpha, gamma=gamma).values
    assert np.allclose(ours, theirs, rtol=1e-6, atol=0.0)
    # scaled by wavespectra to Hs on this grid: the same shape, scale 1 to its integration's accuracy
    scaled = frequency.jonswap(freq, fp, gamma=gamma, hs=HS).values
    nonzero = scaled > 0.0  # both are 0 below ~0.3 fp
    assert np.all(ours[~nonzero] == 0.0) and nonzero.sum() > 350
    ratio = ours[nonzero] / scaled[nonzero]
    assert np.ptp(ratio) < 1e-6 * ratio[0]
    assert ratio[0] == pytest.approx(1.0, rel=1e-4)  # measured: 1e-6 to 5e-5


def test_pierson_moskowitz_matches_wavespectra():
    frequency = pytest.importorskip("wavespectra.construct.frequency")
    freq = np.linspace(0.02, 1.0, 400)
    ours = 2.0 * math.pi * spectra.pierson_moskowitz(2.0 * math.pi * freq, HS, TP)
    alpha = 5.0 / 16.0 * HS**2 * WP**4 / frequency.g**2
    theirs = frequency.pierson_moskowitz(freq, 1.0 / TP, alpha=alpha).values
    assert np.allclose(ours, theirs, rtol=1e-6, atol=0.0)
    # gamma = 1 JONSWAP is Pierson-Moskowitz
    assert np.allclose(spectra.jonswap(2 * math.pi * freq, HS, TP, 1.0), ours / (2 * math.pi), rtol=1e-14)


@pytest.mark.parametrize("gamma", [1.0, 3.3, 20.0])
def test_energy_fraction_quantile_and_centroid_against_quadrature(gamma):
    s = reference(gamma)

    def below(w):
        return sum(quad(s, a, b) for a, b in [(0.0, min(w, WP)), (min(w, WP), w)] if b > a)

    m0 = HS**2 / 16
    omegas = np.array([0.6, 0.9, 1.0, 1.05, 1.3, 2.5]) * WP
    fraction = spectra.energy_fraction(omegas, TP, gamma)
    for w, f in zip(omegas, fraction, strict=True):
        assert f == pytest.approx(below(w) / m0, rel=1e-9, abs=1e-14)
    q = np.array([0.001, 0.05, 0.3, 0.5, 0.8, 0.999])
    for qi, w in zip(q, spectra.energy_quantile(q, TP, gamma), strict=True):
        assert below(w) / m0 == pytest.approx(qi, rel=1e-9)
    lo, hi = np.array([0.7, 0.95, 1.2]) * WP, np.array([0.95, 1.2, 4.0]) * WP
    for a, b, c in zip(lo, hi, spectra.band_centroid(lo, hi, TP, gamma), strict=True):
        pts = [WP] if a < WP < b else None
        expected = quad(lambda w: w * s(w), a, b, pts) / quad(s, a, b, pts)
        assert c == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize("s", [1.0, 2.5, 10.0, 100.0, 1000.0])
def test_spreading_is_normalised_and_its_quantile_inverts_it(s):
    beta0 = 0.4
    total = quad(
        lambda b: spectra.spreading(np.array([b]), s, beta0)[0], beta0 - math.pi, beta0 + math.pi, [beta0]
    )
    assert total == pytest.approx(1.0, rel=1e-10)
    # the closed form of the brief, Γ(s+1)² 2^{2s-1} / (π Γ(2s+1)), in logarithms
    log_c = (
        2 * special.gammaln(s + 1)
        + (2 * s - 1) * math.log(2)
        - math.log(math.pi)
        - special.gammaln(2 * s + 1)
    )
    assert spectra.spreading_constant(s) == pytest.approx(math.exp(log_c), rel=1e-12)
    width = min(math.pi, 12.0 / math.sqrt(s))  # where D is not negligible
    for q in [0.01, 0.2, 0.5, 0.77, 0.99]:
        b = spectra.spreading_quantile(np.array([q]), s, beta0)[0]
        cdf = quad(lambda x: spectra.spreading(np.array([x]), s, beta0)[0], beta0 - width, b)
        assert cdf == pytest.approx(q, rel=1e-8)
    assert spectra.spreading_quantile(np.array([0.5]), s, beta0)[0] == pytest.approx(beta0, abs=1e-15)


def test_dispersion_residual_and_limits():
    omega = np.logspace(-3, 2, 300)
    g = 9.81
    for depth in [0.01, 1.0, 30.0, 1000.0, 12000.0]:
        k = spectra.wave_number(omega, depth, g)
        residual = np.abs(g * k * np.tanh(k * depth) - omega**2) / omega**2
        assert residual.max() < 1e-12
        kh = k * depth
        deep, shallow = kh > 20, kh < 1e-3
        assert np.allclose(k[deep], omega[deep] ** 2 / g, rtol=1e-14)
        # ω = k √(gh) (1 - (kh)²/6 + ...): the shallow-water limit to second order
        k_shallow = omega[shallow] / math.sqrt(g * depth)
        assert np.all(np.abs(k[shallow] / k_shallow - 1.0) <= kh[shallow] ** 2 / 6 * 1.001 + 1e-15)
    # an independent root finder on a few values
    for w, depth in [(0.05, 4000.0), (0.6, 20.0), (3.0, 2.0), (10.0, 0.5)]:
        root = optimize.brentq(lambda k, w=w, d=depth: g * k * math.tanh(k * d) - w**2, 1e-9, 1e4, xtol=1e-15)
        assert spectra.wave_number(np.array([w]), depth, g)[0] == pytest.approx(root, rel=1e-12)


@pytest.mark.parametrize("kind, gamma", [("pm", 1.0), ("jonswap", 3.3)])
def test_equal_energy_bins(kind, gamma):
    n = 16
    omega, amplitude = spectra.discretise(kind, HS, TP, gamma, n, "equal-energy")
    m0 = HS**2 / 16
    s = reference(gamma)

    def below(w):
        return sum(quad(s, a, b) for a, b in [(0.0, min(w, WP)), (min(w, WP), w)] if b > a)

    lo, hi = spectra.energy_quantile(np.array([0.001, 0.999]), TP, gamma)
    assert below(lo) == pytest.approx(0.001 * m0, rel=1e-9)
    assert below(hi) == pytest.approx(0.999 * m0, rel=1e-9)
    assert np.sum(amplitude**2) / 2 == pytest.approx(0.998 * m0, rel=1e-12)
    assert np.all(np.diff(omega) > 0)
    # each component carries its bin's energy, at the bin's energy centroid; the edges are where
    # the reference's cumulative energy reaches j/n of the band (root finding on the quadrature)
    edges = [lo]
    for j in range(1, n):
        target = (0.001 + 0.998 * j / n) * m0
        edges.append(optimize.brentq(lambda w, t=target: below(w) - t, edges[-1], hi, xtol=1e-12))
    edges.append(hi)
    for j in range(n):
        a, b = edges[j], edges[j + 1]
        pts = [WP] if a < WP < b else None
        assert amplitude[j] ** 2 / 2 == pytest.approx(quad(s, a, b, pts), rel=1e-8)
        assert omega[j] == pytest.approx(quad(lambda w: w * s(w), a, b, pts) / quad(s, a, b, pts), rel=1e-8)


def test_equal_dw_bins():
    n = 400
    omega, amplitude = spectra.discretise("jonswap", HS, TP, 3.3, n, "equal-dw", omega_range=(0.3, 3.0))
    d_omega = 2.7 / n
    assert np.allclose(omega, 0.3 + (np.arange(n) + 0.5) * d_omega, rtol=1e-14)
    assert np.allclose(amplitude**2 / 2, spectra.jonswap(omega, HS, TP, 3.3) * d_omega, rtol=1e-13)
    # the midpoint rule: Σ a²/2 approaches the band's energy as Δω²
    band = quad(reference(3.3), 0.3, 3.0, [WP])
    assert np.sum(amplitude**2) / 2 == pytest.approx(band, rel=1e-4)


@pytest.mark.parametrize(
    "call, field",
    [
        (lambda: spectra.jonswap([1.0], 0.0, TP), "waves.hs"),
        (lambda: spectra.jonswap([1.0], -1.0, TP), "waves.hs"),
        (lambda: spectra.jonswap([1.0], float("nan"), TP), "waves.hs"),
        (lambda: spectra.jonswap([1.0], "2", TP), "waves.hs"),
        (lambda: spectra.jonswap([1.0], HS, 0.0), "waves.tp"),
        (lambda: spectra.jonswap([1.0], HS, TP, 0.5), "waves.gamma"),
        (lambda: spectra.jonswap([1.0], HS, TP, 21.0), "waves.gamma"),
        (lambda: spectra.jonswap([1.0], HS, TP, 3.3, "exact"), "waves.normalisation"),
        (lambda: spectra.jonswap([np.inf], HS, TP), "omega"),
        (lambda: spectra.spectrum([1.0], "bretschneider", HS, TP), "waves.spectrum"),
        (lambda: spectra.spreading([0.0], 0.5), "waves.spreading_s"),
        (lambda: spectra.wave_number([1.0], 0.0), "waves.depth"),
        (lambda: spectra.wave_number([0.0], 10.0), "omega"),
        (lambda: spectra.wave_number([1.0], 10.0, g=-9.81), "waves.g"),
        (lambda: spectra.energy_quantile([1.0], TP), "q"),
        (lambda: spectra.discretise("pm", HS, TP, 1.0, 8, "equal-dw", (0.01, 0.05)), "waves.omega_range"),
        (lambda: spectra.discretise("pm", HS, TP, 1.0, 8, "equal-dw", (1.0, 0.5)), "waves.omega_range"),
        (lambda: spectra.discretise("pm", HS, TP, 1.0, 8, "equal-dw", (-1.0, 0.5)), "waves.omega_range[0]"),
        (lambda: spectra.discretise("pm", HS, TP, 1.0, 8, "equal-dw", (1.0,)), "waves.omega_range"),
        (lambda: spectra.discretise("pm", HS, TP, 1.0, 8, "spectral"), "waves.discretisation"),
    ],
)
def test_bad_input_names_the_field(call, field):
    with pytest.raises(ConfigError) as info:
        call()
    assert info.value.field == field


def test_empty_band_is_an_error_not_nans():
    # Tp = 9 s peaks at 0.70 rad/s: a band of 0.01 to 0.05 rad/s (Hz taken for rad/s...) is empty
    with pytest.raises(ConfigError, match="holds 0 of the spectrum's energy") as info:
        spectra.discretise("jonswap", HS, TP, 3.3, 16, "equal-energy", (0.01, 0.05))
    assert "allowed" in str(info.value)
    # far in the tail the spectrum is below the float range: zero, not NaN
    assert np.all(spectra.jonswap(np.array([0.0, 1e-300, 1e-3, -1.0]), HS, TP) == 0.0)
