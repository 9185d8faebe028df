"""Turn a ``uvms.model.symbolic.SymbolicModel`` into Numba kernels.

The generated module is plain Python source written into the uvms cache
(``cache_dir("models")``, through :func:`uvms.cache.load_generated`).  Each kernel is a module-level
``@numba.njit(cache=True)`` function that reads contiguous float64 arrays,
writes into an ``out`` array and allocates nothing; common subexpressions are
shared through ``sympy.cse``.  ``forward_dynamics`` factorises ``M(q)`` with an
unrolled Cholesky decomposition whose structural zeros are known at generation
time, so no loop, no temporary array and no LAPACK call is made.

Every dispatcher is given a deterministic Numba UUID derived from the model's
key and the source hash.  Numba pickles a dispatcher argument by UUID, so a
jitted simulation loop that receives a kernel as an argument finds its own
on-disk cache entry again in a new process (with random UUIDs the caller
would be recompiled, and its cache would grow, at every start).
"""

from __future__ import annotations

import hashlib
from typing import Any

import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

from uvms.model.symbolic import SymbolicModel

#: The kernels of a generated module (the fields of :class:`uvms.model.model.ModelKernels`).
KERNEL_NAMES = (
    "mass_matrix",
    "coriolis",
    "coriolis_matrix",
    "drag",
    "restoring",
    "forward_dynamics",
    "kinetic_energy",
    "potential_energy",
)


class _Printer(PythonCodePrinter):  # type: ignore[misc]  # sympy is untyped: the base is Any
    """Python printer tuned for Numba: small integer powers as products."""

    def _print_Pow(self, expr: sp.Pow, rational: bool = False) -> str:  # noqa: D401 - sympy hook
        base, exp = expr.as_base_exp()
        if exp.is_Integer:
            k = int(exp)
            b = self.parenthesize(base, 100)
            if 1 <= k <= 4:
                return "*".join([b] * k)
            if -4 <= k <= -1:
                return "1.0/(" + "*".join([b] * (-k)) + ")"
        if exp == sp.Rational(1, 2):
            return f"math.sqrt({self._print(base)})"
        if exp == -sp.Rational(1, 2):
            return f"1.0/math.sqrt({self._print(base)})"
        text: str = super()._print_Pow(expr, rational=rational)
        return text

    def _print_Rational(self, expr: sp.Rational) -> str:
        return repr(float(expr))

    def _print_Half(self, expr: sp.Rational) -> str:
        return "0.5"

    def _print_Integer(self, expr: sp.Integer) -> str:
        return f"{int(expr)}.0"

    def _print_Abs(self, expr: sp.Abs) -> str:
        return f"abs({self._print(expr.args[0])})"


def _rename(sym: SymbolicModel) -> tuple[dict[sp.Symbol, sp.Symbol], list[str], list[str], list[str]]:
    """Map model symbols to the local variable names used in the source."""
    n = len(sym.q)
    qn = [f"q{i}" for i in range(n)]
    vn = [f"qd{i}" for i in range(n)]
    pn = [f"p_{s.name}" for s in sym.params]
    subs: dict[sp.Symbol, sp.Symbol] = {}
    for s, name in zip(sym.q, qn, strict=True):
        subs[s] = sp.Symbol(name, real=True)
    for s, name in zip(sym.qd, vn, strict=True):
        subs[s] = sp.Symbol(name, real=True)
    for s, name in zip(sym.params, pn, strict=True):
        subs[s] = sp.Symbol(name, real=True)
    return subs, qn, vn, pn


def _body(
    exprs: list[sp.Expr],
    targets: list[str],
    unpack: list[str],
    printer: _Printer,
    prefix: str = "t",
) -> list[str]:
    """Lines computing ``exprs`` (with CSE) and assigning them to ``targets``."""
    tmp = sp.numbered_symbols(prefix)
    repl, reduced = sp.cse(exprs, symbols=tmp)
    used: set[str] = set()
    for e in list(reduced) + [r[1] for r in repl]:
        used |= {s.name for s in e.free_symbols}
    lines = [u for u in unpack if u.split(" = ")[0] in used]
    lines += [f"{s} = {printer.doprint(e)}" for s, e in repl]
    lines += [f"{t} = {printer.doprint(e)}" for t, e in zip(targets, reduced, strict=True)]
    return lines


def _staged(
    exprs: list[sp.Expr],
    targets: list[str],
    unpack: list[str],
    printer: _Printer,
    defs: dict[sp.Symbol, sp.Expr],
    level: dict[sp.Symbol, int],
) -> list[str]:
    """Like :func:`_body`, first computing the intermediate symbols ``exprs`` need.

    ``defs`` maps an intermediate symbol to its expression and ``level`` to its
    depth in the dependency graph; each depth is one CSE stage, so a temporary
    never refers to an intermediate that is assigned later.
    """
    need: set[sp.Symbol] = set()
    stack = [s for e in exprs for s in e.free_symbols if s in defs]
    while stack:
        s = stack.pop()
        if s in need:
            continue
        need.add(s)
        stack.extend(x for x in defs[s].free_symbols if x in defs)
    lines: list[str] = []
    unpacked: set[str] = set()
    for depth in sorted({level[s] for s in need}):
        group = sorted((s for s in need if level[s] == depth), key=lambda s: s.name)
        stage = _body(
            [defs[s] for s in group],
            [s.name for s in group],
            [u for u in unpack if u.split(" = ")[0] not in unpacked],
            printer,
            prefix=f"s{depth}_",
        )
        unpacked |= {ln.split(" = ")[0] for ln in stage}
        lines += stage
    lines += _body(exprs, targets, [u for u in unpack if u.split(" = ")[0] not in unpacked], printer)
    return lines


def _cholesky_solve_lines(Mz: list[list[bool]], n: int) -> list[str]:
    """Unrolled Cholesky solve of ``M x = b`` with locals ``m_i_j``, ``b_i``.

    ``Mz[i][j]`` is True where ``M`` is structurally zero; the fill-in of the
    factor is tracked so that known zeros cost nothing.
    """
    Lnz = [[False] * n for _ in range(n)]
    lines = []
    for j in range(n):
        terms = [f"l_{j}_{k}*l_{j}_{k}" for k in range(j) if Lnz[j][k]]
        rhs = f"m_{j}_{j}" + "".join(f" - {t}" for t in terms)
        lines.append(f"l_{j}_{j} = math.sqrt({rhs})")
        lines.append(f"r_{j} = 1.0/l_{j}_{j}")
        Lnz[j][j] = True
        for i in range(j + 1, n):
            prods = [f"l_{i}_{k}*l_{j}_{k}" for k in range(j) if Lnz[i][k] and Lnz[j][k]]
            if Mz[i][j] and not prods:
                continue
            base = "0.0" if Mz[i][j] else f"m_{i}_{j}"
            lines.append(f"l_{i}_{j} = ({base}" + "".join(f" - {t}" for t in prods) + f")*r_{j}")
            Lnz[i][j] = True
    for i in range(n):
        terms = [f"l_{i}_{k}*y_{k}" for k in range(i) if Lnz[i][k]]
        lines.append(f"y_{i} = (b_{i}" + "".join(f" - {t}" for t in terms) + f")*r_{i}")
    for i in reversed(range(n)):
        terms = [f"l_{k}_{i}*x_{k}" for k in range(i + 1, n) if Lnz[k][i]]
        lines.append(f"x_{i} = (y_{i}" + "".join(f" - {t}" for t in terms) + f")*r_{i}")
    return lines


def generate_source(sym: SymbolicModel, key: str, structure: dict[str, Any] | None = None) -> str:
    """Return the source of the kernel module of a symbolic model.

    Parameters
    ----------
    sym : SymbolicModel
        The derived model.
    key : str
        Cache key of the model structure (used in the Numba UUIDs).
    structure : dict, optional
        JSON-compatible structure description, stored in the module's ``META``.

    Returns
    -------
    str
        Python source defining the kernels of :data:`KERNEL_NAMES` and
        ``META = {"names": [...], "param_names": [...], "structure": {...}}``.
    """
    n = len(sym.q)
    subs, qn, vn, pn = _rename(sym)
    pr = _Printer({"fully_qualified_modules": True})
    uq = [f"{name} = q[{i}]" for i, name in enumerate(qn)]
    uv = [f"{name} = qd[{i}]" for i, name in enumerate(vn)]
    up = [f"{name} = p[{i}]" for i, name in enumerate(pn)]

    for dsym, _ in sym.defs:
        subs[dsym] = sp.Symbol("w_" + dsym.name, real=True)
    defs: dict[sp.Symbol, sp.Expr] = {}
    level: dict[sp.Symbol, int] = {}
    for dsym, dexpr in sym.defs:
        key_ = subs[dsym]
        e = sp.sympify(dexpr).xreplace(subs)
        defs[key_] = e
        level[key_] = 1 + max((level[s] for s in e.free_symbols if s in level), default=-1)

    def x(e: sp.Expr) -> sp.Expr:
        return sp.sympify(e).xreplace(subs)

    M = sym.M.xreplace(subs)
    tri = [(i, j) for i in range(n) for j in range(i + 1)]
    out: list[str] = []

    def fn(name: str, args: str, lines: list[str], doc: str) -> None:
        out.append("")
        out.append("")
        out.append("@numba.njit(cache=True, error_model='numpy')")
        out.append(f"def {name}({args}):")
        out.append(f'    """{doc}"""')
        for ln in lines:
            out.append("    " + ln)

    # mass_matrix
    exprs = [M[i, j] for i, j in tri]
    targets = [f"m_{i}_{j}" for i, j in tri]
    lines = _body(exprs, targets, uq + up, pr)
    for i in range(n):
        for j in range(n):
            a, b = (i, j) if i >= j else (j, i)
            lines.append(f"out[{i}, {j}] = m_{a}_{b}")
    fn("mass_matrix", "q, p, out", lines, "M(q) into out (n, n).")

    for name, vec, doc in (
        ("coriolis", sym.C, "C(q, qd) of Eq. 8 into out (n,)."),
        ("drag", sym.D, "D(q, qd) into out (n,)."),
    ):
        lines = _staged([x(e) for e in vec], [f"out[{i}]" for i in range(n)], uq + uv + up, pr, defs, level)
        fn(name, "q, qd, p, out", lines, doc)

    Cm = sym.C_matrix.xreplace(subs)
    lines = _staged(
        [Cm[i, j] for i in range(n) for j in range(n)],
        [f"out[{i}, {j}]" for i in range(n) for j in range(n)],
        uq + uv + up,
        pr,
        defs,
        level,
    )
    fn("coriolis_matrix", "q, qd, p, out", lines, "Christoffel C(q, qd) into out (n, n).")

    lines = _body([x(e) for e in sym.h], [f"out[{i}]" for i in range(n)], uq + up, pr)
    fn("restoring", "q, p, out", lines, "h(q) into out (n,).")

    # forward dynamics: M qdd = tau - C - D - h
    rhs = [x(sym.C[i] + sym.D[i] + sym.h[i]) for i in range(n)]
    Mz = [[M[max(i, j), min(i, j)] == 0 for j in range(n)] for i in range(n)]
    nz = [(i, j) for i, j in tri if not Mz[i][j]]
    lines = _staged(
        [M[i, j] for i, j in nz] + rhs,
        [f"m_{i}_{j}" for i, j in nz] + [f"n_{i}" for i in range(n)],
        uq + uv + up,
        pr,
        defs,
        level,
    )
    lines += [f"b_{i} = tau[{i}] - n_{i}" for i in range(n)]
    lines += _cholesky_solve_lines(Mz, n)
    lines += [f"out[{i}] = x_{i}" for i in range(n)]
    fn(
        "forward_dynamics",
        "q, qd, tau, p, out",
        lines,
        "qdd solving M(q) qdd = tau - C - D - h, into out (n,).",
    )

    lines = _body([x(sym.T)], ["T"], uq + uv + up, pr) + ["return T"]
    fn("kinetic_energy", "q, qd, p", lines, "Kinetic energy T(q, qd) [J].")
    lines = _body([x(sym.u)], ["U"], uq + up, pr) + ["return U"]
    fn("potential_energy", "q, p", lines, "Potential energy u(q) [J].")

    meta = {
        "names": [s.name for s in sym.q],
        "param_names": [s.name for s in sym.params],
        "structure": structure,
    }
    head = [
        '"""Generated by uvms.model.codegen; do not edit.',
        "",
        f"Model key {key}: n = {n}, coordinates {', '.join(s.name for s in sym.q)}.",
        f"Parameter vector p: {', '.join(s.name for s in sym.params)}.",
        '"""',
        "",
        "import math",
        "",
        "import numba",
        "",
        f"META = {meta!r}",
    ]
    body = "\n".join(head + out) + "\n"
    digest = hashlib.sha256(body.encode()).hexdigest()[:16]
    tail = [
        "",
        "",
        "# Deterministic UUIDs: see uvms.model.codegen (cross-process caching of jitted",
        "# callers).  _set_uuid is Numba-internal; without it only that caching is lost.",
        "for _f, _name in (",
    ]
    for name in KERNEL_NAMES:
        tail.append(f'    ({name}, "{name}"),')
    tail += [
        "):",
        "    try:",
        f'        _f._set_uuid("uvms-model-{key}-{digest}-" + _name)',
        "    except (AttributeError, AssertionError):  # pragma: no cover",
        "        pass",
    ]
    return body + "\n".join(tail) + "\n"
