"""Compiled flow loads: where the flow points are, how fast they move, and what the water does.

The ocean acts on a model through its chain description (``uvms.model.kinematics.chain_of``):
the packed chain ``g`` of :func:`uvms.model.chain.pack` gives the bodies, the vehicle's joints
and every strip point, read with the numeric kernel's layout (``uvms.model._rnea``).  The
flow points are the vehicle's origin (point 0) and every strip Gauss point (1 .. P − 1).

:func:`geometry` computes, at a configuration, a *geometry block*: every flow point's
world position, strip axis and velocity Jacobian ``J_p`` (``ẋ_p = J_p q̇``), and the
vehicle's attitude ``R`` and body-velocity Jacobian ``J_ν``.  :func:`stage_loads` turns the
ambient velocity ``u`` and acceleration ``u̇`` at the points into the generalized force
``Σ J_pᵀ f_p + J_νᵀ w_ν`` with the block ``A + w D`` (``w = s/L``): the simulator evaluates
the block at the period's start and at its predicted end (``q + L q̇``) and interpolates
between them, as it does the waves, so a stage costs a few hundred multiply-adds and no
trigonometry; the error is about ``(|q̇| L)² / 8``.  The exact mode evaluates the block at
every stage.  The loads are what the flow *adds* to the still-water model the plant
already integrates:

- strip points: cross-flow Morison drag on the relative velocity minus the still-water drag,
  ``−k (|v_r⊥| v_r⊥ − |v⊥| v⊥)``, ``v_r = v − u``, and the inertia of the fluid's
  acceleration, ``(1 + C_a) ρ A Δl u̇⊥`` (Froude–Krylov plus added mass; the added mass on the
  body's own acceleration is the model's, not counted twice);
- the vehicle: its own damping law on the relative velocity minus the still-water one (body
  ``D_l``, ``D_q`` on ``ν_r = ν − (Rᵀu, 0)``, and the per-coordinate laws of the paper models
  on ``q̇_c − a_c·u`` for coordinates along world axes), Froude–Krylov ``ρ V u̇`` at the centre
  of buoyancy and the added mass on the fluid's acceleration ``M_A (Rᵀu̇, 0)``.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from uvms.cache import numba_cache_depends_on
from uvms.model import _rnea as K

numba_cache_depends_on(__file__, ("uvms.model._rnea",))

# -- morison point table: one row per flow point --------------------------------------
#: ``k``: ½ ρ C_D d Δl, times |v⊥| v⊥ gives the drag [N]
M_DRAG = 0
#: ``(1 + C_a) ρ π d²/4 Δl``, times u̇⊥ gives the inertia force [N]
M_INERTIA = 1
MROW = 2


def sizes(g: np.ndarray) -> tuple[int, int, int]:
    """``(bodies, vehicle joints, flow points)`` of a packed chain."""
    return int(g[K.H_NB]), max(int(g[K.H_NVEH]), 1), int(g[K.H_NPTS]) + 1


@nb.njit(cache=True, inline="always")
def _offsets(g: np.ndarray) -> tuple[int, int, int, int, int, int, int, int, int, int, int, int, int]:
    """Offsets of the blocks of the flat workspace (see :func:`workspace`)."""
    nb_ = int(g[K.H_NB])
    nv = max(int(g[K.H_NVEH]), 1)
    P = int(g[K.H_NPTS]) + 1
    oR = 0
    oO = oR + 9 * nb_
    oW = oO + 3 * nb_
    oV = oW + 3 * nb_
    oF = oV + 3 * nb_
    oM = oF + 3 * nb_
    oJ = oM + 3 * nb_
    oRv = oJ + 6 * nv
    oX = oRv + 9 * nv
    oXV = oX + 3 * P
    oE = oXV + 3 * P
    oNU = oE + 3 * P
    oSC = oNU + 6
    return oR, oO, oW, oV, oF, oM, oJ, oRv, oX, oXV, oE, oNU, oSC


def workspace(g: np.ndarray, npoints: int | None = None) -> np.ndarray:
    """The flat scratch vector of :func:`flow_state` and :func:`add_loads` for the chain ``g``.

    One array (no tuple of arrays to unpack at every stage): per body its world rotation
    ``R`` (9, row-major), origin ``o``, angular velocity ``w``, origin velocity ``v`` and
    wrench accumulators ``F``, ``M`` (3 each); the vehicle's Jacobian ``J`` (6 × nv) and
    joint rotations (9 each); per flow point its position, velocity and strip axis (3 each);
    the vehicle's body velocity (6) and 18 entries of scratch.

    Parameters
    ----------
    g : ndarray
        Packed chain (:func:`uvms.model.chain.pack`).
    npoints : int, optional
        Flow points; must equal the chain's strip points + 1 (checked).

    Returns
    -------
    ndarray
    """
    nb_, nv, P = sizes(g)
    if npoints is not None and npoints != P:
        raise ValueError(f"the chain has {P} flow points, not {npoints}")
    return np.zeros(24 * nb_ + 15 * nv + 9 * P + 24)


def points(W: np.ndarray, g: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Views of the flow points' world positions, velocities and strip axes, (P, 3) each.

    Parameters
    ----------
    W : ndarray
        Workspace filled by :func:`flow_state`.
    g : ndarray
        Packed chain.

    Returns
    -------
    x, xv, e : ndarray (P, 3)
    """
    off = _offsets(g)
    P = sizes(g)[2]
    oX, oXV, oE = off[8], off[9], off[10]
    return (
        W[oX : oX + 3 * P].reshape(P, 3),
        W[oXV : oXV + 3 * P].reshape(P, 3),
        W[oE : oE + 3 * P].reshape(P, 3),
    )


@nb.njit(cache=True, error_model="numpy")
def flow_state(q: np.ndarray, qd: np.ndarray, g: np.ndarray, W: np.ndarray) -> None:
    """Poses and velocities of the bodies and the flow points at ``(q, q̇)``, into ``W``.

    Parameters
    ----------
    q, qd : ndarray (n,)
        State.
    g : ndarray
        Packed chain.
    W : ndarray
        :func:`workspace`: receives every body's pose and velocity, the vehicle's Jacobian
        and body velocity, and every flow point's position, velocity and strip axis
        (point 0 is the vehicle's origin).
    """
    oR, oO, oW, oV, _oF, _oM, oJ, oRv, oX, oXV, oE, oNU, sc = _offsets(g)
    nbody = int(g[K.H_NB])
    off = int(g[K.H_BODIES])
    nveh = int(g[K.H_NVEH])
    vj = int(g[K.H_VJ])
    for i in range(nbody):
        b = off + i * K.REC
        typ = int(g[b + K.B_TYPE])
        R = oR + 9 * i
        if typ == K.VEHICLE:
            # prismatic joints along world axes, then rotations R = R_1 R_2 ... (body origin)
            for m in range(3):
                W[oO + m] = 0.0
                for n_ in range(3):
                    W[R + 3 * m + n_] = 1.0 if m == n_ else 0.0
            for j in range(nveh):
                c = vj + j * K.VREC
                t = q[int(g[c + K.V_Q])]
                a0, a1, a2 = g[c + K.V_AXIS], g[c + K.V_AXIS + 1], g[c + K.V_AXIS + 2]
                rv = oRv + 9 * j
                if int(g[c + K.V_TYPE]) == K.PRISMATIC:
                    W[oO] += a0 * t
                    W[oO + 1] += a1 * t
                    W[oO + 2] += a2 * t
                    for m in range(9):
                        W[rv + m] = 1.0 if m % 4 == 0 else 0.0
                    continue
                cs, sn = math.cos(t), math.sin(t)
                k = 1.0 - cs
                W[rv + 0], W[rv + 1], W[rv + 2] = (
                    cs + k * a0 * a0,
                    k * a0 * a1 - sn * a2,
                    k * a0 * a2 + sn * a1,
                )
                W[rv + 3], W[rv + 4], W[rv + 5] = (
                    k * a1 * a0 + sn * a2,
                    cs + k * a1 * a1,
                    k * a1 * a2 - sn * a0,
                )
                W[rv + 6], W[rv + 7], W[rv + 8] = (
                    k * a2 * a0 - sn * a1,
                    k * a2 * a1 + sn * a0,
                    cs + k * a2 * a2,
                )
                for m in range(3):
                    x0, x1, x2 = W[R + 3 * m], W[R + 3 * m + 1], W[R + 3 * m + 2]
                    for n_ in range(3):
                        W[R + 3 * m + n_] = x0 * W[rv + n_] + x1 * W[rv + 3 + n_] + x2 * W[rv + 6 + n_]
            # J: linear columns Rᵀ a_j, angular ones (R_{j+1} ⋯ R_last)ᵀ a_j (Euler-rate map)
            P00, P01, P02, P10, P11, P12, P20, P21, P22 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
            for j in range(nveh - 1, -1, -1):
                c = vj + j * K.VREC
                a0, a1, a2 = g[c + K.V_AXIS], g[c + K.V_AXIS + 1], g[c + K.V_AXIS + 2]
                if int(g[c + K.V_TYPE]) == K.PRISMATIC:
                    for m in range(3):
                        W[oJ + m * nveh + j] = W[R + m] * a0 + W[R + 3 + m] * a1 + W[R + 6 + m] * a2
                        W[oJ + (3 + m) * nveh + j] = 0.0
                    continue
                for m in range(3):
                    W[oJ + m * nveh + j] = 0.0
                W[oJ + 3 * nveh + j] = P00 * a0 + P01 * a1 + P02 * a2
                W[oJ + 4 * nveh + j] = P10 * a0 + P11 * a1 + P12 * a2
                W[oJ + 5 * nveh + j] = P20 * a0 + P21 * a1 + P22 * a2
                rv = oRv + 9 * j
                # P <- P R_jᵀ
                Q00 = P00 * W[rv + 0] + P01 * W[rv + 1] + P02 * W[rv + 2]
                Q01 = P00 * W[rv + 3] + P01 * W[rv + 4] + P02 * W[rv + 5]
                Q02 = P00 * W[rv + 6] + P01 * W[rv + 7] + P02 * W[rv + 8]
                Q10 = P10 * W[rv + 0] + P11 * W[rv + 1] + P12 * W[rv + 2]
                Q11 = P10 * W[rv + 3] + P11 * W[rv + 4] + P12 * W[rv + 5]
                Q12 = P10 * W[rv + 6] + P11 * W[rv + 7] + P12 * W[rv + 8]
                Q20 = P20 * W[rv + 0] + P21 * W[rv + 1] + P22 * W[rv + 2]
                Q21 = P20 * W[rv + 3] + P21 * W[rv + 4] + P22 * W[rv + 5]
                Q22 = P20 * W[rv + 6] + P21 * W[rv + 7] + P22 * W[rv + 8]
                P00, P01, P02, P10, P11, P12, P20, P21, P22 = Q00, Q01, Q02, Q10, Q11, Q12, Q20, Q21, Q22
            for m in range(6):
                acc = 0.0
                for j in range(nveh):
                    acc += W[oJ + m * nveh + j] * qd[int(g[vj + j * K.VREC + K.V_Q])]
                W[oNU + m] = acc
            for m in range(3):
                W[oV + m] = (
                    W[R + 3 * m] * W[oNU] + W[R + 3 * m + 1] * W[oNU + 1] + W[R + 3 * m + 2] * W[oNU + 2]
                )
                W[oW + m] = (
                    W[R + 3 * m] * W[oNU + 3] + W[R + 3 * m + 1] * W[oNU + 4] + W[R + 3 * m + 2] * W[oNU + 5]
                )
            continue
        # an arm body: its frame in the parent's is Ro Rj (revolute) or Ro, shifted (prismatic)
        par = int(g[b + K.B_PARENT])
        qk = q[int(g[b + K.B_Q])] + g[b + K.B_OFFSET]
        ax0, ax1, ax2 = g[b + K.B_AXIS], g[b + K.B_AXIS + 1], g[b + K.B_AXIS + 2]
        if typ == K.REVOLUTE:
            cs, sn = math.cos(qk), math.sin(qk)
            k = 1.0 - cs
            j00, j01, j02 = cs + k * ax0 * ax0, k * ax0 * ax1 - sn * ax2, k * ax0 * ax2 + sn * ax1
            j10, j11, j12 = k * ax1 * ax0 + sn * ax2, cs + k * ax1 * ax1, k * ax1 * ax2 - sn * ax0
            j20, j21, j22 = k * ax2 * ax0 - sn * ax1, k * ax2 * ax1 + sn * ax0, cs + k * ax2 * ax2
        else:
            j00, j01, j02, j10, j11, j12, j20, j21, j22 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
        # scratch: the body's frame in its parent's, Ro Rj (3x3), and its origin there (3)
        for m in range(3):
            o0, o1, o2 = g[b + K.B_ROT + 3 * m], g[b + K.B_ROT + 3 * m + 1], g[b + K.B_ROT + 3 * m + 2]
            W[sc + 3 * m] = o0 * j00 + o1 * j10 + o2 * j20
            W[sc + 3 * m + 1] = o0 * j01 + o1 * j11 + o2 * j21
            W[sc + 3 * m + 2] = o0 * j02 + o1 * j12 + o2 * j22
            shift = 0.0 if typ == K.REVOLUTE else qk * (o0 * ax0 + o1 * ax1 + o2 * ax2)
            W[sc + 9 + m] = g[b + K.B_POS + m] + shift
        if par < 0:
            for m in range(3):
                W[oO + 3 * i + m] = W[sc + 9 + m]
                for n_ in range(3):
                    W[R + 3 * m + n_] = W[sc + 3 * m + n_]
            w0 = w1 = w2 = 0.0
            u0 = u1 = u2 = 0.0
        else:
            Rp = oR + 9 * par
            for m in range(3):
                acc = W[oO + 3 * par + m]
                for l in range(3):  # noqa: E741
                    acc += W[Rp + 3 * m + l] * W[sc + 9 + l]
                W[oO + 3 * i + m] = acc
                for n_ in range(3):
                    W[R + 3 * m + n_] = (
                        W[Rp + 3 * m] * W[sc + n_]
                        + W[Rp + 3 * m + 1] * W[sc + 3 + n_]
                        + W[Rp + 3 * m + 2] * W[sc + 6 + n_]
                    )
            w0, w1, w2 = W[oW + 3 * par], W[oW + 3 * par + 1], W[oW + 3 * par + 2]
            d0 = W[oO + 3 * i] - W[oO + 3 * par]
            d1 = W[oO + 3 * i + 1] - W[oO + 3 * par + 1]
            d2 = W[oO + 3 * i + 2] - W[oO + 3 * par + 2]
            u0 = W[oV + 3 * par] + w1 * d2 - w2 * d1
            u1 = W[oV + 3 * par + 1] + w2 * d0 - w0 * d2
            u2 = W[oV + 3 * par + 2] + w0 * d1 - w1 * d0
        rate = qd[int(g[b + K.B_Q])]
        z0 = W[R] * ax0 + W[R + 1] * ax1 + W[R + 2] * ax2
        z1 = W[R + 3] * ax0 + W[R + 4] * ax1 + W[R + 5] * ax2
        z2 = W[R + 6] * ax0 + W[R + 7] * ax1 + W[R + 8] * ax2
        if typ == K.REVOLUTE:
            w0, w1, w2 = w0 + z0 * rate, w1 + z1 * rate, w2 + z2 * rate
        else:
            u0, u1, u2 = u0 + z0 * rate, u1 + z1 * rate, u2 + z2 * rate
        W[oW + 3 * i], W[oW + 3 * i + 1], W[oW + 3 * i + 2] = w0, w1, w2
        W[oV + 3 * i], W[oV + 3 * i + 1], W[oV + 3 * i + 2] = u0, u1, u2
    # point 0: the vehicle's (or the first body's) origin
    for m in range(3):
        W[oX + m] = W[oO + m]
        W[oXV + m] = W[oV + m]
        W[oE + m] = 0.0
    npts = int(g[K.H_NPTS])
    p0 = int(g[K.H_POINTS])
    for s in range(npts):
        c = p0 + s * K.PREC
        i = int(g[c + K.S_BODY])
        R = oR + 9 * i
        l0, l1, l2 = g[c + K.S_POS], g[c + K.S_POS + 1], g[c + K.S_POS + 2]
        a0, a1, a2 = g[c + K.S_AXIS], g[c + K.S_AXIS + 1], g[c + K.S_AXIS + 2]
        x = oX + 3 * (s + 1)
        e = oE + 3 * (s + 1)
        xv = oXV + 3 * (s + 1)
        r0 = W[R] * l0 + W[R + 1] * l1 + W[R + 2] * l2
        r1 = W[R + 3] * l0 + W[R + 4] * l1 + W[R + 5] * l2
        r2 = W[R + 6] * l0 + W[R + 7] * l1 + W[R + 8] * l2
        W[x] = W[oO + 3 * i] + r0
        W[x + 1] = W[oO + 3 * i + 1] + r1
        W[x + 2] = W[oO + 3 * i + 2] + r2
        W[e] = W[R] * a0 + W[R + 1] * a1 + W[R + 2] * a2
        W[e + 1] = W[R + 3] * a0 + W[R + 4] * a1 + W[R + 5] * a2
        W[e + 2] = W[R + 6] * a0 + W[R + 7] * a1 + W[R + 8] * a2
        w0, w1, w2 = W[oW + 3 * i], W[oW + 3 * i + 1], W[oW + 3 * i + 2]
        W[xv] = W[oV + 3 * i] + w1 * r2 - w2 * r1
        W[xv + 1] = W[oV + 3 * i + 1] + w2 * r0 - w0 * r2
        W[xv + 2] = W[oV + 3 * i + 2] + w0 * r1 - w1 * r0


def block_size(n: int, P: int) -> int:
    """Length of a geometry block for ``n`` coordinates and ``P`` flow points (:func:`geometry`)."""
    return 3 * P * n + 6 * n + 9 + 6 * P


@nb.njit(cache=True, inline="always")
def _block(n: int, P: int) -> tuple[int, int, int, int, int]:
    """Offsets in a geometry block: point Jacobians, vehicle Jacobian, R, axes, positions."""
    oJp = 0
    oJn = oJp + 3 * P * n
    oRb = oJn + 6 * n
    oEb = oRb + 9
    oXb = oEb + 3 * P
    return oJp, oJn, oRb, oEb, oXb


@nb.njit(cache=True, error_model="numpy")
def geometry(
    q: np.ndarray, g: np.ndarray, W: np.ndarray, JB: np.ndarray, zero: np.ndarray, blk: np.ndarray
) -> None:
    """The geometry block at ``q``: point positions, axes and Jacobians; the vehicle's R and J_ν.

    Parameters
    ----------
    q : ndarray (n,)
        Configuration.
    g : ndarray
        Packed chain.
    W : ndarray
        :func:`workspace` (overwritten).
    JB : ndarray (bodies, 6, n)
        Scratch: each body's angular (rows 0–2) and origin-velocity (rows 3–5) Jacobians.
    zero : ndarray (n,)
        Zeros (the rates :func:`flow_state` is called with).
    blk : ndarray
        Receives the block (:func:`block_size` entries).
    """
    n = q.shape[0]
    flow_state(q, zero, g, W)
    oR, oO, _oW, _oV, _oF, _oM, oJ, _oRv, oX, _oXV, oE, _oNU, _oSC = _offsets(g)
    nbody = int(g[K.H_NB])
    P = int(g[K.H_NPTS]) + 1
    oJp, oJn, oRb, oEb, oXb = _block(n, P)
    off = int(g[K.H_BODIES])
    nveh = int(g[K.H_NVEH])
    vj = int(g[K.H_VJ])
    for m in range(6 * n):
        blk[oJn + m] = 0.0
    for i in range(nbody):
        b = off + i * K.REC
        typ = int(g[b + K.B_TYPE])
        R = oR + 9 * i
        for m in range(6):
            for c in range(n):
                JB[i, m, c] = 0.0
        if typ == K.VEHICLE:
            for jv in range(nveh):
                c = int(g[vj + jv * K.VREC + K.V_Q])
                for m in range(6):
                    blk[oJn + m * n + c] = W[oJ + m * nveh + jv]
                for m in range(3):
                    lin = W[R + 3 * m] * W[oJ + jv] + W[R + 3 * m + 1] * W[oJ + nveh + jv]
                    lin += W[R + 3 * m + 2] * W[oJ + 2 * nveh + jv]
                    ang = W[R + 3 * m] * W[oJ + 3 * nveh + jv] + W[R + 3 * m + 1] * W[oJ + 4 * nveh + jv]
                    ang += W[R + 3 * m + 2] * W[oJ + 5 * nveh + jv]
                    JB[i, m, c] = ang
                    JB[i, 3 + m, c] = lin
            for m in range(9):
                blk[oRb + m] = W[R + m]
            continue
        par = int(g[b + K.B_PARENT])
        if par >= 0:
            d0 = W[oO + 3 * i] - W[oO + 3 * par]
            d1 = W[oO + 3 * i + 1] - W[oO + 3 * par + 1]
            d2 = W[oO + 3 * i + 2] - W[oO + 3 * par + 2]
            for c in range(n):
                w0, w1, w2 = JB[par, 0, c], JB[par, 1, c], JB[par, 2, c]
                JB[i, 0, c] = w0
                JB[i, 1, c] = w1
                JB[i, 2, c] = w2
                JB[i, 3, c] = JB[par, 3, c] + w1 * d2 - w2 * d1
                JB[i, 4, c] = JB[par, 4, c] + w2 * d0 - w0 * d2
                JB[i, 5, c] = JB[par, 5, c] + w0 * d1 - w1 * d0
        a0, a1, a2 = g[b + K.B_AXIS], g[b + K.B_AXIS + 1], g[b + K.B_AXIS + 2]
        z0 = W[R] * a0 + W[R + 1] * a1 + W[R + 2] * a2
        z1 = W[R + 3] * a0 + W[R + 4] * a1 + W[R + 5] * a2
        z2 = W[R + 6] * a0 + W[R + 7] * a1 + W[R + 8] * a2
        kq = int(g[b + K.B_Q])
        r = 0 if typ == K.REVOLUTE else 3
        JB[i, r, kq] += z0
        JB[i, r + 1, kq] += z1
        JB[i, r + 2, kq] += z2
    # points: J_p = Jv_b + Jw_b × (x_p − o_b); point 0 is the first body's origin
    p0 = int(g[K.H_POINTS])
    for j in range(P):
        i = 0 if j == 0 else int(g[p0 + (j - 1) * K.PREC + K.S_BODY])
        r0 = W[oX + 3 * j] - W[oO + 3 * i]
        r1 = W[oX + 3 * j + 1] - W[oO + 3 * i + 1]
        r2 = W[oX + 3 * j + 2] - W[oO + 3 * i + 2]
        base = oJp + 3 * n * j
        for c in range(n):
            w0, w1, w2 = JB[i, 0, c], JB[i, 1, c], JB[i, 2, c]
            blk[base + c] = JB[i, 3, c] + w1 * r2 - w2 * r1
            blk[base + n + c] = JB[i, 4, c] + w2 * r0 - w0 * r2
            blk[base + 2 * n + c] = JB[i, 5, c] + w0 * r1 - w1 * r0
        for m in range(3):
            blk[oEb + 3 * j + m] = W[oE + 3 * j + m]
            blk[oXb + 3 * j + m] = W[oX + 3 * j + m]


# -- the vehicle's hydrodynamics, packed once (stage_loads reads them) ------------------
V_FLAG = 0  # 1: the chain has a moving vehicle
V_DLIN = 1  # D_l (6x6)
V_DQUAD = 37  # D_q (6x6)
V_ADDED = 73  # ρ-scaled M_A[:, :3] (6x3): the added mass on the fluid's acceleration
V_RHOV = 91  # ρ V
V_CB = 92  # centre of buoyancy (3)
V_HASDQ = 95  # 1: quadratic damping on the linear rates (the only rate-dependent vehicle term)
VSIZE = 96


def vehicle_table(g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The vehicle's terms the flow acts through, and its per-coordinate laws on world axes.

    Parameters
    ----------
    g : ndarray
        Packed chain.

    Returns
    -------
    veh : ndarray (VSIZE,)
        Damping matrices, the added mass on the fluid's acceleration, ``ρ V`` and the
        centre of buoyancy (``V_*`` offsets).
    gen : ndarray (m, 7)
        Per vehicle coordinate along a world axis: ``(index, axis (3), inertia, linear,
        quadratic)`` of its own law (the paper models' ``E``, ``F``, ``d_t``).
    """
    veh = np.zeros(VSIZE)
    b = int(g[K.H_BODIES])
    rows = []
    if int(g[b + K.B_TYPE]) == K.VEHICLE:
        rho = float(g[K.H_RHO])
        veh[V_FLAG] = 1.0
        if int(g[b + K.B_FLAGS]) & K.HAS_DAMPING:
            veh[V_DLIN : V_DLIN + 36] = g[b + K.B_DLIN : b + K.B_DLIN + 36]
            veh[V_DQUAD : V_DQUAD + 36] = g[b + K.B_DQUAD : b + K.B_DQUAD + 36]
        added = g[b + K.B_ADDED : b + K.B_ADDED + 36].reshape(6, 6) * rho * g[K.H_ADDED_SCALE]
        veh[V_ADDED : V_ADDED + 18] = added[:, :3].reshape(-1)
        veh[V_RHOV] = rho * g[b + K.B_VOLUME]
        veh[V_CB : V_CB + 3] = g[b + K.B_CB : b + K.B_CB + 3]
        veh[V_HASDQ] = 1.0 if np.any(veh[V_DQUAD : V_DQUAD + 36].reshape(6, 6)[:, :3]) else 0.0
        g0 = int(g[K.H_GENERAL])
        vj = int(g[K.H_VJ])
        for jv in range(int(g[K.H_NVEH])):
            c = vj + jv * K.VREC
            if int(g[c + K.V_TYPE]) != K.PRISMATIC:
                continue
            kq = int(g[c + K.V_Q])
            gi, gl, gq = g[g0 + 3 * kq : g0 + 3 * kq + 3]
            if gi or gl or gq:
                rows.append((kq, *g[c + K.V_AXIS : c + K.V_AXIS + 3], gi, gl, gq))
    gen = np.asarray(rows, dtype=np.float64).reshape(-1, 7)
    return veh, np.ascontiguousarray(gen)


#: Reassociation and contraction only (as the numeric kernel): sums vectorise, NaN stays NaN.
_FAST = {"contract", "reassoc", "nsz", "arcp"}


@nb.njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def _cross_flow(
    G: np.ndarray, base: int, oe: int, n: int, qd: np.ndarray, u: np.ndarray, j: int
) -> tuple[float, float, float, float, float, float, float, float, float, float, float]:
    """Strip point ``j``'s axis ``e``, its own and its relative cross-flow velocities
    ``n = P⊥ v`` and ``m = P⊥ (v − u)`` and their norms, from the block ``G``."""
    v0 = v1 = v2 = 0.0
    for c in range(n):
        v0 += G[base + c] * qd[c]
        v1 += G[base + n + c] * qd[c]
        v2 += G[base + 2 * n + c] * qd[c]
    e0, e1, e2 = G[oe], G[oe + 1], G[oe + 2]
    r0, r1, r2 = v0 - u[j, 0], v1 - u[j, 1], v2 - u[j, 2]
    dv = v0 * e0 + v1 * e1 + v2 * e2
    dr = r0 * e0 + r1 * e1 + r2 * e2
    n0, n1, n2 = v0 - dv * e0, v1 - dv * e1, v2 - dv * e2
    m0, m1, m2 = r0 - dr * e0, r1 - dr * e1, r2 - dr * e2
    sn = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
    sr = math.sqrt(m0 * m0 + m1 * m1 + m2 * m2)
    return e0, e1, e2, n0, n1, n2, m0, m1, m2, sn, sr


@nb.njit(cache=True, error_model="numpy", fastmath=_FAST)
def stage_loads(
    qd: np.ndarray,
    A: np.ndarray,
    D: np.ndarray,
    w: float,
    mor: np.ndarray,
    veh: np.ndarray,
    gen: np.ndarray,
    u: np.ndarray,
    ud: np.ndarray,
    G: np.ndarray,
    out: np.ndarray,
) -> None:
    """Add the flow's generalized force on the geometry ``A + w D`` to ``out``.

    Parameters
    ----------
    qd : ndarray (n,)
        Generalized velocities.
    A, D : ndarray
        Geometry blocks (:func:`geometry`): the start and the change to the end of the
        interpolation (``D = 0`` with ``w = 0`` for one configuration).
    w : float
        Interpolation weight, ``s / L``.
    mor : ndarray (P, MROW)
        Strip points' drag and inertia factors (row 0, the vehicle, unused).
    veh, gen : ndarray
        :func:`vehicle_table`.
    u, ud : ndarray (P, 3)
        Ambient water velocity and acceleration at the points, world frame.
    G : ndarray (block_size + 24)
        Scratch: the interpolated block, then 24 entries for the vehicle.
    out : ndarray (n,)
        Receives ``+=`` the generalized force of the flow on the system.
    """
    n = qd.shape[0]
    P = mor.shape[0]
    oJp, oJn, oRb, oEb, _oXb = _block(n, P)
    size = A.shape[0]
    for i in range(size):
        G[i] = A[i] + w * D[i]
    for j in range(1, P):
        base = oJp + 3 * n * j
        e0, e1, e2, n0, n1, n2, m0, m1, m2, sn, sr = _cross_flow(G, base, oEb + 3 * j, n, qd, u, j)
        k = mor[j, M_DRAG]
        ci = mor[j, M_INERTIA]
        da = ud[j, 0] * e0 + ud[j, 1] * e1 + ud[j, 2] * e2
        f0 = -k * (sr * m0 - sn * n0) + ci * (ud[j, 0] - da * e0)
        f1 = -k * (sr * m1 - sn * n1) + ci * (ud[j, 1] - da * e1)
        f2 = -k * (sr * m2 - sn * n2) + ci * (ud[j, 2] - da * e2)
        for c in range(n):
            out[c] += G[base + c] * f0 + G[base + n + c] * f1 + G[base + 2 * n + c] * f2
    if veh[V_FLAG] != 0.0:
        _vehicle(qd, G, size, veh, u, ud, out, oJn, oRb)
    # the per-coordinate laws (the paper models') on the relative rate along their world axis
    for r in range(gen.shape[0]):
        kq = int(gen[r, 0])
        uc = gen[r, 1] * u[0, 0] + gen[r, 2] * u[0, 1] + gen[r, 3] * u[0, 2]
        ac = gen[r, 1] * ud[0, 0] + gen[r, 2] * ud[0, 1] + gen[r, 3] * ud[0, 2]
        rel = qd[kq] - uc
        out[kq] += (
            gen[r, 4] * ac - gen[r, 5] * (rel - qd[kq]) - gen[r, 6] * (abs(rel) * rel - abs(qd[kq]) * qd[kq])
        )


@nb.njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def _vehicle(
    qd: np.ndarray,
    G: np.ndarray,
    sc: int,
    veh: np.ndarray,
    u: np.ndarray,
    ud: np.ndarray,
    out: np.ndarray,
    oJn: int,
    oRb: int,
) -> None:
    """The vehicle's part: relative-velocity damping, Froude–Krylov and added mass (point 0).

    ``G`` holds the interpolated block and, from ``sc``, 24 entries of scratch.
    """
    n = qd.shape[0]
    # scratch: ν (6), the velocity change ν_r − ν (6), the wrench (6), u and u̇ in body axes
    nu, dl, wb, ub = sc, sc + 6, sc + 12, sc + 18
    for m in range(6):
        acc = 0.0
        for c in range(n):
            acc += G[oJn + m * n + c] * qd[c]
        G[nu + m] = acc
    for m in range(3):
        r0, r1, r2 = G[oRb + m], G[oRb + 3 + m], G[oRb + 6 + m]
        G[ub + m] = r0 * u[0, 0] + r1 * u[0, 1] + r2 * u[0, 2]
        G[ub + 3 + m] = r0 * ud[0, 0] + r1 * ud[0, 1] + r2 * ud[0, 2]
    # ν_r = ν − (Rᵀu, 0): the linear damping sees −Rᵀu, the quadratic |ν_r|ν_r − |ν|ν
    for m in range(3):
        G[dl + m] = -G[ub + m]
        rl, nl = G[nu + m] - G[ub + m], G[nu + m]
        G[dl + 3 + m] = abs(rl) * rl - abs(nl) * nl
    for m in range(6):
        acc = 0.0
        for l in range(3):  # noqa: E741 - only the linear rates change
            acc += veh[V_DLIN + 6 * m + l] * G[dl + l] + veh[V_DQUAD + 6 * m + l] * G[dl + 3 + l]
            acc -= veh[V_ADDED + 3 * m + l] * G[ub + 3 + l]
        G[wb + m] = -acc
    # Froude–Krylov: ρ V u̇ at the centre of buoyancy
    rv = veh[V_RHOV]
    c0, c1, c2 = veh[V_CB], veh[V_CB + 1], veh[V_CB + 2]
    f0, f1, f2 = rv * G[ub + 3], rv * G[ub + 4], rv * G[ub + 5]
    G[wb] += f0
    G[wb + 1] += f1
    G[wb + 2] += f2
    G[wb + 3] += c1 * f2 - c2 * f1
    G[wb + 4] += c2 * f0 - c0 * f2
    G[wb + 5] += c0 * f1 - c1 * f0
    for c in range(n):
        acc = 0.0
        for m in range(6):
            acc += G[oJn + m * n + c] * G[wb + m]
        out[c] += acc


@nb.njit(cache=True, error_model="numpy", fastmath=_FAST)
def load_rates(
    qd: np.ndarray,
    A: np.ndarray,
    mor: np.ndarray,
    veh: np.ndarray,
    gen: np.ndarray,
    u: np.ndarray,
    G: np.ndarray,
    Kq: np.ndarray,
) -> None:
    """``Kq = ∂Q/∂q̇``: how the flow's generalized force changes with the rates, on the block ``A``.

    The drag terms are the only ones that depend on ``q̇``; with ``m = P⊥(v − u)`` and
    ``n = P⊥ v`` (``P⊥ = I − e eᵀ``), ``∂(|m| m)/∂v = |m| P⊥ + m mᵀ/|m|``, so a strip point
    adds ``J_pᵀ H J_p`` with ``H = −k (|m| P⊥ + m mᵀ/|m| − |n| P⊥ − n nᵀ/|n|)``; the vehicle's
    quadratic damping adds ``J_νᵀ H_ν J_ν`` and its per-coordinate laws a diagonal term.

    Parameters
    ----------
    qd : ndarray (n,)
        Rates at which to linearise.
    A : ndarray
        Geometry block.
    mor : ndarray (P, MROW)
        Strip points' factors.
    veh, gen : ndarray
        :func:`vehicle_table`.
    u : ndarray (P, 3)
        Ambient velocity at the points.
    G : ndarray (≥ 6 n + 36)
        Scratch.
    Kq : ndarray (n, n)
        Receives the Jacobian (overwritten).
    """
    n = qd.shape[0]
    P = mor.shape[0]
    oJp, oJn, oRb, oEb, _oXb = _block(n, P)
    for a in range(n):
        for b in range(n):
            Kq[a, b] = 0.0
    for j in range(1, P):
        k = mor[j, M_DRAG]
        if k == 0.0:
            continue
        base = oJp + 3 * n * j
        e0, e1, e2, n0, n1, n2, m0, m1, m2, sn, sr = _cross_flow(A, base, oEb + 3 * j, n, qd, u, j)
        im = 1.0 / sr if sr > 0.0 else 0.0
        jn = 1.0 / sn if sn > 0.0 else 0.0
        ee = (e0, e1, e2)
        mm = (m0, m1, m2)
        nn = (n0, n1, n2)
        # H (3x3) into G[0:9], then H J (3 x n) into G[9 : 9 + 3n]
        for a in range(3):
            for b in range(3):
                pab = (1.0 if a == b else 0.0) - ee[a] * ee[b]
                G[3 * a + b] = -k * ((sr - sn) * pab + mm[a] * mm[b] * im - nn[a] * nn[b] * jn)
        for a in range(3):
            for c in range(n):
                G[9 + a * n + c] = (
                    G[3 * a] * A[base + c]
                    + G[3 * a + 1] * A[base + n + c]
                    + G[3 * a + 2] * A[base + 2 * n + c]
                )
        for a in range(n):
            ja0, ja1, ja2 = A[base + a], A[base + n + a], A[base + 2 * n + a]
            for c in range(n):
                Kq[a, c] += ja0 * G[9 + c] + ja1 * G[9 + n + c] + ja2 * G[9 + 2 * n + c]
    if veh[V_FLAG] != 0.0 and veh[V_HASDQ] != 0.0:
        # ν and the body-axes current; H_ν[m, l] = −D_q[m, l] · 2 (|ν_r,l| − |ν_l|), l < 3
        for m in range(6):
            acc = 0.0
            for c in range(n):
                acc += A[oJn + m * n + c] * qd[c]
            G[m] = acc
        for m in range(3):
            ub = A[oRb + m] * u[0, 0] + A[oRb + 3 + m] * u[0, 1] + A[oRb + 6 + m] * u[0, 2]
            G[6 + m] = 2.0 * (abs(G[m] - ub) - abs(G[m]))
        for m in range(6):
            for c in range(n):
                acc = 0.0
                for l in range(3):  # noqa: E741
                    acc -= veh[V_DQUAD + 6 * m + l] * G[6 + l] * A[oJn + l * n + c]
                G[12 + m * n + c] = acc
        for a in range(n):
            for c in range(n):
                acc = 0.0
                for m in range(6):
                    acc += A[oJn + m * n + a] * G[12 + m * n + c]
                Kq[a, c] += acc
    for r in range(gen.shape[0]):
        kq = int(gen[r, 0])
        uc = gen[r, 1] * u[0, 0] + gen[r, 2] * u[0, 1] + gen[r, 3] * u[0, 2]
        Kq[kq, kq] -= gen[r, 6] * 2.0 * (abs(qd[kq] - uc) - abs(qd[kq]))
