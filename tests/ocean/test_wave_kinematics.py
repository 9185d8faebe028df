"""Airy kinematics, irregular seas, Morison loads and the compiled evaluators.

References: ``raschii.AiryWave`` (it takes a wavelength, measures z from the sea bed and has
no acceleration: the local acceleration of a linear wave is ``∂u/∂t (t) = -ω u(t - T/4)``,
and a fourth-order central difference of raschii's velocity checks that identity too), the
closed forms of the Morison integrals, the estimator variance of a sample variance, and
``scipy.signal.welch``.  The compiled fast evaluator is checked against the direct sum
along moving paths.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate, signal

from uvms.errors import ConfigError
from uvms.ocean import spectra, waves


def points_in_column(w, length, n_x=7, n_z=6):
    """World points along the propagation direction, from near the bed to the mean surface."""
    s = np.linspace(0.0, length, n_x, endpoint=False)
    zeta = np.linspace(-w.depth * 0.999, 0.0, n_z)
    ss, zz = np.meshgrid(s, zeta, indexing="ij")
    beta = w.heading[0]
    return np.column_stack(
        [ss.ravel() * math.cos(beta), ss.ravel() * math.sin(beta), zz.ravel() + w.z_surface]
    )


@pytest.mark.parametrize(
    "height, period, depth, heading",
    [(1.0, 8.0, 30.0, 0.0), (2.0, 6.0, 200.0, 0.7), (0.4, 12.0, 5.0, -2.0), (0.1, 2.0, 50.0, 3.0)],
)
def test_regular_wave_matches_raschii(height, period, depth, heading):
    raschii = pytest.importorskip("raschii")
    w = waves.regular_wave(height, period, depth, heading=heading, z_surface=-1.5)
    k, omega = w.k[0], w.omega[0]
    ref = raschii.AiryWave(height, depth, 2 * math.pi / k)
    assert ref.omega == pytest.approx(omega, rel=1e-12)  # the same dispersion relation
    length = 2 * math.pi / k
    pts = points_in_column(w, length)
    s = pts[:, 0] * math.cos(heading) + pts[:, 1] * math.sin(heading)  # distance along the wave
    z_bed = pts[:, 2] - w.z_surface + depth
    scale_u = height / 2 * omega / math.tanh(k * depth)  # the largest speed
    for t in [0.0, 0.37 * period, 5.1]:
        eta = waves.elevation(w, pts[:, 0], pts[:, 1], t)
        assert np.allclose(eta, ref.surface_elevation(s, t, include_depth=False), rtol=0, atol=1e-9 * height)
        u, a = waves.kinematics(w, pts, t)
        v = ref.velocity(s, z_bed, t, all_points_wet=True)
        horizontal = u[:, 0] * math.cos(heading) + u[:, 1] * math.sin(heading)
        across = -u[:, 0] * math.sin(heading) + u[:, 1] * math.cos(heading)
        assert np.allclose(horizontal, v[:, 0], rtol=0, atol=1e-9 * scale_u)
        assert np.allclose(u[:, 2], v[:, 1], rtol=0, atol=1e-9 * scale_u)
        assert np.allclose(across, 0.0, atol=1e-12 * scale_u)
        v_quarter = ref.velocity(s, z_bed, t - period / 4, all_points_wet=True)
        da = a[:, 0] * math.cos(heading) + a[:, 1] * math.sin(heading)
        assert np.allclose(da, -omega * v_quarter[:, 0], rtol=0, atol=1e-9 * scale_u * omega)
        assert np.allclose(a[:, 2], -omega * v_quarter[:, 1], rtol=0, atol=1e-9 * scale_u * omega)
        # the identity itself, by a fourth-order central difference of raschii's velocity
        h = 1e-3 * period
        vt = [ref.velocity(s, z_bed, t + m * h, all_points_wet=True) for m in (-2, -1, 1, 2)]
        fd = (vt[0] - 8 * vt[1] + 8 * vt[2] - vt[3]) / (12 * h)
        assert np.allclose(np.column_stack([da, a[:, 2]]), fd, rtol=0, atol=1e-7 * scale_u * omega)


def test_phase_and_surface_offset():
    w = waves.regular_wave(2.0, 7.0, 40.0, phase=0.9, z_surface=3.0)
    assert waves.elevation(w, 0.0, 0.0, 0.0) == pytest.approx(math.cos(0.9), rel=1e-14)
    u_surface, _ = waves.kinematics(w, [[0.0, 0.0, 3.0]], 0.0)
    u_shifted, _ = waves.kinematics(waves.regular_wave(2.0, 7.0, 40.0, phase=0.9), [[0.0, 0.0, 0.0]], 0.0)
    assert np.allclose(u_surface, u_shifted, rtol=1e-14)


def test_deep_water_does_not_overflow_and_matches_the_exponential_profile():
    # T = 2 s in 10 km of water: kh = 1e4, cosh and sinh of which overflow
    w = waves.regular_wave(1.0, 2.0, 10000.0)
    k, omega = w.k[0], w.omega[0]
    assert k * w.depth > 9000
    zeta = np.array([0.0, -0.5, -3.0, -50.0, -9999.0, -10000.0])
    pts = np.column_stack([np.full(zeta.size, 0.3), np.zeros(zeta.size), zeta])
    u, a = waves.kinematics(w, pts, 0.2)
    theta = k * 0.3 - omega * 0.2
    profile = 0.5 * omega * np.exp(k * zeta)  # deep water: F_c = F_s = e^{kζ}
    assert np.all(np.isfinite(u)) and np.all(np.isfinite(a))
    assert np.allclose(u[:, 0], profile * math.cos(theta), rtol=1e-12, atol=1e-300)
    assert np.allclose(u[:, 2], profile * math.sin(theta), rtol=1e-12, atol=1e-300)
    assert np.allclose(a[:, 0], profile * omega * math.sin(theta), rtol=1e-12, atol=1e-300)
    wp = waves.pack(w, 0.01)
    ue, ae = np.zeros_like(u), np.zeros_like(a)
    waves.wave_exact(wp, pts, 0.2, ue, ae)
    assert np.allclose(ue, u, rtol=1e-12, atol=1e-300) and np.allclose(ae, a, rtol=1e-12, atol=1e-300)


def test_points_above_the_surface_and_below_the_bed_are_clamped():
    w = waves.irregular_sea("jonswap", hs=1.0, tp=6.0, depth=15.0, n=16, seed=2, z_surface=1.0)
    clamped = np.array([[0.5, 0.2, 2.5], [0.5, 0.2, -20.0]])
    level = np.array([[0.5, 0.2, 1.0], [0.5, 0.2, -14.0]])
    for t in [0.0, 3.3]:
        assert np.array_equal(waves.kinematics(w, clamped, t)[0], waves.kinematics(w, level, t)[0])
        assert np.array_equal(waves.kinematics(w, clamped, t)[1], waves.kinematics(w, level, t)[1])
    # at the bed the vertical velocity vanishes
    assert np.allclose(waves.kinematics(w, level[1:], 1.0)[0][0, 2], 0.0, atol=1e-15)


def test_irregular_sea_variance_and_welch_spectrum():
    hs, tp, gamma, n = 2.0, 8.0, 3.3, 64
    w = waves.irregular_sea("jonswap", hs=hs, tp=tp, gamma=gamma, depth=200.0, n=n, seed=1)
    assert w.m0 == pytest.approx(0.998 * hs**2 / 16, rel=1e-12)  # the default band holds 99.8 %
    dt, m = 0.25, 2**17  # a 9-hour record
    t = np.arange(m) * dt
    eta = waves.elevation(w, 3.0, -2.0, t)
    # a Gaussian sea's sample variance has the standard deviation √(4π/T ∫S² dω)
    s2 = integrate.quad(lambda x: spectra.jonswap(np.array([x]), hs, tp, gamma)[0] ** 2, 0.3, 6.0, limit=200)[
        0
    ]
    std = math.sqrt(4 * math.pi / (m * dt) * s2)
    assert abs(np.mean(eta**2) - w.m0) < 4 * std
    f, psd = signal.welch(eta, fs=1 / dt, nperseg=16384)
    df = f[1] - f[0]
    cumulative = np.cumsum(psd) * df
    assert cumulative[-1] == pytest.approx(w.m0, rel=0.01)
    # the record's energy distribution against the target's (band from 0.1 % to 99.9 %): a sum
    # of n lines of m0/n each is a staircase within 1/n of it; window leakage adds < 0.3 %
    target = (spectra.energy_fraction(2 * math.pi * (f + df / 2), tp, gamma) - 0.001) / 0.998
    assert np.abs(cumulative / cumulative[-1] - np.clip(target, 0.0, 1.0)).max() < 1.0 / n + 0.003


def test_seeds_phases_and_directions():
    kwargs = dict(hs=1.5, tp=7.0, depth=60.0, n=200, heading=0.5)
    a = waves.irregular_sea("jonswap", seed=7, spreading_s=4.0, **kwargs)
    b = waves.irregular_sea("jonswap", seed=7, spreading_s=4.0, **kwargs)
    c = waves.irregular_sea("jonswap", seed=8, spreading_s=4.0, **kwargs)
    assert np.array_equal(a.phase, b.phase) and np.array_equal(a.heading, b.heading)
    assert not np.array_equal(a.phase, c.phase)
    assert np.all((a.phase >= 0) & (a.phase < 2 * math.pi))
    long_crested = waves.irregular_sea("jonswap", seed=7, **kwargs)
    assert np.all(long_crested.heading == 0.5)
    # stratified inverse-CDF draws: the directions' empirical CDF is within 1/n of D's CDF
    directions = np.sort(a.heading)

    def cdf(x):
        return integrate.quad(lambda y: spectra.spreading(np.array([y]), 4.0, 0.5)[0], 0.5 - math.pi, x)[0]

    n = directions.size
    for i in range(0, n, 10):
        assert abs(cdf(directions[i]) - (i + 0.5) / n) <= 1.0 / n


def test_dataclass_is_frozen_and_its_arrays_read_only():
    w = waves.regular_wave(1.0, 5.0, 20.0)
    with pytest.raises(AttributeError):
        w.depth = 3.0
    with pytest.raises(ValueError):
        w.amplitude[0] = 2.0
    assert w.amplitude.flags.c_contiguous and w.amplitude.dtype == np.float64


@pytest.mark.parametrize("D, z_bottom, z_top", [(0.5, -25.0, 2.0), (1.2, -12.0, -3.0), (0.3, -19.0, -18.5)])
def test_morison_cylinder_matches_the_closed_forms(D, z_bottom, z_top):
    rho, cd, cm = 1025.0, 1.2, 2.0
    w = waves.regular_wave(1.5, 6.0, 20.0, heading=0.3, phase=0.2, z_surface=0.0)
    a, k, omega, h, beta = 0.75, w.k[0], w.omega[0], 20.0, 0.3
    x = (2.0, -1.0)
    lo, hi = max(z_bottom, -h), min(z_top, 0.0)
    for t in [0.0, 1.1, 2.9, 4.4]:
        theta = k * (x[0] * math.cos(beta) + x[1] * math.sin(beta)) - omega * t + 0.2
        fc_integral = (math.sinh(k * (hi + h)) - math.sinh(k * (lo + h))) / (k * math.sinh(k * h))
        fc2_integral = (
            (hi - lo) / 2 + (math.sinh(2 * k * (hi + h)) - math.sinh(2 * k * (lo + h))) / (4 * k)
        ) / (math.sinh(k * h) ** 2)
        direction = np.array([math.cos(beta), math.sin(beta), 0.0])
        inertia = rho * cm * math.pi * D**2 / 4 * a * omega**2 * math.sin(theta) * fc_integral * direction
        drag = 0.5 * rho * cd * D * (a * omega) ** 2 * math.cos(theta) * abs(math.cos(theta)) * fc2_integral
        force = waves.morison_vertical_cylinder(w, D, cd, cm, z_bottom, z_top, x, t, rho=rho)
        scale = np.linalg.norm(inertia) + abs(drag) + 1.0
        assert np.allclose(force.inertia, inertia, rtol=0, atol=1e-10 * scale)
        assert np.allclose(force.drag, drag * direction, rtol=0, atol=1e-10 * scale)
        assert np.allclose(force.total, inertia + drag * direction, rtol=0, atol=1e-10 * scale)
    dry = waves.morison_vertical_cylinder(w, D, cd, cm, 0.5, 3.0, x, 0.0)
    assert np.all(dry.total == 0.0)


def run_paths(w, L, calls, seed, n_points=5, step=1e-3):
    """fast_eval and wave_exact along random paths; the largest difference and recurrence use."""
    rng = np.random.default_rng(seed)
    wp = waves.pack(w, L)
    st = waves.fast_state(wp, n_points)
    pts = np.column_stack(
        [
            rng.uniform(-5, 5, n_points),
            rng.uniform(-5, 5, n_points),
            w.z_surface - w.depth * rng.uniform(0, 1, n_points),
        ]
    )
    pts[0, 2] = w.z_surface + 0.3  # above the surface: clamped
    pts[1, 2] = w.z_surface - w.depth + 0.002  # at the bed, stepping below it
    uf, af, ue, ae = (np.zeros((n_points, 3)) for _ in range(4))
    t, worst, stepped, advanced = 3.0, 0.0, 0, 0
    for i in range(calls):
        if i % 97 == 50:
            t += 0.37 * L  # an irregular step
        elif i % 211 == 100:
            t -= 2 * L  # back in time
        elif i % 151 != 75:  # (else: the same time again)
            t += L
        pts += rng.normal(0.0, step, pts.shape)
        if i % 700 == 350:
            pts[i % n_points] += rng.normal(0.0, 1.0, 3)  # a jump of ~1 m
        before = st[:, 3].copy()
        waves.fast_eval(wp, st, pts, t, uf, af)
        stepped += st[0, 1] > 0
        advanced += int(np.sum(st[3 + 5 * np.arange(n_points), 3] == before[3 + 5 * np.arange(n_points)] + 1))
        waves.wave_exact(wp, pts, t, ue, ae)
        worst = max(worst, np.abs(uf - ue).max(), np.abs(af - ae).max())
    return worst, stepped / calls, advanced / (calls * n_points)


@pytest.mark.parametrize(
    "sea",
    [
        dict(spectrum="jonswap", hs=2.0, tp=8.0, depth=50.0, n=64, spreading_s=5.0, z_surface=2.0),
        dict(spectrum="pm", hs=3.0, tp=5.0, depth=5000.0, n=32),  # deep water
        dict(spectrum="jonswap", hs=0.8, tp=10.0, depth=3.0, n=16, spreading_s=2.0, gamma=1.5),  # shallow
    ],
)
def test_fast_eval_follows_the_direct_sum(sea):
    w = waves.irregular_sea(seed=11, **sea)
    worst, stepped, advanced = run_paths(w, L=0.001, calls=5000, seed=4)
    assert worst <= 1e-9 * np.sum(w.amplitude * w.omega**2)
    # the recurrences did the work (not the exact fallback): time steps of L and Taylor steps
    assert stepped > 0.9 and advanced > 0.9


def test_fast_eval_steps_near_the_taylor_limit():
    # steps of k_max |Δx| ~ 0.03, up to and past the 0.05 limit: the series' truncation (and
    # any missing term) shows here, where 1 mm steps would hide it
    w = waves.irregular_sea("jonswap", hs=2.0, tp=8.0, depth=30.0, n=48, seed=2, spreading_s=2.0)
    step = 0.03 / np.max(w.k) / math.sqrt(2)
    worst, stepped, advanced = run_paths(w, L=0.002, calls=3000, seed=8, step=step)
    # far below the 1e-9 required: the degree-6 series loses < 1e-13 a step (measured: 3e-14
    # overall), a degree-4 one ~1e-10
    assert worst <= 1e-11 * np.sum(w.amplitude * w.omega**2)
    assert 0.5 < advanced < 0.98  # most by the series, some past the limit


@pytest.mark.parametrize("direction", [(1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.0, 0.0, -1.0), (0.6, 0.8, -1.0)])
def test_one_taylor_step_at_the_limit(direction):
    # one step of k|Δx| = 0.049 and/or k|Δz| = 0.049 (just inside the 0.05 limit): the series
    # of degree 6 is within 0.05⁷/7! = 1.6e-13 of the exponentials; one degree less is not
    w = waves.regular_wave(1.0, 6.0, 40.0, heading=0.0)
    k = w.k[0]
    wp = waves.pack(w, 0.01)
    st = waves.fast_state(wp, 1)
    u, a, ue, ae = (np.zeros((1, 3)) for _ in range(4))
    start = np.array([[1.0, 2.0, -7.0]])
    waves.fast_eval(wp, st, start, 0.0, u, a)
    moved = start + 0.049 / k * np.array(direction)
    waves.fast_eval(wp, st, moved, 0.01, u, a)
    assert st[3, 3] == 1.0  # one call advanced by the series (not recomputed)
    waves.wave_exact(wp, moved, 0.01, ue, ae)
    scale = w.amplitude[0] * w.omega[0] ** 2 / math.tanh(k * w.depth)
    assert np.abs(u - ue).max() <= 1e-12 * scale and np.abs(a - ae).max() <= 1e-12 * scale


def test_fast_eval_large_steps_fall_back_to_exact():
    w = waves.irregular_sea("jonswap", hs=2.0, tp=8.0, depth=50.0, n=32, seed=3)
    worst, _, advanced = run_paths(w, L=0.01, calls=300, seed=5)
    assert worst <= 1e-9 * np.sum(w.amplitude * w.omega**2)
    wp = waves.pack(w, 0.01)
    st = waves.fast_state(wp, 1)
    u, a = np.zeros((1, 3)), np.zeros((1, 3))
    waves.fast_eval(wp, st, np.array([[0.0, 0.0, -1.0]]), 0.0, u, a)
    waves.fast_eval(wp, st, np.array([[0.0, 0.0, -1.0]]), 0.01, u, a)
    assert st[0, 1] == 1.0  # one recurrence step of the time phasors
    with pytest.raises(ValueError, match="another number of points"):
        waves.fast_eval(wp, st, np.zeros((2, 3)), 0.02, np.zeros((2, 3)), np.zeros((2, 3)))


def test_compiled_direct_sum_and_elevation_match_numpy():
    w = waves.irregular_sea(
        "jonswap", hs=2.0, tp=8.0, depth=40.0, n=48, seed=9, spreading_s=3.0, z_surface=-1.0
    )
    pts = np.random.default_rng(3).uniform([-20, -20, -41], [20, 20, 1], (9, 3))
    wp = waves.pack(w, 0.005)
    u, a = np.zeros((9, 3)), np.zeros((9, 3))
    waves.wave_exact(wp, pts, 12.5, u, a)
    un, an = waves.kinematics(w, pts, 12.5)
    scale = np.sum(w.amplitude * w.omega**2)
    assert np.allclose(u, un, rtol=0, atol=1e-13 * scale) and np.allclose(a, an, rtol=0, atol=1e-13 * scale)
    assert waves.wave_elevation(wp, 3.0, 4.0, 1.5) == pytest.approx(
        waves.elevation(w, 3.0, 4.0, 1.5), abs=1e-13
    )


REGULAR = waves.regular_wave(1.0, 5.0, 10.0)


def good_sea(**change):
    kwargs = dict(hs=2.0, tp=8.0, depth=50.0)
    kwargs.update(change)
    return lambda: waves.irregular_sea(**kwargs)


@pytest.mark.parametrize(
    "call, field",
    [
        (lambda: waves.regular_wave(0.0, 5.0, 10.0), "waves.height"),
        (lambda: waves.regular_wave(1.0, 0.01, 10.0), "waves.period"),
        (lambda: waves.regular_wave(1.0, 5.0, -10.0), "waves.depth"),
        (lambda: waves.regular_wave(1.0, 5.0, 10.0, heading=float("inf")), "waves.heading"),
        (lambda: waves.regular_wave(1.0, 5.0, 10.0, g=0.0), "waves.g"),
        (good_sea(hs=0.0), "waves.hs"),
        (good_sea(tp=-8.0), "waves.tp"),
        (good_sea(gamma=30.0), "waves.gamma"),
        (good_sea(n=0), "waves.n"),
        (good_sea(n=5000), "waves.n"),
        (good_sea(n=2.0), "waves.n"),
        (good_sea(spreading_s=0.5), "waves.spreading_s"),
        (good_sea(seed=-1), "waves.seed"),
        (good_sea(spectrum="bretschneider"), "waves.spectrum"),
        (good_sea(discretisation="random"), "waves.discretisation"),
        (good_sea(normalisation="none"), "waves.normalisation"),
        (good_sea(omega_range=(0.01, 0.05)), "waves.omega_range"),
        (good_sea(depth=0.0), "waves.depth"),
        (good_sea(z_surface=float("nan")), "waves.z_surface"),
        (lambda: waves.WaveComponents([1.0], [1.0], [0.5], [0.0], [0.0, 1.0], depth=10.0), "waves.phase"),
        (lambda: waves.WaveComponents([1.0], [1.0], [0.5], [0.0], [0.0], depth=10.0), "waves.k"),
        (lambda: waves.WaveComponents([], [], [], [], [], depth=10.0), "waves.amplitude"),
        (lambda: waves.pack(waves.regular_wave(1.0, 5.0, 10.0), 0.0), "L"),
        (lambda: waves.morison_vertical_cylinder(REGULAR, 0.0, 1, 2, -5, 0, (0, 0), 0), "morison.D"),
        (lambda: waves.morison_vertical_cylinder(REGULAR, 1, -1, 2, -5, 0, (0, 0), 0), "morison.cd"),
        (lambda: waves.morison_vertical_cylinder(REGULAR, 1, 1, 2, -5, -6, (0, 0), 0), "morison.z_top"),
        (lambda: waves.morison_vertical_cylinder(REGULAR, 1, 1, 2, -5, 0, (0, 0, 0), 0), "morison.x"),
    ],
)
def test_bad_input_names_the_field(call, field):
    with pytest.raises(ConfigError) as info:
        call()
    assert info.value.field == field
