"""Time-delay control: conventional TDC (Eq. 28–29) and the proposed TDC + TSM + PID (Eq. 31).

Time-delay estimation (Eq. 27) replaces the unknown dynamics ``H`` of Eq. 23 by
its value one sample ago, ``Ĥ(t) = τ(t − L) − M̄ q̈(t − L)``, with the past
acceleration from the measured positions (Eq. 29)
``q̈(t − L) = (q(t) − 2 q(t − L) + q(t − 2L)) / L²``.

Start-up (READING.md §3, our default): ``τ(t − L) = 0`` and ``q̈(t − L) = 0``
until two past samples exist, i.e. at the samples ``k = 0`` and ``k = 1``.

State of ``cs``: :data:`TDC_LAYOUT` (and :data:`TDC_TSM_PID_LAYOUT`), whose offsets
are the last array of the packed parameters::

    q_prev      n    measured position one sample ago, q(t − L)
    q_prev2     n    q(t − 2L)
    tau_prev    n    τ(t − L), the torque applied over the last period
    count       1    number of samples seen
    mbar_prev   n²   M̄(q(t − L)), only used with M̄ = "model"
    integral    n    ∫e dt (proposed controller only)
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any, ClassVar

import numba as nb
import numpy as np

from uvms.cache import numba_cache_depends_on
from uvms.control.base import GAIN, GAIN_POSITIVE, Controller, PerDof, as_array, register, resolve_mbar
from uvms.errors import ConfigError
from uvms.parts import Layout
from uvms.validation import POSITIVE, Spec

#: State of the conventional TDC (one definition: offsets are packed into ``cp``).
TDC_LAYOUT = Layout(
    q_prev=lambda n: n, q_prev2=lambda n: n, tau_prev=lambda n: n, count=1, mbar_prev=lambda n: n * n
)
#: State of the proposed controller: the TDC's and the integral of the PID surface.
TDC_TSM_PID_LAYOUT = Layout(
    q_prev=lambda n: n,
    q_prev2=lambda n: n,
    tau_prev=lambda n: n,
    count=1,
    mbar_prev=lambda n: n * n,
    integral=lambda n: n,
)


# the cached code of this module's functions is kept in the uvms cache, named by content
numba_cache_depends_on(__file__, ())


@nb.njit(cache=True)
def tdc_core(
    Mbar: np.ndarray,
    use_model: bool,
    kD: np.ndarray,
    kP: np.ndarray,
    off: np.ndarray,
    cs: np.ndarray,
    L: float,
    q: np.ndarray,
    qd: np.ndarray,
    qr: np.ndarray,
    qdr: np.ndarray,
    qddr: np.ndarray,
    Mn: np.ndarray,
    tau: np.ndarray,
) -> None:
    """Write the conventional TDC torque of Eq. 28 into ``tau`` (history not yet shifted).

    ``off`` are the offsets of :data:`TDC_LAYOUT`'s blocks in ``cs``.
    """
    n = q.shape[0]
    q1, q2, tp, count_at, mb0 = off[0], off[1], off[2], off[3], off[4]
    count = cs[count_at]
    inv_l2 = 1.0 / (L * L)
    for i in range(n):
        # Ĥ_i = τ_i(t − L) − Σ_j M̄_ij(t − L) q̈_j(t − L)   (Eq. 27, 29)
        h = 0.0
        if count >= 2.0:
            h = cs[tp + i]
            for j in range(n):
                qdd_prev = (q[j] - 2.0 * cs[q1 + j] + cs[q2 + j]) * inv_l2
                mij = cs[mb0 + i * n + j] if use_model else Mbar[i, j]
                h -= mij * qdd_prev
        # + M̄ (q̈_d + k_D ė + k_P e)   (Eq. 25, 28)
        acc = 0.0
        for j in range(n):
            u = qddr[j] + kD[j] * (qdr[j] - qd[j]) + kP[j] * (qr[j] - q[j])
            if use_model:
                acc += Mn[i, j] * u
            else:
                acc += Mbar[i, j] * u
        tau[i] = h + acc


@nb.njit(cache=True)
def tdc_commit(
    use_model: bool, off: np.ndarray, cs: np.ndarray, q: np.ndarray, Mn: np.ndarray, tau: np.ndarray
) -> None:
    """Shift the TDC history after the final torque of this sample is known."""
    n = q.shape[0]
    q1, q2, tp, count_at, mb0 = off[0], off[1], off[2], off[3], off[4]
    for i in range(n):
        cs[q2 + i] = cs[q1 + i]
        cs[q1 + i] = q[i]
        cs[tp + i] = tau[i]
    cs[count_at] += 1.0
    if use_model:
        for i in range(n):
            for j in range(n):
                cs[mb0 + i * n + j] = Mn[i, j]


@nb.njit(cache=True)
def tdc_step(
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
    """Conventional TDC update (Eq. 28–29)."""
    Mbar, kD, kP, flags, off = cp
    use_model = flags[0] > 0.5
    tdc_core(Mbar, use_model, kD, kP, off, cs, L, q, qd, qr, qdr, qddr, Mn, tau)
    tdc_commit(use_model, off, cs, q, Mn, tau)


@nb.njit(cache=True)
def tdc_tsm_pid_step(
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
    """Proposed update (Eq. 31): TDC + ``k1 sat(s/φ) + k2 s`` with the PID surface ``s``."""
    Mbar, kD, kP, lam, phi, N1, N2, flags, off = cp
    use_model = flags[0] > 0.5
    n = q.shape[0]
    tdc_core(Mbar, use_model, kD, kP, off, cs, L, q, qd, qr, qdr, qddr, Mn, tau)
    i0 = off[5]
    for i in range(n):
        e = qr[i] - q[i]
        ed = qdr[i] - qd[i]
        cs[i0 + i] += e * L  # ∫e by the rectangle rule, current sample included
        s = ed + lam[i] * e + 0.5 * lam[i] * lam[i] * cs[i0 + i]
        x = s / phi[i]
        if x > 1.0:
            x = 1.0
        elif x < -1.0:
            x = -1.0
        # k1 = N1 k_fuzz, k2 = N2 k_fuzz (gain = k_fuzz from a tuner, 1 without one)
        tau[i] += N1[i] * gain[i] * x + N2[i] * gain[i] * s
    tdc_commit(use_model, off, cs, q, Mn, tau)


def _mbar_array(mbar: Any, n: int) -> tuple[np.ndarray, np.ndarray]:
    if mbar == "model":
        return np.zeros((n, n)), as_array([1.0])
    mat = as_array(mbar)
    if mat.shape != (n, n):
        raise ConfigError("controller.M_bar", f"must be {n} x {n}, got shape {mat.shape}")
    return mat, as_array([0.0])


@register
@dataclasses.dataclass(frozen=True)
class TDC(Controller):
    """Conventional time-delay control (Eq. 28–29).

    ``τ = τ(t − L) − M̄ q̈(t − L) + M̄ (q̈_d + k_D ė + k_P e)``.

    Parameters
    ----------
    L : float
        Control period [s] (Eq. 35: 0.001).
    M_bar : tuple of tuples or "model"
        Constant ``M̄`` (Eq. 22, 30) as a full matrix [kg, kg m²], or
        ``"model"`` for ``M̄ = M(q)`` of the nominal model (a verification
        choice, not the paper's).
    k_D, k_P : tuple of float
        Gains of Eq. 25 [1/s, 1/s²] (Eq. 35: 20, 5).
    """

    type_name: ClassVar[str] = "tdc"
    layout: ClassVar[Layout] = TDC_LAYOUT
    step: ClassVar[Any] = tdc_step
    special_keys: ClassVar[tuple[str, ...]] = ("M_bar",)
    special_defaults: ClassVar[dict[str, Any]] = {"L": 0.001, "M_bar": "model"}
    special_specs: ClassVar[dict[str, Spec]] = {
        "M_bar": Spec("M_bar", POSITIVE, default="model", doc="the constant M̄ of Eq. 22")
    }
    per_dof: ClassVar[dict[str, PerDof]] = {"k_D": PerDof("k_D", 20.0, GAIN), "k_P": PerDof("k_P", 5.0, GAIN)}

    M_bar: tuple[tuple[float, ...], ...] | str = "model"
    k_D: tuple[float, ...] = ()
    k_P: tuple[float, ...] = ()

    @property
    def needs_model(self) -> bool:
        return self.M_bar == "model"

    def pack_gains(self, n: int) -> tuple[np.ndarray, ...]:
        """``(M̄, k_D, k_P, [M̄ is "model"])``."""
        mb, flags = _mbar_array(self.M_bar, n)
        return (mb, as_array(self.k_D, n, "controller.k_D"), as_array(self.k_P, n, "controller.k_P"), flags)

    @classmethod
    def special_fields(cls, cfg: Mapping[str, Any], n: int, prefix: str) -> dict[str, Any]:
        """``M_bar``: a diagonal, a matrix, a scalar γ or ``"model"`` (``resolve_mbar``)."""
        return {"M_bar": resolve_mbar(f"{prefix}.M_bar", cls.default(cfg, "M_bar"), n)}


@register
@dataclasses.dataclass(frozen=True)
class TDCTSMPID(TDC):
    """The proposed controller's torque law (Eq. 31), without or with a gain tuner.

    ``τ = TDC (Eq. 28) + k1 sat(s/φ) + k2 s``, ``s = ė + λ1 e + (λ1²/2) ∫e dt``,
    ``k1 = N1 g``, ``k2 = N2 g`` where ``g`` is the tuner's ``k_fuzz``
    (``g = 1`` without a tuner, i.e. fixed gains ``N1``, ``N2``).

    Parameters
    ----------
    L, M_bar, k_D, k_P
        As :class:`TDC`.
    lambda1 : tuple of float
        Surface slope λ1 [1/s] (READING.md §3: 5).
    phi : tuple of float
        Boundary layer φ of ``sat(s/φ)`` (READING.md §3: 0.1).
    N1, N2 : tuple of float
        Normalising factors of the fuzzy gains (Eq. 31, Section 5: 10).
    """

    type_name: ClassVar[str] = "tdc-tsm-pid"
    layout: ClassVar[Layout] = TDC_TSM_PID_LAYOUT
    step: ClassVar[Any] = tdc_tsm_pid_step
    tunable: ClassVar[bool] = True
    per_dof: ClassVar[dict[str, PerDof]] = {
        **TDC.per_dof,
        "lambda1": PerDof("lambda1", 5.0, GAIN_POSITIVE),
        "phi": PerDof("phi", 0.1, GAIN_POSITIVE),
        "N1": PerDof("N1", 10.0, GAIN),
        "N2": PerDof("N2", 10.0, GAIN),
    }

    lambda1: tuple[float, ...] = ()
    phi: tuple[float, ...] = ()
    N1: tuple[float, ...] = ()
    N2: tuple[float, ...] = ()

    @property
    def surface_lambda(self) -> tuple[float, ...]:
        return self.lambda1

    def pack_gains(self, n: int) -> tuple[np.ndarray, ...]:
        """``(M̄, k_D, k_P, λ1, φ, N1, N2, [M̄ is "model"])``."""
        mb, flags = _mbar_array(self.M_bar, n)
        vec = {
            k: as_array(getattr(self, k), n, f"controller.{k}")
            for k in ("k_D", "k_P", "lambda1", "phi", "N1", "N2")
        }
        return (mb, vec["k_D"], vec["k_P"], vec["lambda1"], vec["phi"], vec["N1"], vec["N2"], flags)


def tde_time_constant(L: float, m_true: float, m_bar: float) -> float:
    """Time constant of the time-delay estimator's convergence for one coordinate.

    With ``H`` slowly varying, Eq. 27 gives the estimation-error recursion
    ``ε_{k+1} = (1 − m̄/m) ε_k`` per sample (scalar case), so for ``0 < m̄ ≪ m``
    the error decays like ``exp(−t m̄ / (L m))``: time constant ``L m / m̄``
    (READING.md §2).  For ``m̄ > m`` the decay is faster; it oscillates for
    ``m̄ > m`` and diverges for ``m̄ > 2m`` (Eq. 30).

    Parameters
    ----------
    L : float
        Control period [s].
    m_true, m_bar : float
        True inertia ``M_ii`` and its estimate ``M̄_ii``.

    Returns
    -------
    float
        ``-L / ln|1 − m̄/m|`` [s]; ``inf`` if ``m̄ = 0`` or ``m̄ >= 2m``, ``0`` if ``m̄ = m``.
    """
    r = abs(1.0 - m_bar / m_true)
    if r == 0.0:
        return 0.0
    if r >= 1.0:
        return math.inf
    return -L / math.log(r)
