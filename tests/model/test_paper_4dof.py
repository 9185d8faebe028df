"""The 4-DOF case study (READING.md §2): closed forms, physics laws, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from model_helpers import RHO, closed_form_h, closed_form_M, energy, mdot_fd, simulate

from uvms.errors import ConfigError
from uvms.model import Paper4DOFParams, paper_4dof


@pytest.fixture(scope="module")
def m4():
    return paper_4dof()


def random_states(rng, n=20, scale=1.0):
    for _ in range(n):
        yield rng.uniform(-3, 3, 4), scale * rng.normal(size=4)


def test_names_and_parameters(m4):
    assert m4.n == 4 and m4.names == ("x", "z", "pitch", "joint")
    assert m4.p[m4.param_index("m_l")] == 20.0
    assert m4.p[m4.param_index("I_v")] == pytest.approx(8 / 15 * math.pi * 1000.0)
    assert m4.params == Paper4DOFParams()


def test_mass_matrix_matches_hand_written_closed_form(m4):
    rng = np.random.default_rng(1)
    for q, _ in random_states(rng):
        np.testing.assert_allclose(m4.mass_matrix(q), closed_form_M(q), rtol=1e-12, atol=1e-9)


def test_restoring_matches_hand_written_closed_form(m4):
    rng = np.random.default_rng(2)
    for q, _ in random_states(rng):
        np.testing.assert_allclose(m4.restoring(q), closed_form_h(q), rtol=1e-12, atol=1e-8)


def test_paper_switches_truncated_h_and_literal_energy():
    rng = np.random.default_rng(3)
    mp = paper_4dof(restoring="paper")
    ml = paper_4dof(energy="literal")
    for q, _ in random_states(rng, 5):
        np.testing.assert_allclose(mp.restoring(q), closed_form_h(q, truncated=True), rtol=1e-12, atol=1e-8)
        np.testing.assert_allclose(ml.mass_matrix(q), closed_form_M(q, literal=True), rtol=1e-12, atol=1e-9)


def test_mass_matrix_symmetric_positive_definite(m4):
    rng = np.random.default_rng(4)
    for q, _ in random_states(rng, 50):
        M = m4.mass_matrix(q)
        np.testing.assert_array_equal(M, M.T)
        assert np.linalg.eigvalsh(M).min() > 0


def test_coriolis_vector_and_christoffel_matrix_agree_and_Mdot_minus_2C_is_skew(m4):
    rng = np.random.default_rng(5)
    for q, qd in random_states(rng):
        C = m4.coriolis_matrix(q, qd)
        np.testing.assert_allclose(C @ qd, m4.coriolis(q, qd), rtol=1e-10, atol=1e-10)
        N = mdot_fd(m4, q, qd) - 2 * C
        scale = np.abs(C).max()
        assert np.abs(N + N.T).max() < 1e-6 * scale
        # and Ṁ − 2C is not trivially zero: the test can fail
        assert np.abs(N).max() > 1e-3 * scale


def test_coriolis_vector_equals_lagrange_identity(m4):
    """C = Ṁ q̇ − ∂T/∂q (Eq. 8), with both terms by finite differences of M."""
    rng = np.random.default_rng(6)
    eps = 1e-6
    for q, qd in random_states(rng, 5):
        dTdq = np.empty(4)
        for k in range(4):
            e = np.zeros(4)
            e[k] = eps
            dTdq[k] = (m4.kinetic_energy(q + e, qd) - m4.kinetic_energy(q - e, qd)) / (2 * eps)
        expected = mdot_fd(m4, q, qd) @ qd - dTdq
        np.testing.assert_allclose(m4.coriolis(q, qd), expected, rtol=1e-6, atol=1e-5)


def test_forward_dynamics_solves_equation_of_motion(m4):
    rng = np.random.default_rng(7)
    for q, qd in random_states(rng):
        tau = rng.normal(size=4) * 100
        qdd = m4.forward_dynamics(q, qd, tau)
        lhs = m4.mass_matrix(q) @ qdd + m4.coriolis(q, qd) + m4.drag(q, qd) + m4.restoring(q)
        np.testing.assert_allclose(lhs, tau, rtol=1e-10, atol=1e-8)


def test_energy_conserved_without_drag():
    # Near-neutral buoyancy keeps the 10 s motion bounded; T and u still trade.
    m = paper_4dof(F=(0, 0, 0, 0), m_v=4000.0)
    q0 = np.array([0.0, 0.0, 0.3, -0.5])
    qd0 = np.array([0.5, -0.3, 0.8, 2.0])
    t, q, qd = simulate(m, q0, qd0, 10.0)
    E = energy(m, q, qd)
    T = np.array([m.kinetic_energy(a, b) for a, b in zip(q, qd, strict=True)])
    assert T.max() - T.min() > 100.0  # energy really moves between T and u
    assert np.abs(E - E[0]).max() < 1e-7 * np.abs(T).max()
    # x is a cyclic coordinate: its generalized momentum (M q̇)_x is conserved
    px = np.array([(m.mass_matrix(a) @ b)[0] for a, b in zip(q, qd, strict=True)])
    pz = np.array([(m.mass_matrix(a) @ b)[1] for a, b in zip(q, qd, strict=True)])
    assert np.abs(px - px[0]).max() < 1e-7 * np.abs(pz).max()
    assert np.abs(pz - pz[0]).max() > 1.0  # buoyancy changes the heave momentum


def test_energy_never_increases_with_drag():
    m = paper_4dof(m_v=4000.0)
    t, q, qd = simulate(m, np.array([0, 0, 0.3, -0.5]), np.array([0.5, -0.3, 0.8, 2.0]), 10.0)
    E = energy(m, q, qd)
    assert E[-1] < E[0] - 1.0
    assert np.all(np.diff(E) <= 1e-7 * np.abs(E).max())


def test_drag_is_dissipative_and_quadratic(m4):
    rng = np.random.default_rng(8)
    for q, qd in random_states(rng):
        D = m4.drag(q, qd)
        assert qd @ D >= 0
        np.testing.assert_allclose(D, np.array([5, 5, 1, 1]) * np.abs(qd) * qd)


def test_neutrally_buoyant_system_stays_at_rest():
    V_v = 4 / 3 * math.pi
    V_l = math.pi * 0.05**2
    m = paper_4dof(m_v=RHO * V_v, m_l=RHO * V_l)
    rng = np.random.default_rng(9)
    for q, _ in random_states(rng, 5):
        assert np.abs(m.forward_dynamics(q, np.zeros(4), np.zeros(4))).max() < 1e-12
    t, q, qd = simulate(m, np.array([0.2, -0.1, 0.4, 1.0]), np.zeros(4), 10.0)
    assert np.abs(q - q[0]).max() < 1e-12 and np.abs(qd).max() < 1e-12


def test_with_params_reuses_kernels_and_changes_p(m4):
    m25 = m4.with_params(m_l=25.0)
    assert m25.kernels is m4.kernels
    assert m25.p[m25.param_index("m_l")] == 25.0
    q = np.array([0.1, 0.2, 0.3, 0.4])
    np.testing.assert_allclose(m25.mass_matrix(q), closed_form_M(q, m_l=25.0), rtol=1e-12)
    np.testing.assert_allclose(paper_4dof(m_l=25.0).mass_matrix(q), m25.mass_matrix(q))


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"m_v": -1.0}, "m_v"),
        ({"m_l": 0.0}, "m_l"),
        ({"l_v": 0.0}, "l_v"),
        ({"dia": -0.1}, "dia"),
        ({"E": (1, 2, 3)}, "E"),
        ({"F": (1, 2, -3, 4)}, "F[2]"),
        ({"rho": float("nan")}, "rho"),
        ({"mass": 3.0}, "mass"),
        ({"energy": "fancy"}, "energy"),
        ({"restoring": "none"}, "restoring"),
    ],
)
def test_bad_parameters_raise_clear_errors(kwargs, field):
    with pytest.raises(ConfigError) as info:
        paper_4dof(**kwargs)
    assert info.value.field == field
    assert str(info.value).startswith(field + ":")
    assert "\n" not in str(info.value)


def test_bad_states_raise_clear_errors(m4):
    with pytest.raises(ConfigError, match=r"^q: must have shape \(4,\)"):
        m4.mass_matrix(np.zeros(3))
    with pytest.raises(ConfigError, match=r"^qd: must be finite"):
        m4.coriolis(np.zeros(4), [0, np.nan, 0, 0])
    with pytest.raises(ConfigError, match=r"^tau: must have shape"):
        m4.forward_dynamics(np.zeros(4), np.zeros(4), np.zeros((4, 1)))
    with pytest.raises(ConfigError, match=r"^q: must be finite"):
        m4.restoring([0, 0, np.inf, 0])
    with pytest.raises(ConfigError, match=r"^m_q: is not a runtime parameter"):
        m4.param_index("m_q")
    with pytest.raises(ConfigError, match=r"^m_l: out of range"):
        m4.with_params(m_l=-2.0)
