"""The 8-DOF model (Section 2) and the general builder, checked by physics.

The kinetic and potential energies are compared with an independent numpy
forward-kinematics written here (DH matrices, velocities and angular
velocities by finite differences), so the symbolic Jacobian assembly is not
checked against itself.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from model_helpers import energy, mdot_fd, simulate

from uvms.errors import ConfigError
from uvms.model import (
    DHLink,
    Mount,
    UVMSDescription,
    Vehicle,
    build_model,
    paper_4dof,
    paper_8dof,
)

RHO, G = 1000.0, 9.81
NAMES8 = ("x", "y", "z", "yaw", "pitch", "roll", "q1", "q2")


@pytest.fixture(scope="module")
def m8():
    return paper_8dof()


def _rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def forward_kinematics(q, l_v=1.0, d_v=0.5, l_l=1.0):
    """Bodies of the paper's 8-DOF arm: (centre, rotation, rod axis) per body."""
    x, y, z, yaw, pitch, roll, q1, q2 = q
    Rv = _rz(yaw) @ _ry(pitch) @ _rx(roll)
    p = np.array([x, y, z])
    o0 = p + Rv @ np.array([0, 0, l_v])
    o1 = o0 + Rv @ _rz(q1) @ np.array([d_v, 0, 0])
    R1 = Rv @ _rz(q1) @ _rx(math.pi / 2)
    o2 = o1 + R1 @ _rz(q2) @ np.array([l_l, 0, 0])
    R2 = R1 @ _rz(q2) @ _rx(-math.pi / 2)
    return [(p, Rv, None), ((o0 + o1) / 2, R1, (o1 - o0) / d_v), ((o1 + o2) / 2, R2, (o2 - o1) / l_l)]


def independent_energies(q, qd, m_v=100.0, m_d=10.0, m_l=20.0, l_v=1.0, d_v=0.5, l_l=1.0, dia=0.1, eps=1e-6):
    bodies = forward_kinematics(q, l_v, d_v, l_l)
    plus = forward_kinematics(q + eps * qd, l_v, d_v, l_l)
    minus = forward_kinematics(q - eps * qd, l_v, d_v, l_l)
    I_v = 8 / 15 * math.pi * RHO * l_v**5
    A = 2 / 3 * math.pi * RHO * l_v**3
    T = 0.0
    u = 0.0
    for k, ((c, R, e), (cp, Rp, _), (cm, Rm, _)) in enumerate(zip(bodies, plus, minus, strict=True)):
        v = (cp - cm) / (2 * eps)
        W = (Rp - Rm) / (2 * eps) @ R.T
        w = np.array([W[2, 1], W[0, 2], W[1, 0]])
        if k == 0:
            T += 0.5 * (m_v + A) * v @ v + 0.5 * I_v * w @ w
            u += (m_v - RHO * 4 / 3 * math.pi * l_v**3) * G * c[2]
        else:
            m, L = (m_d, d_v) if k == 1 else (m_l, l_l)
            T += 0.5 * m * v @ v + 0.5 * m * L**2 / 12 * (w @ w - (e @ w) ** 2)
            u += (m - RHO * math.pi * (dia / 2) ** 2 * L) * G * c[2]
    return T, u


def random_states(rng, n=20):
    for _ in range(n):
        q = rng.uniform(-2, 2, 8)
        q[4] = rng.uniform(-1.2, 1.2)  # keep pitch away from the Euler singularity
        yield q, rng.normal(size=8)


def test_names(m8):
    assert m8.n == 8 and m8.names == NAMES8
    assert m8.angular == (False,) * 3 + (True,) * 5
    assert m8.p[m8.param_index("m_l")] == 20.0


def test_energies_match_independent_kinematics(m8):
    rng = np.random.default_rng(11)
    for q, qd in random_states(rng, 10):
        T, u = independent_energies(q, qd)
        assert m8.kinetic_energy(q, qd) == pytest.approx(T, rel=1e-8)
        assert m8.potential_energy(q) == pytest.approx(u, rel=1e-10, abs=1e-6)


def test_restoring_is_gradient_of_potential(m8):
    rng = np.random.default_rng(12)
    eps = 1e-6
    for q, _ in random_states(rng, 5):
        grad = np.empty(8)
        for k in range(8):
            e = np.zeros(8)
            e[k] = eps
            grad[k] = (
                independent_energies(q + e, np.zeros(8))[1] - independent_energies(q - e, np.zeros(8))[1]
            ) / (2 * eps)
        np.testing.assert_allclose(m8.restoring(q), grad, rtol=1e-6, atol=1e-4)


def test_sphere_added_mass_is_two_thirds_pi_rho_r_cubed():
    for rho, r in ((1000.0, 1.0), (1025.0, 0.4)):
        m = paper_8dof(rho=rho, l_v=r)
        q = np.array([1.0, -2.0, 0.5, 0.3, 0.2, -0.4, 0.7, 1.1])
        M = m.mass_matrix(q)
        rigid = 100.0 + 10.0 + 20.0
        for i in range(3):
            assert M[i, i] - rigid == pytest.approx(2 / 3 * math.pi * rho * r**3, rel=1e-12)


def test_mass_matrix_spd_and_Mdot_minus_2C_skew(m8):
    rng = np.random.default_rng(13)
    for q, qd in random_states(rng):
        M = m8.mass_matrix(q)
        np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-9)
        assert np.linalg.eigvalsh(M).min() > 0
        C = m8.coriolis_matrix(q, qd)
        np.testing.assert_allclose(C @ qd, m8.coriolis(q, qd), rtol=1e-9, atol=1e-8)
        N = mdot_fd(m8, q, qd) - 2 * C
        assert np.abs(N + N.T).max() < 1e-6 * np.abs(C).max()


def test_forward_dynamics_solves_equation_of_motion(m8):
    rng = np.random.default_rng(14)
    for q, qd in random_states(rng):
        tau = rng.normal(size=8) * 50
        qdd = m8.forward_dynamics(q, qd, tau)
        lhs = m8.mass_matrix(q) @ qdd + m8.coriolis(q, qd) + m8.drag(q, qd) + m8.restoring(q)
        np.testing.assert_allclose(lhs, tau, rtol=1e-9, atol=1e-7)


def test_energy_conserved_without_drag_8dof():
    m = paper_8dof(c_d=0.0, d_t=0.0, d1=0.0, d2=0.0, m_v=4000.0)
    q0 = np.array([0, 0, 0, 0.2, 0.3, -0.2, 0.5, -0.4])
    qd0 = np.array([0.3, -0.2, 0.1, 0.2, -0.1, 0.3, 1.0, -1.5])
    t, q, qd = simulate(m, q0, qd0, 10.0, n_out=101)
    E = energy(m, q, qd)
    T = np.array([m.kinetic_energy(a, b) for a, b in zip(q, qd, strict=True)])
    assert T.max() - T.min() > 10.0
    assert np.abs(E - E[0]).max() < 1e-7 * np.abs(T).max()
    # x and y are cyclic: their generalized momenta are conserved
    P = np.array([m.mass_matrix(a) @ b for a, b in zip(q, qd, strict=True)])
    assert np.abs(P[:, :2] - P[0, :2]).max() < 1e-7 * np.abs(P).max()
    assert np.abs(P[:, 2] - P[0, 2]).max() > 1.0  # heave momentum is not conserved


def test_drag_dissipates(m8):
    rng = np.random.default_rng(15)
    for q, qd in random_states(rng, 50):
        assert qd @ m8.drag(q, qd) > 0
    m = paper_8dof(m_v=4000.0)
    t, q, qd = simulate(
        m,
        np.array([0, 0, 0, 0.2, 0.3, -0.2, 0.5, -0.4]),
        np.array([0.3, -0.2, 0.1, 0.2, -0.1, 0.3, 1.0, -1.5]),
        5.0,
        rtol=1e-9,
        atol=1e-9,
        n_out=51,
    )
    E = energy(m, q, qd)
    assert E[-1] < E[0]
    assert np.all(np.diff(E) <= 1e-6 * np.abs(E).max())


def test_strip_drag_of_rotating_links_matches_closed_form(m8):
    """A rod turning about one end: D = ½ ρ c_d dia |ω| ω L⁴ / 4 (Eq. 9–10)."""
    rng = np.random.default_rng(16)
    k = 0.5 * RHO * 1.0 * 0.1
    for _ in range(5):
        q = rng.uniform(-1, 1, 8)
        w = rng.normal() * 2
        qd = np.zeros(8)
        qd[7] = w
        assert m8.drag(q, qd)[7] == pytest.approx(k * abs(w) * w * 1.0**4 / 4, rel=1e-12)
        # q1 with q2 = 0: links 1 and 2 form one straight rod of radii 0..d_v..d_v+l_l
        q[7] = 0.0
        qd = np.zeros(8)
        qd[6] = w
        expected = k * abs(w) * w * (0.5**4 / 4 + ((0.5 + 1.0) ** 4 - 0.5**4) / 4)
        assert m8.drag(q, qd)[6] == pytest.approx(expected, rel=1e-12)


def test_neutrally_buoyant_8dof_stays_at_rest():
    Vl = math.pi * 0.05**2
    m = paper_8dof(m_v=RHO * 4 / 3 * math.pi, m_d=RHO * Vl * 0.5, m_l=RHO * Vl * 1.0)
    rng = np.random.default_rng(17)
    for q, _ in random_states(rng, 5):
        assert np.abs(m.forward_dynamics(q, np.zeros(8), np.zeros(8))).max() < 1e-12


def test_locked_8dof_equals_4dof_of_same_geometry(m8):
    active = ("x", "z", "pitch", "q2")
    m4 = paper_8dof(active=active)
    assert m4.names == active
    idx = [NAMES8.index(a) for a in active]
    rng = np.random.default_rng(18)
    for _ in range(10):
        q4, qd4 = rng.uniform(-2, 2, 4), rng.normal(size=4)
        q8, qd8 = np.zeros(8), np.zeros(8)
        q8[idx], qd8[idx] = q4, qd4
        np.testing.assert_allclose(
            m4.mass_matrix(q4), m8.mass_matrix(q8)[np.ix_(idx, idx)], rtol=1e-12, atol=1e-10
        )
        np.testing.assert_allclose(m4.coriolis(q4, qd4), m8.coriolis(q8, qd8)[idx], rtol=1e-10, atol=1e-9)
        np.testing.assert_allclose(m4.drag(q4, qd4), m8.drag(q8, qd8)[idx], rtol=1e-10, atol=1e-9)
        np.testing.assert_allclose(m4.restoring(q4), m8.restoring(q8)[idx], rtol=1e-12, atol=1e-8)
        assert m4.kinetic_energy(q4, qd4) == pytest.approx(m8.kinetic_energy(q8, qd8), rel=1e-12)
        assert m4.potential_energy(q4) == pytest.approx(m8.potential_energy(q8), rel=1e-12)


def test_builder_reproduces_the_hand_derived_paper_4dof():
    """The DH builder, set up as READING.md §2, equals the planar derivation.

    Pivot at body point (l_v, 0, 0); base frame turned so its z axis is −y
    (joint counter-clockwise towards +z).  The builder's pitch turns about +y,
    the 4-DOF's about −y, hence the sign map S.
    """
    A = 2 / 3 * math.pi * RHO
    desc = UVMSDescription(
        vehicle=Vehicle(mass=100.0, radius=1.0),
        links=(DHLink("l", "joint", a=1.0, alpha=0.0, mass=20.0, diameter=0.1),),
        mount=Mount(direction=(1.0, 0.0, 0.0), rpy=(math.pi / 2, 0.0, 0.0)),
        active=("x", "z", "pitch", "joint"),
    )
    mb = build_model(desc)
    m4 = paper_4dof(E=(A, A, 0.0, 0.0))
    S = np.diag([1.0, 1.0, -1.0, 1.0])
    rng = np.random.default_rng(19)
    for _ in range(10):
        q, qd = rng.uniform(-3, 3, 4), rng.normal(size=4)
        np.testing.assert_allclose(m4.mass_matrix(q), S @ mb.mass_matrix(S @ q) @ S, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(m4.restoring(q), S @ mb.restoring(S @ q), rtol=1e-12, atol=1e-8)
        np.testing.assert_allclose(m4.coriolis(q, qd), S @ mb.coriolis(S @ q, S @ qd), rtol=1e-10, atol=1e-8)


def test_paper_truncated_h_and_literal_energy_switches():
    mt = paper_8dof(restoring="paper")
    m = paper_8dof()
    q = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8])
    h, hf = mt.restoring(q), m.restoring(q)
    Bv = (100.0 - RHO * 4 / 3 * math.pi) * G
    np.testing.assert_allclose(h[:7], [0, 0, Bv, 0, 0, 0, 0])
    assert h[7] == pytest.approx(hf[7])
    assert np.linalg.eigvalsh(paper_8dof(energy="literal").mass_matrix(np.zeros(8))).min() > 0


def test_vehicle_rotational_energy_exact_and_literal():
    """Body rates of Z-Y-X Euler angles (exact) versus Eq. 2's Euler rates squared."""
    veh = Vehicle(mass=10.0, radius=0.5, inertia=(1.0, 2.0, 3.0))
    exact = build_model(UVMSDescription(vehicle=veh))
    literal = build_model(UVMSDescription(vehicle=veh, energy="literal"))
    rng = np.random.default_rng(20)
    for _ in range(5):
        q = rng.uniform(-1.2, 1.2, 6)
        roll, pitch = q[5], q[4]
        E = np.array(
            [  # ω_body = E @ (yaw, pitch, roll) rates
                [-math.sin(pitch), 0.0, 1.0],
                [math.sin(roll) * math.cos(pitch), math.cos(roll), 0.0],
                [math.cos(roll) * math.cos(pitch), -math.sin(roll), 0.0],
            ]
        )
        np.testing.assert_allclose(
            exact.mass_matrix(q)[3:, 3:], E.T @ np.diag([1.0, 2.0, 3.0]) @ E, atol=1e-12
        )
        np.testing.assert_allclose(literal.mass_matrix(q)[3:, 3:], np.diag([3.0, 2.0, 1.0]))


def _body_rate_matrix(R_of, q, eps=1e-6):
    """E with ω_body = E @ (yaw, pitch, roll) rates, by finite differences of R."""
    E = np.empty((3, 3))
    for col, idx in enumerate((3, 4, 5)):
        dq = np.zeros(6)
        dq[idx] = eps
        W = R_of(q).T @ (R_of(q + dq) - R_of(q - dq)) / (2 * eps)
        E[:, col] = [W[2, 1], W[0, 2], W[1, 0]]
    return E


@pytest.mark.parametrize(
    ("euler", "R_of"),
    [
        ("zyx", lambda q: _rz(q[3]) @ _ry(q[4]) @ _rx(q[5])),
        ("zxy", lambda q: _rz(q[3]) @ _rx(q[5]) @ _ry(q[4])),
    ],
)
def test_vehicle_rotational_energy_of_both_euler_conventions(euler, R_of):
    veh = Vehicle(mass=10.0, radius=0.5, inertia=(1.0, 2.0, 3.0))
    m = build_model(UVMSDescription(vehicle=veh, euler=euler))
    rng = np.random.default_rng(21)
    for _ in range(5):
        q = rng.uniform(-1.2, 1.2, 6)
        E = _body_rate_matrix(R_of, q)
        np.testing.assert_allclose(m.mass_matrix(q)[3:, 3:], E.T @ np.diag([1.0, 2.0, 3.0]) @ E, atol=1e-8)


def test_zxy_convention_is_regular_at_pitch_90_degrees():
    q = np.zeros(8)
    q[4] = np.pi / 2
    regular = paper_8dof(euler="zxy").mass_matrix(q)
    singular = paper_8dof().mass_matrix(q)
    assert np.linalg.eigvalsh(regular).min() > 1.0
    assert np.linalg.eigvalsh(singular).min() < 1e-6 * np.linalg.eigvalsh(singular).max()


def test_with_params_reuses_kernels(m8):
    m = m8.with_params(m_l=25.0, a_l=1.2)
    assert m.kernels is m8.kernels
    assert m.params.l_l == 1.2
    assert m.p[m.param_index("a_l")] == 1.2
    q = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8])
    np.testing.assert_allclose(m.mass_matrix(q), paper_8dof(m_l=25.0, l_l=1.2).mass_matrix(q))


@pytest.mark.parametrize(
    ("make", "field"),
    [
        (lambda: paper_8dof(l_v=0.0), "l_v"),
        (lambda: paper_8dof(m_d=-3.0), "m_d"),
        (lambda: paper_8dof(active=("x", "w")), "active"),
        (lambda: paper_8dof(active=("x", "x")), "active"),
        (lambda: paper_8dof(gauss_points=0), "gauss_points"),
        (lambda: paper_8dof(foo=1.0), "foo"),
        (lambda: Vehicle(radius=0.0), "vehicle.radius"),
        (lambda: Vehicle(added_mass=(1, 2)), "vehicle.added_mass"),
        (lambda: DHLink("k", "q9", a=0.0, alpha=0.0), "link[k].a"),
        (lambda: DHLink("k", "q9", a=1.0, alpha=0.0, mass=-1.0), "link[k].mass"),
        (
            lambda: (
                DHLink("k", "x", a=1.0, alpha=0.0).joint
                and UVMSDescription(links=(DHLink("k", "x", a=1.0, alpha=0.0),))
            ),
            "links",
        ),
        (lambda: Mount(direction=(1.0, 1.0, 0.0)), "mount.direction"),
        (lambda: build_model("paper-8dof"), "description"),
    ],
)
def test_bad_input_raises_clear_errors(make, field):
    with pytest.raises(ConfigError) as info:
        make()
    assert info.value.field == field
    assert "\n" not in str(info.value)


def test_bad_states_and_structure_changes(m8):
    with pytest.raises(ConfigError, match=r"^q: must have shape \(8,\)"):
        m8.mass_matrix(np.zeros(4))
    with pytest.raises(ConfigError, match=r"^qd: must be finite"):
        m8.drag(np.zeros(8), np.full(8, np.nan))
    desc = UVMSDescription(links=(DHLink("k", "q9", a=1.0, alpha=0.0),), active=("z", "q9"))
    m = build_model(desc)
    assert m.with_params(m_k=2.0).p[m.param_index("m_k")] == 2.0
    m2 = m.with_params(d_k=0.3)  # d from zero to non-zero: another structure
    assert m2.key != m.key
    # a slanted rod (a = 1, d = 0.3) spinning about the joint axis: ½ m ω² a² / 3
    assert m2.kinetic_energy([0.0, 0.0], [0.0, 1.0]) == pytest.approx(0.5 * 1.0 * 1.0**2 / 3)
    m8l = m8.with_params(energy="literal")
    assert m8l.key != m8.key and m8l.key == paper_8dof(energy="literal").key
