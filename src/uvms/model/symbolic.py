"""Lagrange's equations, symbolically (SymPy).

Given the kinetic energy ``T(q, q̇)``, the potential ``u(q)`` and the generalized
drag forces ``D(q, q̇)`` of a system, :func:`lagrange` returns every term of

    Q = M(q) q̈ + C(q, q̇) + D(q, q̇) + h(q)            (paper, Eq. 6, 8, 18)

with ``M = ∂²T/∂q̇²``, ``C = d/dt(∂T/∂q̇) − ∂T/∂q − M q̈`` (the vector of Eq. 8),
``h = ∂u/∂q`` (Eq. 14) and, in addition, the Coriolis matrix built from the
Christoffel symbols of the first kind, for which ``Ṁ − 2C`` is skew-symmetric.
The result stays symbolic in the physical parameters: numbers enter only when
the generated kernels are called with a parameter vector.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp


@dataclass
class SymbolicModel:
    """Symbolic terms of a Lagrangian system ``M q̈ + C + D + h = τ``.

    Parameters
    ----------
    q, qd : tuple of sympy.Symbol
        Generalized coordinates and their rates.
    params : tuple of sympy.Symbol
        Runtime parameters, in the order of the parameter vector ``p``.
    T, u : sympy.Expr
        Kinetic and potential energy.
    M : sympy.Matrix
        Mass matrix, ``(n, n)``.
    C : sympy.Matrix
        Coriolis/centrifugal vector of Eq. 8, ``(n, 1)``.
    C_matrix : sympy.Matrix
        Coriolis matrix from Christoffel symbols, ``C_matrix q̇ = C``.
    D : sympy.Matrix
        Generalized drag forces, ``(n, 1)``.
    h : sympy.Matrix
        Restoring forces, ``(n, 1)``.
    extra : dict
        Free-form notes of the builder (e.g. which switches were used).
    """

    q: tuple
    qd: tuple
    params: tuple
    T: sp.Expr
    u: sp.Expr
    M: sp.Matrix
    C: sp.Matrix
    C_matrix: sp.Matrix
    D: sp.Matrix
    h: sp.Matrix
    extra: dict = field(default_factory=dict)


def _simplify_entry(expr: sp.Expr, simplify: bool) -> sp.Expr:
    """Cheap, predictable simplification of one matrix entry."""
    expr = sp.expand(expr)
    if simplify:
        # trigsimp collapses the sin² + cos² produced by |ċ|²; fu-based
        # simplify is far too slow for the 8-DOF model, so it is not used.
        expr = sp.trigsimp(expr)
    return expr


def mass_matrix_from_energy(T: sp.Expr, qd: tuple, simplify: bool = True) -> sp.Matrix:
    """Return ``M = ∂²T/∂q̇²`` of a kinetic energy quadratic in ``q̇``.

    Parameters
    ----------
    T : sympy.Expr
        Kinetic energy.
    qd : tuple of sympy.Symbol
        Generalized velocities.
    simplify : bool
        Apply ``trigsimp`` to each entry.

    Returns
    -------
    sympy.Matrix
        The symmetric mass matrix.
    """
    n = len(qd)
    p = [sp.diff(T, v) for v in qd]
    M = sp.zeros(n, n)
    for i in range(n):
        for j in range(i, n):
            e = _simplify_entry(sp.diff(p[i], qd[j]), simplify)
            M[i, j] = e
            M[j, i] = e
    return M


def christoffel_matrix(M: sp.Matrix, q: tuple, qd: tuple) -> sp.Matrix:
    """Coriolis matrix from Christoffel symbols of the first kind.

    ``C_kj = Σ_i ½ (∂M_kj/∂q_i + ∂M_ki/∂q_j − ∂M_ij/∂q_k) q̇_i``; with this
    choice ``Ṁ − 2C`` is skew-symmetric.

    Parameters
    ----------
    M : sympy.Matrix
        Mass matrix.
    q, qd : tuple of sympy.Symbol
        Coordinates and rates.

    Returns
    -------
    sympy.Matrix
        ``(n, n)`` Coriolis matrix.
    """
    n = len(q)
    dM = [M.diff(qi) for qi in q]  # dM[i][k, j] = ∂M_kj/∂q_i
    C = sp.zeros(n, n)
    for k in range(n):
        for j in range(n):
            s = 0
            for i in range(n):
                g = dM[i][k, j] + dM[j][k, i] - dM[k][i, j]
                if g != 0:
                    s += sp.Rational(1, 2) * g * qd[i]
            C[k, j] = sp.expand(s)
    return C


def lagrange(
    T: sp.Expr,
    u: sp.Expr,
    D: sp.Matrix,
    q: tuple,
    qd: tuple,
    params: tuple,
    *,
    M: sp.Matrix | None = None,
    h: sp.Matrix | None = None,
    simplify: bool = True,
    extra: dict | None = None,
) -> SymbolicModel:
    """Derive every term of the equations of motion by Lagrange.

    Parameters
    ----------
    T, u : sympy.Expr
        Kinetic and potential energy.
    D : sympy.Matrix
        Generalized drag forces ``(n, 1)``.
    q, qd : tuple of sympy.Symbol
        Coordinates and rates.
    params : tuple of sympy.Symbol
        Parameter symbols, in parameter-vector order.
    M : sympy.Matrix, optional
        Mass matrix if the caller already has it in a simpler form (it must
        equal ``∂²T/∂q̇²``); otherwise it is derived from ``T``.
    h : sympy.Matrix, optional
        Replacement restoring vector (used for the paper's truncated ``h``);
        default ``∂u/∂q``.
    simplify : bool
        Apply ``trigsimp`` to the entries of ``M``.
    extra : dict, optional
        Notes stored in the result.

    Returns
    -------
    SymbolicModel
    """
    n = len(q)
    if M is None:
        M = mass_matrix_from_energy(T, qd, simplify)
    # Eq. 8: C = d/dt(∂T/∂q̇) − ∂T/∂q − M q̈, with ∂T/∂q̇ = M q̇ (T quadratic in q̇),
    # so d/dt(∂T/∂q̇) − M q̈ = Σ_i ∂(M q̇)/∂q_i q̇_i.
    qd_vec = sp.Matrix(qd)
    p = M * qd_vec
    Tq = sp.Rational(1, 2) * (qd_vec.T * M * qd_vec)[0, 0]
    C = sp.zeros(n, 1)
    for k in range(n):
        s = sum((sp.diff(p[k], q[i]) * qd[i] for i in range(n)), sp.Integer(0))
        C[k] = sp.expand(s - sp.diff(Tq, q[k]))
    Cm = christoffel_matrix(M, q, qd)
    if h is None:
        h = sp.Matrix([sp.expand(sp.diff(u, qi)) for qi in q])
    return SymbolicModel(
        q=tuple(q), qd=tuple(qd), params=tuple(params), T=T, u=u, M=M, C=C,
        C_matrix=Cm, D=sp.Matrix(D), h=sp.Matrix(h), extra=dict(extra or {}),
    )
