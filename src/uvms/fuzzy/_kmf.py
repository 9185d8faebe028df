"""Kernel building blocks: the data layout and membership functions (Numba).

Performance rule of the whole kernel (measured, Numba 0.6x): a function that
takes arrays costs tens of nanoseconds per call (reference counting), and
reading a field of the data tuple inside a loop nested in a branch costs an
atomic increment per iteration.  So every kernel function binds the arrays it
needs to locals at its top, and the functions called inside loops take scalars
only (:func:`mfs`), except for the rarely used piecewise-linear term.
"""

from __future__ import annotations

import math
from collections import namedtuple
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

from uvms.cache import numba_cache_depends_on

FISData = namedtuple(
    "FISData",
    [
        "iopt",  # int64: n_in, n_out, n_rules, and, or, imp, agg, defuzz, mode, n_samples, policy
        "in_lo",
        "in_hi",
        "in_var",
        "in_kind",
        "in_par",
        "out_lo",
        "out_hi",
        "out_first",
        "out_kind",
        "out_par",
        "out_centre",
        "out_linear",
        "out_vx",
        "out_vy",
        "out_nv",
        "out_ref",
        "rule_ant",
        "rule_conn",
        "rule_w",
        "rule_cons",
        "nofire_val",
        "state",
        "has_state",
        "s_mu",
        "s_fire",
        "s_lev",
        "s_shterm",
        "s_shlev",
        "s_fa",
        "s_fb",
        "s_bp",
        "s_sa",
        "s_sb",
        "s_sfa",
        "s_sfb",
        "s_stack",
        "sk_in_u",
        "sk_in_off",
        "sk_in_mf",
        "sk_out_u",
        "sk_out_off",
        "sk_out_mf",
        "s_u",
        "s_m",
        "fast_i",
        "fast_f",  # tables and scratch of the fast lane (uvms.fuzzy._kfast)
    ],
)
FISData.__doc__ = "Views of a compiled FIS's arrays (parameters, rules, options, scratch, state)."

#: fields stored in the int64 array ``I`` (the rest live in the float64 array ``F``)
INT_FIELDS = frozenset(
    {
        "iopt",
        "in_var",
        "in_kind",
        "out_first",
        "out_kind",
        "out_linear",
        "out_nv",
        "out_ref",
        "rule_ant",
        "rule_conn",
        "rule_cons",
        "s_shterm",
        "sk_in_off",
        "sk_out_off",
        "fast_i",
    }
)
#: 2-D fields (rows, cols); the others are 1-D
TWO_D_FIELDS = frozenset(
    {
        "in_par",
        "out_par",
        "out_vx",
        "out_vy",
        "rule_ant",
        "rule_cons",
        "s_stack",
        "sk_in_mf",
        "sk_out_mf",
    }
)
N_OPT = 11
#: ``I[HDR + 3 j : HDR + 3 j + 3]`` = (offset, rows, cols) of field j in I or F
HDR = N_OPT
FIELD = {name: HDR + 3 * j for j, name in enumerate(FISData._fields)}
# header positions as module constants (Numba freezes them): H_<FIELD>
globals().update({"H_" + name.upper(): pos for name, pos in FIELD.items()})
if TYPE_CHECKING:  # the same names, spelled out for the type checker (set above at import)
    H_IOPT: int
    H_IN_LO: int
    H_IN_HI: int
    H_IN_VAR: int
    H_IN_KIND: int
    H_IN_PAR: int
    H_OUT_LO: int
    H_OUT_HI: int
    H_OUT_FIRST: int
    H_OUT_KIND: int
    H_OUT_PAR: int
    H_OUT_CENTRE: int
    H_OUT_LINEAR: int
    H_OUT_VX: int
    H_OUT_VY: int
    H_OUT_NV: int
    H_OUT_REF: int
    H_RULE_ANT: int
    H_RULE_CONN: int
    H_RULE_W: int
    H_RULE_CONS: int
    H_NOFIRE_VAL: int
    H_STATE: int
    H_HAS_STATE: int
    H_S_MU: int
    H_S_FIRE: int
    H_S_LEV: int
    H_S_SHTERM: int
    H_S_SHLEV: int
    H_S_FA: int
    H_S_FB: int
    H_S_BP: int
    H_S_SA: int
    H_S_SB: int
    H_S_SFA: int
    H_S_SFB: int
    H_S_STACK: int
    H_SK_IN_U: int
    H_SK_IN_OFF: int
    H_SK_IN_MF: int
    H_SK_OUT_U: int
    H_SK_OUT_OFF: int
    H_SK_OUT_MF: int
    H_S_U: int
    H_S_M: int
    H_FAST_I: int
    H_FAST_F: int

# option indices into iopt
N_IN, N_OUT, N_RULES, AND_OP, OR_OP, IMP_OP, AGG_OP, DEFUZZ, MODE, N_SAMPLES, POLICY = range(11)

#: The options of a FIS (:class:`uvms.fuzzy.model.FIS` validates against them); the
#: index of a name is its code in ``iopt``.
AND_METHODS = ("min", "prod")
OR_METHODS = ("max", "probor")
IMPLICATIONS = ("min", "prod")
AGGREGATIONS = ("max", "probor")
DEFUZZIFIERS = ("centroid", "bisector", "mom", "som", "lom", "centre_average")
MODES = ("exact", "matlab", "skfuzzy")
NO_FIRE = ("default", "hold", "raise")
# codes
DEF_CENTROID, DEF_BISECTOR, DEF_MOM, DEF_SOM, DEF_LOM, DEF_CAVG = range(len(DEFUZZIFIERS))
MODE_EXACT, MODE_MATLAB, MODE_SKFUZZY = range(len(MODES))
POL_DEFAULT, POL_HOLD, POL_RAISE = range(len(NO_FIRE))
KIND_PWL = 7
KIND_SINGLETON = 6

#: tolerance (membership units) for "equal to the maximum" in MOM/SOM/LOM
MAX_TOL = 1e-12


# the cached code of this module's functions is kept in the uvms cache, named by content
numba_cache_depends_on(__file__, ())


@njit(cache=True, inline="always")
def mfs(kind: int, p0: float, p1: float, p2: float, p3: float, x: float) -> float:
    """Membership of ``x`` for every kind except piecewise-linear (scalars only)."""
    if kind == 0:  # triangle (a, b, c), MATLAB trimf
        if x == p1:
            return 1.0
        if x <= p0 or x >= p2:
            return 0.0
        if x < p1:
            return (x - p0) / (p1 - p0)
        return (p2 - x) / (p2 - p1)
    if kind == 1:  # trapezoid (a, b, c, d), MATLAB trapmf
        y1 = (0.0 if x < p0 else (x - p0) / (p1 - p0)) if x < p1 else 1.0
        y2 = (0.0 if x > p3 else (p3 - x) / (p3 - p2)) if x > p2 else 1.0
        return y1 if y1 < y2 else y2
    if kind == 2:  # gaussian (mean, sigma)
        z = (x - p0) / p1
        return math.exp(-0.5 * z * z)
    if kind == 3:  # gaussian2 (m1, s1, m2, s2)
        y = 1.0
        if x < p0:
            z = (x - p0) / p1
            y = math.exp(-0.5 * z * z)
        if x > p2:
            z = (x - p2) / p3
            y *= math.exp(-0.5 * z * z)
        return y
    if kind == 4:  # bell (center, width, slope)
        z = abs((x - p0) / p1)
        return 1.0 / (1.0 + z ** (2.0 * p2))
    if kind == 5:  # sigmoid (center, slope)
        return 1.0 / (1.0 + math.exp(-p1 * (x - p0)))
    if kind == 6:  # singleton
        return 1.0 if x == p0 else 0.0
    return 0.0


@njit(cache=True)
def pwl(p: np.ndarray, o: int, x: float) -> float:
    """Piecewise-linear term stored at ``p[o:]`` as ``[n, x1..xn, y1..yn]``.

    Holds the end values outside the vertices; right-continuous on vertical edges.
    """
    n = int(p[o])
    if x < p[o + 1]:
        return p[o + 1 + n]
    if x >= p[o + n]:
        return p[o + 2 * n]
    for j in range(1, n):
        x1 = p[o + 1 + j]
        if x < x1:
            x0 = p[o + j]
            y0 = p[o + n + j]
            y1 = p[o + n + j + 1]
            return y0 + (y1 - y0) * (x - x0) / (x1 - x0)
    return p[o + 2 * n]


@njit(cache=True)
def mf(kind: int, P: np.ndarray, t: int, x: float) -> float:
    """Membership of ``x`` in term ``t`` of parameter table ``P`` (any kind)."""
    if kind == KIND_PWL:
        return pwl(P[t], 0, x)
    return mfs(kind, P[t, 0], P[t, 1], P[t, 2], P[t, 3], x)


@njit(cache=True)
def agg_val(
    okind: np.ndarray,
    opar: np.ndarray,
    shterm: np.ndarray,
    shlev: np.ndarray,
    imp_min: bool,
    agg_max: bool,
    nk: int,
    x: float,
) -> float:
    """Aggregated output membership at ``x`` from the ``nk`` implied sets (term, level)."""
    f = 0.0
    for k in range(nk):
        t = shterm[k]
        kind = okind[t]
        if kind == KIND_PWL:
            m = pwl(opar[t], 0, x)
        else:
            m = mfs(kind, opar[t, 0], opar[t, 1], opar[t, 2], opar[t, 3], x)
        lev = shlev[k]
        g = (m if m < lev else lev) if imp_min else m * lev
        if agg_max:
            if g > f:
                f = g
        else:
            f = f + g - f * g
    return f


@njit(cache=True)
def interp0(u: np.ndarray, m: np.ndarray, n: int, x: float) -> float:
    """``np.interp(x, u[:n], m[:n], left=0, right=0)`` without allocation."""
    if x < u[0] or x > u[n - 1]:
        return 0.0
    if x == u[n - 1]:
        return m[n - 1]
    lo = 0
    hi = n - 1
    while hi - lo > 1:  # keep u[lo] <= x < u[hi]
        mid = (lo + hi) >> 1
        if u[mid] <= x:
            lo = mid
        else:
            hi = mid
    du = u[hi] - u[lo]
    if du == 0.0:
        return m[hi]
    # NumPy's formula: slope times offset from the left sample
    return (m[hi] - m[lo]) / du * (x - u[lo]) + m[lo]


@njit(cache=True)
def _v1(a: np.ndarray, I: np.ndarray, h: int) -> np.ndarray:
    o = I[h]
    return a[o : o + I[h + 1]]


@njit(cache=True)
def _v2(a: np.ndarray, I: np.ndarray, h: int) -> np.ndarray:
    o = I[h]
    r = I[h + 1]
    c = I[h + 2]
    return a[o : o + r * c].reshape((r, c))


@njit(cache=True)
def unpack(I: np.ndarray, F: np.ndarray) -> FISData:
    """Named views of the packed arrays (used by the paths off the fast lane)."""
    return FISData(
        _v1(I, I, 11),  # iopt
        _v1(F, I, 14),  # in_lo
        _v1(F, I, 17),  # in_hi
        _v1(I, I, 20),  # in_var
        _v1(I, I, 23),  # in_kind
        _v2(F, I, 26),  # in_par
        _v1(F, I, 29),  # out_lo
        _v1(F, I, 32),  # out_hi
        _v1(I, I, 35),  # out_first
        _v1(I, I, 38),  # out_kind
        _v2(F, I, 41),  # out_par
        _v1(F, I, 44),  # out_centre
        _v1(I, I, 47),  # out_linear
        _v2(F, I, 50),  # out_vx
        _v2(F, I, 53),  # out_vy
        _v1(I, I, 56),  # out_nv
        _v1(I, I, 59),  # out_ref
        _v2(I, I, 62),  # rule_ant
        _v1(I, I, 65),  # rule_conn
        _v1(F, I, 68),  # rule_w
        _v2(I, I, 71),  # rule_cons
        _v1(F, I, 74),  # nofire_val
        _v1(F, I, 77),  # state
        _v1(F, I, 80),  # has_state
        _v1(F, I, 83),  # s_mu
        _v1(F, I, 86),  # s_fire
        _v1(F, I, 89),  # s_lev
        _v1(I, I, 92),  # s_shterm
        _v1(F, I, 95),  # s_shlev
        _v1(F, I, 98),  # s_fa
        _v1(F, I, 101),  # s_fb
        _v1(F, I, 104),  # s_bp
        _v1(F, I, 107),  # s_sa
        _v1(F, I, 110),  # s_sb
        _v1(F, I, 113),  # s_sfa
        _v1(F, I, 116),  # s_sfb
        _v2(F, I, 119),  # s_stack
        _v1(F, I, 122),  # sk_in_u
        _v1(I, I, 125),  # sk_in_off
        _v2(F, I, 128),  # sk_in_mf
        _v1(F, I, 131),  # sk_out_u
        _v1(I, I, 134),  # sk_out_off
        _v2(F, I, 137),  # sk_out_mf
        _v1(F, I, 140),  # s_u
        _v1(F, I, 143),  # s_m
        _v1(I, I, 146),  # fast_i
        _v1(F, I, 149),  # fast_f
    )
