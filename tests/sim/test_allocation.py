"""Thrust allocation (uvms.sim.allocation): the vehicle's Jacobian against finite differences of
its pose, the allocation matrix against the virtual work of a force at the thruster, and the
compiled least-squares solvers against NumPy and SciPy."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import lsq_linear
from scipy.spatial.transform import Rotation

from uvms.model import model_by_name
from uvms.model.kinematics import chain_of
from uvms.sim.allocation import (
    BOUNDED_LSQ,
    PRISMATIC,
    PSEUDO_INVERSE,
    REVOLUTE,
    allocate,
    allocation_matrix,
    bvls,
    lstsq_min_norm,
    make_workspace,
    pinv_clip,
    saturation_fraction,
    uncontrollable_axes,
    vehicle_jacobian,
    wrench_matrix,
)

# A chain with every kind of joint order the vehicle list allows: two prismatic joints along
# world axes, then three rotations about axes that are not the coordinate axes.
ODD_CHAIN = (
    ("px", "prismatic", (1.0, 0.0, 0.0)),
    ("pz", "prismatic", (0.0, 0.0, 1.0)),
    ("r1", "revolute", tuple(np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8]))),
    ("r2", "revolute", (0.0, 1.0, 0.0)),
    ("r3", "revolute", tuple(np.array([1.0, 0.2, 0.0]) / np.linalg.norm([1.0, 0.2, 0.0]))),
)


def _packed(chain):
    vidx = np.arange(len(chain), dtype=np.int64)
    vtype = np.array([REVOLUTE if j == "revolute" else PRISMATIC for _, j, _ in chain], dtype=np.int64)
    vaxis = np.array([a for _, _, a in chain], dtype=np.float64).reshape(-1, 3)
    return vidx, vtype, vaxis


def _pose(chain, q):
    """The vehicle's origin and axes in the world, by SciPy's rotations (independent of the code)."""
    o = np.zeros(3)
    R = np.eye(3)
    for (_, joint, axis), qi in zip(chain, q, strict=True):
        if joint == "prismatic":
            o = o + qi * np.asarray(axis)
        else:  # the axis is in the frame after the previous rotations: R <- R Rot(axis, q)
            R = R @ Rotation.from_rotvec(qi * np.asarray(axis)).as_matrix()
    return o, R


def _jacobian(chain, q):
    vidx, vtype, vaxis = _packed(chain)
    nv = len(chain)
    A = np.zeros((6, nv))
    vehicle_jacobian(np.asarray(q, float), vidx, vtype, vaxis, np.zeros((nv, 3, 3)), A)
    return A


def _fd_twist(chain, q, h=1e-6):
    """Body twist per unit rate of each coordinate: (Rᵀ ∂o/∂q_j, vee(Rᵀ ∂R/∂q_j)), central differences."""
    nv = len(chain)
    _, R = _pose(chain, q)
    out = np.zeros((6, nv))
    for j in range(nv):
        dq = np.zeros(nv)
        dq[j] = h
        op, Rp = _pose(chain, q + dq)
        om, Rm = _pose(chain, q - dq)
        out[:3, j] = R.T @ (op - om) / (2 * h)
        W = R.T @ (Rp - Rm) / (2 * h)  # skew(ω_body)
        out[3:, j] = [W[2, 1], W[0, 2], W[1, 0]]
    return out


@pytest.mark.parametrize("which", ["bluerov2-heavy", "paper-4dof", "odd"])
def test_vehicle_jacobian_is_the_derivative_of_the_pose(which):
    chain = ODD_CHAIN if which == "odd" else chain_of(model_by_name(which)).vehicle
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = rng.uniform(-1.2, 1.2, len(chain))
        np.testing.assert_allclose(_jacobian(chain, q), _fd_twist(chain, q), atol=2e-9)


def test_allocation_matrix_is_the_virtual_work_of_the_thrust():
    """Q_j = f_world · ∂p/∂q_j for a force f at the point p = o + R r (finite differences)."""
    chain = chain_of(model_by_name("bluerov2-heavy")).vehicle
    rng = np.random.default_rng(4)
    r = rng.uniform(-0.5, 0.5, (5, 3))
    d = rng.standard_normal((5, 3))
    B = wrench_matrix(r, d)
    dn = d / np.linalg.norm(d, axis=1, keepdims=True)
    np.testing.assert_allclose(B[:3], dn.T, atol=1e-15)
    np.testing.assert_allclose(B[3:], np.cross(r, dn).T, atol=1e-15)
    for _ in range(10):
        q = rng.uniform(-1.0, 1.0, 6)
        G = np.zeros((6, 5))
        allocation_matrix(_jacobian(chain, q), B, G)
        _, R = _pose(chain, q)
        h = 1e-6
        for i in range(5):
            f_world = R @ dn[i]
            for j in range(6):
                dq = np.zeros(6)
                dq[j] = h
                op, Rp = _pose(chain, q + dq)
                om, Rm = _pose(chain, q - dq)
                dp = ((op + Rp @ r[i]) - (om + Rm @ r[i])) / (2 * h)
                assert G[j, i] == pytest.approx(f_world @ dp, abs=1e-8)


def test_least_norm_solution_matches_numpy_for_every_shape_and_rank():
    rng = np.random.default_rng(5)
    for trial in range(300):
        m = int(rng.integers(1, 7))
        n = int(rng.integers(1, 17))
        A = rng.standard_normal((m, n))
        if trial % 3 == 0 and n > 2:  # rank deficient: repeated and zero columns
            A[:, 1] = 2.0 * A[:, 0]
            A[:, 2] = 0.0
        if trial % 7 == 0 and m > 1:  # a zero row: an axis nothing acts on
            A[-1] = 0.0
        b = rng.standard_normal(m)
        U, V, sig, *_ = make_workspace(m, n)
        free = np.arange(n, dtype=np.int64)
        z = np.zeros(n)
        lstsq_min_norm(A, b, free, n, z, U, V, sig)
        ref = np.linalg.lstsq(A, b, rcond=1e-12)[0]
        np.testing.assert_allclose(z, ref, atol=1e-10 * (1 + np.abs(ref).max()))
        # a subset of the columns, in any order
        sub = rng.permutation(n)[: max(1, n // 2)].astype(np.int64)
        lstsq_min_norm(A, b, sub, sub.size, z, U, V, sig)
        ref = np.linalg.lstsq(A[:, sub], b, rcond=1e-12)[0]
        np.testing.assert_allclose(z[: sub.size], ref, atol=1e-10 * (1 + np.abs(ref).max()))


def _problem(rng, trial):
    m = int(rng.integers(1, 7))
    n = int(rng.integers(1, 17))
    A = rng.standard_normal((m, n))
    if trial % 5 == 0 and n > 1:
        A[:, 1] = A[:, 0]  # rank deficient
    # scaled so that about half the problems cannot be met within the bounds
    b = rng.standard_normal(m) * rng.choice([0.1, 1.0, 10.0, 100.0])
    lo = -rng.uniform(0.0, 3.0, n)
    hi = rng.uniform(0.1, 3.0, n)
    if trial % 7 == 0:  # bounds that exclude 0: the start is on a bound
        lo = rng.uniform(-1.0, 1.0, n)
        hi = lo + rng.uniform(0.1, 2.0, n)
    return A, b, lo, hi


def test_bvls_objective_equals_scipys_on_random_problems():
    """400 problems, m <= 6, n <= 16, many saturating or infeasible: ½‖Ax − b‖² to 1e-9.

    SciPy's BVLS occasionally stops early on its cost-change test (its solution then fails
    the optimality conditions), so the reference is the better of SciPy's BVLS and TRF.
    """
    rng = np.random.default_rng(6)
    infeasible = worst = 0.0
    for trial in range(400):
        A, b, lo, hi = _problem(rng, trial)
        m, n = A.shape
        x = np.zeros(n)
        solves = bvls(A, b, lo, hi, x, make_workspace(m, n))
        assert solves >= 0
        assert np.all(x >= lo) and np.all(x <= hi)
        cost = 0.5 * np.sum((A @ x - b) ** 2)
        ref = min(
            lsq_linear(A, b, bounds=(lo, hi), method="bvls", tol=1e-14, lsq_solver="exact").cost,
            lsq_linear(
                A, b, bounds=(lo, hi), method="trf", tol=1e-13, lsq_solver="exact", max_iter=2000
            ).cost,
        )
        scale = 0.5 * np.sum(b**2)
        assert abs(cost - ref) <= 1e-9 * ref + 1e-12 * scale, (trial, cost, ref)
        worst = max(worst, abs(cost - ref) / (ref + 1e-12 * scale))
        infeasible += cost > 1e-9 * scale
        # Karush-Kuhn-Tucker: the gradient points out of the box at the bound variables
        w = A.T @ (b - A @ x)
        tol = 1e-8 * np.linalg.norm(A) * max(np.linalg.norm(b), 1.0)
        free = (x > lo) & (x < hi)
        assert np.all(np.abs(w[free]) <= tol)
        assert np.all(w[(x == lo) & ~free] <= tol) and np.all(w[(x == hi) & ~free] >= -tol)
    assert infeasible >= 100  # the set exercises the bounds
    assert worst <= 1e-9


def test_bvls_gives_the_pseudo_inverse_when_it_is_feasible_and_fixes_equal_bounds():
    rng = np.random.default_rng(7)
    for _ in range(50):
        A = rng.standard_normal((4, 8))
        b = rng.standard_normal(4) * 0.1
        x = np.zeros(8)
        bvls(A, b, -np.full(8, 10.0), np.full(8, 10.0), x, make_workspace(4, 8))
        np.testing.assert_allclose(x, np.linalg.pinv(A) @ b, atol=1e-12)
    # lo == hi fixes a variable; the rest solve the reduced problem
    A = rng.standard_normal((3, 5))
    b = rng.standard_normal(3)
    lo, hi = -np.ones(5), np.ones(5)
    lo[2] = hi[2] = 0.4
    x = np.zeros(5)
    bvls(A, b, lo, hi, x, make_workspace(3, 5))
    keep = [0, 1, 3, 4]
    ref = lsq_linear(A[:, keep], b - 0.4 * A[:, 2], bounds=(lo[keep], hi[keep]), method="bvls", tol=1e-14)
    assert x[2] == 0.4
    assert 0.5 * np.sum((A @ x - b) ** 2) == pytest.approx(ref.cost, rel=1e-9, abs=1e-15)


def test_pseudo_inverse_allocation_clips_and_bounded_lsq_is_never_worse():
    rng = np.random.default_rng(8)
    for _ in range(100):
        G = rng.standard_normal((6, 8))
        tau = rng.standard_normal(6) * 5.0
        lo, hi = -np.full(8, 1.0), np.full(8, 1.5)
        ws = make_workspace(6, 8)
        T1, T2 = np.zeros(8), np.zeros(8)
        r1 = allocate(PSEUDO_INVERSE, G, tau, lo, hi, T1, ws)
        r2 = allocate(BOUNDED_LSQ, G, tau, lo, hi, T2, ws)
        np.testing.assert_allclose(T1, np.clip(np.linalg.pinv(G) @ tau, lo, hi), atol=1e-12)
        assert r1 == pytest.approx(np.linalg.norm(G @ T1 - tau), rel=1e-12)
        assert r2 == pytest.approx(np.linalg.norm(G @ T2 - tau), rel=1e-12)
        assert r2 <= r1 * (1 + 1e-12)
        x = np.zeros(8)
        pinv_clip(G, tau, lo, hi, x, ws)
        np.testing.assert_array_equal(x, T1)


def test_uncontrollable_axes_names_what_the_thrusters_cannot_push():
    chain = chain_of(model_by_name("bluerov2-heavy"))
    names = [c for c, _, _ in chain.vehicle]
    r = np.array([t.position for t in chain.thrusters])
    d = np.array([t.direction for t in chain.thrusters])
    G = np.zeros((6, 8))
    allocation_matrix(_jacobian(chain.vehicle, np.zeros(6)), wrench_matrix(r, d), G)
    assert uncontrollable_axes(G, names) == ()
    # the four horizontal thrusters alone: no heave, and roll and pitch only with surge and sway
    axes = uncontrollable_axes(G[:, :4], names)
    assert "z" in axes and "yaw" not in axes and len(axes) >= 2
    # the four vertical ones: nothing in the horizontal plane
    assert set(uncontrollable_axes(G[:, 4:], names)) >= {"x", "y", "yaw"}
    assert uncontrollable_axes(np.zeros((3, 0)), ["a", "b", "c"]) == ("a", "b", "c")


def test_saturation_fraction():
    cols = ("thrust.t1", "saturated", "allocation_residual")
    vals = np.array([[1.0, 0.0, 0.0], [2.0, 1.0, 0.5], [3.0, 1.0, 0.1], [4.0, np.nan, 0.0]])
    assert saturation_fraction(cols, vals) == pytest.approx(2 / 3)
    signals = {"actuator.saturated": np.array([0.0, 0.0, 1.0, 0.0])}
    assert saturation_fraction(tuple(signals), signals) == 0.25
    assert saturation_fraction(("saturated",), np.zeros((0, 1))) == 0.0
    with pytest.raises(KeyError):
        saturation_fraction(("thrust.t1",), np.zeros((2, 1)))
