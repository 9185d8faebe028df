"""Straight-line Numba code for one FIS (the fastest lane of the compiled kernel).

A loop over packed rule and term tables costs an order of magnitude more than
the same arithmetic written out (measured: 15 two-literal rules, 130 ns as a
table loop, 10 ns as straight-line code).  For the common case -- one output
whose terms are piecewise linear, triangle/trapezoid (or analytic curved)
input terms, ``max`` aggregation, ``min``/``prod`` implication, exact centroid
and at most two output terms overlapping between consecutive vertices (a fuzzy
partition, as the paper's) -- this module writes a Python module with every
parameter as a literal and every loop unrolled, into the cache folder
``uvms.cache.cache_dir("fuzzy")``, named by the hash of its source, and
imports it.  Its functions are module-level ``numba.njit(cache=True)``, so they
are cached across processes, and have the signatures of
:func:`uvms.fuzzy._kernel.eval_first` and :func:`~uvms.fuzzy._kernel.eval_batch`:
the packed data is still the ``(I, F)`` pair, used for the no-fire policy and
its ``hold`` state.  The arithmetic is that of :mod:`uvms.fuzzy._kfast`
(whose helpers it calls, inlined).
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from types import ModuleType

from uvms.fileio import import_generated, write_text_atomic
from uvms.fuzzy.model import FIS
from uvms.fuzzy.terms import KIND_CODES

#: bump when the generated text changes meaning
GENERATOR_VERSION = "4"
_LOADED: dict[str, ModuleType] = {}


def _digest(path: str) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]


def eligible(fis: FIS) -> bool:
    """Whether :func:`module_for` can generate code for ``fis``."""
    if (fis.mode != "exact" or fis.defuzzifier != "centroid" or fis.aggregation != "max"
            or len(fis.outputs) != 1):
        return False
    if not all(t.is_linear for t in fis.outputs[0].terms):
        return False
    if any(t.kind == "piecewise_linear" for v in fis.inputs for t in v.terms):
        return False
    return all(len(e) <= 2 for _, _, e in _intervals(fis))


def _intervals(fis: FIS) -> list[tuple[float, float, list[tuple[int, float, float]]]]:
    """Static intervals of the output: ``(a, b, [(term, ya, yb), ...])`` (see ``fast_tables``)."""
    from uvms.fuzzy.compiled import _one_sided

    v = fis.outputs[0]
    verts = [tuple(map(float, t.vertices()[0])) for t in v.terms]
    pts = sorted({v.low, v.high} | {x for xs in verts for x in xs if v.low < x < v.high})
    out = []
    for a, b in zip(pts[:-1], pts[1:]):
        ents = []
        for j, t in enumerate(v.terms):
            txs, tys = t.vertices()
            fa, fb = _one_sided(tuple(map(float, txs)), tuple(map(float, tys)), a, b)
            if fa != 0.0 or fb != 0.0:
                ents.append((j, fa, fb))
        out.append((a, b, ents))
    return out


def _source(fis: FIS) -> str:
    r = repr
    lines = []
    emit = lines.append
    for i, v in enumerate(fis.inputs):
        emit(f"    x{i} = x[{i}]")
        emit(f"    x{i} = {r(v.low)} if x{i} < {r(v.low)} else x{i}")
        emit(f"    x{i} = {r(v.high)} if x{i} > {r(v.high)} else x{i}")
    mu = {}
    k = 0
    for i, v in enumerate(fis.inputs):
        for ti, t in enumerate(v.terms):
            name = f"m{k}"
            mu[(i, ti)] = name
            p = t.params
            if t.kind in ("triangle", "trapezoid"):
                p0, p1, p2, p3 = (p[0], p[1], p[1], p[2]) if t.kind == "triangle" else p
                iu = 1.0 / (p1 - p0) if p1 > p0 else 0.0
                idn = 1.0 / (p3 - p2) if p3 > p2 else 0.0
                emit(f"    u = (x{i} - {r(p0)}) * {r(iu)}")
                emit(f"    u = 0.0 if x{i} < {r(p0)} else u")
                emit(f"    u = 1.0 if x{i} >= {r(p1)} else u")
                emit(f"    d = ({r(p3)} - x{i}) * {r(idn)}")
                emit(f"    d = 0.0 if x{i} > {r(p3)} else d")
                emit(f"    d = 1.0 if x{i} <= {r(p2)} else d")
                emit(f"    {name} = u if u < d else d")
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
                emit("    f = f * g" if fis.and_method == "prod" else "    f = g if g < f else f")
            else:
                emit("    f = f + g - f * g" if fis.or_method == "probor" else "    f = g if g > f else f")
        emit(f"    r{ri} = f" if rule.weight == 1.0 else f"    r{ri} = f * {r(rule.weight)}")
        for _, ti in con:
            consequents[ti].append(f"r{ri}")
    for j, rs in consequents.items():
        emit(f"    c{j} = 0.0")
        for rn in rs:
            emit(f"    c{j} = {rn} if {rn} > c{j} else c{j}")
    prod = fis.implication == "prod"
    emit("    area = 0.0")
    emit("    mom = 0.0")
    for a, b, ents in _intervals(fis):
        if not ents:
            continue
        args = []
        for j, ya, yb in ents + [(None, 0.0, 0.0)] * (2 - len(ents)):
            if j is None:
                args += ["0.0", "0.0", "0.0"]
            elif prod:
                args += [f"c{j} * {r(ya)}", f"c{j} * {r(yb - ya)}", "np.inf"]
            else:
                args += [r(ya), r(yb - ya), f"c{j}"]
        emit(f"    pa, pm = two_terms({r(a)}, {r(b)}, {', '.join(args)}, {prod})")
        emit("    area += pa")
        emit("    mom += pm")
    emit("    return mom / (6.0 * area) if area > 0.0 else np.nan")
    body = "\n".join(lines)
    return f'''"""Generated by uvms.fuzzy._codegen for FIS {fis.name!r} (do not edit)."""
import numpy as np
from numba import njit

from uvms.fuzzy._kmf import POL_RAISE, POLICY, mfs
from uvms.fuzzy._kfast import fast_policy, two_terms


@njit(cache=True, error_model="numpy", inline="always")
def _core(x):
{body}


@njit(cache=True, error_model="numpy")
def eval_first(data, x):
    I = data[0]
    F = data[1]
    v = fast_policy(I, F, 0, _core(x))
    if v != v and I[POLICY] == POL_RAISE:
        raise ValueError("fuzzy: no rule fired (empty output set) and no_fire='raise'")
    return v


@njit(cache=True, error_model="numpy")
def eval_batch(data, xs, out):
    I = data[0]
    F = data[1]
    for i in range(xs.shape[0]):
        out[i, 0] = fast_policy(I, F, 0, _core(xs[i]))
'''


def module_for(fis: FIS) -> ModuleType:
    """The generated module (``eval_first``, ``eval_batch``) of an eligible ``fis``."""
    from uvms.cache import cache_dir
    from uvms.fuzzy import _kfast, _kmf

    src = _source(fis)
    deps = f"# generator {GENERATOR_VERSION} _kfast {_digest(_kfast.__file__)} _kmf {_digest(_kmf.__file__)}\n"
    src = src + deps
    key = hashlib.sha256(src.encode()).hexdigest()[:20]
    if key in _LOADED:
        return _LOADED[key]
    folder = cache_dir("fuzzy")
    name = f"uvms_fis_{key}"
    path = folder / f"{name}.py"
    if not path.exists():
        write_text_atomic(path, src)
    module = import_generated(path, name)
    _LOADED[key] = module
    return module
