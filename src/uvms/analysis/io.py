"""Run output files: write a :class:`~uvms.sim.Result` to a folder and read it back.

A run folder holds three files (and the figures, written by ``uvms.analysis.plots``):

``timeseries.csv``
    One row per recorded sample; columns ``t``, then ``q_<dof>``, ``q_ref_<dof>``,
    ``e_<dof>`` (``e = q_ref - q``, Eq. 19), ``tau_<dof>``, ``kfuzz_<dof>`` for every
    degree of freedom, named as the model names them (``x, z, pitch, joint`` for the
    4-DOF case study).  ``kfuzz_*`` is ``nan`` when the controller has no fuzzy tuner.
    Numbers are written with 17 significant digits so that they round-trip exactly.
``metrics.json``
    ``result.metrics`` (see ``docs/architecture.md``) plus ``message``; non-finite
    numbers are written as ``null`` because JSON has no NaN.
``scenario.toml``
    The resolved scenario (``result.scenario``) and a ``[versions]`` table with the
    versions of uvms, numpy, scipy, numba, matplotlib and Python that produced the run.
``signals.csv`` (only for a run with sensors, actuators or an environment that record)
    ``t``, then ``qm_<dof>`` and ``qdm_<dof>`` (what the controller measured),
    ``taua_<dof>`` (the generalized force the actuators delivered), then every recorded
    part signal by its name (``environment.eta``, ``actuator.thrust.<name>``, ...;
    docs/environment.md).

Every file is written to a temporary name in the same folder and moved into place with
:func:`os.replace`, so an interrupted write never leaves a half-written file and never
destroys a previous complete one.
"""

from __future__ import annotations

import json
import math
import os
import platform
import re
import tempfile
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from uvms.errors import ConfigError, FileFormatError, UVMSError

# re-exported: uvms.analysis and uvms.cli import them from here
from uvms.fileio import atomic_path as atomic_path
from uvms.fileio import write_bytes_atomic as write_bytes_atomic
from uvms.fileio import write_text_atomic as write_text_atomic

TIMESERIES = "timeseries.csv"
SIGNALS = "signals.csv"
METRICS = "metrics.json"
SCENARIO = "scenario.toml"

#: Column groups of ``timeseries.csv``, in file order, as (prefix, attribute).
COLUMN_GROUPS = (("q_", "q"), ("q_ref_", "q_ref"), ("e_", "e"), ("tau_", "tau"), ("kfuzz_", "k_fuzz"))


class ResultLike(Protocol):
    """What the writers and the figures need from a run (a ``Result`` or :class:`RunData`).

    A typing protocol, never instantiated: any object with these attributes qualifies.

    Parameters
    ----------
    *args, **kwargs
        Not used.
    """

    names: tuple[str, ...]
    t: np.ndarray
    q: np.ndarray
    q_ref: np.ndarray
    tau: np.ndarray
    k_fuzz: np.ndarray
    metrics: dict[str, Any]
    scenario: dict[str, Any]
    diverged: bool
    diverged_at: float | None
    message: str


@dataclass
class RunData:
    """A run loaded back from its folder; duck-types the parts of ``Result`` that
    figures and reports read.

    Parameters
    ----------
    names : tuple of str
        Degree-of-freedom names, in column order.
    t : ndarray, shape (K,)
        Sample times [s].
    q, q_ref, tau, k_fuzz : ndarray, shape (K, n)
        Positions [m or rad], references, generalized forces [N or N m] and fuzzy gains.
    metrics : dict
        Contents of ``metrics.json``.
    scenario : dict
        The resolved scenario (``[versions]`` removed, see ``versions``).
    versions : dict
        Package versions that produced the run.
    path : Path or None
        Folder the run was read from.
    q_meas, qd_meas, tau_applied : ndarray (K, n) or None
        Measured state and delivered force, from ``signals.csv`` when the run has one.
    signals : dict of str to ndarray (K,)
        The parts' recorded signals (``signals.csv``).
    """

    names: tuple[str, ...]
    t: np.ndarray
    q: np.ndarray
    q_ref: np.ndarray
    tau: np.ndarray
    k_fuzz: np.ndarray
    metrics: dict[str, Any] = field(default_factory=dict)
    scenario: dict[str, Any] = field(default_factory=dict)
    versions: dict[str, Any] = field(default_factory=dict)
    path: Path | None = None
    q_meas: np.ndarray | None = None
    qd_meas: np.ndarray | None = None
    tau_applied: np.ndarray | None = None
    signals: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def e(self) -> np.ndarray:
        """Tracking error ``q_ref - q`` (Eq. 19)."""
        e: np.ndarray = self.q_ref - self.q
        return e

    @property
    def diverged(self) -> bool:
        return bool(self.metrics.get("diverged", False))

    @property
    def diverged_at(self) -> float | None:
        value = self.metrics.get("diverged_at")
        return None if value is None else float(value)

    @property
    def message(self) -> str:
        return str(self.metrics.get("message", ""))

    @property
    def label(self) -> str:
        """Short name used in tables and legends."""
        return str(self.scenario.get("name") or (self.path.name if self.path else "run"))


# Atomic writers live in uvms.fileio; re-exported here for existing callers.


# --------------------------------------------------------------------------- coordinate kinds
def is_angular(dof: str, result: ResultLike | None = None) -> bool:
    """Whether a run's degree of freedom is an angle [rad] rather than a length [m].

    The model registry (:data:`uvms.model.MODELS`) knows it: the run's model is the
    ``plant.model`` of its resolved scenario, which a ``Result`` carries and a run
    folder keeps in ``scenario.toml``, so results in memory and read back by
    :func:`read_run` are answered alike.  Without a registered model (no scenario,
    or a coordinate the model does not name), the coordinate is looked up in every
    registered model; it is a length only if some model names it and all those that
    do call it a length, otherwise an angle (the generalized coordinate of a joint).

    Parameters
    ----------
    dof : str
        Degree-of-freedom name, e.g. ``"pitch"``.
    result : Result-like, optional
        The run (its ``scenario``); ``None`` for the registry-wide lookup.

    Returns
    -------
    bool
    """
    from uvms.model import MODELS

    scenario = getattr(result, "scenario", None)
    plant = scenario.get("plant") if isinstance(scenario, Mapping) else None
    name = plant.get("model") if isinstance(plant, Mapping) else None
    entry: Any = MODELS.get(name) if isinstance(name, str) else None
    if entry is None and isinstance(name, str) and name.endswith(".toml"):
        from uvms.model import model_entry

        try:
            entry = model_entry(name)
        except UVMSError:  # the file is gone or damaged: fall back on the registry-wide answer
            entry = None
    if entry is not None and dof in entry.coordinates:
        return bool(entry.is_angular(dof))
    kinds = {e.is_angular(dof) for e in MODELS.values() if dof in e.coordinates}
    return kinds != {False}


def angular_flags(result: ResultLike) -> tuple[bool, ...]:
    """:func:`is_angular` for each of ``result.names`` (like ``Model.angular``).

    Parameters
    ----------
    result : Result-like
        The run (``names`` and ``scenario``).

    Returns
    -------
    tuple of bool
    """
    return tuple(is_angular(dof, result) for dof in result.names)


def prepare_out_dir(out_dir: str | os.PathLike[str], option: str = "--out") -> Path:
    """Create ``out_dir`` (and parents) and check that files can be written in it.

    Parameters
    ----------
    out_dir : path-like
        The output folder.
    option : str
        Name of the option shown in the error message.

    Returns
    -------
    Path
        The folder, which exists and takes new files.

    Raises
    ------
    ConfigError
        Naming ``option``, if the folder cannot be created or written to.
    """
    if not str(os.fspath(out_dir)).strip():
        # Path("") is the current folder: an empty --out would scatter files there.
        raise ConfigError(option, "empty path", "a folder path")
    path = Path(out_dir)
    if path.exists() and not path.is_dir():
        raise ConfigError(option, f"{str(path)!r} exists and is not a directory")
    try:
        path.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".uvms-probe.", dir=path)
        os.close(fd)
        os.unlink(probe)
    except FileExistsError:
        raise ConfigError(option, f"{str(path)!r} exists and is not a directory") from None
    except OSError as exc:
        raise ConfigError(option, f"cannot write to {str(path)!r}: {exc.strerror or exc}") from None
    return path


# --------------------------------------------------------------------------- TOML writer
_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")
_ESCAPES = {"\\": "\\\\", '"': '\\"', "\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f", "\r": "\\r"}


def _toml_key(key: object) -> str:
    key = str(key)
    return key if _BARE_KEY.match(key) else _toml_string(key)


def _toml_string(s: str) -> str:
    out = []
    for ch in s:
        if ch in _ESCAPES:
            out.append(_ESCAPES[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _toml_value(value: Any, where: str) -> str:
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        x = float(value)
        if math.isnan(x):
            return "nan"
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        text = repr(x)  # shortest repr that round-trips
        return text if any(c in text for c in ".eE") else text + ".0"
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        items = [_toml_value(v, f"{where}[{i}]") for i, v in enumerate(value) if v is not None]
        return "[" + ", ".join(items) + "]"
    if isinstance(value, Mapping):
        items = [
            f"{_toml_key(k)} = {_toml_value(v, f'{where}.{k}')}" for k, v in value.items() if v is not None
        ]
        return "{ " + ", ".join(items) + " }" if items else "{}"
    raise ConfigError(
        where,
        f"cannot be written to TOML (type {type(value).__name__})",
        "str, int, float, bool, lists and tables",
    )


def dumps_toml(data: Mapping[str, Any]) -> str:
    """Serialise a nested dict to TOML text.

    Scalars (str, int, float, bool), lists of those (or of tables, written inline) and
    nested dicts (written as ``[a.b]`` tables) are supported.  ``None`` has no TOML
    spelling, so keys whose value is ``None`` are left out.

    Parameters
    ----------
    data : mapping
        The document.

    Returns
    -------
    str
        TOML text that ``tomllib.loads`` reads back to the same values.
    """
    lines: list[str] = []

    def emit(table: Mapping[str, Any], prefix: tuple[str, ...]) -> None:
        scalars = [(k, v) for k, v in table.items() if v is not None and not isinstance(v, Mapping)]
        tables = [(k, v) for k, v in table.items() if isinstance(v, Mapping)]
        if prefix and (scalars or not tables):
            if lines:
                lines.append("")
            lines.append("[" + ".".join(_toml_key(p) for p in prefix) + "]")
        where = ".".join(prefix)
        for k, v in scalars:
            lines.append(f"{_toml_key(k)} = {_toml_value(v, f'{where}.{k}' if where else str(k))}")
        for k, v in tables:
            emit(v, prefix + (str(k),))

    emit(data, ())
    return "\n".join(lines) + "\n"


def package_versions() -> dict[str, str]:
    """Versions of the packages that determine a run's numbers."""
    versions = {"python": platform.python_version()}
    for pkg in ("uvms", "numpy", "scipy", "numba", "matplotlib"):
        try:
            versions[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            versions[pkg] = "not installed"
    return versions


# --------------------------------------------------------------------------- write / read
def _json_safe(value: Any) -> Any:
    """Convert numpy scalars/arrays and non-finite floats into plain JSON values."""
    if isinstance(value, Mapping):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_json_safe(v) for v in (value.tolist() if isinstance(value, np.ndarray) else value)]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        x = float(value)
        return x if math.isfinite(x) else None
    return value


def _columns(result: ResultLike) -> tuple[list[str], np.ndarray]:
    names = tuple(result.names)
    t = np.asarray(result.t, dtype=np.float64)
    k = t.shape[0]
    n = len(names)
    blocks = {
        "q": result.q,
        "q_ref": result.q_ref,
        "tau": result.tau,
        "k_fuzz": getattr(result, "k_fuzz", None),
    }
    arrays: dict[str, np.ndarray] = {}
    for attr, value in blocks.items():
        if value is None:
            arr = np.full((k, n), np.nan)
        else:
            arr = np.asarray(value, dtype=np.float64)
            if arr.ndim == 1 and n == 1:
                arr = arr[:, None]
        if arr.shape != (k, n):
            raise ConfigError(f"result.{attr}", f"has shape {arr.shape}", f"({k}, {n}) to match t and names")
        arrays[attr] = arr
    arrays["e"] = arrays["q_ref"] - arrays["q"]
    header = ["t"]
    data = [t[:, None]]
    for prefix, attr in COLUMN_GROUPS:
        header += [f"{prefix}{name}" for name in names]
        data.append(arrays[attr])
    return header, np.hstack(data)


def write_timeseries(result: ResultLike, path: str | os.PathLike[str]) -> Path:
    """Write ``timeseries.csv`` for ``result`` atomically (see module docstring).

    Parameters
    ----------
    result : Result-like
        Needs ``names, t, q, q_ref, tau`` and optionally ``k_fuzz``.
    path : path-like
        Destination file.

    Returns
    -------
    Path
    """
    header, table = _columns(result)
    with atomic_path(path) as tmp:
        np.savetxt(tmp, table, delimiter=",", header=",".join(header), comments="", fmt="%.17g")
    return Path(path)


def write_run(result: ResultLike, out_dir: str | os.PathLike[str]) -> dict[str, Path]:
    """Write a run's ``timeseries.csv``, ``metrics.json`` and ``scenario.toml``.

    Parameters
    ----------
    result : Result-like
        Needs ``names, t, q, q_ref, tau, k_fuzz, metrics, scenario, message``.
    out_dir : path-like
        Folder (created if missing).

    Returns
    -------
    dict
        ``{"timeseries": path, "metrics": path, "scenario": path}``.
    """
    out = prepare_out_dir(out_dir)
    metrics = dict(result.metrics)
    metrics.setdefault("diverged", bool(getattr(result, "diverged", False)))
    metrics.setdefault("diverged_at", getattr(result, "diverged_at", None))
    metrics["message"] = str(getattr(result, "message", "") or "")
    scenario_doc = dict(result.scenario)
    scenario_doc.pop("versions", None)
    scenario_doc["versions"] = package_versions()
    # Serialise everything before the first write, so a value that cannot be written
    # fails before any file of the run has been replaced.
    toml_text = dumps_toml(scenario_doc)
    json_text = json.dumps(_json_safe(metrics), indent=2, allow_nan=False) + "\n"
    signals = _signal_table(result)
    paths = {"timeseries": write_timeseries(result, out / TIMESERIES)}
    if signals is not None:
        header, table = signals
        with atomic_path(out / SIGNALS) as tmp:
            np.savetxt(tmp, table, delimiter=",", header=",".join(header), comments="", fmt="%.17g")
        paths["signals"] = out / SIGNALS
    paths["metrics"] = write_text_atomic(out / METRICS, json_text)
    paths["scenario"] = write_text_atomic(out / SCENARIO, toml_text)
    if signals is None and (out / SIGNALS).exists():
        (out / SIGNALS).unlink()  # a previous run's: it would not belong to this one
    return paths


def _signal_table(result: ResultLike) -> tuple[list[str], np.ndarray] | None:
    """The ``signals.csv`` table of a run, or ``None`` when it has nothing beyond the time series."""
    names = tuple(result.names)
    t = np.asarray(result.t, dtype=np.float64)
    parts: dict[str, np.ndarray] = dict(getattr(result, "signals", None) or {})
    blocks: list[Any] = [getattr(result, a, None) for a in ("q_meas", "qd_meas", "tau_applied")]
    qd = getattr(result, "qd", None)
    same = blocks[0] is None or (
        np.array_equal(blocks[0], result.q, equal_nan=True)
        and (blocks[2] is None or np.array_equal(blocks[2], result.tau, equal_nan=True))
        and (blocks[1] is None or qd is None or np.array_equal(blocks[1], qd, equal_nan=True))
    )
    if not parts and same:
        return None
    header = ["t"]
    data = [t[:, None]]
    for prefix, block in zip(("qm_", "qdm_", "taua_"), blocks, strict=True):
        arr = np.full((t.shape[0], len(names)), np.nan) if block is None else np.asarray(block, float)
        header += [f"{prefix}{n}" for n in names]
        data.append(arr.reshape(t.shape[0], len(names)))
    for key in sorted(parts):
        header.append(key)
        data.append(np.asarray(parts[key], dtype=np.float64).reshape(-1, 1))
    return header, np.hstack(data)


def read_signals(path: str | os.PathLike[str], names: tuple[str, ...]) -> dict[str, Any]:
    """Read ``signals.csv``: ``{"q_meas", "qd_meas", "tau_applied", "signals"}``.

    Parameters
    ----------
    path : path-like
        The file.
    names : tuple of str
        The run's degree-of-freedom names (from ``timeseries.csv``).

    Returns
    -------
    dict
    """
    path = Path(path)
    try:
        with path.open(encoding="utf-8") as fh:
            header = fh.readline().strip().split(",")
        table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2, dtype=np.float64)
    except OSError as exc:
        raise FileFormatError(str(path), None, f"cannot read: {exc.strerror or exc}") from None
    except ValueError as exc:
        raise FileFormatError(str(path), None, f"not a numeric table: {exc}") from None
    n = len(names)
    expected = ["t"] + [f"{p}{d}" for p in ("qm_", "qdm_", "taua_") for d in names]
    if header[: len(expected)] != expected:
        raise FileFormatError(
            str(path), 1, f"unexpected columns {header[: len(expected)]}; expected {expected}"
        )
    if table.size == 0:
        table = np.empty((0, len(header)))
    if table.shape[1] != len(header):
        raise FileFormatError(str(path), 2, f"rows have {table.shape[1]} values, header {len(header)}")
    return {
        "q_meas": table[:, 1 : 1 + n],
        "qd_meas": table[:, 1 + n : 1 + 2 * n],
        "tau_applied": table[:, 1 + 2 * n : 1 + 3 * n],
        "signals": {key: table[:, i] for i, key in enumerate(header) if i >= len(expected)},
    }


def read_timeseries(path: str | os.PathLike[str]) -> tuple[tuple[str, ...], dict[str, np.ndarray]]:
    """Read ``timeseries.csv``.

    Parameters
    ----------
    path : path-like
        The file.

    Returns
    -------
    names : tuple of str
        Degree-of-freedom names.
    columns : dict
        ``{"t": (K,), "q": (K, n), "q_ref": ..., "e": ..., "tau": ..., "k_fuzz": ...}``.
    """
    path = Path(path)
    try:
        with path.open(encoding="utf-8") as fh:
            header = fh.readline().strip().split(",")
    except OSError as exc:
        raise FileFormatError(str(path), None, f"cannot read: {exc.strerror or exc}") from None
    if not header or header[0] != "t":
        raise FileFormatError(str(path), 1, "header must start with column 't'")
    names = tuple(c[2:] for c in header if c.startswith("q_") and not c.startswith("q_ref_"))
    expected = ["t"] + [f"{p}{n}" for p, _ in COLUMN_GROUPS for n in names]
    if header != expected:
        raise FileFormatError(str(path), 1, f"unexpected columns {header}; expected {expected}")
    try:
        table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2, dtype=np.float64)
    except ValueError as exc:
        raise FileFormatError(str(path), None, f"not a numeric table: {exc}") from None
    if table.size == 0:
        table = np.empty((0, len(header)))
    if table.shape[1] != len(header):
        raise FileFormatError(str(path), 2, f"rows have {table.shape[1]} values, header {len(header)}")
    n = len(names)
    cols = {"t": table[:, 0]}
    for g, (_, attr) in enumerate(COLUMN_GROUPS):
        cols[attr] = table[:, 1 + g * n : 1 + (g + 1) * n]
    return names, cols


def read_run(run_dir: str | os.PathLike[str]) -> RunData:
    """Load a run folder written by :func:`write_run`.

    Parameters
    ----------
    run_dir : path-like
        The folder.

    Returns
    -------
    RunData

    Raises
    ------
    FileFormatError
        If a file is missing or does not parse.
    """
    folder = Path(run_dir)
    for name in (TIMESERIES, METRICS, SCENARIO):
        if not (folder / name).is_file():
            raise FileFormatError(str(folder), None, f"not a uvms run folder: {name} missing")
    names, cols = read_timeseries(folder / TIMESERIES)
    try:
        metrics = json.loads((folder / METRICS).read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise FileFormatError(str(folder / METRICS), exc.lineno, exc.msg) from None
    try:
        scenario = tomllib.loads((folder / SCENARIO).read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise FileFormatError(str(folder / SCENARIO), None, str(exc)) from None
    versions = scenario.pop("versions", {})
    extra = read_signals(folder / SIGNALS, names) if (folder / SIGNALS).is_file() else {}
    return RunData(
        names=names,
        t=cols["t"],
        q=cols["q"],
        q_ref=cols["q_ref"],
        tau=cols["tau"],
        k_fuzz=cols["k_fuzz"],
        metrics=metrics,
        scenario=scenario,
        versions=versions,
        path=folder,
        **extra,
    )
