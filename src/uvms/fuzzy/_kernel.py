"""The one compiled definition of Mamdani inference (Numba, ``cache=True``).

The compiled data is two arrays, ``I`` (int64) and ``F`` (float64), packed by
:mod:`uvms.fuzzy.compiled`; ``I`` starts with the options and a table of
(offset, rows, cols) of every field (:data:`uvms.fuzzy._kmf.FIELD`).  Two arrays
rather than a tuple of forty because Numba reference-counts every array
argument at every call (tens of nanoseconds for forty).  Nothing allocates:
all working storage is scratch space inside ``F`` and ``I``.  Scalar, batch and embedded evaluation all go
through :func:`_fire` and :func:`_output`, so they agree to the last bit.

Exact defuzzification works on the *breakpoints* of the aggregated set: the
range ends, the vertices of every active piecewise-linear term, the points where
a clipped term crosses its clip level and (for max aggregation) the points where
two implied sets cross.  Between consecutive breakpoints the aggregated set of
piecewise-linear terms is linear, so area, moment, bisector and maxima are
closed-form.  Curved terms, and probabilistic-sum aggregation (a polynomial
between breakpoints), use adaptive Gauss-Kronrod quadrature (:mod:`._kmodes`).

Linear pieces are evaluated at two interior points and extrapolated to the
piece's ends, so vertical edges (a shoulder ``trapezoid(-1, -1, ...)``) never
leak the wrong one-sided value into an integral.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from uvms.cache import numba_cache_depends_on
from uvms.fuzzy import _kfast, _kmodes
from uvms.fuzzy._kmf import (  # H_*: header positions of the fields
    AGG_OP,
    AND_OP,
    DEF_BISECTOR,
    DEF_CAVG,
    DEF_CENTROID,
    DEF_LOM,
    DEF_SOM,
    DEFUZZ,
    H_FAST_I,
    H_HAS_STATE,
    H_IN_HI,
    H_IN_KIND,
    H_IN_LO,
    H_IN_PAR,
    H_IN_VAR,
    H_NOFIRE_VAL,
    H_OUT_CENTRE,
    H_OUT_FIRST,
    H_OUT_HI,
    H_OUT_KIND,
    H_OUT_LINEAR,
    H_OUT_LO,
    H_OUT_NV,
    H_OUT_PAR,
    H_OUT_VX,
    H_OUT_VY,
    H_RULE_ANT,
    H_RULE_CONN,
    H_RULE_CONS,
    H_RULE_W,
    H_S_BP,
    H_S_FA,
    H_S_FB,
    H_S_FIRE,
    H_S_LEV,
    H_S_MU,
    H_S_SA,
    H_S_SB,
    H_S_SFA,
    H_S_SFB,
    H_S_SHLEV,
    H_S_SHTERM,
    H_S_U,
    H_STATE,
    IMP_OP,
    KIND_PWL,
    KIND_SINGLETON,
    MAX_TOL,
    MODE,
    MODE_MATLAB,
    MODE_SKFUZZY,
    N_IN,
    N_OUT,
    N_RULES,
    OR_OP,
    POL_DEFAULT,
    POL_HOLD,
    POL_RAISE,
    POLICY,
    mfs,
    pwl,
    unpack,
)

__all__ = ["eval_first", "eval_batch"]


# the cached code of this module's functions contains the functions they call from these
numba_cache_depends_on(__file__, ("uvms.fuzzy._kfast", "uvms.fuzzy._kmodes", "uvms.fuzzy._kmf"))


@njit(cache=True)
def _memberships(I: np.ndarray, F: np.ndarray, x: np.ndarray) -> None:
    """Input memberships from the analytic terms (inputs clipped to their ranges)."""
    o_mu = I[H_S_MU]
    o_var = I[H_IN_VAR]
    o_lo = I[H_IN_LO]
    o_hi = I[H_IN_HI]
    o_kind = I[H_IN_KIND]
    o_par = I[H_IN_PAR]
    w_par = I[H_IN_PAR + 2]
    for t in range(I[H_IN_KIND + 1]):
        v = I[o_var + t]
        xv = x[v]
        if xv < F[o_lo + v]:
            xv = F[o_lo + v]
        elif xv > F[o_hi + v]:
            xv = F[o_hi + v]
        kind = I[o_kind + t]
        q = o_par + t * w_par
        if kind == KIND_PWL:
            F[o_mu + t] = pwl(F, q, xv)
        else:
            F[o_mu + t] = mfs(kind, F[q], F[q + 1], F[q + 2], F[q + 3], xv)


@njit(cache=True)
def _rules(I: np.ndarray, F: np.ndarray) -> None:
    """Rule firing strengths (times the rule weights) from the input memberships."""
    o_mu = I[H_S_MU]
    o_ant = I[H_RULE_ANT]
    o_conn = I[H_RULE_CONN]
    o_w = I[H_RULE_W]
    o_fire = I[H_S_FIRE]
    n_in = I[N_IN]
    and_prod = I[AND_OP] == 1
    or_prob = I[OR_OP] == 1
    for r in range(I[N_RULES]):
        is_and = I[o_conn + r] == 0
        acc = 1.0 if is_and else 0.0
        base = o_ant + r * n_in
        for i in range(n_in):
            code = I[base + i]
            if code == 0:
                continue
            m = F[o_mu + code - 1] if code > 0 else 1.0 - F[o_mu - code - 1]
            if is_and:
                if and_prod:
                    acc *= m
                elif m < acc:
                    acc = m
            elif or_prob:
                acc = acc + m - acc * m
            elif m > acc:
                acc = m
        F[o_fire + r] = acc * F[o_w + r]


@njit(cache=True)
def _fire(I: np.ndarray, F: np.ndarray, x: np.ndarray) -> None:
    """Input memberships and rule firing strengths."""
    if I[MODE] == MODE_SKFUZZY:
        _kmodes.sk_memberships(unpack(I, F), x)
    else:
        _memberships(I, F, x)
    _rules(I, F)


@njit(cache=True)
def _shapes(I: np.ndarray, F: np.ndarray, o: int) -> int:
    """Collect the implied sets of output ``o`` as (term, level) pairs; return their count."""
    o_lev = I[H_S_LEV]
    o_cons = I[H_RULE_CONS]
    n_out = I[N_OUT]
    o_fire = I[H_S_FIRE]
    o_sht = I[H_S_SHTERM]
    o_shl = I[H_S_SHLEV]
    first = I[I[H_OUT_FIRST] + o]
    last = I[I[H_OUT_FIRST] + o + 1]
    agg_max = I[AGG_OP] == 0
    k = 0
    # max aggregation: rules sharing a term reduce to their largest level,
    # since min and product implication are monotone in the level
    for t in range(first, last):
        F[o_lev + t] = 0.0
    for r in range(I[N_RULES]):
        t = I[o_cons + r * n_out + o]
        if t < 0:
            continue
        w = F[o_fire + r]
        if agg_max:
            if w > F[o_lev + t]:
                F[o_lev + t] = w
        elif w > 0.0:
            I[o_sht + k] = t
            F[o_shl + k] = w
            k += 1
    if agg_max:
        for t in range(first, last):
            if F[o_lev + t] > 0.0:
                I[o_sht + k] = t
                F[o_shl + k] = F[o_lev + t]
                k += 1
    return k


@njit(cache=True)
def _addbp(F: np.ndarray, o_bp: int, nb: int, x: float, lo: float, hi: float) -> int:
    if lo < x < hi:
        F[o_bp + nb] = x
        return nb + 1
    return nb


@njit(cache=True)
def _curved_points(
    F: np.ndarray, o_bp: int, nb: int, kind: int, q: int, lev: float, cut: bool, lo: float, hi: float
) -> int:
    """Peaks and clip crossings (closed forms) of the curved term with parameters ``F[q:]``."""
    p0 = F[q]
    p1 = F[q + 1]
    p2 = F[q + 2]
    p3 = F[q + 3]
    if kind == 2:  # gaussian
        nb = _addbp(F, o_bp, nb, p0, lo, hi)
        if cut:
            w = p1 * math.sqrt(-2.0 * math.log(lev))
            nb = _addbp(F, o_bp, nb, p0 - w, lo, hi)
            nb = _addbp(F, o_bp, nb, p0 + w, lo, hi)
    elif kind == 3:  # gaussian2
        nb = _addbp(F, o_bp, nb, p0, lo, hi)
        nb = _addbp(F, o_bp, nb, p2, lo, hi)
        if cut and p0 <= p2:
            r = math.sqrt(-2.0 * math.log(lev))
            nb = _addbp(F, o_bp, nb, p0 - p1 * r, lo, hi)
            nb = _addbp(F, o_bp, nb, p2 + p3 * r, lo, hi)
    elif kind == 4:  # bell
        nb = _addbp(F, o_bp, nb, p0, lo, hi)
        if cut:
            w = abs(p1) * (1.0 / lev - 1.0) ** (1.0 / (2.0 * p2))
            nb = _addbp(F, o_bp, nb, p0 - w, lo, hi)
            nb = _addbp(F, o_bp, nb, p0 + w, lo, hi)
    elif kind == 5:  # sigmoid
        nb = _addbp(F, o_bp, nb, p0, lo, hi)
        if cut:
            nb = _addbp(F, o_bp, nb, p0 - math.log(1.0 / lev - 1.0) / p1, lo, hi)
    return nb


@njit(cache=True)
def _breakpoints(I: np.ndarray, F: np.ndarray, o: int, nk: int) -> tuple[int, bool]:
    """Sorted breakpoints of output ``o`` in ``s_bp``; returns (count, all linear and max)."""
    o_bp = I[H_S_BP]
    o_sht = I[H_S_SHTERM]
    o_shl = I[H_S_SHLEV]
    o_kind = I[H_OUT_KIND]
    o_par = I[H_OUT_PAR]
    w_par = I[H_OUT_PAR + 2]
    o_lin = I[H_OUT_LINEAR]
    o_vx = I[H_OUT_VX]
    o_vy = I[H_OUT_VY]
    w_v = I[H_OUT_VX + 2]
    o_nv = I[H_OUT_NV]
    lo = F[I[H_OUT_LO] + o]
    hi = F[I[H_OUT_HI] + o]
    imp_min = I[IMP_OP] == 0
    linear = I[AGG_OP] == 0
    F[o_bp] = lo
    F[o_bp + 1] = hi
    nb = 2
    for k in range(nk):
        t = I[o_sht + k]
        lev = F[o_shl + k]
        if I[o_lin + t] == 1:
            nv = I[o_nv + t]
            qx = o_vx + t * w_v
            qy = o_vy + t * w_v
            for j in range(nv):
                xv = F[qx + j]
                if lo < xv < hi:
                    F[o_bp + nb] = xv
                    nb += 1
            if imp_min:
                for j in range(nv - 1):
                    x0 = F[qx + j]
                    x1 = F[qx + j + 1]
                    y0 = F[qy + j]
                    y1 = F[qy + j + 1]
                    if x1 > x0 and (y0 - lev) * (y1 - lev) < 0.0:
                        xc = x0 + (lev - y0) * (x1 - x0) / (y1 - y0)
                        if lo < xc < hi:
                            F[o_bp + nb] = xc
                            nb += 1
        else:
            linear = False
            nb = _curved_points(
                F, o_bp, nb, I[o_kind + t], o_par + t * w_par, lev, imp_min and 0.0 < lev < 1.0, lo, hi
            )
    for i in range(1, nb):  # insertion sort: nb is small
        v = F[o_bp + i]
        j = i - 1
        while j >= 0 and F[o_bp + j] > v:
            F[o_bp + j + 1] = F[o_bp + j]
            j -= 1
        F[o_bp + j + 1] = v
    return nb, linear


@njit(cache=True)
def _linear_pieces(I: np.ndarray, F: np.ndarray, nk: int, nb: int) -> int:
    """Split the breakpoints further where implied sets cross; store linear pieces.

    Piece ``i`` is ``[s_sa[i], s_sb[i]]`` with end values ``s_sfa[i], s_sfb[i]``
    of the (max-)aggregated set, which is linear on it.  Returns the count.
    """
    o_bp = I[H_S_BP]
    o_sht = I[H_S_SHTERM]
    o_shl = I[H_S_SHLEV]
    o_kind = I[H_OUT_KIND]
    o_par = I[H_OUT_PAR]
    w_par = I[H_OUT_PAR + 2]
    o_vx = I[H_OUT_VX]
    o_vy = I[H_OUT_VY]
    w_v = I[H_OUT_VX + 2]
    o_nv = I[H_OUT_NV]
    o_fa = I[H_S_FA]
    o_fb = I[H_S_FB]
    o_sub = I[H_S_U]  # small buffer for crossing points
    o_sa = I[H_S_SA]
    o_sb = I[H_S_SB]
    o_sfa = I[H_S_SFA]
    o_sfb = I[H_S_SFB]
    imp_min = I[IMP_OP] == 0
    ns = 0
    for i in range(nb - 1):
        a = F[o_bp + i]
        b = F[o_bp + i + 1]
        h = b - a
        if h <= 0.0:
            continue
        x1 = a + 0.25 * h
        x2 = a + 0.75 * h
        live = 0
        for k in range(nk):
            t = I[o_sht + k]
            # a term that is zero at both ends of its vertex list is zero outside them
            qv = o_vx + t * w_v
            nvt = I[o_nv + t]
            if (
                (b <= F[qv] or a >= F[qv + nvt - 1])
                and F[o_vy + t * w_v] == 0.0
                and F[o_vy + t * w_v + nvt - 1] == 0.0
            ):
                F[o_fa + k] = 0.0
                F[o_fb + k] = 0.0
                continue
            live += 1
            lev = F[o_shl + k]
            kind = I[o_kind + t]
            q = o_par + t * w_par
            if kind == KIND_PWL:
                m1 = pwl(F, q, x1)
                m2 = pwl(F, q, x2)
            else:
                m1 = mfs(kind, F[q], F[q + 1], F[q + 2], F[q + 3], x1)
                m2 = mfs(kind, F[q], F[q + 1], F[q + 2], F[q + 3], x2)
            if imp_min:
                g1 = m1 if m1 < lev else lev
                g2 = m2 if m2 < lev else lev
            else:
                g1 = m1 * lev
                g2 = m2 * lev
            F[o_fa + k] = 1.5 * g1 - 0.5 * g2
            F[o_fb + k] = 1.5 * g2 - 0.5 * g1
        nx = 0
        for k in range(nk if live > 1 else 0):
            for j in range(k + 1, nk):
                da = F[o_fa + k] - F[o_fa + j]
                db = F[o_fb + k] - F[o_fb + j]
                if da * db < 0.0:
                    xc = a + h * (da / (da - db))
                    if a < xc < b:
                        F[o_sub + nx] = xc
                        nx += 1
        for q in range(1, nx):
            v = F[o_sub + q]
            j = q - 1
            while j >= 0 and F[o_sub + j] > v:
                F[o_sub + j + 1] = F[o_sub + j]
                j -= 1
            F[o_sub + j + 1] = v
        prev = a
        pv = 0.0
        for k in range(nk):
            if F[o_fa + k] > pv:
                pv = F[o_fa + k]
        for j in range(nx + 1):
            sv = 0.0
            if j < nx:
                s = F[o_sub + j]
                if s <= prev:
                    continue
                tt = (s - a) / h
                for k in range(nk):
                    g = F[o_fa + k] + (F[o_fb + k] - F[o_fa + k]) * tt
                    if g > sv:
                        sv = g
            else:
                s = b
                for k in range(nk):
                    if F[o_fb + k] > sv:
                        sv = F[o_fb + k]
            F[o_sa + ns] = prev
            F[o_sb + ns] = s
            F[o_sfa + ns] = pv
            F[o_sfb + ns] = sv
            ns += 1
            prev = s
            pv = sv
    return ns


@njit(cache=True)
def _linear_defuzz(I: np.ndarray, F: np.ndarray, ns: int) -> float:
    """Closed-form centroid, bisector or MOM/SOM/LOM over the linear pieces."""
    o_sa = I[H_S_SA]
    o_sb = I[H_S_SB]
    o_sfa = I[H_S_SFA]
    o_sfb = I[H_S_SFB]
    dz = I[DEFUZZ]
    if dz in (DEF_CENTROID, DEF_BISECTOR):
        area = 0.0
        mom = 0.0
        for i in range(ns):
            a = F[o_sa + i]
            b = F[o_sb + i]
            fa = F[o_sfa + i]
            fb = F[o_sfb + i]
            h = b - a
            area += 0.5 * h * (fa + fb)
            mom += h * (fa * (2.0 * a + b) + fb * (a + 2.0 * b))
        if area <= 0.0:
            return np.nan
        if dz == DEF_CENTROID:
            return mom / (6.0 * area)
        half = 0.5 * area
        cum = 0.0
        for i in range(ns):
            a = F[o_sa + i]
            fa = F[o_sfa + i]
            fb = F[o_sfb + i]
            h = F[o_sb + i] - a
            piece = 0.5 * h * (fa + fb)
            if cum + piece >= half and piece > 0.0:
                r = half - cum
                m = (fb - fa) / h
                disc = fa * fa + 2.0 * m * r
                if disc < 0.0:
                    disc = 0.0
                # root of fa u + m u^2 / 2 = r in the cancellation-free form
                u = 2.0 * r / (fa + math.sqrt(disc))
                return a + min(u, h)
            cum += piece
        return F[o_sb + ns - 1]
    top = 0.0
    for i in range(ns):
        top = max(top, F[o_sfa + i], F[o_sfb + i])
    if top <= 0.0:
        return np.nan
    lim = top - MAX_TOL
    smallest = np.inf
    largest = -np.inf
    length = 0.0
    wsum = 0.0
    psum = 0.0
    npts = 0
    last = -np.inf
    for i in range(ns):
        a = F[o_sa + i]
        b = F[o_sb + i]
        ia = F[o_sfa + i] >= lim
        ib = F[o_sfb + i] >= lim
        if ia and ib:  # a plateau at the maximum
            length += b - a
            wsum += 0.5 * (a + b) * (b - a)
            smallest = min(smallest, a)
            largest = max(largest, b)
            continue
        for j in range(2):
            if ia if j == 0 else ib:
                x = a if j == 0 else b
                smallest = min(smallest, x)
                largest = max(largest, x)
                if x != last:
                    psum += x
                    npts += 1
                    last = x
    if dz == DEF_SOM:
        return smallest
    if dz == DEF_LOM:
        return largest
    if length > 0.0:
        return wsum / length  # mean over the maximising set (by its measure)
    return psum / npts  # isolated maximisers: their mean


@njit(cache=True)
def _centre_average(I: np.ndarray, F: np.ndarray, o: int) -> float:
    """Eq. 32: ``sum w_r c_r / sum w_r`` over the rules of output ``o``."""
    o_cons = I[H_RULE_CONS]
    n_out = I[N_OUT]
    o_fire = I[H_S_FIRE]
    o_c = I[H_OUT_CENTRE]
    num = 0.0
    den = 0.0
    for r in range(I[N_RULES]):
        t = I[o_cons + r * n_out + o]
        if t >= 0:
            w = F[o_fire + r]
            num += w * F[o_c + t]
            den += w
    if den <= 0.0:
        return np.nan
    return num / den


@njit(cache=True)
def _output(I: np.ndarray, F: np.ndarray, o: int) -> float:
    """Defuzzified output ``o`` from the firing strengths; NaN when the set is empty."""
    fi = I[H_FAST_I]
    if I[fi + I[fi + _kfast.FI_FLAGS] + o] == 1:
        return _kfast.fast_centroid(I, F, o)
    dz = I[DEFUZZ]
    mode = I[MODE]
    if dz == DEF_CAVG:
        return _centre_average(I, F, o)
    if mode == MODE_SKFUZZY:
        return _kmodes.skfuzzy(unpack(I, F), o)
    nk = _shapes(I, F, o)
    if nk == 0:
        return np.nan
    if mode == MODE_MATLAB:
        return _kmodes.matlab(unpack(I, F), o, nk)
    if I[I[H_OUT_KIND] + I[I[H_OUT_FIRST] + o]] == KIND_SINGLETON:
        return _kmodes.singletons(unpack(I, F), o, nk)
    nb, linear = _breakpoints(I, F, o, nk)
    if linear:
        return _linear_defuzz(I, F, _linear_pieces(I, F, nk, nb))
    d = unpack(I, F)
    if dz in (DEF_CENTROID, DEF_BISECTOR):
        return _kmodes.curved(d, nk, nb, _kmodes.QUAD_TOL * (d.out_hi[o] - d.out_lo[o]))
    return _kmodes.maxima_curved(d, nk, nb)


@njit(cache=True)
def _policy(I: np.ndarray, F: np.ndarray, o: int, v: float) -> float:
    """Apply the no-fire policy; NaN is returned (not raised) for policy 'raise'."""
    pol = I[POLICY]
    o_state = I[H_STATE]
    o_has = I[H_HAS_STATE]
    if v != v:
        if pol == POL_DEFAULT:
            v = F[I[H_NOFIRE_VAL] + o]
        elif pol == POL_HOLD:
            v = F[o_state + o] if F[o_has + o] > 0.0 else F[I[H_NOFIRE_VAL] + o]
        else:
            return v
    if pol == POL_HOLD:
        F[o_state + o] = v
        F[o_has + o] = 1.0
    return v


@njit(cache=True, error_model="numpy")  # numpy: the inlined fast lane divides unchecked
def eval_first(data: tuple[np.ndarray, np.ndarray], x: np.ndarray) -> float:
    """Compiled evaluation of the first output at inputs ``x`` (allocation-free).

    ``data`` is ``(I, F)``.  Inputs are clipped to their ranges.  With the
    ``raise`` no-fire policy an empty output set raises ``ValueError``.
    """
    I = data[0]
    F = data[1]
    fi = I[H_FAST_I]
    if I[fi + I[fi + _kfast.FI_FLAGS]] == 1:
        # fast lane inlined here: each call of a function taking arrays costs
        # reference counting, comparable to the whole fast evaluation
        _kfast.fast_fire(I, F, x)
        v = _kfast.fast_policy(I, F, 0, _kfast.fast_centroid(I, F, 0))
    else:
        _fire(I, F, x)
        v = _policy(I, F, 0, _output(I, F, 0))
    if v != v and I[POLICY] == POL_RAISE:
        raise ValueError("fuzzy: no rule fired (empty output set) and no_fire='raise'")
    return v


@njit(cache=True, error_model="numpy")
def eval_batch(data: tuple[np.ndarray, np.ndarray], xs: np.ndarray, out: np.ndarray) -> None:
    """Evaluate every row of ``xs`` (N, n_in) in order into ``out`` (N, n_out).

    Rows are evaluated sequentially, so the ``hold`` policy holds the previous
    row's value exactly as repeated scalar calls would.  With policy ``raise``
    an empty set leaves NaN (the Python caller raises a user error).
    """
    I = data[0]
    F = data[1]
    n_out = I[N_OUT]
    fi = I[H_FAST_I]
    if n_out == 1 and I[fi + I[fi + _kfast.FI_FLAGS]] == 1:
        for i in range(xs.shape[0]):
            _kfast.fast_fire(I, F, xs[i])
            out[i, 0] = _kfast.fast_policy(I, F, 0, _kfast.fast_centroid(I, F, 0))
        return
    fire_fast = I[fi + _kfast.FI_FIRE_FAST] == 1
    for i in range(xs.shape[0]):
        if fire_fast:
            _kfast.fast_fire(I, F, xs[i])
        else:
            _fire(I, F, xs[i])
        for o in range(n_out):
            out[i, o] = _policy(I, F, o, _output(I, F, o))
