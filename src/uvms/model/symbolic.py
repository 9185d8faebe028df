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
from typing import Any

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
    defs : list of (sympy.Symbol, sympy.Expr)
        Intermediate quantities (partial derivatives ``∂M_kj/∂q_i``, strip
        velocities, ...) in dependency order; ``C``, ``C_matrix`` and ``D``
        may refer to their symbols.  :meth:`expand` substitutes them.
    extra : dict
        Free-form notes of the builder (e.g. which switches were used).
    """

    q: tuple[sp.Symbol, ...]
    qd: tuple[sp.Symbol, ...]
    params: tuple[sp.Symbol, ...]
    T: sp.Expr
    u: sp.Expr
    M: sp.Matrix
    C: sp.Matrix
    C_matrix: sp.Matrix
    D: sp.Matrix
    h: sp.Matrix
    defs: list[tuple[sp.Symbol, sp.Expr]] = field(default_factory=list)
    extra: dict[str, Any] = field(default_factory=dict)

    def expand(self, expr: Any) -> Any:
        """Substitute every intermediate symbol of :attr:`defs` into ``expr``.

        Parameters
        ----------
        expr : sympy.Expr or sympy.Matrix
            An expression that may contain symbols of :attr:`defs`.

        Returns
        -------
        sympy.Expr or sympy.Matrix
        """
        for sym, value in reversed(self.defs):
            expr = expr.xreplace({sym: value})
        return expr


def _simplify_entry(expr: sp.Expr, simplify: bool) -> sp.Expr:
    """Cheap, predictable simplification of one matrix entry."""
    expr = sp.expand(expr)
    if simplify:
        # trigsimp collapses the sin² + cos² produced by |ċ|²; fu-based
        # simplify is far too slow for the 8-DOF model, so it is not used.
        expr = sp.trigsimp(expr)
    return expr


def mass_matrix_from_energy(T: sp.Expr, qd: tuple[sp.Symbol, ...], simplify: bool = True) -> sp.Matrix:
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


def christoffel_matrix(
    M: sp.Matrix, q: tuple[sp.Symbol, ...], qd: tuple[sp.Symbol, ...], dM: list[sp.Matrix] | None = None
) -> sp.Matrix:
    """Coriolis matrix from Christoffel symbols of the first kind.

    ``C_kj = Σ_i ½ (∂M_kj/∂q_i + ∂M_ki/∂q_j − ∂M_ij/∂q_k) q̇_i``; with this
    choice ``Ṁ − 2C`` is skew-symmetric.

    Parameters
    ----------
    M : sympy.Matrix
        Mass matrix.
    q, qd : tuple of sympy.Symbol
        Coordinates and rates.
    dM : list of sympy.Matrix, optional
        Precomputed ``∂M/∂q_i``.

    Returns
    -------
    sympy.Matrix
        ``(n, n)`` Coriolis matrix.
    """
    n = len(q)
    if dM is None:
        dM = [M.diff(qi) for qi in q]  # dM[i][k, j] = ∂M_kj/∂q_i
    C = sp.zeros(n, n)
    for k in range(n):
        for j in range(n):
            terms = []
            for i in range(n):
                g = dM[i][k, j] + dM[j][k, i] - dM[k][i, j]
                if g != 0:
                    terms.append(g * qd[i])
            C[k, j] = sp.Rational(1, 2) * sp.Add(*terms)
    return C


def _partials(
    M: sp.Matrix, q: tuple[sp.Symbol, ...], defs: list[tuple[sp.Symbol, sp.Expr]]
) -> list[sp.Matrix]:
    """``∂M/∂q_i`` as matrices of named symbols, appending their values to ``defs``.

    Naming each non-zero partial keeps ``C`` (a double sum over them) small
    enough for common-subexpression elimination of the 8-DOF model.
    """
    n = len(q)
    out = []
    for i, qi in enumerate(q):
        Di = sp.zeros(n, n)
        for k in range(n):
            for j in range(k, n):
                d = sp.diff(M[k, j], qi)
                if d != 0:
                    s = sp.Symbol(f"dM_{i}_{k}_{j}", real=True)
                    defs.append((s, d))
                    Di[k, j] = Di[j, k] = s
        out.append(Di)
    return out


def lagrange(
    T: sp.Expr,
    u: sp.Expr,
    D: sp.Matrix,
    q: tuple[sp.Symbol, ...],
    qd: tuple[sp.Symbol, ...],
    params: tuple[sp.Symbol, ...],
    *,
    M: sp.Matrix | None = None,
    h: sp.Matrix | None = None,
    simplify: bool = True,
    defs: list[tuple[sp.Symbol, sp.Expr]] | None = None,
    extra: dict[str, Any] | None = None,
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
    defs : list of (sympy.Symbol, sympy.Expr), optional
        Intermediate symbols used by ``D``.
    extra : dict, optional
        Notes stored in the result.

    Returns
    -------
    SymbolicModel
    """
    n = len(q)
    if M is None:
        M = mass_matrix_from_energy(T, qd, simplify)
    # Eq. 8: C = d/dt(∂T/∂q̇) − ∂T/∂q − M q̈.  With T = ½ q̇ᵀ M q̇,
    # d/dt(∂T/∂q̇) − M q̈ = Σ_ij ∂M_kj/∂q_i q̇_i q̇_j and ∂T/∂q_k = ½ q̇ᵀ ∂M/∂q_k q̇.
    defs = list(defs or [])
    dM = _partials(M, q, defs)
    C = sp.zeros(n, 1)
    for k in range(n):
        terms = []
        for i in range(n):
            for j in range(n):
                g = dM[i][k, j] - sp.Rational(1, 2) * dM[k][i, j]
                if g != 0:
                    terms.append(g * qd[i] * qd[j])
        C[k] = sp.Add(*terms)
    Cm = christoffel_matrix(M, q, qd, dM)
    if h is None:
        h = sp.Matrix([sp.diff(u, qi) for qi in q])
    return SymbolicModel(
        q=tuple(q),
        qd=tuple(qd),
        params=tuple(params),
        T=T,
        u=u,
        M=M,
        C=C,
        C_matrix=Cm,
        D=sp.Matrix(D),
        h=sp.Matrix(h),
        defs=defs,
        extra=dict(extra or {}),
    )
