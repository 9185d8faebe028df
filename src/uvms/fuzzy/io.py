"""Reading and writing MATLAB ``.fis`` and fuzzylite ``.fll`` files.

Both writers emit numbers with :func:`repr` (shortest text that reads back to
the same float), so ``load_fis(save_fis(fis))`` gives an equal :class:`FIS`.

Extensions (documented in docs/fuzzy.md, ignored or unknown to the original tools):

- ``.fis``: the MF types ``singletonmf [c]`` and ``pwlmf [x1 y1 x2 y2 ...]``,
  ``DefuzzMethod='centre_average'``, and ``[System]`` keys ``UVMSMode``,
  ``UVMSSamples``, ``UVMSNoFire``, ``UVMSNoFireValue`` written only when they
  differ from the defaults (so the paper's file is plain MATLAB).
- ``.fll``: the term ``Singleton c`` and a comment ``# uvms: mode=... no_fire=...``
  (fuzzylite skips comments).  The no-fire policy also maps onto fuzzylite's
  ``default:`` (value, ``nan`` for ``raise``) and ``lock-previous:`` (``hold``).

Every problem in a file raises :class:`uvms.errors.FileFormatError` with the
line number.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Mapping, Sequence
from importlib import resources
from pathlib import Path
from typing import Any

from uvms.errors import ConfigError, FileFormatError
from uvms.fileio import write_text_atomic
from uvms.fuzzy.model import FIS, MODES, N_SAMPLES_MAX, NO_FIRE, Rule, Variable
from uvms.fuzzy.terms import Term
from uvms.validation import decode_utf8

# ----------------------------------------------------------------- mappings
# MATLAB name -> (our kind, where each MATLAB parameter goes): MATLAB's parameter i is our
# parameter order[i].  The reader and the writer both use this one map; a permutation that
# is not its own inverse (gbellmf's) is where a wrong reading would hide.
_MATLAB_MF = {
    "trimf": ("triangle", (0, 1, 2)),
    "trapmf": ("trapezoid", (0, 1, 2, 3)),
    "gaussmf": ("gaussian", (1, 0)),  # [sigma c] -> (mean, sigma)
    "gauss2mf": ("gaussian2", (1, 0, 3, 2)),  # [s1 c1 s2 c2] -> (m1, s1, m2, s2)
    # [a b c] = (width, slope, centre), mu = 1 / (1 + |(x - c)/a|^(2b)) -> (centre, width, slope)
    "gbellmf": ("bell", (1, 2, 0)),
    "sigmf": ("sigmoid", (1, 0)),  # [a c] -> (center, slope)
    "singletonmf": ("singleton", (0,)),
}
_KIND_TO_MATLAB = {v[0]: (k, v[1]) for k, v in _MATLAB_MF.items()}

_FLL_TERM = {
    "Triangle": "triangle",
    "Trapezoid": "trapezoid",
    "Gaussian": "gaussian",
    "GaussianProduct": "gaussian2",
    "Bell": "bell",
    "Sigmoid": "sigmoid",
    "Singleton": "singleton",
    "Discrete": "piecewise_linear",
}
_KIND_TO_FLL = {v: k for k, v in _FLL_TERM.items()}
_FLL_TNORM = {"Minimum": "min", "AlgebraicProduct": "prod"}
_FLL_SNORM = {"Maximum": "max", "AlgebraicSum": "probor"}
_FLL_DEFUZZ = {
    "Centroid": "centroid",
    "Bisector": "bisector",
    "MeanOfMaximum": "mom",
    "SmallestOfMaximum": "som",
    "LargestOfMaximum": "lom",
    "CentreAverage": "centre_average",
}
_FIS_DEFAULTS = {"mode": "exact", "n_samples": 101, "no_fire": "default", "no_fire_value": None}


def _num(v: float) -> str:
    if math.isnan(v):
        return "nan"
    if v == int(v) and abs(v) < 1e15 and not (v == 0 and math.copysign(1.0, v) < 0):
        return str(int(v))
    return repr(float(v))


# ----------------------------------------------------------------- public API
def load_fis(path_or_name: str | os.PathLike[str], **options: Any) -> FIS:
    """Load a FIS.

    Parameters
    ----------
    path_or_name : str or path
        ``"paper"`` (the shipped ``paper.fis``), or a path ending in ``.fis`` or ``.fll``.
    **options
        FIS options that override the file's (e.g. ``mode="matlab"``).

    Returns
    -------
    FIS
    """
    if str(path_or_name) == "paper":
        text = resources.files("uvms.fuzzy").joinpath("data/paper.fis").read_text(encoding="utf-8")
        fis = parse_fis(text, "paper.fis")
    else:
        path = Path(path_or_name)
        if not str(path_or_name):
            raise ConfigError("fis file", "empty path", "'paper' or a .fis/.fll path")
        if not path.is_file():
            raise ConfigError("fis file", f"no such file {str(path)!r}", "'paper' or a .fis/.fll path")
        suffix = path.suffix.lower()
        if suffix not in (".fis", ".fll"):
            raise ConfigError("fis file", f"unknown extension {suffix!r}", ".fis, .fll")
        shown = str(path) if str(path).isprintable() else repr(str(path))
        text = read_text_file(path, shown)
        fis = parse_fis(text, shown) if suffix == ".fis" else parse_fll(text, shown)
    return fis.replace(**options) if options else fis


def read_text_file(path: str | os.PathLike[str], shown: str | None = None) -> str:
    """The UTF-8 text of ``path`` (a leading byte-order mark is dropped).

    Raises
    ------
    FileFormatError
        If the file is not UTF-8 (with the line of the first bad byte).
    ConfigError
        If it cannot be read.
    """
    shown = str(path) if shown is None else shown
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise ConfigError("fis file", f"cannot read {shown!r}: {exc.strerror or exc}") from None
    return decode_utf8(data, shown, "; save the file as UTF-8", bom=True)


def _show(text: str, limit: int = 60) -> str:
    """``repr(text)`` cut to ``limit`` characters, for echoing file text in a one-line error."""
    r = repr(text)
    return r if len(r) <= limit else r[: limit - 4] + "...'"


def save_fis(fis: FIS, path: str | os.PathLike[str]) -> Path:
    """Write ``fis`` as ``.fis`` or ``.fll`` (by extension), atomically.

    Parameters
    ----------
    fis : FIS
        The system.
    path : str or path
        Destination; its extension picks the format.

    Returns
    -------
    pathlib.Path
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".fis":
        text = to_fis_text(fis)
    elif suffix == ".fll":
        text = to_fll_text(fis)
    else:
        raise ConfigError("output file", f"unknown extension {suffix!r}", ".fis, .fll")
    write_text_atomic(path, text)
    return path


# ----------------------------------------------------------------- MATLAB .fis
def to_fis_text(fis: FIS) -> str:
    """The MATLAB ``.fis`` text of ``fis``."""
    out = [
        "[System]",
        f"Name='{fis.name}'",
        "Type='mamdani'",
        "Version=2.0",
        f"NumInputs={len(fis.inputs)}",
        f"NumOutputs={len(fis.outputs)}",
        f"NumRules={len(fis.rules)}",
        f"AndMethod='{fis.and_method}'",
        f"OrMethod='{fis.or_method}'",
        f"ImpMethod='{fis.implication}'",
        f"AggMethod='{fis.aggregation}'",
        f"DefuzzMethod='{fis.defuzzifier}'",
    ]
    if fis.mode != "exact":
        out.append(f"UVMSMode='{fis.mode}'")
    if fis.n_samples != 101:
        out.append(f"UVMSSamples={fis.n_samples}")
    if fis.no_fire != "default":
        out.append(f"UVMSNoFire='{fis.no_fire}'")
    if fis.no_fire_value is not None:
        out.append(f"UVMSNoFireValue={_num(fis.no_fire_value)}")
    for section, variables in (("Input", fis.inputs), ("Output", fis.outputs)):
        for i, v in enumerate(variables, 1):
            out += [
                "",
                f"[{section}{i}]",
                f"Name='{v.name}'",
                f"Range=[{_num(v.low)} {_num(v.high)}]",
                f"NumMFs={len(v.terms)}",
            ]
            for j, t in enumerate(v.terms, 1):
                params: Sequence[float]
                if t.kind == "piecewise_linear":
                    mname, params = "pwlmf", t.params
                else:
                    mname, order = _KIND_TO_MATLAB[t.kind]
                    reordered = [0.0] * len(order)
                    for src, dst in enumerate(order):
                        reordered[src] = t.params[dst]
                    params = reordered
                out.append(f"MF{j}='{t.name}':'{mname}',[{' '.join(_num(p) for p in params)}]")
    out += ["", "[Rules]"]
    for i, r in enumerate(fis.rules):
        ant, con = fis.resolve_rule(i, r)
        ins = [0] * len(fis.inputs)
        for vi, ti, neg in ant:
            ins[vi] = -(ti + 1) if neg else ti + 1
        outs = [0] * len(fis.outputs)
        for oi, ti in con:
            outs[oi] = ti + 1
        conn = 1 if r.connective == "and" else 2
        out.append(f"{' '.join(map(str, ins))}, {' '.join(map(str, outs))} ({_num(r.weight)}) : {conn}")
    return "\n".join(out) + "\n"


_KV = re.compile(r"^\s*([A-Za-z][A-Za-z0-9]*)\s*=\s*(.*?)\s*$")
_MF = re.compile(r"^MF(\d+)\s*=\s*'([^']*)'\s*:\s*'([^']*)'\s*,\s*\[([^\]]*)\]\s*$")
_RULE = re.compile(r"^([-\d\s.]+),([-\d\s.]+)\(\s*([^)]*)\)\s*:\s*(\d+)\s*$")


def _unquote(v: str, path: str, line: int) -> str:
    if len(v) >= 2 and v[0] == v[-1] == "'":
        return v[1:-1]
    raise FileFormatError(path, line, f"expected a quoted string, got {_show(v)}")


def _numbers(text: str, path: str, line: int, what: str) -> list[float]:
    try:
        return [float(p) for p in text.replace(",", " ").split()]
    except ValueError:
        raise FileFormatError(path, line, f"{what}: not a list of numbers: {_show(text)}") from None


def _one_number(text: str, path: str, line: int, what: str, allow_nan: bool = False) -> float:
    """Exactly one finite number (or ``nan`` if ``allow_nan``)."""
    vals = _numbers(text, path, line, what)
    if len(vals) != 1:
        got = "nothing" if not vals else f"{len(vals)} numbers"
        raise FileFormatError(path, line, f"{what}: expected one number, got {got}")
    x = vals[0]
    if math.isinf(x) or (math.isnan(x) and not allow_nan):
        raise FileFormatError(path, line, f"{what}: must be finite, got {_show(text.strip())}")
    return x


#: Largest integer text read from a file (more digits is never a valid count or index).
_MAX_INT_DIGITS = 18


def _int(v: str, path: str, line: int, key: str) -> int:
    t = v.strip()
    if not re.fullmatch(rf"[+-]?[0-9]{{1,{_MAX_INT_DIGITS}}}", t):
        if re.fullmatch(r"[+-]?[0-9]+", t):
            raise FileFormatError(
                path, line, f"{key}: integer with {len(t.lstrip('+-'))} digits is out of range"
            )
        raise FileFormatError(path, line, f"{key}: expected an integer, got {_show(v)}")
    return int(t)


def _is_number(digits: str, expected: int) -> bool:
    """``digits`` (from a ``\\d+`` match) is the decimal text of ``expected``."""
    return digits.isascii() and len(digits) <= _MAX_INT_DIGITS and int(digits) == expected


def _n_samples(v: str, path: str, line: int, key: str) -> int:
    n = _int(v, path, line, key)
    if not 2 <= n <= N_SAMPLES_MAX:
        raise FileFormatError(path, line, f"{key}: {n} samples (allowed: 2..{N_SAMPLES_MAX})")
    return n


def parse_fis(text: str, path: str = "<string>") -> FIS:
    """Parse MATLAB ``.fis`` text (Mamdani systems)."""
    sections: list[tuple[str, int, list[tuple[int, str]]]] = []
    for no, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        if not line or line.startswith("%") or line.startswith("#"):
            continue
        m = re.fullmatch(r"\[(\w+)\]", line)
        if m:
            sections.append((m.group(1), no, []))
            continue
        if not sections:
            raise FileFormatError(path, no, f"text before the first [section]: {_show(line)}")
        sections[-1][2].append((no, line))
    if not sections or sections[0][0] != "System":
        raise FileFormatError(path, 1, "a .fis file starts with [System]")
    system: dict[str, tuple[int, str]] = {}
    for no, line in sections[0][2]:
        m = _KV.match(line)
        if not m:
            raise FileFormatError(path, no, f"expected Key=value, got {_show(line)}")
        system[m.group(1)] = (no, m.group(2))

    def sys_get(key: str, default: str | None = None) -> tuple[int, str]:
        if key in system:
            return system[key]
        if default is None:
            raise FileFormatError(path, sections[0][1], f"[System] lacks {key}")
        return sections[0][1], default

    no, typ = sys_get("Type", "'mamdani'")
    if _unquote(typ, path, no).lower() != "mamdani":
        raise FileFormatError(path, no, f"only Mamdani systems are supported, got Type={_show(typ)}")
    opts: dict[str, Any] = {}
    no, v = sys_get("Name", "'fis'")
    opts["name"] = _unquote(v, path, no)
    for key, field in (
        ("AndMethod", "and_method"),
        ("OrMethod", "or_method"),
        ("ImpMethod", "implication"),
        ("AggMethod", "aggregation"),
        ("DefuzzMethod", "defuzzifier"),
        ("UVMSMode", "mode"),
        ("UVMSNoFire", "no_fire"),
    ):
        if key in system:
            no, v = system[key]
            opts[field] = _unquote(v, path, no)
    if "UVMSSamples" in system:
        no, v = system["UVMSSamples"]
        opts["n_samples"] = _n_samples(v, path, no, "UVMSSamples")
    if "UVMSNoFireValue" in system:
        no, v = system["UVMSNoFireValue"]
        opts["no_fire_value"] = _one_number(v, path, no, "UVMSNoFireValue")
    n_in = _int(sys_get("NumInputs")[1], path, sys_get("NumInputs")[0], "NumInputs")
    n_out = _int(sys_get("NumOutputs")[1], path, sys_get("NumOutputs")[0], "NumOutputs")
    n_rules = _int(sys_get("NumRules", "-1")[1], path, sys_get("NumRules", "-1")[0], "NumRules")

    inputs: list[Variable] = []
    outputs: list[Variable] = []
    rule_lines: list[tuple[int, str]] = []
    rules_no = None
    for name, sec_no, lines in sections[1:]:
        m = re.fullmatch(r"(Input|Output)(\d+)", name)
        if m:
            target = inputs if m.group(1) == "Input" else outputs
            if not _is_number(m.group(2), len(target) + 1):
                raise FileFormatError(
                    path,
                    sec_no,
                    f"[{_show(name)[1:-1]}] out of order (expected {m.group(1)}{len(target) + 1})",
                )
            target.append(_fis_variable(lines, path, sec_no))
        elif name == "Rules":
            rule_lines = lines
            rules_no = sec_no
        else:
            raise FileFormatError(
                path,
                sec_no,
                f"unknown section [{_show(name)[1:-1]}] (allowed: System, InputN, OutputN, Rules)",
            )
    if len(inputs) != n_in:
        raise FileFormatError(
            path, system["NumInputs"][0], f"NumInputs={n_in} but {len(inputs)} [Input] sections"
        )
    if len(outputs) != n_out:
        raise FileFormatError(
            path, system["NumOutputs"][0], f"NumOutputs={n_out} but {len(outputs)} [Output] sections"
        )
    if rules_no is None:
        raise FileFormatError(path, len(text.splitlines()), "no [Rules] section")
    rules = []
    for no, line in rule_lines:
        rules.append(_fis_rule(line, no, path, inputs, outputs))
    if n_rules >= 0 and n_rules != len(rules):
        raise FileFormatError(path, system["NumRules"][0], f"NumRules={n_rules} but {len(rules)} rules")
    try:
        return FIS(inputs=tuple(inputs), outputs=tuple(outputs), rules=tuple(rules), **opts)
    except ConfigError as exc:
        raise FileFormatError(path, sections[0][1], str(exc)) from None


def _fis_variable(lines: list[tuple[int, str]], path: str, sec_no: int) -> Variable:
    name = None
    rng = None
    num_mfs = None
    terms: list[Term] = []
    for no, line in lines:
        mm = _MF.match(line)
        if mm:
            idx, tname, mtype, ptxt = mm.groups()
            if not _is_number(idx, len(terms) + 1):
                raise FileFormatError(
                    path, no, f"MF{_show(idx)[1:-1]} out of order (expected MF{len(terms) + 1})"
                )
            params = _numbers(ptxt, path, no, f"MF{idx}")
            if mtype == "pwlmf":
                kind, ours = "piecewise_linear", tuple(params)
            elif mtype in _MATLAB_MF:
                kind, order = _MATLAB_MF[mtype]
                if len(params) != len(order):
                    raise FileFormatError(
                        path, no, f"{mtype} needs {len(order)} parameters, got {len(params)}"
                    )
                ours_l = [0.0] * len(order)
                for src, dst in enumerate(order):
                    ours_l[dst] = params[src]
                ours = tuple(ours_l)
            else:
                raise FileFormatError(
                    path,
                    no,
                    f"unknown membership function type {_show(mtype)} "
                    f"(allowed: {', '.join(list(_MATLAB_MF) + ['pwlmf'])})",
                )
            try:
                terms.append(Term(tname, kind, ours))
            except ConfigError as exc:
                raise FileFormatError(path, no, str(exc)) from None
            continue
        m = _KV.match(line)
        if not m:
            raise FileFormatError(
                path, no, f"expected Key=value or MFn='name':'type',[params], got {_show(line)}"
            )
        key, v = m.groups()
        if key == "Name":
            name = (no, _unquote(v, path, no))
        elif key == "Range":
            vals = _numbers(v.strip("[]"), path, no, "Range")
            if len(vals) != 2:
                raise FileFormatError(path, no, f"Range needs 2 numbers, got {len(vals)}")
            rng = (no, vals)
        elif key == "NumMFs":
            num_mfs = (no, _int(v, path, no, "NumMFs"))
        else:
            raise FileFormatError(
                path,
                no,
                f"unknown key {_show(key)} in a variable section (allowed: Name, Range, NumMFs, MFn)",
            )
    if name is None or rng is None:
        raise FileFormatError(path, sec_no, "variable section needs Name and Range")
    if num_mfs is not None and num_mfs[1] != len(terms):
        raise FileFormatError(path, num_mfs[0], f"NumMFs={num_mfs[1]} but {len(terms)} MF lines")
    try:
        return Variable(name[1], rng[1][0], rng[1][1], tuple(terms))
    except ConfigError as exc:
        raise FileFormatError(path, rng[0], str(exc)) from None


def _fis_rule(line: str, no: int, path: str, inputs: list[Variable], outputs: list[Variable]) -> Rule:
    m = _RULE.match(line)
    if not m:
        raise FileFormatError(path, no, f"expected 'in1 in2 ..., out1 ... (weight) : 1|2', got {_show(line)}")
    ins_txt = m.group(1).split()
    outs_txt = m.group(2).split()
    ins = _numbers(m.group(1), path, no, "rule inputs")
    outs = _numbers(m.group(2), path, no, "rule outputs")
    weight = _numbers(m.group(3), path, no, "rule weight")
    if len(ins) != len(inputs):
        raise FileFormatError(
            path, no, f"rule has {len(ins)} input entries, the system has {len(inputs)} inputs"
        )
    if len(outs) != len(outputs):
        raise FileFormatError(
            path, no, f"rule has {len(outs)} output entries, the system has {len(outputs)} outputs"
        )
    if not _is_number(m.group(4), 1) and not _is_number(m.group(4), 2):
        raise FileFormatError(path, no, f"connective must be 1 (and) or 2 (or), got {_show(m.group(4))}")
    conn = int(m.group(4))
    if len(weight) != 1:
        raise FileFormatError(path, no, "rule weight must be one number")

    def index(idx: float) -> int | None:
        # a whole number within the term count (float text such as "2.0" is accepted)
        if abs(idx) <= 1e9 and idx == int(idx):  # False for nan and inf
            return int(idx)
        return None

    ant = []
    for v, idx, txt in zip(inputs, ins, ins_txt, strict=True):
        k = index(idx)
        if k is None or abs(k) > len(v.terms):
            raise FileFormatError(
                path,
                no,
                f"input {v.name!r} has no MF {_show(txt)[1:-1]} (allowed: -{len(v.terms)}..{len(v.terms)})",
            )
        if k:
            ant.append((v.name, v.terms[abs(k) - 1].name, k < 0))
    con = []
    for v, idx, txt in zip(outputs, outs, outs_txt, strict=True):
        k = index(idx)
        if k is None or k < 0 or k > len(v.terms):
            raise FileFormatError(
                path, no, f"output {v.name!r} has no MF {_show(txt)[1:-1]} (allowed: 0..{len(v.terms)})"
            )
        if k:
            con.append((v.name, v.terms[k - 1].name))
    try:
        return Rule(tuple(ant), tuple(con), "and" if conn == 1 else "or", weight[0])
    except ConfigError as exc:
        raise FileFormatError(path, no, str(exc)) from None


# ----------------------------------------------------------------- fuzzylite .fll
def to_fll_text(fis: FIS) -> str:
    """The fuzzylite FLL text of ``fis``."""
    inv = {v: k for k, v in _FLL_TNORM.items()}
    sinv = {v: k for k, v in _FLL_SNORM.items()}
    dinv = {v: k for k, v in _FLL_DEFUZZ.items()}
    out = [f"Engine: {fis.name}"]
    extra = {k: getattr(fis, k) for k in _FIS_DEFAULTS if getattr(fis, k) != _FIS_DEFAULTS[k]}
    if extra:
        out.append(
            "# uvms: "
            + " ".join(f"{k}={v if not isinstance(v, float) else _num(v)}" for k, v in extra.items())
        )

    def terms(v: Variable) -> list[str]:
        return [
            f"  term: {t.name} {_KIND_TO_FLL[t.kind]} {' '.join(_num(p) for p in t.params)}" for t in v.terms
        ]

    for v in fis.inputs:
        out += [
            f"InputVariable: {v.name}",
            "  enabled: true",
            f"  range: {_num(v.low)} {_num(v.high)}",
            "  lock-range: false",
        ] + terms(v)
    for v in fis.outputs:
        if fis.no_fire == "raise":
            default = "nan"
        else:
            default = _num(0.5 * (v.low + v.high) if fis.no_fire_value is None else fis.no_fire_value)
        out += [
            f"OutputVariable: {v.name}",
            "  enabled: true",
            f"  range: {_num(v.low)} {_num(v.high)}",
            "  lock-range: false",
            f"  aggregation: {sinv[fis.aggregation]}",
            f"  defuzzifier: {dinv[fis.defuzzifier]} {fis.n_samples}",
            f"  default: {default}",
            f"  lock-previous: {'true' if fis.no_fire == 'hold' else 'false'}",
        ] + terms(v)
    out += [
        "RuleBlock: rules",
        "  enabled: true",
        f"  conjunction: {inv[fis.and_method]}",
        f"  disjunction: {sinv[fis.or_method]}",
        f"  implication: {inv[fis.implication]}",
        "  activation: General",
    ]
    out += [f"  rule: {r.text()}" for r in fis.rules]
    return "\n".join(out) + "\n"


_RULE_LIT = re.compile(r"^(\w+)\s+is\s+(not\s+)?(\w+)$")


def _parse_rule_text(
    text: str, no: int, path: str, ins: dict[str, Variable], outs: dict[str, Variable]
) -> Rule:
    t = text.strip()
    weight = 1.0
    m = re.match(r"^(.*)\swith\s+(\S+)$", t)
    if m:
        t = m.group(1).strip()
        try:
            weight = float(m.group(2))
        except ValueError:
            raise FileFormatError(path, no, f"rule weight {_show(m.group(2))} is not a number") from None
    m = re.match(r"^if\s+(.*?)\s+then\s+(.*)$", t)
    if not m:
        raise FileFormatError(path, no, f"expected 'if ... then ...', got {_show(text)}")
    lhs, rhs = m.groups()
    if "(" in lhs or ")" in lhs:
        raise FileFormatError(path, no, "parenthesised rule antecedents are not supported")
    words = re.split(r"\s+(and|or)\s+", lhs)
    lits, conns = words[0::2], set(words[1::2])
    if len(conns) > 1:
        raise FileFormatError(
            path, no, "a rule mixing 'and' and 'or' is not supported (one connective per rule)"
        )
    ant = []
    for lit in lits:
        mm = _RULE_LIT.match(lit.strip())
        if not mm:
            raise FileFormatError(
                path,
                no,
                f"cannot read {_show(lit)} (expected 'variable is [not] term'; hedges are unsupported)",
            )
        var, neg, term = mm.groups()
        if var not in ins:
            raise FileFormatError(
                path, no, f"rule names unknown input variable {var!r} (allowed: {', '.join(ins)})"
            )
        if term not in [x.name for x in ins[var].terms]:
            raise FileFormatError(
                path,
                no,
                f"input {var!r} has no term {term!r} (allowed: {', '.join(x.name for x in ins[var].terms)})",
            )
        ant.append((var, term, bool(neg)))
    con = []
    for part in re.split(r"\s+and\s+", rhs):
        mm = _RULE_LIT.match(part.strip())
        if not mm or mm.group(2):
            raise FileFormatError(
                path, no, f"cannot read consequent {_show(part)} (expected 'variable is term')"
            )
        var, _, term = mm.groups()
        if var not in outs:
            raise FileFormatError(
                path, no, f"rule names unknown output variable {var!r} (allowed: {', '.join(outs)})"
            )
        if term not in [x.name for x in outs[var].terms]:
            raise FileFormatError(
                path,
                no,
                f"output {var!r} has no term {term!r} "
                f"(allowed: {', '.join(x.name for x in outs[var].terms)})",
            )
        con.append((var, term))
    try:
        return Rule(tuple(ant), tuple(con), conns.pop() if conns else "and", weight)
    except ConfigError as exc:
        raise FileFormatError(path, no, str(exc)) from None


def _check_absent_operators(
    absent: Mapping[str, tuple[str, int]], rules: Sequence[Rule], lines: Sequence[int], path: str
) -> None:
    """Refuse an operator given as ``none`` that a rule needs, naming that rule's line."""
    concluded: dict[str, int] = {}
    for rule, no in zip(rules, lines, strict=True):
        text = f"rule {_show(_rule_text(rule), 80)}"
        for field, connective in (("and_method", "and"), ("or_method", "or")):
            if field in absent and rule.connective == connective and len(rule.antecedent) > 1:
                key, at = absent[field]
                raise FileFormatError(path, no, f"{text} needs the {key}, which line {at} sets to none")
        if "implication" in absent:
            key, at = absent["implication"]
            raise FileFormatError(path, no, f"{text} needs the {key}, which line {at} sets to none")
        for var, _term in rule.consequent:
            concluded[var] = concluded.get(var, 0) + 1
            if "aggregation" in absent and concluded[var] == 2:
                key, at = absent["aggregation"]
                raise FileFormatError(
                    path,
                    no,
                    f"{text} is the second on {var!r}: it needs the {key}, which line {at} sets to none",
                )


def _rule_text(rule: Rule) -> str:
    ant = f" {rule.connective} ".join(f"{v} is {'not ' if neg else ''}{t}" for v, t, neg in rule.antecedent)
    return f"if {ant} then " + " and ".join(f"{v} is {t}" for v, t in rule.consequent)


def parse_fll(text: str, path: str = "<string>") -> FIS:
    """Parse fuzzylite FLL text (Mamdani rule blocks, the terms of :data:`_FLL_TERM`)."""
    opts: dict[str, Any] = {}
    block: dict[str, Any] | None = None
    inputs: list[dict[str, Any]] = []
    outputs: list[dict[str, Any]] = []
    blocks: list[dict[str, Any]] = []
    rule_lines: list[tuple[int, str]] = []
    current: dict[str, Any] | None = None
    last_line = 1
    for no, raw in enumerate(text.splitlines(), 1):
        last_line = no
        line = raw.strip()
        if line.startswith("# uvms:"):
            for item in line[len("# uvms:") :].split():
                k, _, v = item.partition("=")
                if k == "n_samples":
                    opts[k] = _n_samples(v, path, no, k)
                elif k == "no_fire_value":
                    opts[k] = _one_number(v, path, no, k)
                elif k in ("mode", "no_fire"):
                    allowed = MODES if k == "mode" else NO_FIRE
                    if v not in allowed:
                        raise FileFormatError(
                            path, no, f"uvms option {k}={_show(v)} (allowed: {', '.join(allowed)})"
                        )
                    opts[k] = v
                else:
                    raise FileFormatError(
                        path,
                        no,
                        f"unknown uvms option {_show(k)} (allowed: mode, n_samples, no_fire, no_fire_value)",
                    )
            continue
        if not line or line.startswith("#"):
            continue
        key, sep, value = line.partition(":")
        if not sep:
            raise FileFormatError(path, no, f"expected 'key: value', got {_show(line)}")
        key = key.strip()
        value = value.strip()
        if key == "Engine":
            opts["name"] = value or "fis"
            current = None
        elif key in ("InputVariable", "OutputVariable"):
            if not re.fullmatch(r"\w+", value):
                raise FileFormatError(
                    path, no, f"bad variable name {_show(value)} (allowed: letters, digits, _)"
                )
            current = {"name": value, "line": no, "terms": [], "kind": key}
            (inputs if key == "InputVariable" else outputs).append(current)
        elif key == "RuleBlock":
            current = {"line": no, "kind": key}
            blocks.append(current)
            block = current
        elif current is None:
            if key == "description":
                continue
            raise FileFormatError(path, no, f"{_show(key)} outside a variable or rule block")
        elif key in ("enabled", "lock-range", "description", "activation"):
            if key == "enabled" and value != "true":
                raise FileFormatError(path, no, "disabled variables or rule blocks are not supported")
        elif key == "range" and current["kind"] != "RuleBlock":
            vals = _numbers(value, path, no, "range")
            if len(vals) != 2:
                raise FileFormatError(path, no, f"range needs 2 numbers, got {len(vals)}")
            current["range"] = (no, vals)
        elif key == "term" and current["kind"] != "RuleBlock":
            parts = value.split()
            if len(parts) < 2:
                raise FileFormatError(path, no, f"expected 'term: name Type params...', got {_show(value)}")
            tname, ttype = parts[0], parts[1]
            if ttype not in _FLL_TERM:
                raise FileFormatError(
                    path, no, f"unknown term type {_show(ttype)} (allowed: {', '.join(_FLL_TERM)})"
                )
            params = _numbers(" ".join(parts[2:]), path, no, f"term {tname}")
            try:
                current["terms"].append(Term(tname, _FLL_TERM[ttype], tuple(params)))
            except ConfigError as exc:
                raise FileFormatError(path, no, str(exc)) from None
        elif current["kind"] == "OutputVariable" and key in (
            "aggregation",
            "defuzzifier",
            "default",
            "lock-previous",
        ):
            if key == "lock-previous" and value not in ("true", "false"):
                raise FileFormatError(path, no, f"lock-previous: got {_show(value)} (allowed: true, false)")
            if key == "default":
                _one_number(value, path, no, "default", allow_nan=True)
            current[key] = (no, value)
        elif current["kind"] == "RuleBlock" and key in ("conjunction", "disjunction", "implication"):
            current[key] = (no, value)
        elif current["kind"] == "RuleBlock" and key == "rule":
            rule_lines.append((no, value))
        else:
            raise FileFormatError(path, no, f"unknown key {_show(key)} in {current['kind']}")
    del block
    if not inputs:
        raise FileFormatError(path, last_line, "no InputVariable")
    if not outputs:
        raise FileFormatError(path, last_line, "no OutputVariable")

    def variable(d: dict[str, Any]) -> Variable:
        if "range" not in d:
            raise FileFormatError(path, d["line"], f"variable {d['name']!r} has no range")
        no, (lo, hi) = d["range"]
        try:
            return Variable(d["name"], lo, hi, tuple(d["terms"]))
        except ConfigError as exc:
            raise FileFormatError(path, no, str(exc)) from None

    ins = {d["name"]: variable(d) for d in inputs}
    outs = {d["name"]: variable(d) for d in outputs}

    absent: dict[str, tuple[str, int]] = {}  # operators given as `none`: field -> (key, line)

    def pick(d: dict[str, Any], key: str, table: dict[str, str], field: str) -> None:
        if key in d:
            no, v = d[key]
            name = v.split()[0] if v else ""
            if name == "none" and field != "defuzzifier":
                # FuzzyLite writes `none` for an operator no rule needs; refused below if one does
                absent.setdefault(field, (key, no))
                return
            if name not in table:
                raise FileFormatError(path, no, f"unsupported {key} {_show(v)} (allowed: {', '.join(table)})")
            if field in opts and opts[field] != table[name]:
                raise FileFormatError(path, no, f"{key} differs between blocks or variables")
            opts[field] = table[name]

    for d in blocks:
        pick(d, "conjunction", _FLL_TNORM, "and_method")
        pick(d, "disjunction", _FLL_SNORM, "or_method")
        pick(d, "implication", _FLL_TNORM, "implication")
    policy = None
    for d in outputs:
        pick(d, "aggregation", _FLL_SNORM, "aggregation")
        pick(d, "defuzzifier", _FLL_DEFUZZ, "defuzzifier")
        if "defuzzifier" in d and "n_samples" not in opts:
            no, v = d["defuzzifier"]
            parts = v.split()
            if len(parts) > 2:
                raise FileFormatError(path, no, f"defuzzifier: expected 'Name [resolution]', got {_show(v)}")
            if len(parts) > 1:
                opts["n_samples"] = _n_samples(parts[1], path, no, "defuzzifier resolution")
        lock = d.get("lock-previous", (0, "false"))[1] == "true"
        if "default" in d or lock:
            # FuzzyLite's default value is nan: lock-previous alone holds the last value.
            no, v = d.get("default", (d["lock-previous"][0] if lock else 0, "nan"))
            val = [_one_number(v, path, no, "default", allow_nan=True)]
            pol = "hold" if lock else ("raise" if math.isnan(val[0]) else "default")
            if "no_fire" not in opts:
                if policy is not None and policy != pol:
                    raise FileFormatError(path, no, "outputs differ in their no-fire policy")
                policy = pol
                mid = 0.5 * (outs[d["name"]].low + outs[d["name"]].high)
                if not math.isnan(val[0]) and val[0] != mid:
                    opts.setdefault("no_fire_value", val[0])
    if policy is not None and "no_fire" not in opts:
        opts["no_fire"] = policy
    rules = [_parse_rule_text(t, no, path, ins, outs) for no, t in rule_lines]
    if not rules:
        raise FileFormatError(path, last_line, "no rules")
    _check_absent_operators(absent, rules, [no for no, _ in rule_lines], path)
    try:
        return FIS(inputs=tuple(ins.values()), outputs=tuple(outs.values()), rules=tuple(rules), **opts)
    except ConfigError as exc:
        raise FileFormatError(path, 1, str(exc)) from None
