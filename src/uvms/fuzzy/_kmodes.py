"""Kernel paths off the fast lane: quadrature for curved terms, singleton outputs,
MATLAB-style sampling and the scikit-fuzzy algorithm (Numba, ``cache=True``).

Each takes the output's implied sets (``nk`` pairs term/level in ``s_shterm``,
``s_shlev``) or, for scikit-fuzzy, the rule firing strengths, and returns the
defuzzified value or NaN when the aggregated set is empty.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from uvms.cache import numba_cache_depends_on
from uvms.fuzzy._kmf import (
    AGG_OP,
    DEF_BISECTOR,
    DEF_CENTROID,
    DEF_LOM,
    DEF_MOM,
    DEF_SOM,
    DEFUZZ,
    IMP_OP,
    MAX_TOL,
    N_RULES,
    N_SAMPLES,
    FISData,
    agg_val,
    interp0,
)

#: adaptive quadrature: absolute tolerance per unit of output range and work limit
QUAD_TOL = 1e-14
QUAD_MAX_PANELS = 20000

# Gauss-Kronrod 7/15 nodes and weights on [-1, 1] (Piessens et al., QUADPACK)
_XGK = np.array(
    [
        0.991455371120812639206854697526329,
        0.949107912342758524526189684047851,
        0.864864423359769072789712788640926,
        0.741531185599394439863864773280788,
        0.586087235467691130294144845693013,
        0.405845151377397166906606412076961,
        0.207784955007898467600689403773245,
        0.000000000000000000000000000000000,
    ]
)
_WGK = np.array(
    [
        0.022935322010529224963732008058970,
        0.063092092629978553290700663189204,
        0.104790010322250183839876322541518,
        0.140653259715525918745189590510238,
        0.169004726639267902826583426598550,
        0.190350578064785409913256402421014,
        0.204432940075298892414161999234649,
        0.209482141084727828012999174891714,
    ]
)
_WG = np.array(
    [
        0.129484966168869693270611432679082,
        0.279705391489276667901467771423780,
        0.381830050505118944950369775488975,
        0.417959183673469387755102040816327,
    ]
)


# the cached code of this module's functions contains the functions they call from these
numba_cache_depends_on(__file__, ("uvms.fuzzy._kmf",))


@njit(cache=True)
def _gk15(
    okind: np.ndarray,
    opar: np.ndarray,
    shterm: np.ndarray,
    shlev: np.ndarray,
    imp_min: bool,
    agg_max: bool,
    nk: int,
    a: float,
    b: float,
) -> tuple[float, float, float]:
    """One Gauss-Kronrod 7/15 panel: (area, moment, error estimate)."""
    c = 0.5 * (a + b)
    h = 0.5 * (b - a)
    fc = agg_val(okind, opar, shterm, shlev, imp_min, agg_max, nk, c)
    ak = fc * _WGK[7]
    mk = fc * c * _WGK[7]
    ag = fc * _WG[3]
    mg = fc * c * _WG[3]
    for j in range(7):
        dx = h * _XGK[j]
        x1 = c - dx
        x2 = c + dx
        f1 = agg_val(okind, opar, shterm, shlev, imp_min, agg_max, nk, x1)
        f2 = agg_val(okind, opar, shterm, shlev, imp_min, agg_max, nk, x2)
        ak += _WGK[j] * (f1 + f2)
        mk += _WGK[j] * (f1 * x1 + f2 * x2)
        if j % 2 == 1:
            ag += _WG[j // 2] * (f1 + f2)
            mg += _WG[j // 2] * (f1 * x1 + f2 * x2)
    err = (abs(ak - ag) + abs(mk - mg)) * h
    return ak * h, mk * h, err


@njit(cache=True)
def quad(d: FISData, nk: int, a: float, b: float, tol: float) -> tuple[float, float]:
    """Adaptive Gauss-Kronrod integral of the aggregated set and of its moment on [a, b]."""
    okind = d.out_kind
    opar = d.out_par
    shterm = d.s_shterm
    shlev = d.s_shlev
    st = d.s_stack
    imp_min = d.iopt[IMP_OP] == 0
    agg_max = d.iopt[AGG_OP] == 0
    cap = st.shape[0]
    area = 0.0
    mom = 0.0
    st[0, 0] = a
    st[0, 1] = b
    top = 1
    count = 0
    while top > 0:
        top -= 1
        x0 = st[top, 0]
        x1 = st[top, 1]
        ar, mo, err = _gk15(okind, opar, shterm, shlev, imp_min, agg_max, nk, x0, x1)
        count += 1
        local = tol * (x1 - x0) / (b - a)
        if err <= local or top + 2 > cap or count > QUAD_MAX_PANELS or x1 - x0 < 1e-15 * (1.0 + abs(x0)):
            area += ar
            mom += mo
        else:
            xm = 0.5 * (x0 + x1)
            st[top, 0] = xm
            st[top, 1] = x1
            st[top + 1, 0] = x0
            st[top + 1, 1] = xm
            top += 2
    return area, mom


@njit(cache=True)
def curved(d: FISData, nk: int, nb: int, tol: float) -> float:
    """Centroid or bisector by quadrature between the breakpoints ``s_bp[:nb]``."""
    bp = d.s_bp
    dz = d.iopt[DEFUZZ]
    area = 0.0
    mom = 0.0
    for i in range(nb - 1):
        a = bp[i]
        b = bp[i + 1]
        if b > a:
            ar, mo = quad(d, nk, a, b, tol)
            area += ar
            mom += mo
    if area <= 0.0:
        return np.nan
    if dz == DEF_CENTROID:
        return mom / area
    half = 0.5 * area
    cum = 0.0
    for i in range(nb - 1):
        a = bp[i]
        b = bp[i + 1]
        if b <= a:
            continue
        ar, mo = quad(d, nk, a, b, tol)
        if cum + ar >= half and ar > 0.0:
            left = a
            right = b
            for _ in range(200):  # bisection on the partial area
                mid = 0.5 * (left + right)
                if mid <= left or mid >= right:
                    break
                pa, pm = quad(d, nk, a, mid, tol)
                if cum + pa >= half:
                    right = mid
                else:
                    left = mid
            return 0.5 * (left + right)
        cum += ar
    return bp[nb - 1]


@njit(cache=True)
def _golden(
    okind: np.ndarray,
    opar: np.ndarray,
    shterm: np.ndarray,
    shlev: np.ndarray,
    imp_min: bool,
    agg_max: bool,
    nk: int,
    a: float,
    b: float,
) -> float:
    g = 0.5 * (3.0 - math.sqrt(5.0))
    x1 = a + g * (b - a)
    x2 = b - g * (b - a)
    f1 = agg_val(okind, opar, shterm, shlev, imp_min, agg_max, nk, x1)
    f2 = agg_val(okind, opar, shterm, shlev, imp_min, agg_max, nk, x2)
    for _ in range(80):
        if f1 < f2:
            a = x1
            x1 = x2
            f1 = f2
            x2 = b - g * (b - a)
            f2 = agg_val(okind, opar, shterm, shlev, imp_min, agg_max, nk, x2)
        else:
            b = x2
            x2 = x1
            f2 = f1
            x1 = a + g * (b - a)
            f1 = agg_val(okind, opar, shterm, shlev, imp_min, agg_max, nk, x1)
    return 0.5 * (a + b)


@njit(cache=True)
def maxima_curved(d: FISData, nk: int, nb: int) -> float:
    """MOM/SOM/LOM with curved terms or probabilistic sum.

    Candidates: the breakpoints (which include every term's peak and clip
    crossings), a golden-section maximum inside each piece, and plateaus (a
    piece whose ends and middle all reach the maximum, as a clipped term's top).
    """
    okind = d.out_kind
    opar = d.out_par
    shterm = d.s_shterm
    shlev = d.s_shlev
    bp = d.s_bp
    inner = d.s_sa
    imp_min = d.iopt[IMP_OP] == 0
    agg_max = d.iopt[AGG_OP] == 0
    dz = d.iopt[DEFUZZ]
    top = 0.0
    for i in range(nb):
        top = max(top, agg_val(okind, opar, shterm, shlev, imp_min, agg_max, nk, bp[i]))
    for i in range(nb - 1):
        inner[i] = bp[i]
        if bp[i + 1] > bp[i]:
            inner[i] = _golden(okind, opar, shterm, shlev, imp_min, agg_max, nk, bp[i], bp[i + 1])
            top = max(top, agg_val(okind, opar, shterm, shlev, imp_min, agg_max, nk, inner[i]))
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
    for i in range(nb - 1):
        a = bp[i]
        b = bp[i + 1]
        if b <= a:
            continue
        fa = agg_val(okind, opar, shterm, shlev, imp_min, agg_max, nk, a)
        fb = agg_val(okind, opar, shterm, shlev, imp_min, agg_max, nk, b)
        fm = agg_val(okind, opar, shterm, shlev, imp_min, agg_max, nk, 0.5 * (a + b))
        if fa >= lim and fb >= lim and fm >= lim:
            length += b - a
            wsum += 0.5 * (a + b) * (b - a)
            smallest = min(smallest, a)
            largest = max(largest, b)
            continue
        for j in range(3):
            x = a if j == 0 else (inner[i] if j == 1 else b)
            if agg_val(okind, opar, shterm, shlev, imp_min, agg_max, nk, x) >= lim:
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
        return wsum / length
    return psum / npts


@njit(cache=True)
def singletons(d: FISData, o: int, nk: int) -> float:
    """Outputs whose terms are all singletons: aggregated heights at the spikes."""
    lev = d.s_lev
    shterm = d.s_shterm
    shlev = d.s_shlev
    opar = d.out_par
    first = d.out_first[o]
    last = d.out_first[o + 1]
    agg_max = d.iopt[AGG_OP] == 0
    dz = d.iopt[DEFUZZ]
    for t in range(first, last):
        lev[t] = 0.0
    for k in range(nk):
        t = shterm[k]
        h = shlev[k]
        if agg_max:
            lev[t] = max(lev[t], h)
        else:
            lev[t] = lev[t] + h - lev[t] * h
    num = 0.0
    den = 0.0
    top = 0.0
    for t in range(first, last):
        num += lev[t] * opar[t, 0]
        den += lev[t]
        top = max(top, lev[t])
    if den <= 0.0:
        return np.nan
    if dz == DEF_CENTROID:
        return num / den
    lim = top - MAX_TOL
    s = 0.0
    n = 0
    smallest = np.inf
    largest = -np.inf
    for t in range(first, last):
        if lev[t] >= lim:
            c = opar[t, 0]
            s += c
            n += 1
            smallest = min(smallest, c)
            largest = max(largest, c)
    if dz == DEF_SOM:
        return smallest
    if dz == DEF_LOM:
        return largest
    return s / n


@njit(cache=True)
def matlab(d: FISData, o: int, nk: int) -> float:
    """MATLAB ``evalfis``/``defuzz``: the aggregated set on N equally spaced samples."""
    okind = d.out_kind
    opar = d.out_par
    shterm = d.s_shterm
    shlev = d.s_shlev
    imp_min = d.iopt[IMP_OP] == 0
    agg_max = d.iopt[AGG_OP] == 0
    n = d.iopt[N_SAMPLES]
    dz = d.iopt[DEFUZZ]
    lo = d.out_lo[o]
    hi = d.out_hi[o]
    step = (hi - lo) / (n - 1)
    if nk == 0:
        return np.nan
    total = 0.0
    mom = 0.0
    top = 0.0
    for j in range(n):
        x = hi if j == n - 1 else lo + j * step
        f = agg_val(okind, opar, shterm, shlev, imp_min, agg_max, nk, x)
        total += f
        mom += f * x
        if f > top:
            top = f
    if top <= 0.0:
        return np.nan
    if dz == DEF_CENTROID:
        return mom / total
    if dz == DEF_BISECTOR:
        acc = 0.0
        for j in range(n):
            x = hi if j == n - 1 else lo + j * step
            acc += agg_val(okind, opar, shterm, shlev, imp_min, agg_max, nk, x)
            if acc >= 0.5 * total:
                return x
        return hi
    s = 0.0
    cnt = 0
    best = 0.0
    found = False
    for j in range(n):
        x = hi if j == n - 1 else lo + j * step
        if agg_val(okind, opar, shterm, shlev, imp_min, agg_max, nk, x) == top:
            s += x
            cnt += 1
            # MATLAB's som/lom: the maximiser of smallest/largest magnitude
            if not found:
                best = x
                found = True
            elif dz == DEF_SOM and abs(x) < abs(best) or dz == DEF_LOM and abs(x) >= abs(best):
                best = x
    if dz == DEF_MOM:
        return s / cnt
    return best


@njit(cache=True)
def skfuzzy(d: FISData, o: int) -> float:
    """scikit-fuzzy ``ControlSystemSimulation``: per-term accumulation, min cut, refined universe."""
    lev = d.s_lev
    cons = d.rule_cons
    fire = d.s_fire
    omf = d.sk_out_mf
    buf = d.s_u
    out = d.s_m
    first = d.out_first[o]
    last = d.out_first[o + 1]
    agg_prob = d.iopt[AGG_OP] == 1
    for t in range(first, last):
        lev[t] = -1.0  # None: no rule reached this term yet
    for r in range(d.iopt[N_RULES]):
        t = cons[r, o]
        if t < 0:
            continue
        v = fire[r]
        if lev[t] < 0.0:
            lev[t] = v
        elif agg_prob:
            lev[t] = v + lev[t] - v * lev[t]
        else:
            lev[t] = max(v, lev[t])
    a0 = d.sk_out_off[o]
    nu = d.sk_out_off[o + 1] - a0
    uu = d.sk_out_u[a0 : a0 + nu]
    nn = 0
    for j in range(nu):
        buf[nn] = uu[j]
        nn += 1
    for t in range(first, last):
        y = lev[t]
        if y < 0.0:
            continue
        for j in range(nu - 1):
            if y == 0.0:
                c0 = omf[t, j] > y
                c1 = omf[t, j + 1] > y
            else:
                c0 = omf[t, j] >= y
                c1 = omf[t, j + 1] >= y
            if c0 != c1:
                buf[nn] = uu[j] + (y - omf[t, j]) * (uu[j + 1] - uu[j]) / (omf[t, j + 1] - omf[t, j])
                nn += 1
    buf[:nn].sort()
    k = 0
    for j in range(nn):  # unique, as np.union1d
        if k == 0 or buf[j] != buf[k - 1]:
            buf[k] = buf[j]
            k += 1
    nn = k
    for j in range(nn):
        out[j] = 0.0
    for t in range(first, last):
        y = lev[t]
        if y < 0.0:
            continue
        row = omf[t]
        for j in range(nn):
            v = interp0(uu, row, nu, buf[j])
            if y < v:
                v = y
            if v > out[j]:
                out[j] = v
    return sk_defuzz(buf, out, nn, d.iopt[DEFUZZ])


@njit(cache=True)
def sk_defuzz(x: np.ndarray, f: np.ndarray, n: int, dz: int) -> float:
    """scikit-fuzzy's ``defuzz`` on ``x[:n], f[:n]`` (an all-zero set counts as empty)."""
    total = 0.0
    top = 0.0
    for j in range(n):
        total += f[j]
        top = max(top, f[j])
    if total == 0.0:
        return np.nan
    if dz == DEF_CENTROID:
        sma = 0.0
        sa = 0.0
        for i in range(1, n):
            x1 = x[i - 1]
            x2 = x[i]
            y1 = f[i - 1]
            y2 = f[i]
            if not ((y1 == 0.0 and y2 == 0.0) or x1 == x2):
                if y1 == y2:
                    moment = 0.5 * (x1 + x2)
                    area = (x2 - x1) * y1
                elif y1 == 0.0:
                    moment = 2.0 / 3.0 * (x2 - x1) + x1
                    area = 0.5 * (x2 - x1) * y2
                elif y2 == 0.0:
                    moment = 1.0 / 3.0 * (x2 - x1) + x1
                    area = 0.5 * (x2 - x1) * y1
                else:
                    moment = (2.0 / 3.0 * (x2 - x1) * (y2 + 0.5 * y1)) / (y1 + y2) + x1
                    area = 0.5 * (x2 - x1) * (y1 + y2)
                sma += moment * area
                sa += area
        return sma / max(sa, 2.220446049250313e-16)
    if dz == DEF_BISECTOR:
        sa = 0.0
        for i in range(1, n):
            x1 = x[i - 1]
            x2 = x[i]
            y1 = f[i - 1]
            y2 = f[i]
            if not ((y1 == 0.0 and y2 == 0.0) or x1 == x2):
                if y1 == y2:
                    sa += (x2 - x1) * y1
                elif y1 == 0.0:
                    sa += 0.5 * (x2 - x1) * y2
                elif y2 == 0.0:
                    sa += 0.5 * (x2 - x1) * y1
                else:
                    sa += 0.5 * (x2 - x1) * (y1 + y2)
        # second pass: skfuzzy keeps 0 for skipped intervals in accum_area
        run = 0.0
        prev_acc = 0.0
        for i in range(1, n):
            x1 = x[i - 1]
            x2 = x[i]
            y1 = f[i - 1]
            y2 = f[i]
            acc = 0.0
            if not ((y1 == 0.0 and y2 == 0.0) or x1 == x2):
                if y1 == y2:
                    run += (x2 - x1) * y1
                elif y1 == 0.0:
                    run += 0.5 * (x2 - x1) * y2
                elif y2 == 0.0:
                    run += 0.5 * (x2 - x1) * y1
                else:
                    run += 0.5 * (x2 - x1) * (y1 + y2)
                acc = run
            if acc >= sa / 2.0:
                sub = sa / 2.0 - (prev_acc if i > 1 else 0.0)
                dx = x2 - x1
                if y1 == y2:
                    return sub / y1 + x1
                if y1 == 0.0 and y2 != 0.0:
                    return x1 + math.sqrt(2.0 * sub * dx / y2)
                if y2 == 0.0 and y1 != 0.0:
                    return x2 - math.sqrt(dx * dx - (2.0 * sub * dx / y1))
                m = (y2 - y1) / dx
                return x1 - (y1 - math.sqrt(y1 * y1 + 2.0 * m * sub)) / m
            prev_acc = acc
        return x[n - 1]
    s = 0.0
    cnt = 0
    smallest = np.inf
    largest = -np.inf
    for j in range(n):
        if f[j] == top:
            s += x[j]
            cnt += 1
            smallest = min(smallest, x[j])
            largest = max(largest, x[j])
    if dz == DEF_SOM:
        return smallest
    if dz == DEF_LOM:
        return largest
    return s / cnt


@njit(cache=True)
def sk_memberships(d: FISData, x: np.ndarray) -> None:
    """Input memberships as scikit-fuzzy computes them: ``np.interp`` of the sampled
    term on its universe, the input clipped to the universe's ends."""
    mu = d.s_mu
    in_var = d.in_var
    off = d.sk_in_off
    uu = d.sk_in_u
    imf = d.sk_in_mf
    for t in range(mu.shape[0]):
        v = in_var[t]
        xv = x[v]
        if xv < d.in_lo[v]:
            xv = d.in_lo[v]
        elif xv > d.in_hi[v]:
            xv = d.in_hi[v]
        a = off[v]
        n = off[v + 1] - a
        mu[t] = interp0(uu[a : a + n], imf[t], n, xv)
