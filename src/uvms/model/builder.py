"""Symbolic derivation of a UVMS from a :class:`UVMSDescription`.

Kinematics: the vehicle's pose is ``(x, y, z)`` and Z-Y-X Euler angles; the
manipulator base sits on the sphere's surface (``Mount``) and each link follows
standard DH.  Energies (Eq. 1–5, 13) are written from the body velocities:

- ``T = Σ_b ½ m_b |v_b|² + ½ ω_bᵀ I_b ω_b + T_A`` (exact) or Eq. 2 literally;
- ``u = Σ_b (m_b − ρ V_b) g z_b`` (gravity minus buoyancy, Eq. 13);

and ``M = ∂²T/∂q̇²`` is assembled as ``Σ Jᵀ K J`` from the same Jacobians
(identical to the Hessian of ``T``, much cheaper to simplify).  Link drag is
strip theory (Eq. 9–10, READING.md §3): quadratic cross-flow drag per unit
length, ``f = ½ ρ c_d dia |v⊥| v⊥``, integrated along each rod by
Gauss–Legendre quadrature and mapped to generalized forces by the strip's
Jacobian, ``D = ∫ J(s)ᵀ f(s) ds``.  Vehicle drag is Eq. 11.
"""

from __future__ import annotations

import numpy as np
import sympy as sp

from uvms.model.description import EULER_AXES, EULER_COORDS, UVMSDescription
from uvms.model.symbolic import SymbolicModel, lagrange


def _rx(a: sp.Expr) -> sp.Matrix:
    c, s = sp.cos(a), sp.sin(a)
    return sp.Matrix([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a: sp.Expr) -> sp.Matrix:
    c, s = sp.cos(a), sp.sin(a)
    return sp.Matrix([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(a: sp.Expr) -> sp.Matrix:
    c, s = sp.cos(a), sp.sin(a)
    return sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _num(x: float) -> sp.Expr:
    """Exact SymPy number for angles like ±π/2 so that cos/sin simplify."""
    for k in range(-8, 9):
        if abs(x - k * np.pi / 4) < 1e-12:
            return k * sp.pi / 4
    return sp.Float(x)


def _named(mat: sp.Matrix, name: str, defs: list[tuple[sp.Symbol, sp.Expr]]) -> sp.Matrix:
    """Replace the non-trivial entries of ``mat`` by named symbols.

    The values are appended to ``defs``; numbers and plain symbols are kept.
    """
    out = sp.zeros(*mat.shape)
    for i in range(mat.shape[0]):
        for j in range(mat.shape[1]):
            e = mat[i, j]
            if e.is_Number or e.is_Symbol:
                out[i, j] = e
            else:
                s = sp.Symbol(f"{name}_{i}_{j}", real=True)
                defs.append((s, e))
                out[i, j] = s
    return out


def _simp(e: sp.Expr) -> sp.Expr:
    return sp.trigsimp(sp.expand(e))


def derive(desc: UVMSDescription, simplify: bool = False) -> SymbolicModel:
    """Derive the symbolic model of a UVMS description.

    Every velocity is written in the vehicle's body frame B: the kinetic
    energy is invariant under that rotation, and body-frame Jacobians of the
    arm do not contain the vehicle's yaw at all, which keeps ``M`` small.

    Parameters
    ----------
    desc : UVMSDescription
        The system.
    simplify : bool
        ``trigsimp`` the body-frame blocks of ``M`` (off by default: on the
        8-DOF model it is slow and makes the generated code longer).

    Returns
    -------
    SymbolicModel
    """
    act = desc.coordinates
    P = {name: sp.Symbol(name, real=True) for name in desc.runtime_names()}
    qs = {c: sp.Symbol(c, real=True) for c in act}
    vs = {c: sp.Symbol(c + "d", real=True) for c in act}
    val = {c: qs.get(c, sp.Integer(0)) for c in desc.all_coordinates}
    rate = {c: vs.get(c, sp.Integer(0)) for c in desc.all_coordinates}
    q = tuple(qs[c] for c in act)
    qd = tuple(vs[c] for c in act)
    qv, qdv = sp.Matrix(q), sp.Matrix(qd)
    n = len(q)
    half = sp.Rational(1, 2)
    rho, g = P["rho"], P["g"]
    trans = [i for i, c in enumerate(act) if c in ("x", "y", "z")]
    other = [i for i in range(n) if i not in trans]

    # --- vehicle -------------------------------------------------------
    # Euler angles: R = R_a1(θ1) R_a2(θ2) R_a3(θ3); body angular velocity
    # ω_b = (R_a2 R_a3)ᵀ e_a1 θ̇1 + R_a3ᵀ e_a2 θ̇2 + e_a3 θ̇3 (no simplification needed).
    rot = {"x": _rx, "y": _ry, "z": _rz}
    unit = {"x": sp.Matrix([1, 0, 0]), "y": sp.Matrix([0, 1, 0]), "z": sp.Matrix([0, 0, 1])}
    order = [(EULER_AXES[desc.euler][k], c) for k, c in enumerate(EULER_COORDS[desc.euler])]
    R1, R2, R3 = (rot[a](val[c]) for a, c in order)
    Rv = R1 * R2 * R3
    pdot = sp.Matrix([rate["x"], rate["y"], rate["z"]])
    (a1, c1), (a2, c2), (a3, c3) = order
    w_b = (R2 * R3).T * unit[a1] * rate[c1] + R3.T * unit[a2] * rate[c2] + unit[a3] * rate[c3]
    Sel = pdot.jacobian(qdv)  # 3 x n selector of the translational rates

    def point_blocks(r_b: sp.Matrix) -> sp.Matrix:
        """World translational part and body-frame rest of a point's velocity Jacobian.

        ``v_world = Sel q̇ + Rv Jo q̇`` with ``Jo`` the body-frame Jacobian of
        ``ω_b × r_b + ṙ_b`` (zero in the translational columns).
        """
        rdot = r_b.jacobian(qv) * qdv if n else sp.zeros(3, 1)
        vo = w_b.cross(r_b) + rdot
        return vo.jacobian(qdv)

    def add_point_mass(M: sp.Matrix, mass: sp.Expr, Jo: sp.Matrix) -> sp.Matrix:
        RJ = Rv * Jo
        # |Sel q̇ + Rv Jo q̇|² = q̇ᵀ (SelᵀSel + Selᵀ Rv Jo + (Rv Jo)ᵀ Sel + Joᵀ Jo) q̇
        return M + mass * (Sel.T * Sel + Sel.T * RJ + RJ.T * Sel + Jo.T * Jo)

    M = sp.zeros(n, n)
    m_v = P["m_v"]
    M += m_v * Sel.T * Sel
    Jw_b = w_b.jacobian(qdv)
    I_v = sp.diag(P["I_x"], P["I_y"], P["I_z"])
    A = [P[f"A{i}"] for i in range(1, 7)]
    euler_rates = sp.Matrix([rate["roll"], rate["pitch"], rate["yaw"]])
    if desc.energy == "exact":
        M += Jw_b.T * I_v * Jw_b
        # added mass (Eq. 4-5) on body-frame velocities
        Jlin_b = Rv.T * Sel
        M += Jlin_b.T * sp.diag(A[0], A[1], A[2]) * Jlin_b
        M += Jw_b.T * sp.diag(A[3], A[4], A[5]) * Jw_b
    else:
        Je = euler_rates.jacobian(qdv)
        M += Je.T * I_v * Je  # Eq. 2: ½ I_x q̇_x² + ½ I_y q̇_y² + ½ I_z q̇_z²
        M += Sel.T * sp.diag(A[0], A[1], A[2]) * Sel
        M += Je.T * sp.diag(A[3], A[4], A[5]) * Je
    V_v = P["V_v"]
    u = (m_v - rho * V_v) * g * val["z"]

    # --- manipulator, in the body frame --------------------------------
    r, p_, y_ = (_num(a) for a in desc.mount.rpy)
    R = _rz(y_) * _ry(p_) * _rx(r)  # base frame in body frame
    o = sp.Matrix([_num(c) for c in desc.mount.direction]) * P["l_v"]
    w_rel = sp.zeros(3, 1)  # link angular velocity relative to body
    defs: list[tuple[sp.Symbol, sp.Expr]] = []
    Jt_b = _named(Rv.T * Sel, "Jt", defs)  # body-frame velocity per translational rate
    D = sp.zeros(n, 1)
    gx, gw = np.polynomial.legendre.leggauss(desc.gauss_points)
    last_joint = None
    for link in desc.links:
        nm = link.name
        m_k, a_k, d_k = P[f"m_{nm}"], P[f"a_{nm}"], P[f"d_{nm}"]
        dia, cd = P[f"dia_{nm}"], P[f"cd_{nm}"]
        a_s = sp.Integer(0) if link.a == 0.0 else a_k
        d_s = sp.Integer(0) if link.d == 0.0 else d_k
        L = sp.sqrt(a_s**2 + d_s**2) if a_s != 0 and d_s != 0 else a_s if a_s != 0 else sp.Abs(d_s)
        theta = val[link.joint] + _num(link.theta0)
        z_prev = R[:, 2]
        Rth = _rz(theta)
        seg = R * (Rth * sp.Matrix([a_s, 0, 0]) + sp.Matrix([0, 0, d_s]))
        e = seg / L
        w_rel = w_rel + rate[link.joint] * z_prev
        Jo_c = point_blocks(o + seg / 2)
        M = add_point_mass(M, m_k, Jo_c)
        I_rod = m_k * L**2 / 12
        if desc.energy == "exact":
            Jw = (w_b + w_rel).jacobian(qdv)
            Jax = e.T * Jw
            M += I_rod * (Jw.T * Jw - Jax.T * Jax)  # thin rod: ½ I (|ω|² − (e·ω)²)
        else:
            jr = sp.Matrix([rate[link.joint]]).jacobian(qdv)
            M += I_rod * jr.T * jr  # Eq. 2: ½ I_k q̇_k²
        V_k = sp.pi * (dia / 2) ** 2 * L
        c_world_z = val["z"] + (Rv[2, :] * (o + seg / 2))[0, 0]
        u += (m_k - rho * V_k) * g * c_world_z
        last_joint = link.joint
        # strip-theory drag (Eq. 9-10), body frame: |v⊥| is frame-invariant.
        # Jacobian entries and strip velocities are named intermediates so
        # that the generated code stays linear in the number of strips.
        J0 = _named(Jt_b + point_blocks(o), f"J0{nm}", defs)
        J1 = _named(Jt_b + point_blocks(o + seg), f"J1{nm}", defs)
        ev = _named(e, f"e{nm}", defs)
        for js, (xk, wk) in enumerate(zip(gx, gw, strict=True)):
            s = sp.Float((xk + 1.0) / 2.0)
            Js = J0 + s * (J1 - J0)
            v = _named(Js * qdv, f"v{nm}{js}", defs)
            vpar = _named(sp.Matrix([(ev.T * v)[0, 0]]), f"vpar{nm}{js}", defs)[0]
            vperp = _named(v - vpar * ev, f"vn{nm}{js}", defs)
            speed = _named(sp.Matrix([sp.sqrt((vperp.T * vperp)[0, 0])]), f"sp{nm}{js}", defs)[0]
            k_strip = half * rho * cd * dia * L * sp.Float(wk / 2.0)
            D += k_strip * speed * (Js.T * vperp)
        o, R = o + seg, R * Rth * _rx(_num(link.alpha))

    # --- vehicle drag, Eq. 11 (generalized rates, as printed) ----------
    d_t, d1, d2 = P["d_t"], P["d1"], P["d2"]
    for i, cname in enumerate(act):
        v = qd[i]
        if cname in ("x", "y", "z"):
            D[i] += d_t * sp.Abs(v) * v
        else:
            if cname in ("yaw", "pitch", "roll"):
                D[i] += (d1 * sp.Abs(v) + d2) * v

    if simplify:
        for i in other:
            for j in other:
                if j >= i:
                    M[i, j] = _simp(M[i, j])
                    M[j, i] = M[i, j]
    T = half * (qdv.T * M * qdv)[0, 0]
    h = None
    if desc.restoring == "paper":
        # Eq. 15-17: only heave (vehicle's own net weight) and the last joint.
        h = sp.zeros(n, 1)
        for i, cname in enumerate(act):
            if cname == "z":
                h[i] = (m_v - rho * V_v) * g
            elif cname == last_joint:
                h[i] = sp.diff(u, q[i])
    params = tuple(P[k] for k in desc.runtime_names())
    return lagrange(
        T,
        u,
        D,
        q,
        qd,
        params,
        M=M,
        h=h,
        defs=defs,
        extra={"energy": desc.energy, "restoring": desc.restoring},
    )
