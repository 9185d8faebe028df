"""The numeric model object shared by every UVMS description.

A :class:`Model` couples compiled kernels (one generated module per model
*structure*, see :mod:`uvms.model.codegen`) with a frozen parameter dataclass
and its runtime vector ``p``.  Changing a parameter value never re-derives or
recompiles: :meth:`Model.with_params` returns a model with the same kernels and
a new ``p``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import pickle
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from uvms.cache import cache_dir
from uvms.errors import ConfigError
from uvms.fileio import write_bytes_atomic
from uvms.model import _files
from uvms.validation import check_state


class ModelKernels(NamedTuple):
    """Compiled entry points of a model (module-level ``numba.njit`` dispatchers).

    All take contiguous float64 arrays, write into ``out`` and allocate
    nothing, so a jitted simulation loop can receive them as arguments.

    Attributes
    ----------
    mass_matrix : callable
        ``mass_matrix(q, p, out_nn)``: ``M(q)``.
    coriolis : callable
        ``coriolis(q, qd, p, out_n)``: ``C(q, q̇)`` of Eq. 8.
    drag : callable
        ``drag(q, qd, p, out_n)``: ``D(q, q̇)``.
    restoring : callable
        ``restoring(q, p, out_n)``: ``h(q)``.
    forward_dynamics : callable
        ``forward_dynamics(q, qd, tau, p, out_n)``: ``q̈`` from
        ``M q̈ = τ − C − D − h``.
    kinetic_energy : callable
        ``kinetic_energy(q, qd, p) -> float``.
    potential_energy : callable
        ``potential_energy(q, p) -> float``.
    coriolis_matrix : callable
        ``coriolis_matrix(q, qd, p, out_nn)``: Christoffel-symbol matrix with
        ``coriolis_matrix · q̇ = coriolis``.
    """

    mass_matrix: Callable
    coriolis: Callable
    drag: Callable
    restoring: Callable
    forward_dynamics: Callable
    kinetic_energy: Callable
    potential_energy: Callable
    coriolis_matrix: Callable


@dataclasses.dataclass(frozen=True)
class CompiledStructure:
    """Kernels and metadata of one model structure (shared by many parameter sets).

    Parameters
    ----------
    key : str
        Cache key (hash of the structure description).
    names : tuple of str
        Generalized coordinate names.
    param_names : tuple of str
        Names of the entries of the parameter vector.
    angular : tuple of bool
        Which coordinates are angles [rad] (the others are positions [m]).
    kernels : ModelKernels
        The compiled entry points.
    derived_in : float
        Seconds spent deriving and generating code (0 when loaded from cache).
    from_cache : bool
        Whether the generated module was found on disk.
    """

    key: str
    names: tuple[str, ...]
    param_names: tuple[str, ...]
    angular: tuple[bool, ...]
    kernels: ModelKernels
    derived_in: float
    from_cache: bool


_STRUCTURES: dict[str, CompiledStructure] = {}
_DERIVERS: dict[str, Callable[[], Any]] = {}


def structure_key(structure: dict[str, Any]) -> str:
    """Hash of a JSON-serialisable structure description (the cache key).

    Parameters
    ----------
    structure : dict
        Everything that changes the symbolic derivation (active coordinates,
        DH structure, switches), but no parameter values.

    Returns
    -------
    str
        A 20-character hexadecimal key.
    """
    blob = json.dumps({"structure": structure, "codegen": _files.CODEGEN_VERSION},
                      sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(blob.encode()).hexdigest()[:20]


def get_structure(structure: dict[str, Any], derive: Callable[[], Any],
                  angular: tuple[bool, ...]) -> CompiledStructure:
    """Load the kernels of a structure from the cache, deriving them if absent.

    Parameters
    ----------
    structure : dict
        JSON-serialisable structure description (see :func:`structure_key`).
    derive : callable
        ``derive() -> SymbolicModel``, called only on a cache miss.
    angular : tuple of bool
        Which coordinates are angles.

    Returns
    -------
    CompiledStructure
    """
    key = structure_key(structure)
    _DERIVERS.setdefault(key, derive)
    if key in _STRUCTURES:
        return _STRUCTURES[key]
    folder = cache_dir("models")
    src = folder / f"uvms_model_{key}.py"
    meta_path = folder / f"uvms_model_{key}.json"
    from_cache = src.exists() and meta_path.exists()
    t0 = time.perf_counter()
    meta = None
    if from_cache:
        try:
            meta = json.loads(meta_path.read_text(encoding="utf-8"))
            # a damaged or foreign file is re-derived rather than trusted
            from_cache = meta.get("structure") == json.loads(json.dumps(structure))
        except (OSError, ValueError, AttributeError):
            from_cache = False
    if not from_cache:
        from uvms.model import codegen  # SymPy only when deriving

        sym = derive()
        source = codegen.generate_source(sym, key)
        meta = {
            "names": [s.name for s in sym.q],
            "param_names": [s.name for s in sym.params],
            "structure": structure,
        }
        _write_pickle(folder / f"uvms_model_{key}.sym.pickle", sym)
        _files.write_atomic(src, source)
        _files.write_atomic(meta_path, json.dumps(meta, indent=1))
    mod = _files.import_generated(src, f"uvms_model_{key}")
    kernels = ModelKernels(**{name: getattr(mod, name) for name in ModelKernels._fields})
    st = CompiledStructure(
        key=key, names=tuple(meta["names"]), param_names=tuple(meta["param_names"]),
        angular=tuple(angular), kernels=kernels,
        derived_in=0.0 if from_cache else time.perf_counter() - t0, from_cache=from_cache,
    )
    _STRUCTURES[key] = st
    return st


def _write_pickle(path: Path, obj: Any) -> None:
    """Pickle ``obj`` to ``path`` atomically (temporary file + ``os.replace``)."""
    write_bytes_atomic(path, pickle.dumps(obj))


class Model:
    """A UVMS dynamics model ``M(q) q̈ + C(q, q̇) + D(q, q̇) + h(q) = τ`` (Eq. 18).

    Built by :func:`uvms.model.paper_4dof`, :func:`uvms.model.paper_8dof` or
    :func:`uvms.model.build_model`; not meant to be constructed directly.

    Parameters
    ----------
    structure : CompiledStructure
        Compiled kernels and metadata.
    params : dataclass
        Frozen, validated parameter dataclass with a ``runtime_values()``
        method returning ``{name: float}`` for every runtime parameter.
    """

    def __init__(self, structure: CompiledStructure, params: Any) -> None:
        self._st = structure
        self.params = params
        values = params.runtime_values()
        missing = [k for k in structure.param_names if k not in values]
        if missing:  # pragma: no cover - a builder bug, not a user error
            raise RuntimeError(f"parameters missing from runtime_values(): {missing}")
        self.p = np.ascontiguousarray([values[k] for k in structure.param_names],
                                      dtype=np.float64)
        self.p.setflags(write=False)

    # -- metadata ---------------------------------------------------------
    @property
    def n(self) -> int:
        """Number of generalized coordinates."""
        return len(self._st.names)

    @property
    def names(self) -> tuple[str, ...]:
        """Names of the generalized coordinates."""
        return self._st.names

    @property
    def param_names(self) -> tuple[str, ...]:
        """Name of each entry of :attr:`p`."""
        return self._st.param_names

    @property
    def angular(self) -> tuple[bool, ...]:
        """Which coordinates are angles [rad]."""
        return self._st.angular

    @property
    def kernels(self) -> ModelKernels:
        """Compiled entry points (see :class:`ModelKernels`)."""
        return self._st.kernels

    @property
    def key(self) -> str:
        """Cache key of the model structure."""
        return self._st.key

    @property
    def structure(self) -> CompiledStructure:
        """Compiled structure shared by every parameter set of this model."""
        return self._st

    def param_index(self, name: str) -> int:
        """Index of a runtime parameter in :attr:`p`.

        Parameters
        ----------
        name : str
            Parameter name, e.g. ``"m_l"``.

        Returns
        -------
        int
        """
        try:
            return self._st.param_names.index(name)
        except ValueError:
            raise ConfigError(name, "is not a runtime parameter of this model",
                              ", ".join(self._st.param_names)) from None

    def with_params(self, **changes: Any) -> Model:
        """Return a model with changed parameters, sharing the compiled kernels.

        Runtime parameters only change :attr:`p`.  A change of structure (e.g.
        ``energy="literal"`` or ``active=...`` on the 8-DOF parameters) returns
        the model of the new structure, derived or loaded from the cache.

        Parameters
        ----------
        **changes
            Field values of the parameter dataclass.

        Returns
        -------
        Model
        """
        if hasattr(self.params, "replace"):
            new = self.params.replace(**changes)
        else:
            fields = {f.name for f in dataclasses.fields(self.params)}
            for k in changes:
                if k not in fields:
                    raise ConfigError(k, "unknown parameter", ", ".join(sorted(fields)))
            new = dataclasses.replace(self.params, **changes)
        if hasattr(new, "structure") and structure_key(new.structure()) != self.key:
            # A structural change (switch, active coordinates, a DH length to or
            # from zero) needs other kernels: derive or load them.
            from uvms.model.factory import build_model

            desc = new.description() if hasattr(new, "description") else new
            return build_model(desc, params=new)
        return Model(self._st, new)

    def symbolic(self):
        """Return the symbolic derivation (:class:`~uvms.model.symbolic.SymbolicModel`).

        Returns
        -------
        SymbolicModel
            Loaded from the cache folder, where the derivation stored it.
        """
        path = cache_dir("models") / f"uvms_model_{self.key}.sym.pickle"
        try:
            with open(path, "rb") as fh:
                return pickle.load(fh)
        except (OSError, pickle.UnpicklingError, EOFError):
            derive = _DERIVERS.get(self.key)
            if derive is None:  # pragma: no cover - structure built elsewhere
                raise
            sym = derive()  # the cache was cleaned: derive again and store it
            _write_pickle(path, sym)
            return sym

    def __repr__(self) -> str:
        return f"Model(n={self.n}, names={self.names}, key={self.key!r})"

    # -- numpy-facing evaluation -----------------------------------------
    def _q(self, q):
        return check_state("q", q, self.n)

    def _qd(self, qd):
        return check_state("qd", qd, self.n)

    def mass_matrix(self, q) -> np.ndarray:
        """Mass matrix ``M(q)`` (Eq. 8), shape ``(n, n)``.

        Parameters
        ----------
        q : array_like
            Generalized coordinates, shape ``(n,)``.

        Returns
        -------
        numpy.ndarray
        """
        out = np.empty((self.n, self.n))
        self.kernels.mass_matrix(self._q(q), self.p, out)
        return out

    def coriolis(self, q, qd) -> np.ndarray:
        """Coriolis/centrifugal vector ``C(q, q̇)`` of Eq. 8, shape ``(n,)``.

        Parameters
        ----------
        q, qd : array_like
            Coordinates and rates, shape ``(n,)``.

        Returns
        -------
        numpy.ndarray
        """
        out = np.empty(self.n)
        self.kernels.coriolis(self._q(q), self._qd(qd), self.p, out)
        return out

    def coriolis_matrix(self, q, qd) -> np.ndarray:
        """Coriolis matrix from Christoffel symbols, shape ``(n, n)``.

        Parameters
        ----------
        q, qd : array_like
            Coordinates and rates, shape ``(n,)``.

        Returns
        -------
        numpy.ndarray
            ``C`` with ``C @ qd == coriolis(q, qd)`` and ``Ṁ − 2C`` skew.
        """
        out = np.empty((self.n, self.n))
        self.kernels.coriolis_matrix(self._q(q), self._qd(qd), self.p, out)
        return out

    def drag(self, q, qd) -> np.ndarray:
        """Generalized drag forces ``D(q, q̇)`` (Eq. 9–12), shape ``(n,)``.

        Parameters
        ----------
        q, qd : array_like
            Coordinates and rates, shape ``(n,)``.

        Returns
        -------
        numpy.ndarray
        """
        out = np.empty(self.n)
        self.kernels.drag(self._q(q), self._qd(qd), self.p, out)
        return out

    def restoring(self, q) -> np.ndarray:
        """Restoring forces ``h(q)`` (Eq. 13–17), shape ``(n,)``.

        Parameters
        ----------
        q : array_like
            Generalized coordinates, shape ``(n,)``.

        Returns
        -------
        numpy.ndarray
        """
        out = np.empty(self.n)
        self.kernels.restoring(self._q(q), self.p, out)
        return out

    def forward_dynamics(self, q, qd, tau, t: float = 0.0) -> np.ndarray:
        """Accelerations ``q̈`` solving ``M q̈ + C + D + h = τ`` (Eq. 18).

        Parameters
        ----------
        q, qd : array_like
            Coordinates and rates, shape ``(n,)``.
        tau : array_like
            Generalized forces, shape ``(n,)`` (disturbances already removed).
        t : float
            Time [s]; the model is time-invariant, the argument exists so that
            the signature matches a simulator's right-hand side.

        Returns
        -------
        numpy.ndarray
        """
        out = np.empty(self.n)
        tau = check_state("tau", tau, self.n)
        self.kernels.forward_dynamics(self._q(q), self._qd(qd), tau, self.p, out)
        return out

    def kinetic_energy(self, q, qd) -> float:
        """Kinetic energy ``T(q, q̇)`` [J] (Eq. 1–5).

        Parameters
        ----------
        q, qd : array_like
            Coordinates and rates, shape ``(n,)``.

        Returns
        -------
        float
        """
        return float(self.kernels.kinetic_energy(self._q(q), self._qd(qd), self.p))

    def potential_energy(self, q) -> float:
        """Potential energy ``u(q)`` of gravity and buoyancy [J] (Eq. 13).

        Parameters
        ----------
        q : array_like
            Generalized coordinates, shape ``(n,)``.

        Returns
        -------
        float
        """
        return float(self.kernels.potential_energy(self._q(q), self.p))
