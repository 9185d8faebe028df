"""Thrust allocation: the vehicle's Jacobian, the allocation matrix and small compiled solvers.

The vehicle's coordinates ``q_v`` (``uvms.model.chain.ChainSystem.vehicle``: prismatic joints
along world axes first, then revolute ones, each axis in the frame after the previous
rotations) give its pose, origin ``o(q)`` and axes ``R(q) = R_1 R_2 ⋯`` in the world.  Its body
twist ``ν = (Rᵀ ȯ, ω_body)`` (Fossen's order, linear first) is ``ν = A(q) q̇_v``
(:func:`vehicle_jacobian`).  A body-frame wrench ``w = (f, m)`` about the body origin does the
virtual work ``wᵀ ν δt = (Aᵀ w)ᵀ δq_v``, so its generalized force is ``Q_v = A(q)ᵀ w``.

Thruster ``i`` at ``r_i`` pushing along the unit ``d_i`` (body frame) with thrust ``T_i`` exerts
``T_i (d_i, r_i × d_i)``: the columns of ``B`` (:func:`wrench_matrix`).  The allocation matrix
``G(q) = A(q)ᵀ B`` maps thrusts to generalized forces, and the allocation finds thrusts ``T``
within the thrusters' bounds with ``G T`` as close as possible to the commanded ``τ_v``:

- ``"bounded-lsq"``: ``min ‖G T − τ_v‖`` subject to ``lo ≤ T ≤ hi`` by bounded-variable least
  squares (:func:`bvls`, Stark & Parker 1995); among the unsaturated solutions it returns the
  pseudo-inverse's, the one of least ``‖T‖``;
- ``"pseudo-inverse"``: ``T = G⁺ τ_v`` clipped to the bounds (cheaper, not optimal once a
  thruster saturates).

The solvers are compiled for small problems (up to 6 rows and a few tens of columns) and
allocate nothing: their scratch arrays come from :func:`make_workspace`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numba as nb
import numpy as np

from uvms.cache import numba_cache_depends_on

__all__ = [
    "BOUNDED_LSQ",
    "METHODS",
    "PSEUDO_INVERSE",
    "allocate",
    "allocation_matrix",
    "bvls",
    "lstsq_min_norm",
    "make_workspace",
    "pinv_clip",
    "saturation_fraction",
    "uncontrollable_axes",
    "vehicle_jacobian",
    "wrench_matrix",
]

#: Allocation methods by scenario name, with the integer the compiled code takes.
BOUNDED_LSQ = 0
PSEUDO_INVERSE = 1
METHODS = {"bounded-lsq": BOUNDED_LSQ, "pseudo-inverse": PSEUDO_INVERSE}

#: Joint types of the vehicle's joint list, as in ``uvms.model._rnea``.
REVOLUTE = 1
PRISMATIC = 2

# Singular values below this fraction of the largest count as zero (rank decisions).
RCOND = 1e-12
# State codes of a variable in bounded least squares.
_FREE, _LOWER, _UPPER, _FIXED = 0, -1, 1, 2

# the cached code of this module's functions is kept in the uvms cache, named by content
numba_cache_depends_on(__file__, ())


# -- geometry ---------------------------------------------------------------------------------
@nb.njit(cache=True)
def vehicle_jacobian(
    q: np.ndarray,
    vidx: np.ndarray,
    vtype: np.ndarray,
    vaxis: np.ndarray,
    Rv: np.ndarray,
    A: np.ndarray,
) -> None:
    """The map ``A(q)`` from the vehicle coordinates' rates to its body twist ``ν = (Rᵀ ȯ, ω)``.

    Parameters
    ----------
    q : ndarray (n,)
        Generalized coordinates.
    vidx : int64 ndarray (nv,)
        Index in ``q`` of each vehicle joint, in chain order.
    vtype : int64 ndarray (nv,)
        ``1`` revolute, ``2`` prismatic (world axis); prismatic joints come first.
    vaxis : ndarray (nv, 3)
        Unit axis of each joint (world axis, or the axis in the frame after the previous
        rotations).
    Rv : ndarray (nv, 3, 3)
        Scratch: each joint's rotation.
    A : ndarray (6, nv)
        Out: column ``j`` is the body twist per unit rate of joint ``j``.
    """
    nv = vidx.shape[0]
    # each revolute joint's rotation by Rodrigues' formula (identity for the prismatic ones)
    for j in range(nv):
        for a in range(3):
            for b in range(3):
                Rv[j, a, b] = 1.0 if a == b else 0.0
        if vtype[j] != REVOLUTE:
            continue
        t = q[vidx[j]]
        c, s = math.cos(t), math.sin(t)
        k = 1.0 - c
        x, y, z = vaxis[j, 0], vaxis[j, 1], vaxis[j, 2]
        Rv[j, 0, 0], Rv[j, 0, 1], Rv[j, 0, 2] = c + k * x * x, k * x * y - s * z, k * x * z + s * y
        Rv[j, 1, 0], Rv[j, 1, 1], Rv[j, 1, 2] = k * y * x + s * z, c + k * y * y, k * y * z - s * x
        Rv[j, 2, 0], Rv[j, 2, 1], Rv[j, 2, 2] = k * z * x - s * y, k * z * y + s * x, c + k * z * z
    # From the last joint back: P = (R_{j+1} ⋯ R_last)ᵀ.  A revolute joint's body rate is P a_j;
    # once every rotation is folded in, P = Rᵀ, which takes a prismatic joint's world axis
    # to the body frame (the prismatic joints all precede the rotations).
    P00, P01, P02 = 1.0, 0.0, 0.0
    P10, P11, P12 = 0.0, 1.0, 0.0
    P20, P21, P22 = 0.0, 0.0, 1.0
    for j in range(nv - 1, -1, -1):
        x, y, z = vaxis[j, 0], vaxis[j, 1], vaxis[j, 2]
        if vtype[j] == REVOLUTE:
            A[0, j] = 0.0
            A[1, j] = 0.0
            A[2, j] = 0.0
            A[3, j] = P00 * x + P01 * y + P02 * z
            A[4, j] = P10 * x + P11 * y + P12 * z
            A[5, j] = P20 * x + P21 * y + P22 * z
            # P <- P R_jᵀ
            Q00 = P00 * Rv[j, 0, 0] + P01 * Rv[j, 0, 1] + P02 * Rv[j, 0, 2]
            Q01 = P00 * Rv[j, 1, 0] + P01 * Rv[j, 1, 1] + P02 * Rv[j, 1, 2]
            Q02 = P00 * Rv[j, 2, 0] + P01 * Rv[j, 2, 1] + P02 * Rv[j, 2, 2]
            Q10 = P10 * Rv[j, 0, 0] + P11 * Rv[j, 0, 1] + P12 * Rv[j, 0, 2]
            Q11 = P10 * Rv[j, 1, 0] + P11 * Rv[j, 1, 1] + P12 * Rv[j, 1, 2]
            Q12 = P10 * Rv[j, 2, 0] + P11 * Rv[j, 2, 1] + P12 * Rv[j, 2, 2]
            Q20 = P20 * Rv[j, 0, 0] + P21 * Rv[j, 0, 1] + P22 * Rv[j, 0, 2]
            Q21 = P20 * Rv[j, 1, 0] + P21 * Rv[j, 1, 1] + P22 * Rv[j, 1, 2]
            Q22 = P20 * Rv[j, 2, 0] + P21 * Rv[j, 2, 1] + P22 * Rv[j, 2, 2]
            P00, P01, P02, P10, P11, P12, P20, P21, P22 = Q00, Q01, Q02, Q10, Q11, Q12, Q20, Q21, Q22
        else:
            A[0, j] = P00 * x + P01 * y + P02 * z
            A[1, j] = P10 * x + P11 * y + P12 * z
            A[2, j] = P20 * x + P21 * y + P22 * z
            A[3, j] = 0.0
            A[4, j] = 0.0
            A[5, j] = 0.0


def wrench_matrix(positions: Any, directions: Any) -> np.ndarray:
    """Unit wrenches of the thrusters about the body origin: ``B[:, i] = (d_i, r_i × d_i)``.

    Parameters
    ----------
    positions : array_like (m, 3)
        Thruster positions in the body frame [m].
    directions : array_like (m, 3)
        Thrust directions (normalised here).

    Returns
    -------
    numpy.ndarray (6, m)
        Force [N] and moment [N m] per newton of thrust.
    """
    r = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
    d = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
    d = d / np.linalg.norm(d, axis=1, keepdims=True)
    return np.ascontiguousarray(np.vstack([d.T, np.cross(r, d).T]))


@nb.njit(cache=True)
def allocation_matrix(A: np.ndarray, B: np.ndarray, G: np.ndarray) -> None:
    """``G = Aᵀ B``: generalized force on the vehicle coordinates per newton of each thruster.

    Parameters
    ----------
    A : ndarray (6, nv)
        :func:`vehicle_jacobian`.
    B : ndarray (6, m)
        :func:`wrench_matrix`.
    G : ndarray (nv, m)
        Out.
    """
    for i in range(A.shape[1]):
        for j in range(B.shape[1]):
            acc = 0.0
            for k in range(6):
                acc += A[k, i] * B[k, j]
            G[i, j] = acc


# -- solvers ----------------------------------------------------------------------------------
def make_workspace(m: int, n: int) -> tuple[np.ndarray, ...]:
    """Scratch arrays of :func:`lstsq_min_norm`, :func:`bvls` and :func:`pinv_clip`.

    Parameters
    ----------
    m : int
        Rows of the problems (the vehicle's coordinates).
    n : int
        Columns (the thrusters).

    Returns
    -------
    tuple of numpy.ndarray
        ``(U (n, m), V (m, m), sig (m), rhs (m), w (n), z (n), state, free, excluded)``, the
        last three int64 of length ``n``.
    """
    m1, n1 = max(m, 1), max(n, 1)
    return (
        np.zeros((n1, m1)),
        np.zeros((m1, m1)),
        np.zeros(m1),
        np.zeros(m1),
        np.zeros(n1),
        np.zeros(n1),
        np.zeros(n1, dtype=np.int64),
        np.zeros(n1, dtype=np.int64),
        np.zeros(n1, dtype=np.int64),
    )


@nb.njit(cache=True)
def lstsq_min_norm(
    A: np.ndarray,
    b: np.ndarray,
    free: np.ndarray,
    nfree: int,
    z: np.ndarray,
    U: np.ndarray,
    V: np.ndarray,
    sig: np.ndarray,
) -> None:
    """Least-norm least-squares solution over some columns: ``z = A_F⁺ b``.

    One-sided Jacobi SVD (Hestenes) of ``M = A_Fᵀ`` (``nfree × m``): rotations ``V`` of its
    ``m`` columns until they are orthogonal, ``M V = U``; then ``A_F = V Σ Ûᵀ`` with
    ``U = Û Σ`` and ``A_F⁺ b = Σ_j U_j (V_jᵀ b) / σ_j²`` over ``σ_j > RCOND σ_max``.  Works for
    any shape and rank.

    Parameters
    ----------
    A : ndarray (m, n)
        The matrix.
    b : ndarray (m,)
        Right-hand side.
    free : int64 ndarray
        ``free[:nfree]``: the columns of ``A_F``.
    nfree : int
        Their number.
    z : ndarray
        Out: ``z[:nfree]``, the solution per column of ``free``.
    U, V, sig : ndarray
        Scratch of at least ``(nfree, m)``, ``(m, m)``, ``(m,)``.
    """
    m = A.shape[0]
    for i in range(nfree):
        c = free[i]
        for j in range(m):
            U[i, j] = A[j, c]
    for a in range(m):
        for c in range(m):
            V[a, c] = 1.0 if a == c else 0.0
    total = 0.0
    for i in range(nfree):
        for j in range(m):
            total += U[i, j] * U[i, j]
    # A column this small is a zero singular value already: rotating it against another one
    # would never meet the orthogonality test (when nfree < m, or A_F is rank deficient).
    negligible = 1e-30 * total
    for _sweep in range(60):
        rotated = False
        for p in range(m - 1):
            for r in range(p + 1, m):
                alpha = 0.0
                beta = 0.0
                gamma = 0.0
                for i in range(nfree):
                    alpha += U[i, p] * U[i, p]
                    beta += U[i, r] * U[i, r]
                    gamma += U[i, p] * U[i, r]
                if alpha <= negligible or beta <= negligible:
                    continue
                if gamma == 0.0 or abs(gamma) <= 1e-15 * math.sqrt(alpha * beta):
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * gamma)
                t = (1.0 if zeta >= 0.0 else -1.0) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
                c = 1.0 / math.sqrt(1.0 + t * t)
                s = c * t
                for i in range(nfree):
                    up, ur = U[i, p], U[i, r]
                    U[i, p] = c * up - s * ur
                    U[i, r] = s * up + c * ur
                for i in range(m):
                    vp, vr = V[i, p], V[i, r]
                    V[i, p] = c * vp - s * vr
                    V[i, r] = s * vp + c * vr
        if not rotated:
            break
    smax = 0.0
    for j in range(m):
        acc = 0.0
        for i in range(nfree):
            acc += U[i, j] * U[i, j]
        sig[j] = math.sqrt(acc)
        smax = max(smax, sig[j])
    for i in range(nfree):
        z[i] = 0.0
    for j in range(m):
        if sig[j] <= RCOND * smax or sig[j] == 0.0:
            continue
        coef = 0.0
        for i in range(m):
            coef += V[i, j] * b[i]
        coef /= sig[j] * sig[j]
        for i in range(nfree):
            z[i] += coef * U[i, j]


@nb.njit(cache=True)
def _gradient(A: np.ndarray, b: np.ndarray, x: np.ndarray, r: np.ndarray, w: np.ndarray) -> float:
    """``r = b − A x``, ``w = Aᵀ r`` (minus the gradient of ½‖Ax − b‖²); returns ``‖r‖``."""
    m, n = A.shape
    rr = 0.0
    for i in range(m):
        acc = b[i]
        for j in range(n):
            acc -= A[i, j] * x[j]
        r[i] = acc
        rr += acc * acc
    for j in range(n):
        acc = 0.0
        for i in range(m):
            acc += A[i, j] * r[i]
        w[j] = acc
    return math.sqrt(rr)


@nb.njit(cache=True)
def _interior_min_norm(
    A: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray, x: np.ndarray, S: np.ndarray
) -> bool:
    """The fast path of :func:`allocate`: ``x = Aᵀ (A Aᵀ)⁻¹ b`` when it lies strictly inside the bounds.

    An allocation that saturates nothing is the least-norm solution of ``A x = b`` (unique
    for a full-row-rank ``A``), which a Cholesky factorisation of the small ``A Aᵀ`` gives in
    a few dozen operations; BVLS started from ``clip(0)`` with every variable free reaches
    the same point.  Returns ``False`` (and leaves ``x`` to BVLS) when ``A Aᵀ`` is not safely
    positive definite, when a bound is not strictly around zero, or when ``x`` leaves the
    bounds.  ``S`` is scratch of at least ``m × (m + 1)`` entries.
    """
    m, n = A.shape
    if S.size < m * (m + 1):
        return False
    for j in range(n):
        if not lo[j] < 0.0 < hi[j]:
            return False
    Sf = S.reshape(-1)
    trace = 0.0
    for i in range(m):
        for k in range(i + 1):
            acc = 0.0
            for j in range(n):
                acc += A[i, j] * A[k, j]
            Sf[i * m + k] = acc
        trace += Sf[i * m + i]
    # Cholesky A Aᵀ = C Cᵀ in place (lower triangle), refusing a near-singular matrix
    for i in range(m):
        for k in range(i + 1):
            acc = Sf[i * m + k]
            for l in range(k):  # noqa: E741
                acc -= Sf[i * m + l] * Sf[k * m + l]
            if i == k:
                if acc <= 1e-12 * trace:
                    return False
                Sf[i * m + i] = math.sqrt(acc)
            else:
                Sf[i * m + k] = acc / Sf[k * m + k]
    y = m * m  # y = (A Aᵀ)⁻¹ b by the two triangular solves
    for i in range(m):
        acc = b[i]
        for k in range(i):
            acc -= Sf[i * m + k] * Sf[y + k]
        Sf[y + i] = acc / Sf[i * m + i]
    for i in range(m - 1, -1, -1):
        acc = Sf[y + i]
        for k in range(i + 1, m):
            acc -= Sf[k * m + i] * Sf[y + k]
        Sf[y + i] = acc / Sf[i * m + i]
    for j in range(n):
        acc = 0.0
        for i in range(m):
            acc += A[i, j] * Sf[y + i]
        if not lo[j] < acc < hi[j]:
            return False
        x[j] = acc
    return True


@nb.njit(cache=True)
def bvls(
    A: np.ndarray,
    b: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    x: np.ndarray,
    ws: tuple[np.ndarray, ...],
) -> int:
    """Bounded-variable least squares: ``min ‖A x − b‖`` subject to ``lo ≤ x ≤ hi``.

    Stark & Parker (1995), started from ``x = clip(0)`` with every variable that is strictly
    inside its bounds there free, so that a problem whose least-norm solution is feasible gets
    exactly that solution.  The free variables' subproblem is solved by
    :func:`lstsq_min_norm`; a variable freed by the optimality test that its subproblem pushes
    straight back out (a numerical tie) is set aside until ``x`` next changes, as in the paper.

    Parameters
    ----------
    A : ndarray (m, n)
        The matrix.
    b : ndarray (m,)
        Right-hand side.
    lo, hi : ndarray (n,)
        Bounds, ``lo <= hi`` (``lo == hi`` fixes a variable).
    x : ndarray (n,)
        Out: the solution (always within the bounds).
    ws : tuple
        :func:`make_workspace` ``(m, n)``.

    Returns
    -------
    int
        Subproblems solved, or ``-1`` if the iteration limit (``10 n + 20``) stopped it (``x``
        is then feasible and no worse than the start).
    """
    U, V, sig, r, w, z, state, free, excl = ws
    m, n = A.shape
    for j in range(n):
        excl[j] = 0
        if lo[j] >= hi[j]:
            x[j] = lo[j]
            state[j] = _FIXED
        else:
            x[j] = min(max(0.0, lo[j]), hi[j])
            state[j] = _FREE if lo[j] < x[j] < hi[j] else (_LOWER if x[j] == lo[j] else _UPPER)
    anorm = 0.0
    for i in range(m):
        for j in range(n):
            anorm += A[i, j] * A[i, j]
    anorm = math.sqrt(anorm)
    rnorm = _gradient(A, b, x, r, w)
    bnorm = 0.0
    for i in range(m):
        bnorm += b[i] * b[i]
    # optimality tolerance on the gradient, relative to the problem's scale
    tol = 1e-12 * anorm * max(math.sqrt(bnorm), rnorm) + 1e-300
    solves = 0
    limit = 10 * n + 20
    freed = -1  # the variable the optimality test just freed
    freed_from = 0
    while True:
        # Steps 5-7: solve for the free variables, stepping back to the first bound crossed.
        moved = False
        while True:
            nf = 0
            for j in range(n):
                if state[j] == _FREE:
                    free[nf] = j
                    nf += 1
            if nf == 0:
                break
            solves += 1
            if solves > limit:
                return -1
            for i in range(m):
                acc = b[i]
                for j in range(n):
                    if state[j] != _FREE:
                        acc -= A[i, j] * x[j]
                r[i] = acc
            lstsq_min_norm(A, r, free, nf, z, U, V, sig)
            if freed >= 0:
                jf = -1
                for i in range(nf):
                    if free[i] == freed:
                        jf = i
                into = z[jf] > lo[freed] if freed_from == _LOWER else z[jf] < hi[freed]
                if not into:  # a tie: put it back, set it aside, try the next candidate
                    state[freed] = freed_from
                    excl[freed] = 1
                    freed = -1
                    break
                freed = -1
            alpha = 1.0
            jmin = -1
            bound = 0.0
            for i in range(nf):
                j = free[i]
                if z[i] < lo[j]:
                    a = (lo[j] - x[j]) / (z[i] - x[j])
                    edge = lo[j]
                elif z[i] > hi[j]:
                    a = (hi[j] - x[j]) / (z[i] - x[j])
                    edge = hi[j]
                else:
                    continue
                if jmin < 0 or a < alpha:
                    alpha = a
                    jmin = j
                    bound = edge
            moved = True
            if jmin < 0:  # the subproblem's solution is feasible: take it
                for i in range(nf):
                    j = free[i]
                    x[j] = z[i]
                    if x[j] <= lo[j]:
                        x[j] = lo[j]
                        state[j] = _LOWER
                    elif x[j] >= hi[j]:
                        x[j] = hi[j]
                        state[j] = _UPPER
                break
            alpha = max(alpha, 0.0)
            for i in range(nf):
                j = free[i]
                x[j] = min(max(x[j] + alpha * (z[i] - x[j]), lo[j]), hi[j])
            # the first bound crossed becomes active, and any variable the step left on one
            x[jmin] = bound
            for i in range(nf):
                j = free[i]
                if x[j] <= lo[j]:
                    x[j] = lo[j]
                    state[j] = _LOWER
                elif x[j] >= hi[j]:
                    x[j] = hi[j]
                    state[j] = _UPPER
        if moved:
            for j in range(n):
                excl[j] = 0
        # Steps 2-4: the bound variable whose gradient points most into its interval is freed.
        _gradient(A, b, x, r, w)
        best = -1
        bestv = tol
        for j in range(n):
            if excl[j] != 0:
                continue
            if state[j] == _LOWER:
                v = w[j]
            elif state[j] == _UPPER:
                v = -w[j]
            else:
                continue
            if v > bestv:
                bestv = v
                best = j
        if best < 0:
            return solves
        freed = best
        freed_from = state[best]
        state[best] = _FREE


@nb.njit(cache=True)
def pinv_clip(
    A: np.ndarray,
    b: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    x: np.ndarray,
    ws: tuple[np.ndarray, ...],
) -> None:
    """``x = clip(A⁺ b, lo, hi)``: the least-norm least-squares solution, clipped.

    Parameters
    ----------
    A : ndarray (m, n)
        The matrix.
    b : ndarray (m,)
        Right-hand side.
    lo, hi : ndarray (n,)
        Bounds.
    x : ndarray (n,)
        Out.
    ws : tuple
        :func:`make_workspace` ``(m, n)``.
    """
    U, V, sig, r, w, z, state, free, excl = ws
    n = A.shape[1]
    for j in range(n):
        free[j] = j
    lstsq_min_norm(A, b, free, n, z, U, V, sig)
    for j in range(n):
        x[j] = min(max(z[j], lo[j]), hi[j])


@nb.njit(cache=True)
def allocate(
    method: int,
    G: np.ndarray,
    tau: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    T: np.ndarray,
    ws: tuple[np.ndarray, ...],
) -> float:
    """Thrusts ``T`` for the generalized force ``tau`` by ``method``; returns ``‖G T − τ‖``.

    Parameters
    ----------
    method : int
        :data:`BOUNDED_LSQ` or :data:`PSEUDO_INVERSE`.
    G : ndarray (nv, m)
        Allocation matrix.
    tau : ndarray (nv,)
        Commanded generalized force on the vehicle coordinates.
    lo, hi : ndarray (m,)
        Thrust bounds [N].
    T : ndarray (m,)
        Out: thrust commands [N].
    ws : tuple
        :func:`make_workspace` ``(nv, m)``.

    Returns
    -------
    float
        The allocation residual.
    """
    if method == PSEUDO_INVERSE:
        pinv_clip(G, tau, lo, hi, T, ws)
    elif not _interior_min_norm(G, tau, lo, hi, T, ws[0]):
        # the fast path first, here only: passing the workspace tuple to bvls costs more than it
        bvls(G, tau, lo, hi, T, ws)
    res = 0.0
    for i in range(G.shape[0]):
        acc = -tau[i]
        for j in range(G.shape[1]):
            acc += G[i, j] * T[j]
        res += acc * acc
    return math.sqrt(res)


# -- set-up checks and metrics ----------------------------------------------------------------
def uncontrollable_axes(G: np.ndarray, names: Sequence[str], rcond: float = 1e-9) -> tuple[str, ...]:
    """The coordinates along which ``G``'s columns leave a generalized force unreachable.

    Parameters
    ----------
    G : ndarray (nv, m)
        Allocation matrix.
    names : sequence of str
        The ``nv`` coordinates.
    rcond : float
        Singular values below ``rcond σ_max`` count as zero.

    Returns
    -------
    tuple of str
        Coordinates with a share above 1 % in a direction of the left null space of ``G``
        (empty when ``G`` has full row rank).
    """
    G = np.asarray(G, dtype=np.float64)
    nv = G.shape[0]
    if nv == 0:
        return ()
    if G.shape[1] == 0:
        return tuple(names)
    u, s, _ = np.linalg.svd(G)
    smax = s[0] if s.size else 0.0
    rank = int(np.sum(s > rcond * smax)) if smax > 0 else 0
    null = u[:, rank:]
    if null.shape[1] == 0:
        return ()
    share = np.sqrt(np.sum(null**2, axis=1))
    return tuple(nm for nm, sh in zip(names, share, strict=True) if sh > 0.1)


def saturation_fraction(columns: Sequence[str], values: Any) -> float:
    """Fraction of recorded samples at which the thrusters were saturated.

    Parameters
    ----------
    columns : sequence of str
        Names of the recorded columns; the flag is the one named ``saturated`` (or ending in
        ``.saturated``, as in ``Result.signals``).
    values : array_like (K, len(columns)) or mapping
        The recorded values, one row per sample; or a mapping from column name to its
        series (``Result.signals``), when ``columns`` only serves to pick the flag's name.

    Returns
    -------
    float
        Samples with the flag set over the samples with a finite flag; ``0.0`` without any.

    Raises
    ------
    KeyError
        If no column is the saturation flag.
    """
    names = list(columns)
    flag = next((c for c in names if c == "saturated" or c.endswith(".saturated")), None)
    if flag is None:
        raise KeyError("no 'saturated' column in " + ", ".join(names))
    if hasattr(values, "keys"):
        series = np.asarray(values[flag], dtype=np.float64)
    else:
        arr = np.asarray(values, dtype=np.float64).reshape(-1, len(names))
        series = arr[:, names.index(flag)]
    finite = np.isfinite(series)
    count = int(np.sum(finite))
    if count == 0:
        return 0.0
    return float(np.sum(series[finite] > 0.5)) / count
