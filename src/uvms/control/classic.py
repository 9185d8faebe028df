"""Reference controllers: sliding mode (READING.md §3), PID and computed torque (Eq. 24–25).

All three are sampled with period ``L`` and held by the simulator like the
time-delay controllers, so that every comparison is between digital
controllers with the same sample time.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, ClassVar

import numba as nb
import numpy as np

from uvms.cache import numba_cache_depends_on
from uvms.control.base import GAIN, GAIN_POSITIVE, Controller, PerDof, as_array, register
from uvms.errors import ConfigError
from uvms.parts import Layout
from uvms.validation import Spec

NOMINAL_CHOICES = ("rigid", "full")


# the cached code of this module's functions is kept in the uvms cache, named by content
numba_cache_depends_on(__file__, ())


@nb.njit(cache=True)
def smc_step(
    cp: tuple[np.ndarray, ...],
    cs: np.ndarray,
    k: int,
    t: float,
    L: float,
    q: np.ndarray,
    qd: np.ndarray,
    qr: np.ndarray,
    qdr: np.ndarray,
    qddr: np.ndarray,
    Mn: np.ndarray,
    nn: np.ndarray,
    gain: np.ndarray,
    tau: np.ndarray,
) -> None:
    """``τ = M̂(q)(q̈_d + λ ė) + n̂(q, q̇) + K sat(s/φ)``, ``s = ė + λ e``."""
    lam, K, phi, _off = cp
    n = q.shape[0]
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += Mn[i, j] * (qddr[j] + lam[j] * (qdr[j] - qd[j]))
        s = (qdr[i] - qd[i]) + lam[i] * (qr[i] - q[i])
        x = s / phi[i]
        if x > 1.0:
            x = 1.0
        elif x < -1.0:
            x = -1.0
        tau[i] = acc + nn[i] + gain[i] * K[i] * x


@nb.njit(cache=True)
def pid_step(
    cp: tuple[np.ndarray, ...],
    cs: np.ndarray,
    k: int,
    t: float,
    L: float,
    q: np.ndarray,
    qd: np.ndarray,
    qr: np.ndarray,
    qdr: np.ndarray,
    qddr: np.ndarray,
    Mn: np.ndarray,
    nn: np.ndarray,
    gain: np.ndarray,
    tau: np.ndarray,
) -> None:
    """``τ = g (K_P e + K_I ∫e dt + K_D ė)`` with ∫e by the rectangle rule."""
    Kp, Ki, Kd, off = cp
    n = q.shape[0]
    i0 = off[0]
    for i in range(n):
        e = qr[i] - q[i]
        cs[i0 + i] += e * L
        tau[i] = gain[i] * (Kp[i] * e + Ki[i] * cs[i0 + i] + Kd[i] * (qdr[i] - qd[i]))


@nb.njit(cache=True)
def ctc_step(
    cp: tuple[np.ndarray, ...],
    cs: np.ndarray,
    k: int,
    t: float,
    L: float,
    q: np.ndarray,
    qd: np.ndarray,
    qr: np.ndarray,
    qdr: np.ndarray,
    qddr: np.ndarray,
    Mn: np.ndarray,
    nn: np.ndarray,
    gain: np.ndarray,
    tau: np.ndarray,
) -> None:
    """Computed torque (Eq. 24–25) with the nominal model: ``τ = M̂ U + n̂``."""
    kD, kP, _off = cp
    n = q.shape[0]
    for i in range(n):
        acc = 0.0
        for j in range(n):
            u = qddr[j] + kD[j] * (qdr[j] - qd[j]) + kP[j] * (qr[j] - q[j])
            acc += Mn[i, j] * u
        tau[i] = acc + nn[i]


def _nominal(field: str, value: Any) -> str:
    if not isinstance(value, str) or value not in NOMINAL_CHOICES:
        raise ConfigError(field, f"unknown nominal model {value!r}", ", ".join(NOMINAL_CHOICES))
    return value


class _ModelBased(Controller):
    """A controller whose update uses its nominal model, chosen by the key ``model``."""

    if TYPE_CHECKING:  # a dataclass field of every subclass
        model: str

    special_specs: ClassVar[dict[str, Spec]] = {
        "model": Spec("choice", choices=NOMINAL_CHOICES, doc="nominal model of the update")
    }

    @classmethod
    def special_fields(cls, cfg: Mapping[str, Any], n: int, prefix: str) -> dict[str, Any]:
        """``model``: the nominal model, ``"rigid"`` or ``"full"``."""
        return {"model": _nominal(f"{prefix}.model", cls.default(cfg, "model"))}

    @property
    def needs_model(self) -> bool:  # noqa: D102 - see Controller
        return True

    @property
    def nominal(self) -> str:  # noqa: D102 - see Controller
        return self.model


@register
@dataclasses.dataclass(frozen=True)
class SMC(_ModelBased):
    """Sliding-mode baseline of Fig. 9 (READING.md §3).

    ``τ = M̂(q)(q̈_d + λ ė) + n̂(q, q̇) + K sat(s/φ)``, ``s = ė + λ e``, where
    ``M̂``, ``n̂ = Ĉ + D̂ + ĥ`` come from the nominal model: ``"rigid"`` (default,
    the rigid-body model without added mass, drag and buoyancy, which is the
    paper's argument for why SMC fails) or ``"full"`` (the plant's nominal model).

    Parameters
    ----------
    L : float
        Control period [s].
    lam : tuple of float
        Surface slope λ [1/s].
    K : tuple of float
        Switching gain [N or N m].
    phi : tuple of float
        Boundary layer φ.
    model : {"rigid", "full"}
        Nominal model.
    """

    type_name: ClassVar[str] = "smc"
    step: ClassVar[Any] = smc_step
    tunable: ClassVar[bool] = True
    special_keys: ClassVar[tuple[str, ...]] = ("model",)
    special_defaults: ClassVar[dict[str, Any]] = {"L": 0.001, "model": "rigid"}
    per_dof: ClassVar[dict[str, PerDof]] = {
        "lambda": PerDof("lam", 5.0, GAIN_POSITIVE),
        "K": PerDof("K", 10.0, GAIN),
        "phi": PerDof("phi", 0.1, GAIN_POSITIVE),
    }

    lam: tuple[float, ...] = ()
    K: tuple[float, ...] = ()
    phi: tuple[float, ...] = ()
    model: str = "rigid"

    @property
    def surface_lambda(self) -> tuple[float, ...]:
        return self.lam

    def pack_gains(self, n: int) -> tuple[np.ndarray, ...]:
        """``(λ, K, φ)``."""
        return (
            as_array(self.lam, n, "controller.lambda"),
            as_array(self.K, n, "controller.K"),
            as_array(self.phi, n, "controller.phi"),
        )


@register
@dataclasses.dataclass(frozen=True)
class PID(Controller):
    """Independent-joint PID, ``τ = K_P e + K_I ∫e dt + K_D ė`` (a model-free reference).

    Parameters
    ----------
    L : float
        Control period [s].
    K_P, K_I, K_D : tuple of float
        Gains [N/m, N/(m s), N s/m, or the angular equivalents].
    """

    type_name: ClassVar[str] = "pid"
    step: ClassVar[Any] = pid_step
    layout: ClassVar[Layout] = Layout(integral=lambda n: n)
    tunable: ClassVar[bool] = True
    special_defaults: ClassVar[dict[str, Any]] = {"L": 0.001}
    per_dof: ClassVar[dict[str, PerDof]] = {
        k: PerDof(k, v, GAIN) for k, v in (("K_P", 100.0), ("K_I", 10.0), ("K_D", 50.0))
    }

    K_P: tuple[float, ...] = ()
    K_I: tuple[float, ...] = ()
    K_D: tuple[float, ...] = ()

    def pack_gains(self, n: int) -> tuple[np.ndarray, ...]:
        """``(K_P, K_I, K_D)``."""
        return (
            as_array(self.K_P, n, "controller.K_P"),
            as_array(self.K_I, n, "controller.K_I"),
            as_array(self.K_D, n, "controller.K_D"),
        )


@register
@dataclasses.dataclass(frozen=True)
class ComputedTorque(_ModelBased):
    """Computed-torque control with the nominal model (Eq. 24–26 with ``Ĥ`` exact).

    ``τ = M̂(q)(q̈_d + k_D ė + k_P e) + n̂(q, q̇)``; with a perfect model the error
    obeys Eq. 26 up to the sample-and-hold effect.

    Parameters
    ----------
    L : float
        Control period [s].
    k_D, k_P : tuple of float
        Gains of Eq. 25.
    model : {"full", "rigid"}
        Nominal model (default ``"full"``).
    """

    type_name: ClassVar[str] = "ctc"
    step: ClassVar[Any] = ctc_step
    special_keys: ClassVar[tuple[str, ...]] = ("model",)
    special_defaults: ClassVar[dict[str, Any]] = {"L": 0.001, "model": "full"}
    per_dof: ClassVar[dict[str, PerDof]] = {"k_D": PerDof("k_D", 20.0, GAIN), "k_P": PerDof("k_P", 5.0, GAIN)}

    k_D: tuple[float, ...] = ()
    k_P: tuple[float, ...] = ()
    model: str = "full"

    def pack_gains(self, n: int) -> tuple[np.ndarray, ...]:
        """``(k_D, k_P)``."""
        return (as_array(self.k_D, n, "controller.k_D"), as_array(self.k_P, n, "controller.k_P"))
