"""Gain tuners: the fuzzy tuner of Section 4.1, a part of kind ``"tuner"``.

A tuner computes, at each sample, one gain per coordinate and hands it to the
controller's update, which multiplies its tunable gains by it (for the proposed
law, ``k1 = N1 g`` and ``k2 = N2 g``, Eq. 31; for SMC, ``K g``; for PID, every
gain).  Any controller whose class sets ``tunable = True`` can be tuned.

The tuner's compiled functions (signatures of ``uvms.sim.loop``)::

    tuner_features(tp, ts, k, t, L, q, qd, qr, qdr, x)   x: (n, features)
    tuner_kernel(data_i, x_i) -> g_i                      one evaluation per coordinate

The fuzzy tuner's features are the PID sliding surface and its rate,
``s = ė + λ e + (λ²/2) ∫e dt`` and ``ṡ`` by backward difference
(READING.md §3), divided by scale factors and clipped to [−1, 1]; its kernel is
the Mamdani FIS of Table 2 compiled by :mod:`uvms.fuzzy` (or a table of its
surface), and its output ``k_fuzz ∈ [0, 1]`` is the gain.  Each coordinate has
its own copy of the kernel's data, so a FIS with state (the ``hold`` no-fire
policy) keeps one state per coordinate.

Tuner state ``ts``: :data:`FUZZY_LAYOUT` (``integral`` ∫e dt, ``s_prev`` the previous ``s``).
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable, Mapping
from typing import Any, ClassVar, Self

import numba as nb
import numpy as np

from uvms.cache import file_digest, numba_cache_depends_on
from uvms.control.base import REGISTRY, Controller, as_array, check_keys
from uvms.errors import ConfigError
from uvms.fuzzy import load_fis, paper_fis
from uvms.fuzzy.table import SurfaceTable, surface_table, table_eval
from uvms.parts import BuildContext, Layout, Part, Registry
from uvms.validation import POSITIVE, Range, Spec

__all__ = [
    "FUZZY_LAYOUT",
    "SURFACES",
    "TUNERS",
    "FuzzyGainTuner",
    "Tuner",
    "SurfaceTable",
    "fuzzy_inputs",
    "resolve_fis",
    "surface_table",
    "table_eval",
]

#: Registry of ``controller.tuner.type`` names (``"none"`` means no tuner).
TUNERS: Registry[type[Tuner]] = Registry("tuner", "controller.tuner.type")

#: State of the fuzzy tuner.
FUZZY_LAYOUT = Layout(integral=lambda n: n, s_prev=lambda n: n)


# the cached code of this module's functions is kept in the uvms cache, named by content
numba_cache_depends_on(__file__, ())


@nb.njit(cache=True)
def fuzzy_inputs(
    tp: tuple[np.ndarray, ...],
    ts: np.ndarray,
    k: int,
    t: float,
    L: float,
    q: np.ndarray,
    qd: np.ndarray,
    qr: np.ndarray,
    qdr: np.ndarray,
    xin: np.ndarray,
) -> None:
    """Fill ``xin[i] = (clip(s_i / s_scale_i), clip(ṡ_i / ṡ_scale_i))`` and update ``ts``."""
    lam, s_scale, sd_scale, off = tp
    n = q.shape[0]
    i_int, i_prev = off[0], off[1]
    for i in range(n):
        e = qr[i] - q[i]
        ed = qdr[i] - qd[i]
        ts[i_int + i] += e * L
        s = ed + lam[i] * e + 0.5 * lam[i] * lam[i] * ts[i_int + i]
        sdot = 0.0
        if k > 0:
            sdot = (s - ts[i_prev + i]) / L
        ts[i_prev + i] = s
        a = s / s_scale[i]
        b = sdot / sd_scale[i]
        xin[i, 0] = min(1.0, max(-1.0, a))
        xin[i, 1] = min(1.0, max(-1.0, b))


_FIS_CACHE: dict[str, Any] = {}


def resolve_fis(spec: str, field: str = "controller.tuner.fis") -> Any:
    """Return the FIS named by ``spec`` (``"paper"`` or a .fis/.fll path), cached per process.

    A file is cached by its contents: an edited file is read again.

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
    key: str | None = spec
    if spec != "paper":
        if not os.path.exists(spec):
            raise ConfigError(field, f"file not found: {spec!r}", "'paper' or a .fis/.fll path")
        try:  # by content: an edited file is read again, the same file under two paths once
            # the suffix too: it picks the reader (.fis or .fll)
            key = f"{os.path.splitext(spec)[1].lower()}:sha256:{file_digest(spec)}"
        except OSError:  # unreadable (a folder, no permission): load_fis says why
            key = None
    if key in _FIS_CACHE:
        return _FIS_CACHE[key]
    fis = paper_fis() if spec == "paper" else load_fis(spec)
    n_in, n_out = len(getattr(fis, "inputs", ())), len(getattr(fis, "outputs", ()))
    if n_in != 2 or n_out < 1:
        raise ConfigError(
            field,
            f"the FIS has {n_in} inputs and {n_out} outputs",
            "two inputs (s, sdot) and at least one output",
        )
    if key is not None:
        _FIS_CACHE[key] = fis
    return fis


_COMPILED: dict[tuple[int, str, int], Any] = {}

#: How the tuner evaluates the FIS: the compiled Mamdani kernel, or a table of its surface.
SURFACES = ("exact", "table")


@dataclasses.dataclass(frozen=True)
class Tuner(Part):
    """A part of kind ``tuner``: controller signals -> gains, by a compiled kernel.

    What the simulator asks of every tuner, besides the :class:`~uvms.parts.Part`
    protocol: its compiled kernel, whether that kernel keeps state in its data,
    and one kernel data item per coordinate for a run.  A new tuner derives from
    this class and registers in :data:`TUNERS`.
    """

    kind: ClassVar[str] = "tuner"
    #: Features per coordinate fed to the kernel.
    features: ClassVar[int] = 2

    @classmethod
    def resolve(
        cls,
        cfg: Mapping[str, Any],
        n: int,
        prefix: str = "controller.tuner",
        controller: Controller | None = None,
    ) -> dict[str, Any]:
        """The table with defaults filled in, checked by building the tuner from it.

        Keys without a default (such as a value taken from the controller) are left
        to :meth:`from_config`.

        Parameters
        ----------
        cfg : mapping
            The scenario's ``[controller.tuner]`` table.
        n : int
            Number of coordinates.
        prefix : str
            Dotted key for error messages.
        controller : Controller, optional
            The tuned controller, whose values may give the tuner's defaults.

        Returns
        -------
        dict
        """
        out = {**cls.defaults, **cfg, "type": cls.type_name}
        cls.from_config(out, n, prefix, controller=controller)
        return out

    @classmethod
    def from_config(
        cls,
        cfg: Mapping[str, Any],
        n: int,
        prefix: str = "controller.tuner",
        controller: Controller | None = None,
    ) -> Self:
        """Build the tuner from its table; arguments as :meth:`resolve`.

        Parameters
        ----------
        cfg : mapping
            The scenario's ``[controller.tuner]`` table.
        n : int
            Number of coordinates.
        prefix : str
            Dotted key for error messages.
        controller : Controller, optional
            The tuned controller.

        Returns
        -------
        Tuner
        """
        return super().from_config(cfg, n, prefix)

    def kernel(self) -> Any:
        """The compiled kernel as an object with ``fn`` and ``data``.

        Returns
        -------
        object
        """
        raise NotImplementedError(f"{type(self).__name__} has no kernel")

    @property
    def kernel_state(self) -> bool:
        """Whether the kernel keeps state in its data (each coordinate then gets its own)."""
        return False

    def kernel_data(self, ctx: BuildContext) -> tuple[tuple[np.ndarray, ...], ...]:
        """One kernel data item per coordinate, fresh for each run.

        Parameters
        ----------
        ctx : BuildContext
            The run being built.

        Returns
        -------
        tuple
        """
        return (self.kernel().data,) * ctx.n


@TUNERS.register
@dataclasses.dataclass(frozen=True)
class FuzzyGainTuner(Tuner):
    """Fuzzy gain scheduling of a tunable controller (Section 4.1, Table 2).

    Parameters
    ----------
    fis : object
        A FIS with two inputs (``s``, ``ṡ`` on [−1, 1]) and one output on [0, 1]
        (default: :func:`uvms.fuzzy.paper_fis`).
    lam : tuple of float
        Slope λ of the surface fed to the FIS [1/s] (default in scenarios: the
        controller's λ).
    s_scale, sdot_scale : tuple of float
        Scale factors dividing ``s`` and ``ṡ`` before clipping (READING.md §3; ours).
    fis_name : str
        How the FIS was named in the scenario (for the record).
    surface : {"exact", "table"}
        ``"exact"`` (default): the compiled Mamdani kernel at every sample;
        ``"table"``: its surface sampled on a 401 × 401 grid of [−1, 1]² and
        interpolated bilinearly (approximate; the interpolation error is
        documented in docs/simulation.md).
    """

    type_name: ClassVar[str] = "fuzzy"
    keys: ClassVar[tuple[str, ...]] = ("fis", "lambda", "s_scale", "sdot_scale", "surface")
    defaults: ClassVar[dict[str, Any]] = {
        "fis": "paper",
        "s_scale": 5.0,
        "sdot_scale": 50.0,
        "surface": "exact",
    }
    special_specs: ClassVar[dict[str, Spec]] = {
        "fis": Spec("fis", default="paper", doc="the fuzzy system"),
        "lambda": Spec(
            "per_dof",
            Range(low=0.0, low_open=True, unit="1/s"),
            doc="slope of the surface fed to the FIS (default: the controller's)",
        ),
        "s_scale": Spec("per_dof", POSITIVE, default=5.0, doc="s is divided by it, then clipped"),
        "sdot_scale": Spec("per_dof", POSITIVE, default=50.0, doc="ṡ is divided by it, then clipped"),
        "surface": Spec(
            "choice", choices=SURFACES, default="exact", doc="exact Mamdani kernel, or its 401 x 401 table"
        ),
    }
    layout: ClassVar[Layout] = FUZZY_LAYOUT
    #: Features per coordinate fed to the kernel: (s, ṡ).
    features: ClassVar[int] = 2

    fis: Any = None
    lam: tuple[float, ...] = ()
    s_scale: tuple[float, ...] = ()
    sdot_scale: tuple[float, ...] = ()
    fis_name: str = "paper"
    surface: str = "exact"

    def __post_init__(self) -> None:
        if self.fis is None:
            object.__setattr__(self, "fis", resolve_fis("paper"))
        self.special_specs["surface"].check("controller.tuner.surface", self.surface)

    def pack(self, ctx: BuildContext) -> tuple[np.ndarray, ...]:
        """Parameter tuple ``tp`` of ``fuzzy_inputs``: ``(λ, s_scale, ṡ_scale, offsets)``."""
        n = ctx.n
        return (
            as_array(self.lam, n, "controller.tuner.lambda"),
            as_array(self.s_scale, n, "controller.tuner.s_scale"),
            as_array(self.sdot_scale, n, "controller.tuner.sdot_scale"),
            self.layout.offsets(n),
        )

    def kernel(self) -> Any:
        """The FIS as ``(fn, data)``, built once per process, FIS object and surface mode.

        Returns
        -------
        CompiledFIS or SurfaceTable
        """
        key = (id(self.fis), self.surface, 401)
        hit = _COMPILED.get(key)
        if hit is None or hit[0] is not self.fis:
            kern = self.fis.compile() if self.surface == "exact" else surface_table(self.fis)
            hit = (self.fis, kern)
            _COMPILED[key] = hit
        return hit[1]

    @property
    def kernel_state(self) -> bool:
        """Whether the kernel keeps state in its data (the FIS's ``hold`` no-fire policy)."""
        return self.surface == "exact" and getattr(self.fis, "no_fire", None) == "hold"

    def kernel_data(self, ctx: BuildContext) -> tuple[tuple[np.ndarray, ...], ...]:
        """One kernel data item per coordinate, fresh for each run.

        A compiled FIS keeps the ``hold`` policy's last value in its data, so with that
        policy each coordinate gets its own copy, reset (:attr:`kernel_state`); a kernel
        without state reads one shared copy (the loop then uses the first item only).
        """
        kern = self.kernel()
        if not self.kernel_state:
            return (kern.data,) * ctx.n
        out = []
        for _ in range(ctx.n):
            own = kern.copy()
            own.reset()
            out.append(own.data)
        return tuple(out)

    def functions(self) -> dict[str, Callable[..., Any]]:
        """``tuner_features`` (``fuzzy_inputs``) and ``tuner_kernel`` (the FIS)."""
        return {"tuner_features": fuzzy_inputs, "tuner_kernel": self.kernel().fn}

    @classmethod
    def from_config(
        cls,
        cfg: Mapping[str, Any],
        n: int,
        prefix: str = "controller.tuner",
        controller: Controller | None = None,
    ) -> FuzzyGainTuner:
        """Build the tuner from a scenario's ``[controller.tuner]`` table.

        Parameters
        ----------
        cfg : mapping
            Keys ``fis`` (default ``"paper"``), ``lambda`` (default: the controller's
            λ, else 5), ``s_scale`` (default 5), ``sdot_scale`` (default 50),
            ``surface`` (default ``"exact"``).
        n : int
            Number of coordinates.
        prefix : str
            Dotted prefix for error messages.
        controller : Controller, optional
            The tuned controller: it must be tunable; its λ is the default ``lambda``.

        Returns
        -------
        FuzzyGainTuner
        """
        check_keys(cfg, ("type", *cls.keys), prefix)
        if controller is not None and not controller.tunable:
            raise ConfigError(
                prefix,
                f"controller {controller.type_name!r} has no gains to tune",
                "a tunable controller (" + ", ".join(name for name, c in REGISTRY.items() if c.tunable) + ")",
            )
        fis_name = cfg.get("fis", cls.defaults["fis"])
        if not isinstance(fis_name, str):
            raise ConfigError(
                f"{prefix}.fis", f"must be a string, got {fis_name!r}", "'paper' or a .fis/.fll path"
            )
        spec = cls.special_specs
        lam_default = (controller.surface_lambda if controller is not None else None) or 5.0
        lam_value = cfg.get("lambda", list(lam_default) if isinstance(lam_default, tuple) else lam_default)
        return cls(
            fis=resolve_fis(fis_name, f"{prefix}.fis"),
            lam=spec["lambda"].check(f"{prefix}.lambda", lam_value, n),
            s_scale=spec["s_scale"].check(
                f"{prefix}.s_scale", cfg.get("s_scale", cls.defaults["s_scale"]), n
            ),
            sdot_scale=spec["sdot_scale"].check(
                f"{prefix}.sdot_scale", cfg.get("sdot_scale", cls.defaults["sdot_scale"]), n
            ),
            fis_name=fis_name,
            surface=spec["surface"].check(f"{prefix}.surface", cfg.get("surface", cls.defaults["surface"])),
        )
