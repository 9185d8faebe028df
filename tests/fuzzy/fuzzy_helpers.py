"""Test helpers: random fuzzy systems and a scikit-fuzzy twin of a FIS (test-only oracle)."""

from __future__ import annotations

from itertools import pairwise

import numpy as np

from uvms.fuzzy import FIS, Rule, Term, Variable


def random_term(rng: np.random.Generator, name: str, lo: float, hi: float, kinds: tuple[str, ...]) -> Term:
    """A term with random, off-grid shape parameters inside [lo, hi]."""
    kind = kinds[rng.integers(len(kinds))]
    w = hi - lo
    if kind == "triangle":
        p = np.sort(rng.uniform(lo - 0.1 * w, hi + 0.1 * w, 3))
    elif kind == "trapezoid":
        p = np.sort(rng.uniform(lo - 0.1 * w, hi + 0.1 * w, 4))
    elif kind == "gaussian":
        p = (rng.uniform(lo, hi), rng.uniform(0.05, 0.3) * w)
    elif kind == "gaussian2":
        m = np.sort(rng.uniform(lo, hi, 2))
        p = (m[0], rng.uniform(0.05, 0.3) * w, m[1], rng.uniform(0.05, 0.3) * w)
    elif kind == "bell":
        p = (rng.uniform(lo, hi), rng.uniform(0.05, 0.3) * w, rng.uniform(1.0, 4.0))
    elif kind == "sigmoid":
        p = (rng.uniform(lo, hi), rng.choice([-1, 1]) * rng.uniform(5, 30) / w)
    elif kind == "piecewise_linear":
        xs = np.sort(rng.uniform(lo, hi, 4))
        ys = rng.uniform(0, 1, 4)
        ys[rng.integers(4)] = 1.0
        p = np.ravel(np.column_stack([xs, ys]))
    else:
        raise ValueError(kind)
    return Term(name, kind, tuple(float(v) for v in p))


def random_fis(
    rng: np.random.Generator,
    kinds_in: tuple[str, ...],
    kinds_out: tuple[str, ...],
    n_in: int = 2,
    n_terms: int = 3,
    n_rules: int = 6,
    **options,
) -> FIS:
    """A random Mamdani system (random terms, connectives, negations and weights)."""
    inputs = []
    for i in range(n_in):
        lo = rng.uniform(-2, 0)
        hi = lo + rng.uniform(0.5, 3)
        inputs.append(
            Variable(
                f"x{i}", lo, hi, tuple(random_term(rng, f"A{j}", lo, hi, kinds_in) for j in range(n_terms))
            )
        )
    lo = rng.uniform(-1, 1)
    hi = lo + rng.uniform(0.5, 2)
    out = Variable(
        "y", lo, hi, tuple(random_term(rng, f"B{j}", lo, hi, kinds_out) for j in range(n_terms + 1))
    )
    rules = []
    for _ in range(n_rules):
        k = rng.integers(1, n_in + 1)
        vars_ = rng.choice(n_in, size=k, replace=False)
        ant = tuple((f"x{v}", f"A{rng.integers(n_terms)}", bool(rng.random() < 0.2)) for v in sorted(vars_))
        rules.append(
            Rule(
                ant,
                (("y", f"B{rng.integers(n_terms + 1)}"),),
                "and" if rng.random() < 0.7 else "or",
                float(rng.choice([1.0, rng.uniform(0.3, 1.0)])),
            )
        )
    return FIS(inputs=tuple(inputs), outputs=(out,), rules=tuple(rules), **options)


def skfuzzy_twin(fis: FIS, universes: dict[str, np.ndarray]):
    """scikit-fuzzy ControlSystemSimulation of ``fis`` with each term sampled on its universe."""
    from skfuzzy import control as ctrl

    variables = {}
    for v in fis.inputs:
        variables[v.name] = ctrl.Antecedent(universes[v.name], v.name)
    for v in fis.outputs:
        c = ctrl.Consequent(universes[v.name], v.name, defuzzify_method=fis.defuzzifier)
        if fis.aggregation == "probor":
            c.accumulation_method = lambda a, b: a + b - a * b
        variables[v.name] = c
    for v in fis.inputs + fis.outputs:
        var = variables[v.name]
        for t in v.terms:
            var[t.name] = t(var.universe)
    and_func = np.fmin if fis.and_method == "min" else np.multiply
    or_func = np.fmax if fis.or_method == "max" else (lambda a, b: a + b - a * b)
    rules = []
    for r in fis.rules:
        expr = None
        for name, term, neg in r.antecedent:
            lit = variables[name][term]
            if neg:
                lit = ~lit
            expr = lit if expr is None else expr & lit if r.connective == "and" else expr | lit
        cons = tuple(variables[n][t] % float(r.weight) for n, t in r.consequent)
        rules.append(ctrl.Rule(expr, cons if len(cons) > 1 else cons[0], and_func=and_func, or_func=or_func))
    return ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules), cache=False)


class SkEmpty(Exception):
    """scikit-fuzzy found the output set empty (raised, or skipped the output)."""


def sk_eval(sim, fis: FIS, x) -> float:
    """Evaluate the scikit-fuzzy twin at one input point (first output)."""
    from skfuzzy.control.controlsystem import EmptyMembershipError
    from skfuzzy.defuzzify.exceptions import EmptyMembershipError as DefuzzEmpty

    for v, xv in zip(fis.inputs, x, strict=True):
        sim.input[v.name] = float(xv)
    try:
        sim.compute()
    except (EmptyMembershipError, DefuzzEmpty) as exc:
        raise SkEmpty from exc
    name = fis.outputs[0].name
    if name not in sim.output:
        raise SkEmpty
    return float(sim.output[name])


# --------------------------------------------------------------------------
# An independent exact oracle for piecewise-linear systems: the whole Mamdani
# chain in rational arithmetic.  Every kink of the aggregated set lies at an
# intersection of two of the lines that make it up (term pieces, clip levels,
# zero), so evaluating the set exactly at all such intersections and
# integrating linearly between them is exact.
from fractions import Fraction as Q  # noqa: E402


def _q_membership(term: Term, x: Q) -> Q:
    p = [Q(v) for v in term.params]
    if term.kind == "triangle":
        a, b, c = p
        if x == b:
            return Q(1)
        if x <= a or x >= c:
            return Q(0)
        return (x - a) / (b - a) if x < b else (c - x) / (c - b)
    if term.kind == "trapezoid":
        a, b, c, d = p
        y1 = Q(1) if x >= b else (Q(0) if x < a else (x - a) / (b - a))
        y2 = Q(1) if x <= c else (Q(0) if x > d else (d - x) / (d - c))
        return min(y1, y2)
    if term.kind == "piecewise_linear":
        xs, ys = p[0::2], p[1::2]
        if x < xs[0]:
            return ys[0]
        if x >= xs[-1]:
            return ys[-1]
        for j in range(1, len(xs)):
            if x < xs[j]:
                return ys[j - 1] + (ys[j] - ys[j - 1]) * (x - xs[j - 1]) / (xs[j] - xs[j - 1])
    raise ValueError(term.kind)


def _q_lines(term: Term, lo: Q, hi: Q) -> list[tuple[Q, Q]]:
    """(slope, intercept) of every linear piece of a term."""
    xs, ys = term.vertices()
    xs = [Q(v) for v in xs]
    ys = [Q(v) for v in ys]
    lines = [(Q(0), ys[0]), (Q(0), ys[-1])]
    for j in range(len(xs) - 1):
        if xs[j + 1] > xs[j]:
            m = (ys[j + 1] - ys[j]) / (xs[j + 1] - xs[j])
            lines.append((m, ys[j] - m * xs[j]))
    return lines


def exact_oracle(fis: FIS, x: list[float]):
    """Return (pieces, F) for the first output: pieces [(a, b, fa, fb)] in Fractions."""
    fire = []
    for r in fis.rules:
        vals = []
        for name, tname, neg in r.antecedent:
            v = next(v for v in fis.inputs if v.name == name)
            xv = min(max(Q(x[fis.input_index(name)]), Q(v.low)), Q(v.high))
            m = _q_membership(next(t for t in v.terms if t.name == tname), xv)
            vals.append(1 - m if neg else m)
        if r.connective == "and":
            acc = Q(1)
            for m in vals:
                acc = acc * m if fis.and_method == "prod" else min(acc, m)
        else:
            acc = Q(0)
            for m in vals:
                acc = acc + m - acc * m if fis.or_method == "probor" else max(acc, m)
        fire.append(acc * Q(r.weight))
    out = fis.outputs[0]
    lo, hi = Q(out.low), Q(out.high)
    shapes = []
    for r, w in zip(fis.rules, fire, strict=True):
        for name, tname in r.consequent:
            if name == out.name and w > 0:
                shapes.append((next(t for t in out.terms if t.name == tname), w))
    assert fis.aggregation == "max"

    def F(xq: Q) -> Q:
        best = Q(0)
        for t, w in shapes:
            m = _q_membership(t, xq)
            best = max(best, min(w, m) if fis.implication == "min" else w * m)
        return best

    lines = [(Q(0), Q(0))]
    for t, w in shapes:
        for m, c in _q_lines(t, lo, hi):
            lines.append((m * w, c * w) if fis.implication == "prod" else (m, c))
        lines.append((Q(0), w))
    pts = {lo, hi}
    for t, _ in shapes:
        pts.update(Q(v) for v in t.vertices()[0])
    for i in range(len(lines)):
        for j in range(i + 1, len(lines)):
            (m1, c1), (m2, c2) = lines[i], lines[j]
            if m1 != m2:
                pts.add((c2 - c1) / (m1 - m2))
    pts = sorted(p for p in pts if lo <= p <= hi)
    pieces = []
    for a, b in pairwise(pts):
        # one-sided values at the ends (vertical edges): evaluate just inside
        h = b - a
        f1 = F(a + h / 4)
        f2 = F(a + 3 * h / 4)
        pieces.append((a, b, f1 - (f2 - f1) / 2, f2 + (f2 - f1) / 2))
    return pieces, F


def exact_centroid(pieces) -> Q:
    area = sum((b - a) * (fa + fb) / 2 for a, b, fa, fb in pieces)
    mom = sum((b - a) * (fa * (2 * a + b) + fb * (a + 2 * b)) / 6 for a, b, fa, fb in pieces)
    return mom / area


def exact_bisector(pieces) -> float:
    import math

    area = sum((b - a) * (fa + fb) / 2 for a, b, fa, fb in pieces)
    half = area / 2
    cum = Q(0)
    for a, b, fa, fb in pieces:
        piece = (b - a) * (fa + fb) / 2
        if piece > 0 and cum + piece >= half:
            r = half - cum
            m = (fb - fa) / (b - a)
            if m == 0:
                return float(a + r / fa)
            # fa u + m u^2 / 2 = r
            u = (-float(fa) + math.sqrt(float(fa * fa + 2 * m * r))) / float(m)
            return float(a) + u
        cum += piece
    raise AssertionError("no bisector")


def exact_maxima(pieces) -> tuple[float, float, float]:
    """(SOM, LOM, MOM) with MOM the mean of the maximising set by its measure."""
    top = max(max(fa, fb) for _, _, fa, fb in pieces)
    pts = []
    plateau = []
    for a, b, fa, fb in pieces:
        if fa == top and fb == top:
            plateau.append((a, b))
        else:
            if fa == top:
                pts.append(a)
            if fb == top:
                pts.append(b)
    allx = pts + [a for a, _ in plateau] + [b for _, b in plateau]
    length = sum(b - a for a, b in plateau)
    if length > 0:
        mom = sum((a + b) / 2 * (b - a) for a, b in plateau) / length
    else:
        u = sorted(set(pts))
        mom = sum(u) / len(u)
    return float(min(allx)), float(max(allx)), float(mom)


def rule_strengths(fis, x, mu) -> list[float]:
    """Firing strength of every rule at input ``x`` (clipped to the input ranges).

    ``mu(term, value) -> float`` evaluates one membership: the tests pass either the
    package's own term or a formula written in the test, so the connectives here are the
    only shared part (min/prod AND, max/probor OR, NOT as ``1 - mu``, rule weights).
    """
    out = []
    for r in fis.rules:
        vals = []
        for name, tname, neg in r.antecedent:
            i = fis.input_index(name)
            v = fis.inputs[i]
            m = mu(v.terms[v.term_index(tname)], min(max(float(x[i]), v.low), v.high))
            vals.append(1.0 - m if neg else m)
        if r.connective == "and":
            acc = 1.0
            for m in vals:
                acc = acc * m if fis.and_method == "prod" else min(acc, m)
        else:
            acc = 0.0
            for m in vals:
                acc = acc + m - acc * m if fis.or_method == "probor" else max(acc, m)
        out.append(acc * r.weight)
    return out
