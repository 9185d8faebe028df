"""The Mamdani fuzzy inference system: variables, rules, operators, defuzzifier.

A :class:`FIS` is a frozen, validated description.  It evaluates itself three
ways that share one compiled system (:mod:`uvms.fuzzy.compiled`: the generated
code of ``uvms.fuzzy._codegen`` or the kernels of :mod:`uvms.fuzzy._kernel`):

- ``fis.evaluate(s, sdot)``: scalars give a float, arrays (broadcast) give an
  array; inputs are clipped to each input variable's range;
- ``fis.compile()``: a :class:`~uvms.fuzzy.compiled.CompiledFIS` whose ``fn`` a
  Numba loop calls as ``fn(data, x)`` without allocating;
- the batch path used by ``evaluate`` for arrays, a compiled loop whose memory
  grows with the number of points (times the number of rules inside the loop's
  scratch arrays, which are reused), never with the output resolution.

Operators (``and_method``, ``or_method``, ``implication``, ``aggregation``)
follow MATLAB's names: ``min``/``prod``, ``max``/``probor``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from uvms.errors import ConfigError
from uvms.fuzzy._kmf import AGGREGATIONS, AND_METHODS, DEFUZZIFIERS, IMPLICATIONS, MODES, NO_FIRE, OR_METHODS
from uvms.fuzzy.compiled import CompiledFIS, compile_fis, evaluate_fis
from uvms.fuzzy.terms import Term
from uvms.validation import check_real

__all__ = [
    "AGGREGATIONS",
    "AND_METHODS",
    "DEFUZZIFIERS",
    "FIS",
    "IMPLICATIONS",
    "MODES",
    "NO_FIRE",
    "N_SAMPLES_MAX",
    "OR_METHODS",
    "RANGE_MAX",
    "RANGE_MIN_WIDTH",
    "RANGE_MIN_REL_WIDTH",
    "Rule",
    "Variable",
    "as_variable",
]

#: Largest ``n_samples`` (and universe size): one ``matlab``-mode evaluation samples the
#: output this many times, so 10**6 keeps an evaluation below about a second.
N_SAMPLES_MAX = 1_000_000
#: Largest magnitude of a variable's range ends: the exact centroid integrates ``x * mu(x)``
#: and squares of positions must stay far from float64 overflow (1.8e308).
RANGE_MAX = 1e150
#: Smallest width of a variable's range: areas (width times membership) must stay far from
#: float64 underflow (2.2e-308).
RANGE_MIN_WIDTH = 1e-150
#: Smallest width relative to the range's largest end: below it float64 resolves the range
#: with fewer than about 7 significant digits.
RANGE_MIN_REL_WIDTH = 1e-9
_RANGE_ALLOWED = (
    f"finite low < high, |low|, |high| <= {RANGE_MAX:g}, high - low >= {RANGE_MIN_WIDTH:g} "
    f"and >= {RANGE_MIN_REL_WIDTH:g} * max(|low|, |high|)"
)


@dataclass(frozen=True)
class Variable:
    """A linguistic variable on a closed range.

    Parameters
    ----------
    name : str
        Identifier, e.g. ``"s"``.
    low, high : float
        The range; ``low < high``.  Inputs are clipped to it; an output's
        aggregated set is integrated over it.
    terms : tuple of Term
        Its terms, with distinct names.
    """

    name: str
    low: float
    high: float
    terms: tuple[Term, ...]

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.replace("_", "a").isalnum():
            raise ConfigError("variable.name", f"must be an identifier, got {self.name!r}")
        lo = check_real(f"{self.name}.range", self.low)
        hi = check_real(f"{self.name}.range", self.high)
        if not lo < hi:
            raise ConfigError(f"{self.name}.range", f"empty range [{lo:g}, {hi:g}]", "low < high")
        big = max(abs(lo), abs(hi))
        if big > RANGE_MAX:
            raise ConfigError(
                f"{self.name}.range", f"[{lo:g}, {hi:g}] is too large for float64 integration", _RANGE_ALLOWED
            )
        width = hi - lo
        if width < RANGE_MIN_WIDTH or width < RANGE_MIN_REL_WIDTH * big:
            raise ConfigError(
                f"{self.name}.range",
                f"[{lo:.17g}, {hi:.17g}] is too narrow for float64 integration",
                _RANGE_ALLOWED,
            )
        object.__setattr__(self, "low", lo)
        object.__setattr__(self, "high", hi)
        terms = tuple(self.terms)
        object.__setattr__(self, "terms", terms)
        if not terms:
            raise ConfigError(f"{self.name}.terms", "a variable needs at least one term")
        names = [t.name for t in terms]
        for n in names:
            if names.count(n) > 1:
                raise ConfigError(f"{self.name}.terms", f"duplicate term name {n!r}")

    def term_index(self, name: str) -> int:
        """Index of the term called ``name``; :class:`~uvms.errors.ConfigError` if there is none."""
        for i, t in enumerate(self.terms):
            if t.name == name:
                return i
        raise ConfigError(f"{self.name}", f"unknown term {name!r}", ", ".join(t.name for t in self.terms))


@dataclass(frozen=True)
class Rule:
    """One rule: ``if <antecedent> then <consequents> with <weight>``.

    Parameters
    ----------
    antecedent : tuple of (variable, term, negated)
        Input variable name, term name and whether the literal is negated
        (``not``: membership ``1 - mu``).  A variable appears at most once.
    connective : {"and", "or"}
        How the literals combine (one connective per rule, as in MATLAB).
    consequent : tuple of (variable, term)
        Output variable name and term name.
    weight : float
        In [0, 1]; multiplies the firing strength before implication.
    """

    antecedent: tuple[tuple[str, str, bool], ...]
    consequent: tuple[tuple[str, str], ...]
    connective: str = "and"
    weight: float = 1.0

    def __post_init__(self) -> None:
        ant = tuple((str(v), str(t), bool(n)) for v, t, n in self.antecedent)
        con = tuple((str(v), str(t)) for v, t in self.consequent)
        object.__setattr__(self, "antecedent", ant)
        object.__setattr__(self, "consequent", con)
        if not ant:
            raise ConfigError("rule.antecedent", "a rule needs at least one input literal")
        if not con:
            raise ConfigError("rule.consequent", "a rule needs at least one output")
        if self.connective not in ("and", "or"):
            raise ConfigError("rule.connective", f"got {self.connective!r}", "and, or")
        if len(ant) == 1:
            # one literal: the connective has no effect; normalise so files round-trip
            object.__setattr__(self, "connective", "and")
        w = check_real("rule.weight", self.weight)
        if not 0.0 <= w <= 1.0:
            raise ConfigError("rule.weight", f"out of range, got {w:g}", "[0, 1]")
        object.__setattr__(self, "weight", w)
        vs = [v for v, _, _ in ant]
        for v in vs:
            if vs.count(v) > 1:
                raise ConfigError("rule.antecedent", f"variable {v!r} appears twice in one rule")

    def text(self) -> str:
        """The rule in fuzzylite's syntax, e.g. ``if s is NB and sdot is N then k is B``."""
        lits = [f"{v} is {'not ' if n else ''}{t}" for v, t, n in self.antecedent]
        out = " and ".join(f"{v} is {t}" for v, t in self.consequent)
        s = f"if {f' {self.connective} '.join(lits)} then {out}"
        if self.weight != 1.0:
            s += f" with {self.weight!r}"
        return s


@dataclass(frozen=True)
class FIS:
    """A Mamdani fuzzy inference system.

    Parameters
    ----------
    inputs, outputs : tuple of Variable
    rules : tuple of Rule
    name : str
    and_method : {"min", "prod"}
        T-norm of ``and`` (Table 2 of the paper: ``min``).
    or_method : {"max", "probor"}
        S-norm of ``or``.
    implication : {"min", "prod"}
        How a rule's firing strength shapes its output term (paper: ``min``).
    aggregation : {"max", "probor"}
        How the implied sets of all rules combine (paper: ``max``).
    defuzzifier : {"centroid", "bisector", "mom", "som", "lom", "centre_average"}
        ``centre_average`` is the paper's Eq. 32 (``sum w_i c_i / sum w_i``
        with ``c_i`` the centre of rule i's output term; use it with
        ``and_method="prod"`` for the literal Eq. 32).
    mode : {"exact", "matlab", "skfuzzy"}
        ``exact``: integrals over the breakpoints of the aggregated set
        (analytic for piecewise-linear terms, adaptive Gauss-Kronrod to about
        1e-13 for curved ones).  ``matlab``: the aggregated set sampled at
        ``n_samples`` equally spaced points of the output range, as MATLAB's
        ``evalfis``.  ``skfuzzy``: scikit-fuzzy's ``ControlSystem`` algorithm on
        the sampled ``universes`` (input memberships interpolated on their
        universes, output universe refined with the cut points).
    n_samples : int
        Samples of the ``matlab`` mode and of default ``skfuzzy`` universes.
    universes : mapping of str to array, optional
        ``skfuzzy`` mode: the sampled universe of each variable (default:
        ``n_samples`` points over its range).  Stored as a sorted tuple of
        ``(name, samples)`` pairs; not written to files.
    no_fire : {"default", "hold", "raise"}
        What an output is when its aggregated set is empty (no rule fires):
        ``no_fire_value``, the previous output of this FIS object (or
        ``no_fire_value`` before the first one), or an error.
    no_fire_value : float, optional
        Default: the middle of the output range (MATLAB's choice).
    """

    inputs: tuple[Variable, ...]
    outputs: tuple[Variable, ...]
    rules: tuple[Rule, ...]
    name: str = "fis"
    and_method: str = "min"
    or_method: str = "max"
    implication: str = "min"
    aggregation: str = "max"
    defuzzifier: str = "centroid"
    mode: str = "exact"
    n_samples: int = 101
    universes: Mapping[str, Any] | tuple[tuple[str, Any], ...] | None = None
    no_fire: str = "default"
    no_fire_value: float | None = None
    _cache: dict[str, CompiledFIS] = field(
        default_factory=dict, init=False, repr=False, compare=False, hash=False
    )

    def __post_init__(self) -> None:
        object.__setattr__(self, "inputs", tuple(self.inputs))
        object.__setattr__(self, "outputs", tuple(self.outputs))
        object.__setattr__(self, "rules", tuple(self.rules))
        for fname, allowed in (
            ("and_method", AND_METHODS),
            ("or_method", OR_METHODS),
            ("implication", IMPLICATIONS),
            ("aggregation", AGGREGATIONS),
            ("defuzzifier", DEFUZZIFIERS),
            ("mode", MODES),
            ("no_fire", NO_FIRE),
        ):
            if getattr(self, fname) not in allowed:
                raise ConfigError(f"fis.{fname}", f"got {getattr(self, fname)!r}", ", ".join(allowed))
        if not self.inputs:
            raise ConfigError("fis.inputs", "needs at least one input variable")
        if not self.outputs:
            raise ConfigError("fis.outputs", "needs at least one output variable")
        if not self.rules:
            raise ConfigError("fis.rules", "needs at least one rule")
        names = [v.name for v in self.inputs + self.outputs]
        for n in names:
            if names.count(n) > 1:
                raise ConfigError("fis.variables", f"duplicate variable name {n!r}")
        if (
            isinstance(self.n_samples, bool)
            or not isinstance(self.n_samples, (int, np.integer))
            or not 2 <= self.n_samples <= N_SAMPLES_MAX
        ):
            raise ConfigError("fis.n_samples", f"got {_short(self.n_samples)}", f"integer 2..{N_SAMPLES_MAX}")
        object.__setattr__(self, "n_samples", int(self.n_samples))
        if self.no_fire_value is not None:
            object.__setattr__(self, "no_fire_value", check_real("fis.no_fire_value", self.no_fire_value))
        for i, r in enumerate(self.rules):
            self.resolve_rule(i, r)
        for o in self.outputs:
            kinds = {t.kind for t in o.terms}
            if "singleton" in kinds and kinds != {"singleton"}:
                raise ConfigError(f"{o.name}.terms", "mixes singleton and continuous output terms")
            if kinds == {"singleton"}:
                if self.mode != "exact":
                    raise ConfigError("fis.mode", "singleton outputs need mode 'exact'")
                if self.defuzzifier == "bisector":
                    raise ConfigError("fis.defuzzifier", "bisector is undefined for singleton outputs")
        if self.mode == "skfuzzy" and self.implication != "min":
            raise ConfigError("fis.implication", "scikit-fuzzy mode implies with min only", "min")
        if self.defuzzifier == "centre_average":
            for o in self.outputs:
                for t in o.terms:
                    if t.kind == "sigmoid":
                        raise ConfigError(f"{o.name}.{t.name}", "a sigmoid has no centre for centre_average")
        if self.universes is not None:
            # stored as a tuple of (name, samples) so that FIS objects compare and hash
            items = self.universes.items() if isinstance(self.universes, Mapping) else self.universes
            frozen = []
            for name, values in items:
                if name not in names:
                    raise ConfigError("fis.universes", f"unknown variable {name!r}", ", ".join(names))
                arr = np.asarray(values, dtype=np.float64).ravel()
                if (
                    arr.size < 2
                    or arr.size > N_SAMPLES_MAX
                    or not np.all(np.isfinite(arr))
                    or np.any(np.diff(arr) <= 0)
                ):
                    raise ConfigError(
                        f"fis.universes.{name}", "must be 2 to 10**6 finite, strictly increasing values"
                    )
                frozen.append((str(name), tuple(float(v) for v in arr)))
            object.__setattr__(self, "universes", tuple(sorted(frozen)))

    def __getstate__(self) -> dict[str, Any]:
        # the compiled kernel (scratch, held state) is not part of the description:
        # a pickle holds the description only
        state = dict(self.__dict__)
        state["_cache"] = {}
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)

    # --------------------------------------------------------------- queries
    def input_index(self, name: str) -> int:
        """Index of input ``name``."""
        for i, v in enumerate(self.inputs):
            if v.name == name:
                return i
        raise ConfigError("rule", f"unknown input variable {name!r}", ", ".join(v.name for v in self.inputs))

    def output_index(self, name: str) -> int:
        """Index of output ``name``."""
        for i, v in enumerate(self.outputs):
            if v.name == name:
                return i
        raise ConfigError(
            "rule", f"unknown output variable {name!r}", ", ".join(v.name for v in self.outputs)
        )

    def resolve_rule(self, i: int, r: Rule) -> tuple[list[tuple[int, int, bool]], list[tuple[int, int]]]:
        """Indices ``([(input, term, negated)], [(output, term)])`` of rule ``i``."""
        try:
            ant = []
            for v, t, n in r.antecedent:
                vi = self.input_index(v)
                ant.append((vi, self.inputs[vi].term_index(t), n))
            con = []
            for v, t in r.consequent:
                oi = self.output_index(v)
                con.append((oi, self.outputs[oi].term_index(t)))
        except ConfigError as exc:
            raise ConfigError(f"rules[{i}] ({r.text()})", exc.problem, exc.allowed) from None
        outs = [o for o, _ in con]
        if len(set(outs)) != len(outs):
            raise ConfigError(f"rules[{i}]", "names an output twice")
        return ant, con

    def replace(self, **changes: Any) -> FIS:
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)

    # ------------------------------------------------------------ evaluation
    def compile(self) -> CompiledFIS:
        """Build (once per FIS object) the compiled evaluator.

        Returns
        -------
        uvms.fuzzy.compiled.CompiledFIS
            ``fn(data, x) -> float`` (first output) and ``data``.
        """
        if "compiled" not in self._cache:
            self._cache["compiled"] = compile_fis(self)
        return self._cache["compiled"]

    def evaluate(self, *args: Any, output: str | int | None = None, **kwargs: Any) -> Any:
        """Evaluate the system.

        Parameters
        ----------
        *args, **kwargs : float or array_like
            One value (or array) per input, positionally in input order or by
            name; arrays broadcast against each other.  Values are clipped to
            each input's range.
        output : str or int, optional
            Which output to return; default the first if there is one output,
            else a dict of all outputs.

        Returns
        -------
        float, ndarray or dict
        """
        return evaluate_fis(self, args, kwargs, output)

    def reset(self) -> None:
        """Forget the value held by the ``hold`` no-fire policy."""
        if "compiled" in self._cache:
            self._cache["compiled"].reset()


def _short(value: object, limit: int = 40) -> str:
    """``repr(value)`` cut to ``limit`` characters (a file may hold a number with thousands of digits)."""
    try:
        text = repr(value)
    except ValueError:  # an int too long for str() conversion
        text = f"<integer of about {int(value).bit_length() * 0.30103:.0f} digits>"  # type: ignore[call-overload]
    return text if len(text) <= limit else text[: limit - 3] + "..."


def as_variable(
    name: str, low: float, high: float, terms: Sequence[tuple[str, str, Sequence[float]]]
) -> Variable:
    """Build a :class:`Variable` from plain tuples.

    Parameters
    ----------
    name : str
        Variable name.
    low, high : float
        Its range.
    terms : sequence of (name, kind, params)
        E.g. ``[("NB", "trapezoid", (-1, -1, -0.6, -0.3)), ...]``.

    Returns
    -------
    Variable
    """
    return Variable(name, low, high, tuple(Term(n, k, tuple(p)) for n, k, p in terms))
