"""Straight-line Numba code for one FIS (the fastest lane of the compiled kernel).

A loop over packed rule and term tables costs an order of magnitude more than
the same arithmetic written out (measured: 15 two-literal rules, 130 ns as a
table loop, 10 ns as straight-line code).  For the common case -- one output
whose terms are piecewise linear, triangle/trapezoid (or analytic curved)
input terms, ``max`` aggregation, ``min``/``prod`` implication, exact centroid
and at most two output terms overlapping between consecutive vertices (a fuzzy
partition, as the paper's) -- this module writes a Python module with every
parameter as a literal and every loop unrolled, into the cache folder
``uvms.cache.cache_dir("fuzzy")``, named by a hash of its source and of the
files it calls (:data:`DEPS`), and imports it (:func:`uvms.cache.load_generated`).
Its functions are module-level ``numba.njit(cache=True)``, so they are cached across
processes, and have the signatures of
``uvms.fuzzy._kernel.eval_first`` and :func:`~uvms.fuzzy._kernel.eval_batch`:
the packed data is still the ``(I, F)`` pair, read only for the ``hold``
policy's state (the policy itself is written in).  The arithmetic is that of
:mod:`uvms.fuzzy._kfast` (whose closed forms it calls, inlined, with the
static constants of each interval as literals).  Conditional expressions are
written as ``min``/``max`` calls wherever the two are equal: Numba's compile
time grows with the IR blocks each conditional adds (the paper FIS: 2 s
instead of 5 s).
"""

from __future__ import annotations

from collections.abc import Callable
from itertools import pairwise
from types import ModuleType
from typing import Any

from uvms.cache import load_generated
from uvms.fuzzy.terms import KIND_CODES

#: :class:`uvms.fuzzy.model.FIS`, not imported: that module imports this one (through
#: :mod:`uvms.fuzzy.compiled`), and this one only reads a FIS's fields.
FIS = Any

#: What the generated code runs besides its own text (it imports and inlines their
#: functions): the digests of these files are part of the module's name, so that an
#: edit of one of them gives a new module (and a new Numba cache entry).
DEPS = ("uvms.fuzzy._codegen", "uvms.fuzzy._kfast", "uvms.fuzzy._kmf")


def one_sided(xs: tuple[float, ...], ys: tuple[float, ...], a: float, b: float) -> tuple[float, float]:
    """Values at ``a`` and ``b`` of the linear piece of a term on ``[a, b]``.

    ``[a, b]`` lies between consecutive points of a set containing every vertex,
    so the term is one linear function on it (the values are one-sided limits:
    a vertical edge at ``a`` or ``b`` does not leak in).  Outside its vertices a
    term keeps its end values.  Shared with :func:`uvms.fuzzy.compiled.fast_tables`.
    """
    if b <= xs[0]:
        return ys[0], ys[0]
    if a >= xs[-1]:
        return ys[-1], ys[-1]
    for j in range(len(xs) - 1):
        x0, x1 = xs[j], xs[j + 1]
        if x0 <= a and b <= x1 and x0 < x1:
            s = (ys[j + 1] - ys[j]) / (x1 - x0)
            ya = ys[j] if a == x0 else ys[j] + s * (a - x0)
            yb = ys[j + 1] if b == x1 else ys[j] + s * (b - x0)
            return ya, yb
    raise AssertionError("interval not inside one linear piece")


def eligible(fis: FIS) -> bool:
    """Whether :func:`module_for` can generate code for ``fis``."""
    if (
        fis.mode != "exact"
        or fis.defuzzifier != "centroid"
        or fis.aggregation != "max"
        or len(fis.outputs) != 1
    ):
        return False
    if not all(t.is_linear for t in fis.outputs[0].terms):
        return False
    if any(t.kind == "piecewise_linear" for v in fis.inputs for t in v.terms):
        return False
    return all(len(e) <= 2 for _, _, e in _intervals(fis))


def _intervals(fis: FIS) -> list[tuple[float, float, list[tuple[int, float, float]]]]:
    """Static intervals of the output: ``(a, b, [(term, ya, yb), ...])`` (see ``fast_tables``)."""
    v = fis.outputs[0]
    verts = [tuple(map(float, t.vertices()[0])) for t in v.terms]
    pts = sorted({v.low, v.high} | {x for xs in verts for x in xs if v.low < x < v.high})
    out = []
    for a, b in pairwise(pts):
        ents = []
        for j, t in enumerate(v.terms):
            txs, tys = t.vertices()
            fa, fb = one_sided(tuple(map(float, txs)), tuple(map(float, tys)), a, b)
            if fa != 0.0 or fb != 0.0:
                ents.append((j, fa, fb))
        out.append((a, b, ents))
    return out


def _interval_call(a: float, b: float, ents: list[tuple[int, float, float]], prod: bool) -> str:
    """The code giving ``ps, pm = (2 area, 6 moment)`` of one static interval (after ``ps, pm = ``).

    The falling/rising pair of a fuzzy partition calls the closed form of
    :mod:`uvms.fuzzy._kfast` with its static constants (reciprocal slopes, the
    level where the lines cross) written in; the arguments are exactly what
    :func:`~uvms.fuzzy._kfast.pair_x` computes at run time in the table lane,
    so both lanes evaluate the same expressions.
    """
    r = repr
    if len(ents) == 1:
        j, ya, yb = ents[0]
        return f"one_term_x({r(a)}, {r(b)}, {r(ya)}, {r(yb - ya)}, clip{j}, {prod})"
    (j1, ya1, yb1), (j2, ya2, yb2) = ents
    d1, d2 = yb1 - ya1, yb2 - ya2
    if d1 > 0.0 and d2 < 0.0:
        j1, ya1, d1, j2, ya2, d2 = j2, ya2, d2, j1, ya1, d1
    if not (d1 < 0.0 < d2):
        # rare shapes (a plateau meeting a slope, two slopes the same way): the
        # general crossing search, called rather than inlined (it is large)
        if prod:
            args = (
                f"clip{j1} * {r(ya1)}, clip{j1} * {r(d1)}, np.inf, "
                f"clip{j2} * {r(ya2)}, clip{j2} * {r(d2)}, np.inf, True"
            )
        else:
            args = f"{r(ya1)}, {r(d1)}, clip{j1}, {r(ya2)}, {r(d2)}, clip{j2}, False"
        return f"two_terms({r(a)}, {r(b)}, {args})\n    ps = 2.0 * ps"
    if prod:
        inner = f"fall_rise_prod({r(ya1)}, {r(d1)}, {r(ya2)}, {r(d2)}, clip{j1}, clip{j2})"
    else:
        t5 = (ya2 - ya1) / (d1 - d2)
        inner = (
            f"fall_rise_min({r(ya1)}, {r(d1)}, {r(1.0 / d1)}, {r(ya2)}, {r(d2)}, {r(1.0 / d2)}, "
            f"{r(ya1 + d1 * t5)}, clip{j1}, clip{j2})"
        )
    return f"{inner}\n    ps, pm = to_x({r(a)}, {r(b - a)}, ps, pm)"


def _emit_trapezoid(
    emit: Callable[[str], None],
    name: str,
    x: str,
    p: tuple[float, float, float, float],
    low: float,
    high: float,
) -> None:
    """Code for ``name = trapmf(x, p)`` with ``x`` already clipped to ``[low, high]``.

    The values are bitwise those of :func:`uvms.fuzzy._kfast.fast_fire`: a
    sloped edge is the line (negative beyond its foot, which the final
    ``max(., 0)`` removes, as the select to 0 there does) with the select to 1
    on the plateau kept; an edge the clipped input never sees (a shoulder at or
    beyond the range end) is left out; a vertical edge inside the range is a
    step.
    """
    r = repr
    p0, p1, p2, p3 = p
    parts = []
    sloped = False
    if p1 > p0:
        emit(f"    u = ({x} - {r(p0)}) * {r(1.0 / (p1 - p0))}")
        emit(f"    u = 1.0 if {x} >= {r(p1)} else u")
        parts.append("u")
        sloped = True
    elif p0 > low:
        emit(f"    u = 1.0 if {x} >= {r(p0)} else 0.0")
        parts.append("u")
    if p3 > p2:
        emit(f"    d = ({r(p3)} - {x}) * {r(1.0 / (p3 - p2))}")
        emit(f"    d = 1.0 if {x} <= {r(p2)} else d")
        parts.append("d")
        sloped = True
    elif p3 < high:
        emit(f"    d = 1.0 if {x} <= {r(p3)} else 0.0")
        parts.append("d")
    if not parts:
        emit(f"    {name} = 1.0")
        return
    emit(f"    {name} = {parts[0]}" if len(parts) == 1 else f"    {name} = min(d, u)")
    if sloped:
        emit(f"    {name} = max(0.0, {name})")


def _source(fis: FIS) -> str:
    r = repr
    lines: list[str] = []
    emit = lines.append
    for i, v in enumerate(fis.inputs):
        emit(f"    x{i} = min({r(v.high)}, max({r(v.low)}, x[{i}]))")
    mu: dict[tuple[int, int], str] = {}
    k = 0
    for i, v in enumerate(fis.inputs):
        for ti, t in enumerate(v.terms):
            name = f"m{k}"
            mu[(i, ti)] = name
            p = t.params
            if t.kind in ("triangle", "trapezoid"):
                p0, p1, p2, p3 = (p[0], p[1], p[1], p[2]) if t.kind == "triangle" else p
                _emit_trapezoid(emit, name, f"x{i}", (p0, p1, p2, p3), v.low, v.high)
            else:
                q = list(p) + [0.0] * (4 - len(p))
                emit(f"    {name} = mfs({KIND_CODES[t.kind]}, {', '.join(r(float(c)) for c in q[:4])}, x{i})")
            k += 1
    out = fis.outputs[0]
    consequents: dict[int, list[str]] = {j: [] for j in range(len(out.terms))}
    for ri, rule in enumerate(fis.rules):
        ant, con = fis.resolve_rule(ri, rule)
        lits = [f"(1.0 - {mu[(vi, ti)]})" if neg else mu[(vi, ti)] for vi, ti, neg in ant]
        emit(f"    f = {lits[0]}")
        for lit in lits[1:]:
            emit(f"    g = {lit}")
            if rule.connective == "and":
                emit("    f = f * g" if fis.and_method == "prod" else "    f = min(f, g)")
            else:
                emit("    f = f + g - f * g" if fis.or_method == "probor" else "    f = max(f, g)")
        emit(f"    r{ri} = f" if rule.weight == 1.0 else f"    r{ri} = f * {r(rule.weight)}")
        for _, ti in con:
            consequents[ti].append(f"r{ri}")
    for j, rs in consequents.items():
        emit(f"    clip{j} = 0.0")
        for rn in rs:
            emit(f"    clip{j} = max(clip{j}, {rn})")
    prod = fis.implication == "prod"
    emit("    area2 = 0.0")
    emit("    mom6 = 0.0")
    for a, b, ents in _intervals(fis):
        if ents:
            emit(f"    ps, pm = {_interval_call(a, b, ents, prod)}")
            emit("    area2 += ps")
            emit("    mom6 += pm")
    emit("    return mom6 / (3.0 * area2) if area2 > 0.0 else np.nan")
    body = "\n".join(lines)
    return _MODULE.format(name=repr(fis.name), body=body, entry=_entry_points(fis))


_MODULE = '''"""Generated by uvms.fuzzy._codegen for FIS {name} (do not edit)."""
import numpy as np
from numba import njit

from uvms.fuzzy._kmf import mfs
from uvms.fuzzy._kfast import fall_rise_min, fall_rise_prod, fast_policy, one_term_x, to_x, two_terms


@njit(cache=True, error_model="numpy", inline="always")
def _core(x):
{body}
{entry}'''


def _entry_points(fis: FIS) -> str:
    """``eval_first`` and ``eval_batch`` with the no-fire policy written in.

    Only ``hold`` needs the packed data (its state lives there).  Reading the
    policy from the data at run time and keeping a store and a raise on the
    path cost more than the centroid (measured: 63 ns for the core, 98 ns with
    the generic policy code), so ``default`` and ``raise`` are specialised.
    """
    if fis.no_fire == "hold":
        first = "    return fast_policy(data[0], data[1], 0, _core(x))"
        batch = "        out[i, 0] = fast_policy(data[0], data[1], 0, _core(xs[i]))"
    elif fis.no_fire == "raise":
        first = (
            "    v = _core(x)\n    if v != v:\n"
            "        raise ValueError(\"fuzzy: no rule fired (empty output set) and no_fire='raise'\")\n"
            "    return v"
        )
        batch = "        out[i, 0] = _core(xs[i])  # NaN: the caller raises"
    else:
        out = fis.outputs[0]
        value = 0.5 * (out.low + out.high) if fis.no_fire_value is None else float(fis.no_fire_value)
        first = f"    v = _core(x)\n    return v if v == v else {value!r}"
        batch = f"        v = _core(xs[i])\n        out[i, 0] = v if v == v else {value!r}"
    return f"""

@njit(cache=True, error_model="numpy")
def eval_first(data, x):
{first}


@njit(cache=True, error_model="numpy")
def eval_batch(data, xs, out):
    for i in range(xs.shape[0]):
{batch}
"""


def module_for(fis: FIS) -> ModuleType:
    """The generated module (``eval_first``, ``eval_batch``) of an eligible ``fis``.

    Written to ``cache_dir("fuzzy")/uvms_fis_<key>.py`` by :func:`uvms.cache.load_generated`,
    the key hashing the source and the files of :data:`DEPS`.
    """
    return load_generated("fuzzy", _source(fis), DEPS, name_prefix="uvms_fis")
