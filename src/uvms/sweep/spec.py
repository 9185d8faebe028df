"""Sweep specifications: parsing, validation and the run-index mapping.

A sweep spec names a base scenario and the values to vary.  It is a TOML file
or a plain dict of the same shape::

    base = "paper-fig10"          # shipped scenario name or path (relative to the spec file)
    seed = 2015                   # master seed: every run's seed and draws derive from it
    metrics = ["rmse_*", "diverged"]   # names or glob patterns; default: every metric
    traces = [0, 17]              # run ids whose full time series are kept (.npz)

    [overrides]                   # applied to every run
    duration = 5.0

    [grid]                        # cartesian product, in the order written
    "controller.L" = [0.001, 0.002, 0.005]
    "controller.M_bar" = { scale = [0.5, 1.0, 2.0] }       # multiply the base value
    "plant.m_l" = { linspace = [10.0, 30.0, 5] }

    [random]                      # n samples per grid point
    n = 20
    "disturbance.amplitude" = { dist = "uniform", low = 0.0, high = 50.0 }
    "plant.m_l" = { dist = "normal", mean = 20.0, std = 2.0 }
    "controller.k_P" = { dist = "log-uniform", low = 1.0, high = 20.0 }
    "controller.type" = { dist = "choice", values = ["tdc", "proposed"] }

Run ``r`` (``0 <= r < n_runs``) is grid point ``r // n``, sample ``r % n``.  Its seeds
come from ``numpy.random.SeedSequence(seed, spawn_key=(r,))`` — the ``r``-th child
of ``SeedSequence(seed).spawn`` — whose two children give the scenario's ``seed``
override and the generator of the random draws.  A run's overrides are therefore a
pure function of ``(spec, r)``: identical whatever executor, worker count or order.
"""

from __future__ import annotations

import copy
import fnmatch
import hashlib
import json
import math
import os
import tomllib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from uvms.errors import ConfigError, FileFormatError
from uvms.validation import decode_utf8

__all__ = ["SweepSpec", "GridAxis", "Distribution", "load_spec", "RunPlan"]

#: Top-level keys of a spec and what each holds (shown when a key is unknown).
TOP_KEYS = ("name", "description", "base", "seed", "overrides", "grid", "random", "metrics", "traces")
#: Keys of a grid entry given as a table.
GRID_KEYS = ("values", "linspace", "logspace", "scale")
#: Parameters of each distribution (required, optional).
DIST_PARAMS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "uniform": (("low", "high"), ("scale",)),
    "normal": (("mean", "std"), ("scale",)),
    "log-uniform": (("low", "high"), ("scale",)),
    "choice": (("values",), ("weights", "scale")),
}
#: Largest number of runs a spec may describe (grid points x samples).
MAX_RUNS = 10_000_000
#: Largest number of random samples per grid point.
MAX_SAMPLES = MAX_RUNS
#: Largest number of values of one grid axis (a list, or the num of linspace/logspace).
MAX_AXIS = 1_000_000
#: Largest number of values (and weights) of a ``choice`` distribution.
MAX_CHOICES = 1_000_000
#: Largest number of run ids in ``traces`` (each saves a full time series).
MAX_TRACES = 10_000
#: Largest float (draws and their ranges must stay below it to be finite).
FLOAT_MAX = float(np.finfo(np.float64).max)
#: A normal law is accepted when ``|mean| + NORMAL_SIGMAS * std`` is finite.
NORMAL_SIGMAS = 100
#: Column names reserved by the output table (a parameter may not use them).
#: ("seed" may be varied: its column is then the scenario seed itself).
RESERVED_COLUMNS = ("run_id", "status", "message", "time", "elapsed", "attempts")

Loader = Callable[[Any, dict[str, Any]], Mapping[str, Any]]


def _is_number(x: object) -> bool:
    return isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, bool)


def _finite_number(field_name: str, x: object) -> float:
    if not _is_number(x) or not math.isfinite(float(x)):  # type: ignore[arg-type]
        raise ConfigError(field_name, f"must be a finite number, got {x!r}")
    return float(x)  # type: ignore[arg-type]


def _plain(value: Any) -> Any:
    """Return ``value`` as plain JSON-able Python (numpy scalars to Python)."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    return value


def _column_value(value: Any) -> Any:
    """Value stored in the parameter column: scalars as is, containers as JSON text."""
    if isinstance(value, (list, tuple, Mapping)):
        return json.dumps(_plain(value), separators=(",", ":"), default=str)
    return _plain(value)


def _uniform_types(field_name: str, values: Sequence[Any]) -> list[Any]:
    """Make a list of values storable as one Parquet column (ints promote to float)."""
    vals = [_plain(v) for v in values]
    if all(_is_number(v) for v in vals) and any(isinstance(v, float) for v in vals):
        return [float(v) for v in vals]
    kinds = {type(_column_value(v)) for v in vals}
    if len(kinds) > 1:
        names = ", ".join(sorted(k.__name__ for k in kinds))
        raise ConfigError(field_name, f"values mix types ({names})", "values of one type")
    return vals


@dataclass(frozen=True)
class GridAxis:
    """One axis of the cartesian grid.

    Parameters
    ----------
    key : str
        Dotted scenario key, e.g. ``"controller.L"``.
    values : tuple
        The values taken along the axis (factors when ``scale`` is true).
    scale : bool
        If true, each value multiplies the base scenario's value of ``key``
        (a number or a list such as ``controller.M_bar``).
    """

    key: str
    values: tuple[Any, ...]
    scale: bool = False

    @property
    def column(self) -> str:
        """Name of the output column of this parameter."""
        return f"scale:{self.key}" if self.scale else self.key


@dataclass(frozen=True)
class Distribution:
    """A random parameter drawn independently for every run.

    Parameters
    ----------
    key : str
        Dotted scenario key.
    dist : str
        ``"uniform"`` (low, high), ``"normal"`` (mean, std), ``"log-uniform"``
        (low, high > 0, uniform in log) or ``"choice"`` (values, optional weights).
    params : dict
        The distribution's parameters as written in the spec.
    scale : bool
        If true, the drawn number multiplies the base scenario's value of ``key``.
    """

    key: str
    dist: str
    params: Mapping[str, Any]
    scale: bool = False

    @property
    def column(self) -> str:
        """Name of the output column of this parameter."""
        return f"scale:{self.key}" if self.scale else self.key

    def draw(self, rng: np.random.Generator) -> Any:
        """Draw one value.

        Parameters
        ----------
        rng : numpy.random.Generator
            The run's generator.

        Returns
        -------
        object
            A float, or one of ``values`` for ``"choice"``.
        """
        p = self.params
        if self.dist == "uniform":
            return float(rng.uniform(p["low"], p["high"]))
        if self.dist == "normal":
            return float(rng.normal(p["mean"], p["std"]))
        if self.dist == "log-uniform":
            return float(math.exp(rng.uniform(math.log(p["low"]), math.log(p["high"]))))
        values = p["values"]
        weights = p.get("weights")
        if weights is None:
            index = int(rng.integers(len(values)))
        else:
            w = np.asarray(weights, dtype=float)
            index = int(rng.choice(len(values), p=w / w.sum()))
        return values[index]


@dataclass(frozen=True)
class RunPlan:
    """What one run does: its id, overrides and the parameter values to record.

    Parameters
    ----------
    run_id : int
        Index of the run in ``[0, n_runs)``.
    overrides : dict
        Dotted scenario overrides passed to the run function (include ``seed``).
    params : dict
        Column name -> recorded value (scale factors, not scaled values).
    seed : int
        The scenario seed of this run.
    """

    run_id: int
    overrides: dict[str, Any]
    params: dict[str, Any]
    seed: int


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep specification (see the module docstring for the format).

    Parameters
    ----------
    base : str or dict
        Base scenario: a shipped name, an absolute path, or a scenario dict.
    seed : int
        Master seed.
    overrides : dict
        Dotted overrides applied to every run.
    grid : tuple of GridAxis
        Cartesian axes in spec order (empty: one grid point).
    random : tuple of Distribution
        Random parameters.
    n : int
        Samples per grid point.
    metrics : tuple of str or None
        Metric names/glob patterns to keep; ``None`` keeps all.
    traces : tuple of int
        Run ids whose full traces are saved.
    name, description : str
        Free text.
    base_values : dict
        Base scenario values of every scaled key (filled by :func:`load_spec`).
    """

    base: Any
    seed: int = 0
    overrides: Mapping[str, Any] = field(default_factory=dict)
    grid: tuple[GridAxis, ...] = ()
    random: tuple[Distribution, ...] = ()
    n: int = 1
    metrics: tuple[str, ...] | None = None
    traces: tuple[int, ...] = ()
    name: str = ""
    description: str = ""
    base_values: Mapping[str, Any] = field(default_factory=dict)

    # ----------------------------------------------------------------- shape
    @property
    def grid_shape(self) -> tuple[int, ...]:
        """Number of values along each grid axis."""
        return tuple(len(a.values) for a in self.grid)

    @property
    def n_grid(self) -> int:
        """Number of grid points (1 without a grid)."""
        return int(math.prod(self.grid_shape))

    @property
    def n_runs(self) -> int:
        """Total number of runs: grid points times samples."""
        return self.n_grid * self.n

    @property
    def param_columns(self) -> tuple[str, ...]:
        """Output columns of the varied parameters, grid first, in spec order."""
        return tuple(a.column for a in self.grid) + tuple(d.column for d in self.random)

    # ------------------------------------------------------------- identity
    def to_dict(self) -> dict[str, Any]:
        """Return the normalised spec as JSON-able data (what the hash covers).

        Returns
        -------
        dict
        """
        return {
            "name": self.name,
            "description": self.description,
            "base": _plain(self.base),
            "seed": self.seed,
            "overrides": {k: _plain(self.overrides[k]) for k in sorted(self.overrides)},
            "grid": [[a.key, _plain(list(a.values)), a.scale] for a in self.grid],
            "random": {
                "n": self.n,
                "params": [[d.key, d.dist, _plain(dict(d.params)), d.scale] for d in self.random],
            },
            "metrics": None if self.metrics is None else list(self.metrics),
            "traces": list(self.traces),
        }

    def digest(self) -> str:
        """SHA-256 of the normalised spec; resuming requires the same digest.

        Returns
        -------
        str
            Hex digest.  Name and description do not take part.
        """
        data = self.to_dict()
        data.pop("name")
        data.pop("description")
        text = json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=False, default=str)
        return hashlib.sha256(text.encode()).hexdigest()

    # -------------------------------------------------------------- runs
    def grid_point(self, index: int) -> dict[str, Any]:
        """Return ``{axis key: value}`` of grid point ``index`` (C order).

        Parameters
        ----------
        index : int
            Grid point index in ``[0, n_grid)``.

        Returns
        -------
        dict
        """
        out: dict[str, Any] = {}
        rem = index
        for axis, size in zip(reversed(self.grid), reversed(self.grid_shape), strict=True):
            rem, k = divmod(rem, size)
            out[axis.column] = axis.values[k]
        return {a.column: out[a.column] for a in self.grid}

    def _apply(self, key: str, value: Any, scale: bool) -> Any:
        if not scale:
            return value
        base = self.base_values[key]
        if isinstance(base, (list, tuple)):
            return [float(b) * float(value) for b in base]
        return float(base) * float(value)

    def plan(self, run_id: int) -> RunPlan:
        """Return the overrides and recorded parameters of run ``run_id``.

        Parameters
        ----------
        run_id : int
            Run index in ``[0, n_runs)``.

        Returns
        -------
        RunPlan
        """
        if not 0 <= run_id < self.n_runs:
            raise IndexError(f"run id {run_id} outside [0, {self.n_runs})")
        seq = np.random.SeedSequence(self.seed, spawn_key=(int(run_id),))
        seed_seq, draw_seq = seq.spawn(2)
        seed = int(seed_seq.generate_state(1, np.uint32)[0])
        overrides: dict[str, Any] = {"seed": seed}
        overrides.update(copy.deepcopy(dict(self.overrides)))
        params: dict[str, Any] = {}
        point = self.grid_point(run_id // self.n)
        for axis in self.grid:
            value = point[axis.column]
            params[axis.column] = _column_value(value)
            overrides[axis.key] = self._apply(axis.key, value, axis.scale)
        if self.random:
            rng = np.random.default_rng(draw_seq)
            for dist in self.random:
                value = dist.draw(rng)
                params[dist.column] = _column_value(value)
                overrides[dist.key] = self._apply(dist.key, value, dist.scale)
        user_seed = overrides["seed"]  # the spec may set or vary "seed" itself
        if _is_number(user_seed) and float(user_seed).is_integer():
            seed = int(user_seed)
        return RunPlan(run_id=int(run_id), overrides=overrides, params=params, seed=seed)

    def keeps_metric(self, name: str) -> bool:
        """Whether metric ``name`` is kept in the output table.

        Parameters
        ----------
        name : str
            A key of ``Result.flat_metrics()``.

        Returns
        -------
        bool
        """
        if self.metrics is None:
            return True
        return any(fnmatch.fnmatchcase(name, pat) for pat in self.metrics)


# ====================================================================== parsing
def _flatten(
    table: Mapping[str, Any], prefix: str, is_leaf: Callable[[Mapping[str, Any]], bool]
) -> dict[str, Any]:
    """Flatten nested TOML tables into dotted keys, stopping at leaf tables."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        dotted = f"{prefix}{key}"
        if isinstance(value, Mapping) and not is_leaf(value):
            if not value:
                raise ConfigError(dotted, "is an empty table")
            out.update(_flatten(value, dotted + ".", is_leaf))
        else:
            out[dotted] = value
    return out


def _check_key(field_name: str, key: str) -> None:
    parts = key.split(".")
    if not key or any(not p.strip() for p in parts):
        raise ConfigError(field_name, f"bad scenario key {key!r}", "dotted names like controller.L")


def _too_many_runs(sizes: Sequence[tuple[str, int]], n: int) -> None:
    """Refuse a spec of more than :data:`MAX_RUNS` runs, saying how many it describes."""
    total = int(math.prod(size for _, size in sizes)) * n
    if total > MAX_RUNS:
        shape = " x ".join(f"{where}[{size}]" for where, size in sizes) or "no grid"
        raise ConfigError(
            "grid" if sizes else "random.n",
            f"describes {total} runs ({shape} x random.n {n}), more than the limit",
            f"at most {MAX_RUNS} runs",
        )


def _parse_grid(raw: object, n: int = 1) -> tuple[GridAxis, ...]:
    if not isinstance(raw, Mapping):
        raise ConfigError("grid", "must be a table of key = [values]")
    is_leaf = lambda t: any(k in t for k in GRID_KEYS)  # noqa: E731
    flat = _flatten(raw, "", is_leaf)
    # First the sizes, from the numbers as written: an axis or a grid too large is
    # refused before any value is generated.
    sizes: list[tuple[str, int]] = []
    for key, entry in flat.items():
        where = f"grid.{key}"
        size = None
        if isinstance(entry, Mapping):
            for form in ("linspace", "logspace"):
                spec = entry.get(form)
                if (
                    isinstance(spec, list)
                    and len(spec) == 3
                    and isinstance(spec[2], int)
                    and not isinstance(spec[2], bool)
                ):
                    size = spec[2]
                    if size > MAX_AXIS:
                        raise ConfigError(
                            f"{where}.{form}[2]",
                            f"{size} points on one axis, more than the limit",
                            f"integer in [1, {MAX_AXIS}]",
                        )
            for form in ("values", "scale"):
                if isinstance(entry.get(form), list):
                    size = len(entry[form])
        elif isinstance(entry, list):
            size = len(entry)
        if size is not None:
            if size > MAX_AXIS:
                raise ConfigError(
                    where, f"{size} values on one axis, more than the limit", f"at most {MAX_AXIS} values"
                )
            sizes.append((where, max(size, 1)))
    _too_many_runs(sizes, n)
    axes: list[GridAxis] = []
    for key, entry in flat.items():
        where = f"grid.{key}"
        _check_key(where, key)
        scale = False
        if isinstance(entry, Mapping):
            for k in entry:
                if k not in GRID_KEYS:
                    raise ConfigError(f"{where}.{k}", "unknown key", ", ".join(GRID_KEYS))
            entry = dict(entry)
            if isinstance(entry.get("scale"), list):  # {scale = [factors]} is short for values + scale
                if "values" in entry:
                    raise ConfigError(f"{where}.scale", "give the factors either in scale or in values")
                entry["values"] = entry.pop("scale")
                entry["scale"] = True
            forms = [k for k in ("values", "linspace", "logspace") if k in entry]
            if len(forms) != 1:
                raise ConfigError(where, "needs exactly one of values, linspace, logspace")
            scale = entry.get("scale", False)
            if not isinstance(scale, bool):
                raise ConfigError(
                    f"{where}.scale", f"must be true, false or a list of factors, got {scale!r}"
                )
            form = forms[0]
            spec = entry[form]
            if form == "values":
                values = spec
            else:
                if not (isinstance(spec, list) and len(spec) == 3):
                    raise ConfigError(f"{where}.{form}", "must be [start, stop, num]")
                start = _finite_number(f"{where}.{form}[0]", spec[0])
                stop = _finite_number(f"{where}.{form}[1]", spec[1])
                num = spec[2]
                if not isinstance(num, int) or isinstance(num, bool) or not 1 <= num <= MAX_AXIS:
                    raise ConfigError(
                        f"{where}.{form}[2]",
                        f"must be an integer >= 1, got {num!r}",
                        f"integer in [1, {MAX_AXIS}]",
                    )
                if form == "logspace" and (start <= 0 or stop <= 0):
                    raise ConfigError(f"{where}.{form}", "start and stop must be > 0")
                if form == "linspace" and not math.isfinite(stop - start):
                    raise ConfigError(
                        f"{where}.{form}",
                        f"stop - start overflows ({stop:g} - {start:g})",
                        f"a span below {FLOAT_MAX:.4g}",
                    )
                if form == "linspace":
                    values = [float(v) for v in np.linspace(start, stop, num)]
                else:
                    values = [float(v) for v in np.geomspace(start, stop, num)]
        else:
            values = entry
        if not isinstance(values, list):
            raise ConfigError(where, f"must be a list of values, got {values!r}")
        if not values:
            raise ConfigError(where, "empty grid", "at least one value")
        if scale:
            values = [_finite_number(f"{where}[{i}]", v) for i, v in enumerate(values)]
        for i, v in enumerate(values):
            if isinstance(v, float) and not math.isfinite(v):
                raise ConfigError(f"{where}[{i}]", f"must be finite, got {v!r}")
        axes.append(GridAxis(key=key, values=tuple(_uniform_types(where, values)), scale=scale))
    if not axes:
        raise ConfigError("grid", "empty grid", "at least one key with values")
    return tuple(axes)


def _parse_distribution(key: str, entry: object) -> Distribution:
    where = f"random.{key}"
    if not isinstance(entry, Mapping):
        raise ConfigError(
            where, f'must be a table like {{dist = "uniform", low = 0, high = 1}}, got {entry!r}'
        )
    dist = entry.get("dist")
    if not isinstance(dist, str) or dist not in DIST_PARAMS:
        raise ConfigError(f"{where}.dist", f"unknown distribution {dist!r}", ", ".join(DIST_PARAMS))
    required, optional = DIST_PARAMS[dist]
    for k in entry:
        if k != "dist" and k not in required + optional:
            raise ConfigError(
                f"{where}.{k}", f"unknown key for {dist}", ", ".join(("dist",) + required + optional)
            )
    for k in required:
        if k not in entry:
            raise ConfigError(f"{where}.{k}", f"missing (required by {dist})")
    scale = entry.get("scale", False)
    if not isinstance(scale, bool):
        raise ConfigError(f"{where}.scale", f"must be true or false, got {scale!r}")
    params: dict[str, Any] = {}
    if dist in ("uniform", "log-uniform"):
        low = _finite_number(f"{where}.low", entry["low"])
        high = _finite_number(f"{where}.high", entry["high"])
        if dist == "log-uniform" and low <= 0:
            raise ConfigError(f"{where}.low", f"must be > 0 for log-uniform, got {low:g}", "(0, high)")
        if not high > low:
            raise ConfigError(f"{where}.high", f"must be > low ({low:g}), got {high:g}")
        if dist == "uniform" and not math.isfinite(high - low):
            raise ConfigError(
                where,
                f"high - low overflows ({high:g} - {low:g}): draws would not be finite",
                f"high - low below {FLOAT_MAX:.4g}",
            )
        if dist == "log-uniform":
            try:
                ends = (math.exp(math.log(low)), math.exp(math.log(high)))
            except OverflowError:
                ends = (math.nan, math.nan)
            if not all(math.isfinite(e) and e > 0 for e in ends):
                raise ConfigError(
                    where,
                    f"bounds [{low:g}, {high:g}] overflow in exp(log(x))",
                    f"0 < low < high, both in [{np.finfo(np.float64).tiny:.4g}, 1e308]",
                )
        params = {"low": low, "high": high}
    elif dist == "normal":
        mean = _finite_number(f"{where}.mean", entry["mean"])
        std = _finite_number(f"{where}.std", entry["std"])
        if std <= 0:
            raise ConfigError(f"{where}.std", f"must be > 0, got {std:g}", "(0, inf)")
        if not math.isfinite(abs(mean) + NORMAL_SIGMAS * std):
            raise ConfigError(
                f"{where}.std",
                f"too large for finite draws (|mean| + {NORMAL_SIGMAS} std "
                f"overflows, mean {mean:g}, std {std:g})",
                f"|mean| + {NORMAL_SIGMAS} * std below {FLOAT_MAX:.4g}",
            )
        params = {"mean": mean, "std": std}
    else:
        values = entry["values"]
        if not isinstance(values, list) or not values:
            raise ConfigError(f"{where}.values", "must be a non-empty list", "at least one value")
        if len(values) > MAX_CHOICES:
            raise ConfigError(
                f"{where}.values",
                f"{len(values)} values, more than the limit",
                f"at most {MAX_CHOICES} values",
            )
        if scale:
            values = [_finite_number(f"{where}.values[{i}]", v) for i, v in enumerate(values)]
        params = {"values": _uniform_types(f"{where}.values", values)}
        if "weights" in entry:
            w = entry["weights"]
            if not isinstance(w, list) or len(w) != len(values):
                raise ConfigError(f"{where}.weights", f"must be a list of {len(values)} numbers")
            ws = [_finite_number(f"{where}.weights[{i}]", x) for i, x in enumerate(w)]
            if any(x < 0 for x in ws) or sum(ws) <= 0:
                raise ConfigError(f"{where}.weights", "must be >= 0 with a positive sum")
            if not math.isfinite(sum(ws)):
                raise ConfigError(
                    f"{where}.weights",
                    f"sum overflows to {sum(ws)}",
                    f"weights >= 0 with a finite positive sum (below {FLOAT_MAX:.4g})",
                )
            # The draw normalises exactly so: refuse what numpy would refuse at run time.
            try:
                with np.errstate(all="ignore"):
                    w = np.asarray(ws, dtype=float)
                    np.random.default_rng(0).choice(len(ws), p=w / w.sum())
            except ValueError as exc:
                raise ConfigError(
                    f"{where}.weights",
                    f"not usable as probabilities ({exc})",
                    "weights >= 0 with a finite positive sum",
                ) from None
            params["weights"] = ws
    return Distribution(key=key, dist=dist, params=params, scale=scale)


def _parse_random(raw: object) -> tuple[int, tuple[Distribution, ...]]:
    if not isinstance(raw, Mapping):
        raise ConfigError("random", "must be a table with n and key = {dist = ...} entries")
    if "n" not in raw:
        raise ConfigError("random.n", "missing: the number of samples", f"integer in [1, {MAX_SAMPLES}]")
    n = raw["n"]
    if not isinstance(n, int) or isinstance(n, bool) or not 1 <= n <= MAX_SAMPLES:
        problem = "out of range" if isinstance(n, int) and not isinstance(n, bool) else "must be an integer"
        raise ConfigError("random.n", f"{problem}, got {n!r}", f"integer in [1, {MAX_SAMPLES}]")
    rest = {k: v for k, v in raw.items() if k != "n"}
    flat = _flatten(rest, "", lambda t: "dist" in t)
    dists = []
    for key, entry in flat.items():
        _check_key(f"random.{key}", key)
        dists.append(_parse_distribution(key, entry))
    return n, tuple(dists)


def _read_toml(path: Path) -> dict[str, Any]:
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise ConfigError("spec", f"file not found: {path}") from None
    except OSError as exc:
        raise FileFormatError(str(path), None, f"cannot read: {exc.strerror or exc}") from None
    text = decode_utf8(data, str(path), ": a sweep spec is UTF-8 TOML")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        line = getattr(exc, "lineno", None)
        msg = str(exc)
        if line is None and "(at line " in msg:
            try:
                line = int(msg.split("(at line ")[1].split(",")[0])
            except (IndexError, ValueError):
                line = None
        raise FileFormatError(str(path), line, msg) from None


def _resolve_base(base: object, folder: Path | None) -> Any:
    if isinstance(base, Mapping):
        return _plain(dict(base))
    if not isinstance(base, str) or not base.strip():
        raise ConfigError("base", f"must be a scenario name, a path or a table, got {base!r}")
    looks_like_path = base.endswith(".toml") or os.sep in base or "/" in base
    if looks_like_path:
        p = Path(base).expanduser()
        if not p.is_absolute() and folder is not None:
            p = folder / p
        if not p.is_file():
            raise ConfigError("base", f"scenario file not found: {p}")
        return str(p.resolve())
    return base


def _lookup(data: Mapping[str, Any], key: str) -> Any:
    node: Any = data
    for part in key.split("."):
        if not isinstance(node, Mapping) or part not in node:
            raise KeyError(key)
        node = node[part]
    return node


def load_spec(
    source: str | os.PathLike[str] | Mapping[str, Any] | SweepSpec,
    *,
    loader: Loader | None = None,
) -> SweepSpec:
    """Read and validate a sweep spec, before any run starts.

    Parameters
    ----------
    source : str, path, dict or SweepSpec
        A TOML file or a dict of the same shape.
    loader : callable, optional
        ``loader(base, overrides) -> dict`` resolving a scenario (default: none;
        :func:`uvms.sweep.default_loader` gives the one sweeps use).
        When given, the base scenario, the common overrides and every grid value
        are checked by it, and the base values of ``scale`` keys are read from it.

    Returns
    -------
    SweepSpec

    Raises
    ------
    ConfigError
        Naming the offending key (``grid.controller.L``, ``random.plant.m_l.dist``…).
    FileFormatError
        If the TOML file does not parse.
    """
    if isinstance(source, SweepSpec):
        return source
    folder: Path | None = None
    if isinstance(source, Mapping):
        raw = dict(source)
    else:
        path = Path(source)
        raw = _read_toml(path)
        folder = path.resolve().parent
    for key in raw:
        if key not in TOP_KEYS:
            raise ConfigError(key, "unknown key in sweep spec", ", ".join(TOP_KEYS))
    if "base" not in raw:
        raise ConfigError("base", "missing: the base scenario (name, path or table)")
    base = _resolve_base(raw["base"], folder)
    seed = raw.get("seed", 0)
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise ConfigError("seed", f"must be a non-negative integer, got {seed!r}", "[0, inf)")
    overrides_raw = raw.get("overrides", {})
    if not isinstance(overrides_raw, Mapping):
        raise ConfigError("overrides", "must be a table of key = value")
    overrides = {k: _plain(v) for k, v in _flatten(overrides_raw, "", lambda t: False).items()}
    for key in overrides:
        _check_key(f"overrides.{key}", key)
    # The sample count first (it is one number): a grid is sized against it before
    # any of its values is generated.
    n_hint = raw["random"].get("n", 1) if isinstance(raw.get("random"), Mapping) else 1
    if not isinstance(n_hint, int) or isinstance(n_hint, bool) or not 1 <= n_hint <= MAX_SAMPLES:
        n_hint = 1  # reported by _parse_random below
    grid = _parse_grid(raw["grid"], n_hint) if "grid" in raw else ()
    n, random = _parse_random(raw["random"]) if "random" in raw else (1, ())
    columns: dict[str, str] = {}
    for where, item in [("grid", a) for a in grid] + [("random", d) for d in random]:
        if item.key in columns:
            raise ConfigError(f"{where}.{item.key}", f"already varied in {columns[item.key]}")
        columns[item.key] = where
        if item.column in RESERVED_COLUMNS:
            raise ConfigError(
                f"{where}.{item.key}",
                "name is a reserved output column",
                "any key except " + ", ".join(RESERVED_COLUMNS),
            )
    metrics_raw = raw.get("metrics", "all")
    if metrics_raw == "all" or metrics_raw is None:  # None: as written by SweepSpec.to_dict
        metrics = None
    elif isinstance(metrics_raw, list) and metrics_raw and all(isinstance(m, str) and m for m in metrics_raw):
        metrics = tuple(metrics_raw)
    else:
        raise ConfigError(
            "metrics", f'must be "all" or a non-empty list of names/patterns, got {metrics_raw!r}'
        )
    _too_many_runs([(f"grid.{a.key}", len(a.values)) for a in grid], n)
    n_runs = int(math.prod(len(a.values) for a in grid)) * n
    traces_raw = raw.get("traces", [])
    if not isinstance(traces_raw, list):
        raise ConfigError("traces", f"must be a list of run ids, got {traces_raw!r}")
    if len(traces_raw) > MAX_TRACES:
        raise ConfigError(
            "traces", f"{len(traces_raw)} run ids, more than the limit", f"at most {MAX_TRACES} traced runs"
        )
    for i, r in enumerate(traces_raw):
        if not isinstance(r, int) or isinstance(r, bool) or not 0 <= r < n_runs:
            raise ConfigError(f"traces[{i}]", f"not a run id: {r!r}", f"integers in [0, {n_runs - 1}]")
    for key in ("name", "description"):
        if not isinstance(raw.get(key, ""), str):
            raise ConfigError(key, "must be a string")
    spec = SweepSpec(
        base=base,
        seed=seed,
        overrides=overrides,
        grid=grid,
        random=random,
        n=n,
        metrics=metrics,
        traces=tuple(sorted(set(traces_raw))),
        name=raw.get("name", ""),
        description=raw.get("description", ""),
    )
    axes: tuple[GridAxis | Distribution, ...] = (*grid, *random)
    scaled = [item.key for item in axes if item.scale]
    if loader is not None:
        spec = _check_with_loader(spec, loader, scaled)
    elif scaled:
        raise ConfigError(
            f"grid.{scaled[0]}",
            "scale needs the base scenario, but no scenario loader is available",
            "load_spec(spec, loader=uvms.sweep.default_loader())",
        )
    return spec


def _check_with_loader(spec: SweepSpec, loader: Loader, scaled: list[str]) -> SweepSpec:
    """Check the base scenario, overrides and every grid value with ``loader``."""
    try:
        resolved = loader(spec.base, dict(spec.overrides))
    except ConfigError as exc:
        raise ConfigError("overrides" if spec.overrides else "base", str(exc)) from None
    base_values: dict[str, Any] = {}
    for key in scaled:
        try:
            value = _lookup(resolved, key)
        except KeyError:
            raise ConfigError(f"grid.{key}", "scale: the base scenario has no such value") from None
        ok = _is_number(value) or (isinstance(value, list) and value and all(_is_number(v) for v in value))
        if not ok:
            raise ConfigError(
                f"grid.{key}", f"scale: base value {value!r} is not a number or list of numbers"
            )
        base_values[key] = _plain(value)
    spec = SweepSpec(**{**spec.__dict__, "base_values": base_values})
    for axis in spec.grid:
        for i, v in enumerate(axis.values):
            try:
                loader(spec.base, {**spec.overrides, axis.key: spec._apply(axis.key, v, axis.scale)})
            except ConfigError as exc:
                raise ConfigError(f"grid.{axis.key}[{i}]", str(exc)) from None
    for dist in spec.random:
        # Check the values a draw can take: both ends of a range, the mean of a
        # normal law (unbounded, so no guarantee for its tails), every choice.
        p = dist.params
        if dist.dist == "choice":
            probes = [(f"values[{i}]", v) for i, v in enumerate(p["values"])]
        elif dist.dist == "normal":
            probes = [("mean", p["mean"])]
        else:
            probes = [("low", p["low"]), ("high", p["high"])]
        for where, v in probes:
            try:
                loader(spec.base, {**spec.overrides, dist.key: spec._apply(dist.key, v, dist.scale)})
            except ConfigError as exc:
                raise ConfigError(f"random.{dist.key}.{where}", str(exc)) from None
    return spec
