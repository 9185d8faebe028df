"""Gain tuners that wrap a controller: the fuzzy tuner of Section 4.1.

A tuner is a controller wrapper.  At each sample it computes a gain schedule
``g`` (one value per coordinate) and hands it to the wrapped controller's
update, which multiplies its tunable gains by ``g`` (for the proposed law,
``k1 = N1 g`` and ``k2 = N2 g``, Eq. 31; for SMC, ``K g``; for PID, every gain).
Any controller whose class sets ``tunable = True`` can be wrapped.

The fuzzy tuner's inputs are the PID sliding surface and its rate,
``s = ė + λ e + (λ²/2) ∫e dt`` and ``ṡ`` by backward difference
(READING.md §3), divided by scale factors and clipped to [−1, 1]; the output
``k_fuzz ∈ [0, 1]`` comes from the Mamdani FIS of Table 2 evaluated by the
compiled kernel of :mod:`uvms.fuzzy` (one evaluation per coordinate and sample).

Tuner state ``ts``: ``[0, n)`` ∫e dt, ``[n, 2n)`` previous ``s``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from typing import Any, ClassVar, NamedTuple

import numba as nb
import numpy as np

from uvms.control.base import Controller, as_array, check_keys, per_dof
from uvms.errors import ConfigError


@nb.njit(cache=True)
def fuzzy_inputs(tp, ts, k, L, e, ed, xin):
    """Fill ``xin[i] = (clip(s_i / s_scale_i), clip(ṡ_i / ṡ_scale_i))`` and update ``ts``."""
    lam, s_scale, sd_scale = tp
    n = e.shape[0]
    for i in range(n):
        ts[i] += e[i] * L
        s = ed[i] + lam[i] * e[i] + 0.5 * lam[i] * lam[i] * ts[i]
        sdot = 0.0
        if k > 0:
            sdot = (s - ts[n + i]) / L
        ts[n + i] = s
        a = s / s_scale[i]
        b = sdot / sd_scale[i]
        xin[i, 0] = min(1.0, max(-1.0, a))
        xin[i, 1] = min(1.0, max(-1.0, b))


_FIS_CACHE: dict[str, Any] = {}


def resolve_fis(spec: str, field: str = "controller.tuner.fis") -> Any:
    """Return the FIS named by ``spec`` (``"paper"`` or a .fis/.fll path), cached per process.

    Parameters
    ----------
    spec : str
        ``"paper"`` for :func:`uvms.fuzzy.paper_fis`, otherwise a file path.
    field : str
        Dotted key for error messages.

    Returns
    -------
    object
        The FIS (with ``compile()`` and ``evaluate()``).
    """
    if spec in _FIS_CACHE:
        return _FIS_CACHE[spec]
    import uvms.fuzzy as fz

    if spec == "paper":
        fis = fz.paper_fis()
    else:
        import os

        if not os.path.exists(spec):
            raise ConfigError(field, f"file not found: {spec!r}", "'paper' or a .fis/.fll path")
        fis = fz.load_fis(spec)
    n_in, n_out = len(getattr(fis, "inputs", ())), len(getattr(fis, "outputs", ()))
    if n_in != 2 or n_out < 1:
        raise ConfigError(field, f"the FIS has {n_in} inputs and {n_out} outputs",
                          "two inputs (s, sdot) and at least one output")
    _FIS_CACHE[spec] = fis
    return fis


_COMPILED: dict[tuple[int, str, int], Any] = {}

#: How the tuner evaluates the FIS: the compiled Mamdani kernel, or a table of its surface.
SURFACES = ("exact", "table")


class SurfaceTable(NamedTuple):
    """A FIS surface sampled on a regular grid, evaluated by bilinear interpolation.

    Same ``(fn, data)`` shape as :class:`uvms.fuzzy.compiled.CompiledFIS`:
    ``fn(data, x)`` with ``data = (values (m, m), lo (2,), step (2,))``.
    """

    fn: Any
    data: tuple


@nb.njit(cache=True)
def table_eval(data, x):
    """Bilinear interpolation of the sampled surface at ``x`` (clipped to the grid)."""
    values, lo, step = data
    m0 = values.shape[0] - 1
    m1 = values.shape[1] - 1
    u = (x[0] - lo[0]) / step[0]
    v = (x[1] - lo[1]) / step[1]
    u = min(float(m0), max(0.0, u))
    v = min(float(m1), max(0.0, v))
    i = min(int(u), m0 - 1)
    j = min(int(v), m1 - 1)
    fu = u - i
    fv = v - j
    return ((1.0 - fu) * ((1.0 - fv) * values[i, j] + fv * values[i, j + 1])
            + fu * ((1.0 - fv) * values[i + 1, j] + fv * values[i + 1, j + 1]))


def surface_table(fis: Any, points: int = 401) -> SurfaceTable:
    """Sample a two-input FIS on ``points × points`` nodes of [−1, 1]², cached on disk.

    Parameters
    ----------
    fis : FIS
        Two inputs on [−1, 1] (the tuner clips its inputs to that square).
    points : int
        Nodes per input.

    Returns
    -------
    SurfaceTable
    """
    import hashlib
    import io
    import pickle

    from uvms.cache import cache_dir
    from uvms.fileio import write_bytes_atomic

    key = hashlib.sha256(pickle.dumps((fis, points))).hexdigest()[:20]
    path = cache_dir("fuzzy-tables") / f"surface_{key}.npy"
    if path.exists():
        values = np.load(path)
    else:
        grid = np.linspace(-1.0, 1.0, points)
        S, SD = np.meshgrid(grid, grid, indexing="ij")
        values = np.ascontiguousarray(np.asarray(fis.evaluate(S, SD), dtype=np.float64))
        buf = io.BytesIO()
        np.save(buf, values)
        write_bytes_atomic(path, buf.getvalue())
    step = 2.0 / (points - 1)
    return SurfaceTable(table_eval, (values, as_array([-1.0, -1.0]), as_array([step, step])))


@dataclasses.dataclass(frozen=True)
class FuzzyGainTuner(Controller):
    """Fuzzy gain scheduling wrapped around a tunable controller (Section 4.1, Table 2).

    Parameters
    ----------
    L : float
        Control period [s]; must equal the wrapped controller's.
    inner : Controller
        The controller whose gains are scheduled.
    fis : object
        A FIS with two inputs (``s``, ``ṡ`` on [−1, 1]) and one output on [0, 1]
        (default: :func:`uvms.fuzzy.paper_fis`).
    lam : tuple of float
        Slope λ of the surface fed to the FIS (default: the inner controller's λ).
    s_scale, sdot_scale : tuple of float
        Scale factors dividing ``s`` and ``ṡ`` before clipping (READING.md §3; ours).
    fis_name : str
        How the FIS was named in the scenario (for the record).
    surface : {"table", "exact"}
        ``"exact"`` (default): the compiled Mamdani kernel at every sample;
        ``"table"``: its surface sampled on a 401 × 401 grid of [−1, 1]² and
        interpolated bilinearly (somewhat faster, approximate; the interpolation
        error is documented in docs/simulation.md).
    """

    type_name: ClassVar[str] = "fuzzy"
    keys: ClassVar[tuple[str, ...]] = ("type", "fis", "lambda", "s_scale", "sdot_scale",
                                       "surface")
    defaults: ClassVar[dict[str, Any]] = {"fis": "paper", "s_scale": 5.0, "sdot_scale": 50.0,
                                          "surface": "exact"}

    inner: Controller | None = None
    fis: Any = None
    lam: tuple[float, ...] = ()
    s_scale: tuple[float, ...] = ()
    sdot_scale: tuple[float, ...] = ()
    fis_name: str = "paper"
    surface: str = "table"

    def __post_init__(self) -> None:
        if self.inner is None or not self.inner.tunable:
            name = getattr(self.inner, "type_name", None)
            raise ConfigError("controller.tuner", f"controller {name!r} has no gains to tune",
                              "a tunable controller (tdc-tsm-pid, smc, pid)")
        if self.L != self.inner.L:
            raise ConfigError("controller.tuner", "period differs from the wrapped controller's")

    # Everything that computes τ is the wrapped controller's.
    @property
    def needs_model(self) -> bool:
        return self.inner.needs_model

    @property
    def nominal(self) -> str:
        return self.inner.nominal

    @property
    def surface_lambda(self) -> tuple[float, ...] | None:
        return self.inner.surface_lambda

    @property
    def base(self) -> Controller:
        return self.inner

    def step_function(self) -> Callable:
        return self.inner.step_function()

    def pack(self, n: int) -> tuple[np.ndarray, ...]:
        return self.inner.pack(n)

    def state_size(self, n: int) -> int:
        return self.inner.state_size(n)

    def tuner_parts(self) -> FuzzyGainTuner:
        return self

    # The tuner's own part.
    def inputs_function(self) -> Callable:
        """The ``numba.njit`` function computing the FIS inputs (:func:`fuzzy_inputs`)."""
        return fuzzy_inputs

    def tuner_pack(self, n: int) -> tuple[np.ndarray, ...]:
        """Parameter tuple ``tp`` of :func:`fuzzy_inputs`."""
        return (as_array(self.lam, n, "controller.tuner.lambda"),
                as_array(self.s_scale, n, "controller.tuner.s_scale"),
                as_array(self.sdot_scale, n, "controller.tuner.sdot_scale"))

    def tuner_state_size(self, n: int) -> int:
        """Length of the tuner state ``ts``."""
        return 2 * n

    def compiled_fis(self) -> Any:
        """The FIS as ``(fn, data)``, built once per process, FIS object and surface mode."""
        key = (id(self.fis), self.surface, 401)
        hit = _COMPILED.get(key)
        if hit is None or hit[0] is not self.fis:
            kern = self.fis.compile() if self.surface == "exact" else surface_table(self.fis)
            hit = (self.fis, kern)
            _COMPILED[key] = hit
        return hit[1]

    @classmethod
    def wrap(cls, inner: Controller, cfg: Mapping[str, Any], n: int,
             prefix: str = "controller.tuner") -> FuzzyGainTuner:
        """Wrap ``inner`` using a scenario's ``[controller.tuner]`` table.

        Parameters
        ----------
        inner : Controller
            The controller to tune.
        cfg : mapping
            Keys ``fis`` (default ``"paper"``), ``lambda`` (default: inner's λ or 5),
            ``s_scale`` (default 5), ``sdot_scale`` (default 50).
        n : int
            Number of coordinates.
        prefix : str
            Dotted prefix for error messages.

        Returns
        -------
        FuzzyGainTuner
        """
        check_keys(cfg, cls.keys, prefix)
        fis_name = cfg.get("fis", "paper")
        if not isinstance(fis_name, str):
            raise ConfigError(f"{prefix}.fis", f"must be a string, got {fis_name!r}",
                              "'paper' or a .fis/.fll path")
        lam_default = inner.surface_lambda or 5.0
        return cls(
            L=inner.L,
            inner=inner,
            fis=resolve_fis(fis_name, f"{prefix}.fis"),
            lam=per_dof(f"{prefix}.lambda", cfg.get("lambda", list(lam_default)
                                                    if isinstance(lam_default, tuple)
                                                    else lam_default), n, positive=True),
            s_scale=per_dof(f"{prefix}.s_scale", cls.default(cfg, "s_scale"), n, positive=True),
            sdot_scale=per_dof(f"{prefix}.sdot_scale", cls.default(cfg, "sdot_scale"), n,
                               positive=True),
            fis_name=fis_name,
            surface=_surface(f"{prefix}.surface", cls.default(cfg, "surface")),
        )


def _surface(field: str, value: Any) -> str:
    if value not in SURFACES:
        raise ConfigError(field, f"unknown value {value!r}", ", ".join(SURFACES))
    return value


#: Registry of tuner names -> wrapper classes.
TUNERS: dict[str, type[FuzzyGainTuner]] = {"fuzzy": FuzzyGainTuner}
