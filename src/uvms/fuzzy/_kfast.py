"""Fast lane of the compiled kernel: exact centroid of piecewise-linear outputs (Numba).

Applies to an output whose terms are all piecewise linear (triangle, trapezoid,
piecewise_linear), with ``max`` aggregation, ``min`` or ``prod`` implication,
the ``centroid`` defuzzifier and the ``exact`` mode -- the paper's system and
the common case of control engineering.  It computes the same integral as the
general path (:func:`uvms.fuzzy._kernel._breakpoints` and friends) with less
work per call, by moving everything static to compile time:

1. **Rule reduction.**  With max aggregation and a monotone implication, the
   aggregated set is ``max_j g_j(x)`` over the *output terms* ``j``, with
   ``g_j = min(T_j, c_j)`` (or ``c_j T_j``) and ``c_j`` the largest firing
   strength of the rules concluding ``j``.  The work depends on the number of
   output terms, not rules.
2. **Static intervals.**  The sorted union of every term's vertices (and the
   range ends) is fixed when the FIS is compiled.  Inside one such interval
   every term is a single linear function, stored as its one-sided end values
   ``(ya, yb)`` -- so vertical edges are exact by construction -- and only the
   terms not identically zero there are listed.
3. **Closed forms per interval.**  Where one term falls and one rises (a fuzzy
   partition: the paper's case) :func:`fall_rise_min` / :func:`fall_rise_prod`
   integrate the maximum in closed form, four (two) linear pieces already in
   order; a single term has one clip point (:func:`one_term`).  Other pairs go
   through :func:`two_terms`: the candidate crossings, clamped and sorted by a
   sorting network.  More than two overlapping terms: the crossings where some
   ``T_j`` meets some clip level ``c_k`` or two terms meet are sorted by
   insertion and each linear piece is summed in closed form.

The tables live in the ``fast_i``/``fast_f`` fields of the packed data (built by
:func:`uvms.fuzzy.compiled.fast_tables`); the scratch space is part of
``fast_f``, so nothing allocates.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from uvms.cache import numba_cache_depends_on
from uvms.fuzzy._kmf import (
    AND_OP,
    H_FAST_F,
    H_FAST_I,
    H_HAS_STATE,
    H_IN_KIND,
    H_IN_PAR,
    H_NOFIRE_VAL,
    H_RULE_ANT,
    H_RULE_CONN,
    H_RULE_CONS,
    H_RULE_W,
    H_S_FIRE,
    H_S_LEV,
    H_S_MU,
    H_STATE,
    KIND_PWL,
    N_IN,
    N_OUT,
    N_RULES,
    OR_OP,
    POL_DEFAULT,
    POL_HOLD,
    POLICY,
    mfs,
    pwl,
)

# layout of the header of fast_i (offsets relative to the start of fast_i)
FI_FIRE_FAST = 0  # 1: memberships and rules by the fast loop (analytic input terms)
FI_PROD = 1  # implication: 0 min, 1 prod
FI_FLAGS = 2  # offset of n_out flags: output o uses the fast lane
FI_IVOUT = 3  # offset of n_out + 1 interval ranges (per output)
FI_ENTFIRST = 4  # offset of n_iv + 1 entry ranges (per interval)
FI_ENT = 5  # offset of the entries' term indices
# offsets into fast_f (relative to its start), also stored in the header of fast_i
FF_IVA = 6  # interval left ends
FF_IVB = 7  # interval right ends
FF_YA = 8  # entries: term value at the interval's left end (one-sided)
FF_YB = 9  # entries: ... at its right end
FF_SYA = 10  # scratch: the active entries' ya, yb and clip level (n_max each)
FF_SYB = 11
FF_SC = 12
FF_ST = 13  # scratch: crossing parameters t in [0, 1]
FF_MEM = 14  # input terms as rows of MEM_W: kind code, variable, low, high, p0..p3, 1/(p1-p0), 1/(p3-p2)
FI_HDR = 15
MEM_W = 10


# the cached code of this module's functions contains the functions they call from these
numba_cache_depends_on(__file__, ("uvms.fuzzy._kmf",))


@njit(cache=True, error_model="numpy", inline="always")
def fast_fire(I: np.ndarray, F: np.ndarray, x: np.ndarray) -> None:
    """Input memberships and rule firing strengths; the same values as ``_kernel._fire``.

    Triangles ``(a, b, c)`` are evaluated as trapezoids ``(a, b, b, c)`` (the
    same MATLAB values, to rounding: slopes are multiplied by precomputed
    reciprocals), from one contiguous row per term, with every candidate value
    computed first and then selected, so that the random inputs of a control
    loop cause no branch mispredictions; the other kinds call :func:`mfs`.
    """
    o_mu = I[H_S_MU]
    fi = I[H_FAST_I]
    row = I[H_FAST_F] + I[fi + FF_MEM]
    o_par = I[H_IN_PAR]
    w_par = I[H_IN_PAR + 2]
    for t in range(I[H_IN_KIND + 1]):
        kind = int(F[row])
        xv = x[int(F[row + 1])]
        lo = F[row + 2]
        hi = F[row + 3]
        xv = lo if xv < lo else xv
        xv = hi if xv > hi else xv
        if kind <= 1:  # triangle (a, b, b, c) or trapezoid
            p0 = F[row + 4]
            p1 = F[row + 5]
            p2 = F[row + 6]
            p3 = F[row + 7]
            # slopes by precomputed reciprocals (0 on a vertical edge, never used there)
            y1 = (xv - p0) * F[row + 8]
            y2 = (p3 - xv) * F[row + 9]
            y1 = 0.0 if xv < p0 else y1
            y1 = 1.0 if xv >= p1 else y1
            y2 = 0.0 if xv > p3 else y2
            y2 = 1.0 if xv <= p2 else y2
            F[o_mu + t] = y1 if y1 < y2 else y2
        elif kind == KIND_PWL:
            F[o_mu + t] = pwl(F, o_par + t * w_par, xv)
        else:
            q = o_par + t * w_par
            F[o_mu + t] = mfs(kind, F[q], F[q + 1], F[q + 2], F[q + 3], xv)
        row += MEM_W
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
                else:
                    acc = m if m < acc else acc
            elif or_prob:
                acc = acc + m - acc * m
            else:
                acc = m if m > acc else acc
        F[o_fire + r] = acc * F[o_w + r]


@njit(cache=True, error_model="numpy", inline="always")
def _clamp01(t: float) -> float:
    """``t`` clamped to [0, 1]; NaN (a constant term, no crossing) gives 0."""
    t = t if t > 0.0 else 0.0
    return t if t < 1.0 else 1.0


@njit(cache=True, error_model="numpy", inline="always")
def _cswap(u: float, v: float) -> tuple[float, float]:
    """Compare-exchange of a sorting network (selects, no branches)."""
    return (u if u < v else v), (v if u < v else u)


@njit(cache=True, error_model="numpy", inline="always")
def _f2(ya1: float, d1: float, c1: float, ya2: float, d2: float, c2: float, t: float) -> float:
    """``max(min(ya1 + d1 t, c1), min(ya2 + d2 t, c2), 0)``: two clipped linear terms."""
    g1 = ya1 + d1 * t
    g1 = g1 if g1 < c1 else c1
    g2 = ya2 + d2 * t
    g2 = g2 if g2 < c2 else c2
    g = g1 if g1 > g2 else g2
    return g if g > 0.0 else 0.0


@njit(cache=True, error_model="numpy")
def two_terms(
    a: float, b: float, ya1: float, d1: float, c1: float, ya2: float, d2: float, c2: float, prod: bool
) -> tuple[float, float]:
    """(area, 6 x moment) on ``[a, b]`` of ``max(min(ya1 + d1 t, c1), min(ya2 + d2 t, c2), 0)``.

    ``t = (x - a) / (b - a)``; for product implication the caller passes scaled
    terms and infinite clip levels.  The pieces' ends are the clip and pairwise
    crossings, clamped to [0, 1] (those outside become zero-width pieces) and
    sorted by a 5-input sorting network: straight-line code on registers.
    """
    h = b - a
    if prod:
        t1 = 1.0
        t2 = 1.0
        t3 = 1.0
        t4 = 1.0
    else:
        t1 = _clamp01((c1 - ya1) / d1)
        t2 = _clamp01((c2 - ya1) / d1)
        t3 = _clamp01((c1 - ya2) / d2)
        t4 = _clamp01((c2 - ya2) / d2)
    t5 = _clamp01((ya2 - ya1) / (d1 - d2))
    t1, t2 = _cswap(t1, t2)
    t4, t5 = _cswap(t4, t5)
    t3, t5 = _cswap(t3, t5)
    t3, t4 = _cswap(t3, t4)
    t1, t4 = _cswap(t1, t4)
    t1, t3 = _cswap(t1, t3)
    t2, t5 = _cswap(t2, t5)
    t2, t4 = _cswap(t2, t4)
    t2, t3 = _cswap(t2, t3)
    f0 = _f2(ya1, d1, c1, ya2, d2, c2, 0.0)
    f1 = _f2(ya1, d1, c1, ya2, d2, c2, t1)
    f2 = _f2(ya1, d1, c1, ya2, d2, c2, t2)
    f3 = _f2(ya1, d1, c1, ya2, d2, c2, t3)
    f4 = _f2(ya1, d1, c1, ya2, d2, c2, t4)
    f5 = _f2(ya1, d1, c1, ya2, d2, c2, t5)
    f6 = _f2(ya1, d1, c1, ya2, d2, c2, 1.0)
    x1 = a + h * t1
    x2 = a + h * t2
    x3 = a + h * t3
    x4 = a + h * t4
    x5 = a + h * t5
    area = 0.5 * (
        (x1 - a) * (f0 + f1)
        + (x2 - x1) * (f1 + f2)
        + (x3 - x2) * (f2 + f3)
        + (x4 - x3) * (f3 + f4)
        + (x5 - x4) * (f4 + f5)
        + (b - x5) * (f5 + f6)
    )
    mom = (
        (x1 - a) * (f0 * (2.0 * a + x1) + f1 * (a + 2.0 * x1))
        + (x2 - x1) * (f1 * (2.0 * x1 + x2) + f2 * (x1 + 2.0 * x2))
        + (x3 - x2) * (f2 * (2.0 * x2 + x3) + f3 * (x2 + 2.0 * x3))
        + (x4 - x3) * (f3 * (2.0 * x3 + x4) + f4 * (x3 + 2.0 * x4))
        + (x5 - x4) * (f4 * (2.0 * x4 + x5) + f5 * (x4 + 2.0 * x5))
        + (b - x5) * (f5 * (2.0 * x5 + b) + f6 * (x5 + 2.0 * b))
    )
    return area, mom


@njit(cache=True, error_model="numpy", inline="always")
def _lo(u: float, v: float) -> float:
    """``u if u < v else v``, as ``min`` (a call, not a branch: the generated code's
    compile time grows with Numba IR blocks, and every conditional expression is one)."""
    return min(v, u)


@njit(cache=True, error_model="numpy", inline="always")
def line_min(ya: float, d: float, inv: float, c: float) -> tuple[float, float]:
    """``(2 A, 6 M)`` of ``g(t) = min(ya + d t, c)`` on ``t`` in [0, 1], ``d != 0``, ``inv = 1 / d``.

    ``A = int g dt`` and ``M = int t g dt``; one break, where the line meets
    its clip level (clamped into [0, 1]).  Each linear piece ``[u, v]`` with end
    values ``fu, fv`` adds ``(v - u)(fu + fv)`` and ``(v - u)(fu (2u + v) + fv (u + 2v))``.
    """
    t = (c - ya) * inv
    t = min(1.0, max(0.0, t))
    f0 = _lo(ya, c)
    f1 = _lo(ya + d * t, c)
    f2 = _lo(ya + d, c)
    s = t * (f0 + f1) + (1.0 - t) * (f1 + f2)
    m = t * t * (f0 + 2.0 * f1) + (1.0 - t) * (f1 * (2.0 * t + 1.0) + f2 * (t + 2.0))
    return s, m


@njit(cache=True, error_model="numpy", inline="always")
def fall_rise_min(
    ya1: float, d1: float, inv1: float, ya2: float, d2: float, inv2: float, y5: float, c1: float, c2: float
) -> tuple[float, float]:
    """``(2 A, 6 M)`` on [0, 1] of ``max(min(L1, c1), min(L2, c2))``, ``L1`` falling, ``L2`` rising.

    ``Lk = yak + dk t`` with ``d1 < 0 < d2``, ``invk = 1 / dk`` and ``y5`` the
    level where the two lines cross (all static).  ``g1 = min(L1, c1)`` never
    rises and ``g2 = min(L2, c2)`` never falls, so the maximum is ``g1`` up to
    one point ``ts`` and ``g2`` after it.  Both meet at the level
    ``ys = min(c1, c2, y5)``: ``ts`` is where ``L2`` reaches ``ys`` when
    ``c1 <= c2`` (then ``g1 <= c1 <= g2`` beyond it) and where ``L1`` falls to
    ``ys`` otherwise.  With the clip points ``t1 <= ts <= t4`` of the two terms
    that makes four linear pieces, already sorted: no crossing search, no sort.
    """
    ys = _lo(_lo(c1, c2), y5)
    ts = (ys - ya1) * inv1 if c2 < c1 else (ys - ya2) * inv2
    ts = min(1.0, max(0.0, ts))
    t1 = (c1 - ya1) * inv1
    t1 = min(ts, max(0.0, t1))
    t4 = (c2 - ya2) * inv2
    t4 = min(1.0, max(ts, t4))
    f0 = _lo(ya1, c1)
    f1 = _lo(ya1 + d1 * t1, c1)
    f2 = _lo(ya1 + d1 * ts, c1)
    g2 = _lo(ya2 + d2 * ts, c2)
    g3 = _lo(ya2 + d2 * t4, c2)
    g4 = _lo(ya2 + d2, c2)
    s = t1 * (f0 + f1) + (ts - t1) * (f1 + f2) + (t4 - ts) * (g2 + g3) + (1.0 - t4) * (g3 + g4)
    m = (
        t1 * t1 * (f0 + 2.0 * f1)
        + (ts - t1) * (f1 * (2.0 * t1 + ts) + f2 * (t1 + 2.0 * ts))
        + (t4 - ts) * (g2 * (2.0 * ts + t4) + g3 * (ts + 2.0 * t4))
        + (1.0 - t4) * (g3 * (2.0 * t4 + 1.0) + g4 * (t4 + 2.0))
    )
    return s, m


@njit(cache=True, error_model="numpy", inline="always")
def fall_rise_prod(ya1: float, d1: float, ya2: float, d2: float, c1: float, c2: float) -> tuple[float, float]:
    """``(2 A, 6 M)`` on [0, 1] of ``max(c1 L1, c2 L2)``, ``L1`` falling, ``L2`` rising (product implication).

    The scaled lines cross once, at ``ts`` (0/0 when both levels are zero:
    NaN, which the clamp turns into 0 and the values into zeros).
    """
    ts = (c2 * ya2 - c1 * ya1) / (c1 * d1 - c2 * d2)
    ts = min(1.0, max(0.0, ts))
    f0 = c1 * ya1
    f1 = c1 * (ya1 + d1 * ts)
    g1 = c2 * (ya2 + d2 * ts)
    g2 = c2 * (ya2 + d2)
    s = ts * (f0 + f1) + (1.0 - ts) * (g1 + g2)
    m = ts * ts * (f0 + 2.0 * f1) + (1.0 - ts) * (g1 * (2.0 * ts + 1.0) + g2 * (ts + 2.0))
    return s, m


@njit(cache=True, error_model="numpy", inline="always")
def one_term(ya: float, d: float, c: float, prod: bool) -> tuple[float, float]:
    """``(2 A, 6 M)`` on [0, 1] of a single term, ``min(ya + d t, c)`` or ``c (ya + d t)``."""
    if prod:
        f0 = c * ya
        f1 = c * (ya + d)
        return f0 + f1, f0 + 2.0 * f1
    if d == 0.0:
        g = _lo(ya, c)
        return 2.0 * g, 3.0 * g
    return line_min(ya, d, 1.0 / d, c)


@njit(cache=True, error_model="numpy", inline="always")
def to_x(a: float, h: float, s: float, m: float) -> tuple[float, float]:
    """``(2 A, 6 M)`` of ``t`` in [0, 1] as ``(2 A_x, 6 M_x)`` of ``x = a + h t`` in [a, a + h].

    ``A_x = h A`` and ``M_x = int x g dx = h (a A + h M)``.
    """
    return h * s, (3.0 * h * a) * s + (h * h) * m


@njit(cache=True, error_model="numpy", inline="always")
def one_term_x(a: float, b: float, ya: float, d: float, c: float, prod: bool) -> tuple[float, float]:
    """``(2 A_x, 6 M_x)`` on ``[a, b]`` of :func:`one_term`."""
    s, m = one_term(ya, d, c, prod)
    return to_x(a, b - a, s, m)


@njit(cache=True, error_model="numpy", inline="always")
def pair_x(
    a: float, b: float, ya1: float, d1: float, c1: float, ya2: float, d2: float, c2: float, prod: bool
) -> tuple[float, float]:
    """``(2 A_x, 6 M_x)`` on ``[a, b]`` of two overlapping clipped terms ``yak + dk t``.

    Here ``t = (x - a) / (b - a)``.

    A falling and a rising term (the fuzzy-partition case) take the closed forms
    above; any other pair goes through :func:`two_terms`.
    """
    if d1 > 0.0 and d2 < 0.0:  # put the falling term first
        ya1, d1, c1, ya2, d2, c2 = ya2, d2, c2, ya1, d1, c1
    if d1 < 0.0 and d2 > 0.0:
        if prod:
            s, m = fall_rise_prod(ya1, d1, ya2, d2, c1, c2)
        else:
            t5 = (ya2 - ya1) / (d1 - d2)
            s, m = fall_rise_min(ya1, d1, 1.0 / d1, ya2, d2, 1.0 / d2, ya1 + d1 * t5, c1, c2)
        return to_x(a, b - a, s, m)
    if prod:
        pa, pm = two_terms(a, b, c1 * ya1, c1 * d1, np.inf, c2 * ya2, c2 * d2, np.inf, True)
    else:
        pa, pm = two_terms(a, b, ya1, d1, c1, ya2, d2, c2, False)
    return 2.0 * pa, pm


@njit(cache=True, error_model="numpy", inline="always")
def fast_centroid(I: np.ndarray, F: np.ndarray, o: int) -> float:
    """Exact centroid of output ``o`` (fast lane); NaN when the set is empty."""
    fi = I[H_FAST_I]
    ff = I[H_FAST_F]
    prod = I[fi + FI_PROD] == 1
    o_lev = I[H_S_LEV]
    o_cons = I[H_RULE_CONS]
    o_fire = I[H_S_FIRE]
    n_out = I[N_OUT]
    iv_out = fi + I[fi + FI_IVOUT]
    ent_first = fi + I[fi + FI_ENTFIRST]
    ent = fi + I[fi + FI_ENT]
    iva = ff + I[fi + FF_IVA]
    ivb = ff + I[fi + FF_IVB]
    fya = ff + I[fi + FF_YA]
    fyb = ff + I[fi + FF_YB]
    sya = ff + I[fi + FF_SYA]
    syb = ff + I[fi + FF_SYB]
    sc = ff + I[fi + FF_SC]
    st = ff + I[fi + FF_ST]
    k0 = I[iv_out + o]
    k1 = I[iv_out + o + 1]
    # clip levels per output term: the largest firing strength concluding it
    for e in range(I[ent_first + k0], I[ent_first + k1]):
        F[o_lev + I[ent + e]] = 0.0
    for r in range(I[N_RULES]):
        t = I[o_cons + r * n_out + o]
        if t >= 0:
            w = F[o_fire + r]
            c = F[o_lev + t]
            F[o_lev + t] = w if w > c else c
    # twice the area and six times the moment (the closed forms' natural scale)
    area2 = 0.0
    mom6 = 0.0
    for k in range(k0, k1):
        e0 = I[ent_first + k]
        e1 = I[ent_first + k + 1]
        a = F[iva + k]
        b = F[ivb + k]
        if e1 - e0 <= 2:
            # the usual case (a fuzzy partition): straight-line code on registers,
            # the same expressions as the generated code of uvms.fuzzy._codegen
            if e1 == e0:
                continue
            ya1 = F[fya + e0]
            d1 = F[fyb + e0] - ya1
            c1 = F[o_lev + I[ent + e0]]
            if e1 - e0 == 2:
                ya2 = F[fya + e0 + 1]
                d2 = F[fyb + e0 + 1] - ya2
                c2 = F[o_lev + I[ent + e0 + 1]]
                ps, pm = pair_x(a, b, ya1, d1, c1, ya2, d2, c2, prod)
            else:
                ps, pm = one_term_x(a, b, ya1, d1, c1, prod)
            area2 += ps
            mom6 += pm
            continue
        # more terms overlap: the terms alive here, as linear functions with clip levels
        n = 0
        for e in range(e0, e1):
            c = F[o_lev + I[ent + e]]
            if c > 0.0:
                if prod:
                    F[sya + n] = c * F[fya + e]
                    F[syb + n] = c * F[fyb + e]
                    F[sc + n] = np.inf
                else:
                    F[sya + n] = F[fya + e]
                    F[syb + n] = F[fyb + e]
                    F[sc + n] = c
                n += 1
        if n == 0:
            continue
        h = b - a
        # parameters t in (0, 1) where the maximum may change its linear piece
        F[st] = 0.0
        m = 1
        for j in range(n):
            ya = F[sya + j]
            d = F[syb + j] - ya
            if not prod and d != 0.0:
                for q in range(n):
                    tc = (F[sc + q] - ya) / d
                    if 0.0 < tc < 1.0:
                        F[st + m] = tc
                        m += 1
            for q in range(j + 1, n):
                da = ya - F[sya + q]
                db = F[syb + j] - F[syb + q]
                if da * db < 0.0:
                    tc = da / (da - db)
                    if 0.0 < tc < 1.0:
                        F[st + m] = tc
                        m += 1
        for i in range(2, m):  # insertion sort: a handful of points
            v = F[st + i]
            j = i - 1
            while j >= 1 and F[st + j] > v:
                F[st + j + 1] = F[st + j]
                j -= 1
            F[st + j + 1] = v
        F[st + m] = 1.0
        # f at t = 0, then piece by piece (f is linear between consecutive points)
        fa = 0.0
        for j in range(n):
            g = F[sya + j]
            c = F[sc + j]
            g = g if g < c else c
            if g > fa:
                fa = g
        xa = a
        for i in range(1, m + 1):
            tb = F[st + i]
            if i == m:
                xb = b
                fb = 0.0
                for j in range(n):
                    g = F[syb + j]
                    c = F[sc + j]
                    g = g if g < c else c
                    if g > fb:
                        fb = g
            else:
                xb = a + h * tb
                fb = 0.0
                for j in range(n):
                    ya = F[sya + j]
                    g = ya + (F[syb + j] - ya) * tb
                    c = F[sc + j]
                    g = g if g < c else c
                    if g > fb:
                        fb = g
            w = xb - xa
            if w > 0.0:
                area2 += w * (fa + fb)
                mom6 += w * (fa * (2.0 * xa + xb) + fb * (xa + 2.0 * xb))
            xa = xb
            fa = fb
    if area2 <= 0.0:
        return np.nan
    return mom6 / (3.0 * area2)


@njit(cache=True, error_model="numpy", inline="always")
def fast_policy(I: np.ndarray, F: np.ndarray, o: int, v: float) -> float:
    """The no-fire policy (inlined twin of ``_kernel._policy``): NaN in, policy value out."""
    pol = I[POLICY]
    if v != v:
        if pol == POL_DEFAULT:
            v = F[I[H_NOFIRE_VAL] + o]
        elif pol == POL_HOLD:
            v = F[I[H_STATE] + o] if F[I[H_HAS_STATE] + o] > 0.0 else F[I[H_NOFIRE_VAL] + o]
        else:
            return v
    if pol == POL_HOLD:
        F[I[H_STATE] + o] = v
        F[I[H_HAS_STATE] + o] = 1.0
    return v
