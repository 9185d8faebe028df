"""Lowering a :class:`~uvms.fuzzy.model.FIS` to the arrays of the compiled kernels.

:func:`compile_fis` returns a :class:`CompiledFIS` ``(fn, data)``.  ``data`` is a
tuple ``(I, F)`` of an int64 and a float64 array holding the whole system
(options, parameters, rules, the fast lane's tables, no-fire state and scratch
space; :func:`build_data`).  ``fn`` is a module-level ``numba.njit(cache=True)``
function ``fn(data, x) -> float`` evaluating the first output, one of two:

- the generated straight-line ``eval_first`` of ``uvms.fuzzy._codegen``, when
  the system qualifies (:func:`uvms.fuzzy._codegen.eligible`: the paper's FIS
  does);
- otherwise the table-driven ``uvms.fuzzy._kernel.eval_first``, which takes
  the fast lane of :mod:`uvms.fuzzy._kfast` for an output that allows it and the
  general path of :mod:`uvms.fuzzy._kernel` and :mod:`uvms.fuzzy._kmodes` for
  the others.

Both read the same ``data``, so a compiled simulation loop can take them as
arguments::

    @numba.njit(cache=True)
    def loop(fn, data, xs, out):
        for i in range(xs.shape[0]):
            out[i] = fn(data, xs[i])

:func:`batch_function` gives the ``eval_batch(data, xs, out)`` of the same module.
The scratch arrays and the ``hold`` state live in ``data``: one ``data`` must not
be used by two threads at once; :meth:`CompiledFIS.copy` gives an independent one.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Mapping
from itertools import pairwise
from typing import Any, NamedTuple

import numpy as np

from uvms.errors import ConfigError, UVMSError
from uvms.fuzzy import _codegen
from uvms.fuzzy import _kernel as K
from uvms.fuzzy import _kfast as KF
from uvms.fuzzy._codegen import one_sided
from uvms.fuzzy._kmf import (
    AGGREGATIONS,
    AND_METHODS,
    DEFUZZIFIERS,
    FIELD,
    HDR,
    IMPLICATIONS,
    INT_FIELDS,
    MODES,
    N_OPT,
    NO_FIRE,
    OR_METHODS,
    TWO_D_FIELDS,
    FISData,
)
from uvms.fuzzy.terms import KIND_CODES, Term, membership

#: :class:`uvms.fuzzy.model.FIS`, which is not imported here: that module imports this one
#: (``FIS.compile`` and ``FIS.evaluate``), and this one only reads a FIS's fields.
FIS = Any

#: batches at least this long use the generated ``eval_batch`` when there is one
GENERATED_BATCH_MIN = 4096


class NoFireError(UVMSError, ValueError):
    """No rule fired for an output and the FIS's no-fire policy is ``raise``."""


class CompiledFIS(NamedTuple):
    """A compiled FIS: ``fn(data, x) -> float`` evaluates the first output.

    Attributes
    ----------
    fn : numba dispatcher
        The generated ``eval_first`` of ``uvms.fuzzy._codegen`` for a system
        that qualifies, else ``uvms.fuzzy._kernel.eval_first``.
    data : tuple of (int64 ndarray, float64 ndarray)
        The packed system ``(I, F)``; :meth:`views` names its parts.
    """

    fn: Any
    data: tuple[np.ndarray, np.ndarray]

    def copy(self) -> CompiledFIS:
        """Independent copy (own scratch and ``hold`` state), e.g. for another thread."""
        return CompiledFIS(self.fn, (self.data[0].copy(), self.data[1].copy()))

    def views(self) -> FISData:
        """Named NumPy views into ``data`` (writing to them changes the system)."""
        return unpack_views(*self.data)

    def reset(self) -> None:
        """Forget the value held by the ``hold`` policy."""
        v = self.views()
        v.state[:] = 0.0
        v.has_state[:] = 0.0

    def __call__(self, *x: float) -> float:
        """Convenience: ``kern(s, sdot)`` -> first output (one Python call per value)."""
        return float(self.fn(self.data, np.asarray(x, dtype=np.float64)))


def pack(named: FISData) -> tuple[np.ndarray, np.ndarray]:
    """Pack the named arrays into ``(I, F)`` with the header of :data:`FIELD`."""
    n_fields = len(FISData._fields)
    ints = [np.zeros(HDR + 3 * n_fields, dtype=np.int64)]
    floats: list[np.ndarray] = []
    i_len = HDR + 3 * n_fields
    f_len = 0
    header = ints[0]
    for name in FISData._fields:
        arr = np.asarray(getattr(named, name))
        rows = arr.shape[0]
        cols = arr.shape[1] if arr.ndim == 2 else 1
        if (name in TWO_D_FIELDS) != (arr.ndim == 2):
            raise AssertionError(f"field {name} has {arr.ndim} dimensions")
        h = FIELD[name]
        if name == "iopt":
            header[:N_OPT] = arr
            header[h : h + 3] = (0, N_OPT, 1)
            continue
        flat = arr.ravel()
        if name in INT_FIELDS:
            header[h : h + 3] = (i_len, rows, cols)
            ints.append(flat.astype(np.int64))
            i_len += flat.size
        else:
            header[h : h + 3] = (f_len, rows, cols)
            floats.append(flat.astype(np.float64))
            f_len += flat.size
    return np.concatenate(ints), np.concatenate(floats)


def unpack_views(I: np.ndarray, F: np.ndarray) -> FISData:
    """Named NumPy views of packed ``(I, F)`` (the Python twin of ``_kmf.unpack``)."""
    parts = []
    for name in FISData._fields:
        h = FIELD[name]
        off, rows, cols = (int(v) for v in I[h : h + 3])
        src = I if name in INT_FIELDS else F
        v = src[off : off + rows * cols]
        parts.append(v.reshape(rows, cols) if name in TWO_D_FIELDS else v)
    return FISData(*parts)


def _term_row(term: Term, width: int) -> np.ndarray:
    row = np.zeros(width)
    if term.kind == "piecewise_linear":
        xs, ys = term.vertices()
        n = len(xs)
        row[0] = n
        row[1 : 1 + n] = xs
        row[1 + n : 1 + 2 * n] = ys
    else:
        row[: len(term.params)] = term.params
    return row


def _universe(fis: FIS, name: str, lo: float, hi: float) -> np.ndarray:
    given = None if fis.universes is None else dict(fis.universes).get(name)
    if given is None:
        return np.linspace(lo, hi, fis.n_samples)
    return np.asarray(given, dtype=np.float64)


def fast_tables(fis: FIS, enable: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Tables of the fast lane (:mod:`uvms.fuzzy._kfast`) as ``(fast_i, fast_f)``.

    An output takes the fast lane when the mode is ``exact``, the defuzzifier
    ``centroid``, the aggregation ``max`` and all its terms piecewise linear;
    ``enable=False`` sends every output through the general path (tests compare
    the two).
    """
    eligible = enable and fis.mode == "exact" and fis.defuzzifier == "centroid" and fis.aggregation == "max"
    flags, iv_out, ent_first, ents = [], [0], [0], []
    iva, ivb, ya, yb = [], [], [], []
    n_max = 1
    first = 0
    for v in fis.outputs:
        fast = eligible and all(t.is_linear for t in v.terms)
        flags.append(1 if fast else 0)
        if fast:
            verts = [tuple(map(float, t.vertices()[0])) for t in v.terms]
            pts = sorted({v.low, v.high} | {x for xs in verts for x in xs if v.low < x < v.high})
            for a, b in pairwise(pts):
                iva.append(a)
                ivb.append(b)
                for j, t in enumerate(v.terms):
                    txs, tys = t.vertices()
                    fa, fb = one_sided(tuple(map(float, txs)), tuple(map(float, tys)), a, b)
                    if fa != 0.0 or fb != 0.0:  # terms identically zero here add nothing
                        ents.append(first + j)
                        ya.append(fa)
                        yb.append(fb)
                n_max = max(n_max, len(ents) - ent_first[-1])
                ent_first.append(len(ents))
        iv_out.append(len(iva))
        first += len(v.terms)
    n_t = 2 + n_max * n_max + n_max * (n_max - 1) // 2  # ends, clip and pairwise crossings
    hdr_i = KF.FI_HDR
    fi = np.zeros(hdr_i, dtype=np.int64)
    fi[KF.FI_PROD] = 1 if fis.implication == "prod" else 0
    fi[KF.FI_FIRE_FAST] = 1 if enable and fis.mode != "skfuzzy" else 0
    ints = [
        np.asarray(flags, np.int64),
        np.asarray(iv_out, np.int64),
        np.asarray(ent_first, np.int64),
        np.asarray(ents, np.int64),
    ]
    off = hdr_i
    for key, arr in zip((KF.FI_FLAGS, KF.FI_IVOUT, KF.FI_ENTFIRST, KF.FI_ENT), ints, strict=True):
        fi[key] = off
        off += arr.size
    mem = np.zeros((sum(len(v.terms) for v in fis.inputs), KF.MEM_W))
    row = 0
    for i, v in enumerate(fis.inputs):
        for t in v.terms:
            p = t.params
            mem[row, :4] = (KIND_CODES[t.kind], i, v.low, v.high)
            if t.kind in ("triangle", "trapezoid"):
                p4 = (p[0], p[1], p[1], p[2]) if t.kind == "triangle" else p
                mem[row, 4:8] = p4
                mem[row, 8] = 1.0 / (p4[1] - p4[0]) if p4[1] > p4[0] else 0.0
                mem[row, 9] = 1.0 / (p4[3] - p4[2]) if p4[3] > p4[2] else 0.0
            row += 1
    floats = [
        np.asarray(iva),
        np.asarray(ivb),
        np.asarray(ya),
        np.asarray(yb),
        np.zeros(n_max),
        np.zeros(n_max),
        np.zeros(n_max),
        np.zeros(n_t),
        mem,
    ]
    foff = 0
    for key, arr in zip(
        (KF.FF_IVA, KF.FF_IVB, KF.FF_YA, KF.FF_YB, KF.FF_SYA, KF.FF_SYB, KF.FF_SC, KF.FF_ST, KF.FF_MEM),
        floats,
        strict=False,
    ):
        fi[key] = foff
        foff += arr.size
    return (
        np.concatenate([fi] + ints),
        np.concatenate([np.asarray(a, dtype=np.float64).ravel() for a in floats]),
    )


def build_data(fis: FIS, fast: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Lower ``fis`` to the kernels' arrays ``(I, F)`` (fields: :data:`uvms.fuzzy._kmf.FISData`).

    ``fast=False`` disables the fast lane (:func:`fast_tables`), for tests.
    """
    n_in, n_out, n_rules = len(fis.inputs), len(fis.outputs), len(fis.rules)
    in_terms = [(i, t) for i, v in enumerate(fis.inputs) for t in v.terms]
    out_terms = [(o, t) for o, v in enumerate(fis.outputs) for t in v.terms]
    in_first = np.cumsum([0] + [len(v.terms) for v in fis.inputs])
    out_first = np.cumsum([0] + [len(v.terms) for v in fis.outputs]).astype(np.int64)
    width = max(4, max(1 + len(t.params) for _, t in in_terms + out_terms))
    T_in, T_out = len(in_terms), len(out_terms)

    in_var = np.array([i for i, _ in in_terms], dtype=np.int64)
    in_kind = np.array([KIND_CODES[t.kind] for _, t in in_terms], dtype=np.int64)
    in_par = np.array([_term_row(t, width) for _, t in in_terms])
    out_kind = np.array([KIND_CODES[t.kind] for _, t in out_terms], dtype=np.int64)
    out_par = np.array([_term_row(t, width) for _, t in out_terms])
    out_centre = np.array([t.centre() for _, t in out_terms])
    out_linear = np.array([1 if t.is_linear else 0 for _, t in out_terms], dtype=np.int64)
    nv_max = max(1, max(len(t.vertices()[0]) for _, t in out_terms))
    out_vx = np.zeros((T_out, nv_max))
    out_vy = np.zeros((T_out, nv_max))
    out_nv = np.zeros(T_out, dtype=np.int64)
    for j, (_, t) in enumerate(out_terms):
        xs, ys = t.vertices()
        out_nv[j] = len(xs)
        out_vx[j, : len(xs)] = xs
        out_vy[j, : len(ys)] = ys

    rule_ant = np.zeros((n_rules, n_in), dtype=np.int64)
    rule_conn = np.zeros(n_rules, dtype=np.int64)
    rule_w = np.zeros(n_rules)
    rule_cons = -np.ones((n_rules, n_out), dtype=np.int64)
    out_ref = np.zeros(T_out, dtype=np.int64)
    for r, rule in enumerate(fis.rules):
        ant, con = fis.resolve_rule(r, rule)
        for vi, ti, neg in ant:
            g = int(in_first[vi] + ti) + 1
            rule_ant[r, vi] = -g if neg else g
        for oi, ti in con:
            rule_cons[r, oi] = int(out_first[oi] + ti)
            out_ref[out_first[oi] + ti] = 1
        rule_conn[r] = 0 if rule.connective == "and" else 1
        rule_w[r] = rule.weight

    # scratch sizes: shapes, breakpoints, linear pieces
    n_shapes = max(n_rules, T_out)
    per_out_terms = [list(v.terms) for v in fis.outputs]
    nb = 0
    for terms in per_out_terms:
        cnt = 2
        for t in terms:
            nvt = len(t.vertices()[0])
            cnt += 2 * nvt + 4 if t.is_linear else 6
        if fis.aggregation == "probor":
            # each rule adds its own crossings
            cnt += n_rules * (2 * nv_max + 6)
        nb = max(nb, cnt)
    n_pieces = nb * (1 + n_shapes * (n_shapes - 1) // 2)

    # scikit-fuzzy universes and sampled membership functions
    if fis.mode == "skfuzzy":
        in_u = [_universe(fis, v.name, v.low, v.high) for v in fis.inputs]
        out_u = [_universe(fis, v.name, v.low, v.high) for v in fis.outputs]
    else:
        in_u = [np.zeros(2) for _ in fis.inputs]
        out_u = [np.zeros(2) for _ in fis.outputs]
    sk_in_off = np.cumsum([0] + [u.size for u in in_u]).astype(np.int64)
    sk_out_off = np.cumsum([0] + [u.size for u in out_u]).astype(np.int64)
    umax_in = max(u.size for u in in_u)
    umax_out = max(u.size for u in out_u)
    sk_in_mf = np.zeros((T_in, umax_in))
    sk_out_mf = np.zeros((T_out, umax_out))
    in_lo = np.array([v.low for v in fis.inputs])
    in_hi = np.array([v.high for v in fis.inputs])
    if fis.mode == "skfuzzy":
        for j, (i, t) in enumerate(in_terms):
            sk_in_mf[j, : in_u[i].size] = membership(t.kind, t.params, in_u[i])
        for j, (o, t) in enumerate(out_terms):
            sk_out_mf[j, : out_u[o].size] = membership(t.kind, t.params, out_u[o])
        # scikit-fuzzy clips inputs to the universe, not the declared range
        in_lo = np.array([u[0] for u in in_u])
        in_hi = np.array([u[-1] for u in in_u])
    n_buf = max(umax_out * (1 + T_out), n_shapes * n_shapes + 2)

    fast_i, fast_f = fast_tables(fis, fast)
    nofire = np.array(
        [0.5 * (v.low + v.high) if fis.no_fire_value is None else fis.no_fire_value for v in fis.outputs]
    )
    iopt = np.array(
        [
            n_in,
            n_out,
            n_rules,
            AND_METHODS.index(fis.and_method),
            OR_METHODS.index(fis.or_method),
            IMPLICATIONS.index(fis.implication),
            AGGREGATIONS.index(fis.aggregation),
            DEFUZZIFIERS.index(fis.defuzzifier),
            MODES.index(fis.mode),
            fis.n_samples,
            NO_FIRE.index(fis.no_fire),
        ],
        dtype=np.int64,
    )
    return pack(
        FISData(
            iopt=iopt,
            in_lo=in_lo,
            in_hi=in_hi,
            in_var=in_var,
            in_kind=in_kind,
            in_par=in_par,
            out_lo=np.array([v.low for v in fis.outputs]),
            out_hi=np.array([v.high for v in fis.outputs]),
            out_first=out_first,
            out_kind=out_kind,
            out_par=out_par,
            out_centre=out_centre,
            out_linear=out_linear,
            out_vx=out_vx,
            out_vy=out_vy,
            out_nv=out_nv,
            out_ref=out_ref,
            rule_ant=rule_ant,
            rule_conn=rule_conn,
            rule_w=rule_w,
            rule_cons=rule_cons,
            nofire_val=nofire,
            state=np.zeros(n_out),
            has_state=np.zeros(n_out),
            s_mu=np.zeros(T_in),
            s_fire=np.zeros(n_rules),
            s_lev=np.zeros(T_out),
            s_shterm=np.zeros(n_shapes, dtype=np.int64),
            s_shlev=np.zeros(n_shapes),
            s_fa=np.zeros(n_shapes),
            s_fb=np.zeros(n_shapes),
            s_bp=np.zeros(nb),
            s_sa=np.zeros(n_pieces),
            s_sb=np.zeros(n_pieces),
            s_sfa=np.zeros(n_pieces),
            s_sfb=np.zeros(n_pieces),
            s_stack=np.zeros((200, 2)),
            sk_in_u=np.concatenate(in_u),
            sk_in_off=sk_in_off,
            sk_in_mf=sk_in_mf,
            sk_out_u=np.concatenate(out_u),
            sk_out_off=sk_out_off,
            sk_out_mf=sk_out_mf,
            s_u=np.zeros(n_buf),
            s_m=np.zeros(n_buf),
            fast_i=fast_i,
            fast_f=fast_f,
        )
    )


def compile_fis(fis: FIS) -> CompiledFIS:
    """Lower ``fis`` and return ``CompiledFIS(fn, data)``.

    ``fn`` is the generated straight-line ``eval_first`` of ``uvms.fuzzy._codegen``
    when the system qualifies, else ``uvms.fuzzy._kernel.eval_first``; both
    read the same ``data``.
    """
    data = build_data(fis)
    if _codegen.eligible(fis):
        return CompiledFIS(_codegen.module_for(fis).eval_first, data)
    return CompiledFIS(K.eval_first, data)


def batch_function(kern: CompiledFIS) -> Callable[..., None]:
    """The ``eval_batch(data, xs, out)`` that goes with ``kern.fn`` (same module): a Numba dispatcher."""
    batch: Callable[..., None] = sys.modules[kern.fn.py_func.__module__].eval_batch
    return batch


def _input_columns(fis: FIS, args: tuple[Any, ...], kwargs: Mapping[str, Any]) -> list[np.ndarray]:
    names = [v.name for v in fis.inputs]
    if len(args) > len(names):
        raise ConfigError("inputs", f"got {len(args)} positional values", f"{len(names)}: {', '.join(names)}")
    values: dict[str, Any] = dict(zip(names, args, strict=False))  # fewer positional values: the rest by name
    for k, v in kwargs.items():
        if k not in names:
            raise ConfigError("inputs", f"unknown input {k!r}", ", ".join(names))
        if k in values:
            raise ConfigError(f"inputs.{k}", "given twice")
        values[k] = v
    missing = [n for n in names if n not in values]
    if missing:
        raise ConfigError("inputs", f"missing {', '.join(missing)}", ", ".join(names))
    cols = []
    for n in names:
        try:
            a = np.asarray(values[n], dtype=np.float64)
        except (TypeError, ValueError):
            raise ConfigError(f"inputs.{n}", f"must be a number or array, got {values[n]!r}") from None
        if not np.all(np.isfinite(a)):
            raise ConfigError(f"inputs.{n}", "must be finite (NaN or inf given)")
        cols.append(a)
    return cols


def evaluate_fis(fis: FIS, args: tuple[Any, ...], kwargs: Mapping[str, Any], output: str | int | None) -> Any:
    """Scalar and batch evaluation behind :meth:`FIS.evaluate` (same kernel as ``compile``)."""
    cols = _input_columns(fis, args, kwargs)
    try:
        bcast = np.broadcast(*cols) if len(cols) > 1 else None
    except ValueError:
        raise ConfigError("inputs", f"shapes {[c.shape for c in cols]} do not broadcast") from None
    shape = bcast.shape if bcast is not None else cols[0].shape
    xs = np.empty((int(np.prod(shape)), len(cols)))
    for j, c in enumerate(cols):
        xs[:, j] = np.broadcast_to(c, shape).ravel()
    kern = fis.compile()
    out = np.empty((xs.shape[0], len(fis.outputs)))
    # small batches (and scalar calls) use the table-driven kernel, which evaluates
    # the same expressions (agreement <= 1e-14, tests/fuzzy/test_fuzzy_fast.py), so
    # that evaluating one-off systems never waits for the generated code's compilation
    batch = batch_function(kern) if xs.shape[0] >= GENERATED_BATCH_MIN else K.eval_batch
    batch(kern.data, xs, out)
    if fis.no_fire == "raise":
        bad = np.flatnonzero(np.isnan(out).any(axis=1))
        if bad.size:
            i = int(bad[0])
            where = ", ".join(f"{v.name}={xs[i, j]:g}" for j, v in enumerate(fis.inputs))
            raise NoFireError(f"no rule fired at {where} (no_fire='raise')")
    names = [v.name for v in fis.outputs]
    if output is None and len(names) > 1:
        return {n: _shape_out(out[:, j], shape) for j, n in enumerate(names)}
    if output is None:
        j = 0
    elif isinstance(output, str):
        j = fis.output_index(output)
    else:
        if not 0 <= int(output) < len(names):
            raise ConfigError("output", f"index {output} out of range", f"0..{len(names) - 1}")
        j = int(output)
    return _shape_out(out[:, j], shape)


def _shape_out(col: np.ndarray, shape: tuple[int, ...]) -> Any:
    if shape == ():
        return float(col[0])
    return col.reshape(shape)
