"""The key table: every scenario key with its type, range, unit and default.

One machine-readable table, collected from the declarations the validators apply
(:class:`uvms.validation.Spec` and :class:`uvms.validation.Range` objects declared
next to each key: the top-level keys and ``[sim]``/``[metrics]`` in the schema and the
simulator, the ``[plant]`` keys in each model's parameter class, the keys of every
part in its class).  Nothing here states a range of its own, so the table cannot
drift from what a run accepts; the fuzz tests draw values inside and outside every
range from it, and ``uvms keys`` prints it (``--json`` for programs).

A row may hold only under a condition, for example ``controller.k_D`` when
``controller.type`` is ``"tdc"``: :attr:`KeyRow.when`.
"""

from __future__ import annotations

import dataclasses
import json
import math
from typing import Any

from uvms.control import REGISTRY, TUNERS
from uvms.model import MODELS
from uvms.scenarios.schema import PART_TABLES, PLANT_SPECS, TOP_SPECS
from uvms.sim.simulator import METRIC_SPECS, SIM_SPECS
from uvms.validation import Range, Spec

__all__ = ["KeyRow", "inside", "key_table", "outside", "table_json", "table_markdown"]


@dataclasses.dataclass(frozen=True)
class KeyRow:
    """One key of the table.

    Parameters
    ----------
    key : str
        Dotted key (``controller.k_D``; ``plant.schedule.<name>`` rows name the parameter).
    spec : Spec
        Its declaration: shape, range, choices, default.
    when : tuple of (str, str)
        Conditions under which the key exists: ``(("controller.type", "tdc"),)``.
    """

    key: str
    spec: Spec
    when: tuple[tuple[str, str], ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form: ``{"key", "when", **spec}``."""
        return {"key": self.key, "when": dict(self.when), **self.spec.to_dict()}


def _part_rows(table: str, registry: Any, when: tuple[tuple[str, str], ...] = ()) -> list[KeyRow]:
    rows = []
    for name, cls in registry.items():
        cond = (*when, (f"{table}.type", name))
        for key, spec in cls.key_specs().items():
            rows.append(KeyRow(f"{table}.{key}", spec, cond))
    return rows


def _type_rows(table: str) -> list[KeyRow]:
    """``<table>.type`` and the keys of each of its types (a table of :data:`PART_TABLES`)."""
    registry, default = PART_TABLES[table]
    return [
        KeyRow(f"{table}.type", Spec("choice", choices=registry.names(), default=default)),
        *_part_rows(table, registry),
    ]


def key_table() -> tuple[KeyRow, ...]:
    """Every key a scenario may hold, with its declaration.

    Returns
    -------
    tuple of KeyRow
        Top-level keys, then ``[plant]`` (per model, schedules included),
        ``[reference]``, ``[controller]`` and ``[controller.tuner]`` (per type),
        ``[disturbance]``, ``[noise]``, ``[actuator]``, ``[sim]`` and ``[metrics]``.
    """
    rows = [KeyRow(k, s) for k, s in TOP_SPECS.items()]
    rows += [KeyRow(f"plant.{k}", s) for k, s in PLANT_SPECS.items()]
    for name, entry in MODELS.items():
        when = (("plant.model", name),)
        rows += [KeyRow(f"plant.{k}", s, when) for k, s in entry.key_specs().items()]
        rows += [
            KeyRow(f"plant.schedule.{r}", Spec("expression", entry.runtime_range(r), doc=f"{r}(t)"), when)
            for r in entry.runtime_names()
        ]
    rows += _type_rows("reference")
    rows.append(KeyRow("controller.type", Spec("choice", choices=REGISTRY.names(), doc="required")))
    rows += _part_rows("controller", REGISTRY)
    rows.append(
        KeyRow("controller.tuner.type", Spec("choice", choices=("none", *TUNERS.names()), default="none"))
    )
    rows += _part_rows("controller.tuner", TUNERS)
    for table in ("disturbance", "noise", "actuator"):
        rows += _type_rows(table)
    rows += _ocean_rows()
    rows += [KeyRow(f"sim.{k}", s) for k, s in SIM_SPECS.items()]
    rows += [KeyRow(f"metrics.{k}", s) for k, s in METRIC_SPECS.items()]
    return tuple(rows)


def _ocean_rows() -> list[KeyRow]:
    """``[current]``, ``[current.profile]``, ``[waves]`` and ``[morison]`` (docs/environment.md)."""
    from uvms.ocean import current as cur
    from uvms.ocean import environment as env

    rows = [KeyRow("current.type", cur.CURRENT_KEYS["type"])]
    for typ in cur.CURRENT_TYPES:
        when = (("current.type", typ),)
        specs = {**cur.CURRENT_KEYS, **(cur.GAUSS_MARKOV_KEYS if typ == "gauss-markov" else {})}
        rows += [KeyRow(f"current.{k}", s, when) for k, s in specs.items() if k != "type"]
    const = (("current.type", "constant"),)
    rows.append(
        KeyRow("current.profile.type", Spec("choice", choices=cur.PROFILE_TYPES, default="uniform"), const)
    )
    for typ, specs in cur.PROFILE_KEYS.items():
        pwhen: tuple[tuple[str, str], ...] = (*const, ("current.profile.type", typ))
        # the table's lists have any length (and the depths must increase): documented in
        # docs/environment.md and checked by the current's own tests, not drawn from here
        rows += [KeyRow(f"current.profile.{k}", s, pwhen) for k, s in specs.items() if s.shape != "list"]
    rows.append(KeyRow("waves.type", env.WAVE_SPECS["type"]))
    for typ in env.WAVE_TYPES:
        when = (("waves.type", typ),)
        rows += [KeyRow(f"waves.{k}", s, when) for k, s in env.wave_keys(typ).items() if k != "type"]
    rows += [KeyRow(f"morison.{k}", s, const) for k, s in env.MORISON_SPECS.items()]
    return rows


def table_json() -> str:
    """The key table as JSON (a list of :meth:`KeyRow.to_dict`), sorted keys, 1 row per item.

    Returns
    -------
    str
    """
    return json.dumps([r.to_dict() for r in key_table()], indent=1, sort_keys=True, allow_nan=False) + "\n"


def _default(spec: Spec) -> str:
    d = spec.default
    if d is None:
        return "—"
    return f"`{json.dumps(d)}`"


def table_markdown() -> str:
    """The key table as a Markdown table (what docs/keys.md holds).

    Returns
    -------
    str
    """
    lines = ["| key | when | allowed | default | notes |", "|---|---|---|---|---|"]
    for row in key_table():
        when = ", ".join(f"{k} = {v}" for k, v in row.when) or "always"
        spec = row.spec
        allowed = (
            spec.allowed() if spec.shape != "per_dof" else f"{spec.allowed()}, each (a number or a list of n)"
        )
        if spec.shape == "expression":
            allowed = f"expression in t with values in {spec.allowed()}"
        if spec.shape == "list":
            allowed = f"a list: {allowed}"
        if spec.shape == "coordinates":
            allowed = "a list of: " + ", ".join(spec.choices)
        notes = spec.doc
        rng = spec.range
        if rng is not None and not isinstance(rng, tuple) and rng.why:
            notes = f"{notes}; {rng.why}" if notes else rng.why
        cells = [f"`{row.key}`", when, allowed, _default(spec), notes]
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return "\n".join(lines) + "\n"


def _numbers_inside(rng: Range) -> list[float]:
    """Numbers the range holds: its closed bounds, points next to open ones, a middle, 1."""
    lo, hi = rng.low, rng.high
    out: list[float] = []
    if lo is not None and not rng.low_open:
        out.append(lo)
    if hi is not None and not rng.high_open:
        out.append(hi)
    if lo is not None and rng.low_open:
        out.append(lo + max(abs(lo) * 1e-9, 1e-9) if hi is None or hi > lo + 1e-9 else lo)
    if lo is None and hi is None:
        out += [0.0, -1.0, 1.0]
    elif lo is not None and hi is not None:
        out.append((lo + hi) / 2)
    elif lo is not None:
        out.append(lo + 1.0)
    else:
        out.append(hi - 1.0)  # type: ignore[operator]
    out.append(1.0)  # a typical value, when the range holds it
    if rng.kind == "int":
        return sorted(
            {int(x) for x in out if float(x).is_integer()}
            | {int(round(x)) for x in out if rng.contains(round(x))}
        )
    return [x for x in dict.fromkeys(out) if rng.contains(x)]


def _numbers_outside(rng: Range) -> list[float]:
    """Numbers the range refuses: open bounds themselves, beyond each bound, NaN, inf."""
    out: list[float] = [math.nan, math.inf, -math.inf]
    if rng.low is not None:
        out += [rng.low - max(abs(rng.low), 1.0)] + ([rng.low] if rng.low_open else [])
    if rng.high is not None:
        out += [rng.high + max(abs(rng.high), 1.0)] + ([rng.high] if rng.high_open else [])
    if rng.kind == "int":
        mid = _numbers_inside(rng)[0]
        out = [v for v in out if math.isfinite(v)]
        out = [int(v) for v in out] + [float(mid) + 0.5]
    return out


def inside(spec: Spec, n: int) -> list[Any]:
    """Values a validator of ``spec`` must accept (each on its own, other keys valid).

    Bounds, points next to open bounds and a middle value for numbers, every choice,
    and a few forms of the special shapes (``M_bar``: ``"model"``, a scalar, a
    diagonal, the identity; ``fis``: its default).

    Parameters
    ----------
    spec : Spec
        A key's declaration (:attr:`KeyRow.spec`).
    n : int
        Number of coordinates of the plant.

    Returns
    -------
    list
        TOML-expressible values.
    """
    rng = spec.range
    if spec.shape == "number":
        return _numbers_inside(rng)  # type: ignore[arg-type]
    if spec.shape == "per_dof":
        vals = _numbers_inside(rng)  # type: ignore[arg-type]
        return vals + [[vals[i % len(vals)] for i in range(n)]]
    if spec.shape == "list":
        rows = [_numbers_inside(r) for r in rng]  # type: ignore[union-attr]
        return [[r[0] for r in rows], [r[-1] for r in rows]]
    if spec.shape == "choice":
        return list(spec.choices)
    if spec.shape == "boolean":
        return [True, False]
    if spec.shape == "text":
        return ["x", "a name with spaces"]
    if spec.shape == "expression":
        vals = _numbers_inside(rng)  # type: ignore[arg-type]
        return [repr(v) for v in vals] + [f"{vals[0]!r} + 0*t"]
    if spec.shape == "M_bar":
        return ["model", 1.0, [1.0] * n, [[float(i == j) for j in range(n)] for i in range(n)]]
    if spec.shape == "coordinates":
        return [list(spec.choices)]
    return [] if spec.default is None else [spec.default]


def outside(spec: Spec, n: int) -> list[Any]:
    """Values a validator of ``spec`` must refuse, naming the key.

    Wrong types (a string for a number, a number for a string, a table, a boolean),
    numbers outside the range (NaN and infinities included), lists of the wrong
    length and unknown choices.

    Parameters
    ----------
    spec : Spec
        A key's declaration.
    n : int
        Number of coordinates of the plant.

    Returns
    -------
    list
        Values; NaN and infinities are floats (TOML writes them ``nan``, ``inf``).
    """
    rng = spec.range
    wrong_types: list[Any] = [True, {"a": 1}]
    if spec.shape == "number":
        return _numbers_outside(rng) + wrong_types + ["1", [1.0]]  # type: ignore[arg-type]
    if spec.shape == "per_dof":
        bad = _numbers_outside(rng)  # type: ignore[arg-type]
        good = _numbers_inside(rng)[0]  # type: ignore[arg-type]
        return (
            bad
            + [[good] * (n + 1), [good] * (n - 1), [bad[-1]] + [good] * (n - 1), [[good]] * n, "1"]
            + wrong_types
        )
    if spec.shape == "list":
        rows = [_numbers_inside(r) for r in rng]  # type: ignore[union-attr]
        first = [r[0] for r in rows]
        out = [first + [first[-1]], first[:-1], 1.0, "1"] + wrong_types
        for i, r in enumerate(rng):  # type: ignore[arg-type]
            out.append([*first[:i], _numbers_outside(r)[-1], *first[i + 1 :]])
        return out
    if spec.shape == "choice":
        return ["no-such-choice", "", 1, [spec.choices[0]], {"type": spec.choices[0]}, True]
    if spec.shape == "boolean":
        return ["yes", 1, 0.0, [True], {"a": True}]
    if spec.shape == "text":
        return [1, [], {"a": 1}, True]
    if spec.shape == "expression":
        return [repr(v) for v in _numbers_outside(rng)[3:]] + ["1/0", "sqrt(-1)", "t +", 1.0, "nope(t)"]  # type: ignore[arg-type]
    if spec.shape == "fis":
        return [1, "", "no-such-file.fis", [spec.default]] + wrong_types
    if spec.shape == "M_bar":
        eye = [[float(i == j) for j in range(n)] for i in range(n)]
        indefinite = [row[:] for row in eye]
        indefinite[0][0] = -1.0
        return [
            "no-such-choice",
            0.0,
            -1.0,
            math.nan,
            [1.0] * (n + 1),
            [1.0] * (n - 1) + [0.0],
            [[0.0] * n] * n,
            indefinite,
            eye[:-1],
            [eye[0], *([1.0] * (n - 1))],
        ] + wrong_types
    if spec.shape == "coordinates":
        return ["x", 1, ["no-such-coordinate"]] + wrong_types
    raise TypeError(f"outside() does not know shape {spec.shape!r}")


BEGIN = "<!-- uvms keys: begin -->\n"
END = "<!-- uvms keys: end -->"


def refresh_doc(path: str) -> bool:
    """Rewrite the generated table of a Markdown file (between :data:`BEGIN` and :data:`END`).

    Parameters
    ----------
    path : str
        The file (docs/keys.md); its text outside the markers is kept.

    Returns
    -------
    bool
        Whether the file changed.
    """
    with open(path, encoding="utf-8") as fh:
        text = fh.read()
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    new = head + BEGIN + table_markdown() + END + tail
    if new == text:
        return False
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(new)
    return True


if __name__ == "__main__":  # python -m uvms.scenarios.keys docs/keys.md
    import sys

    for arg in sys.argv[1:]:
        print(arg, "rewritten" if refresh_doc(arg) else "up to date")
