"""Time-delay control: conventional TDC (Eq. 28–29) and the proposed TDC + TSM + PID (Eq. 31).

Time-delay estimation (Eq. 27) replaces the unknown dynamics ``H`` of Eq. 23 by
its value one sample ago, ``Ĥ(t) = τ(t − L) − M̄ q̈(t − L)``, with the past
acceleration from the measured positions (Eq. 29)
``q̈(t − L) = (q(t) − 2 q(t − L) + q(t − 2L)) / L²``.

Start-up (READING.md §3, our default): ``τ(t − L) = 0`` and ``q̈(t − L) = 0``
until two past samples exist, i.e. at the samples ``k = 0`` and ``k = 1``.

The second difference amplifies measurement noise (white noise of standard
deviation σ on ``q`` gives ``√6 σ / L²`` on ``q̈``), so both controllers take three
optional keys (their defaults give the paper's estimator, bit for bit):

- ``differentiator = "velocity"``: ``q̈(t − L) = (q̇(t) − q̇(t − L)) / L`` from the
  measured rates (available from ``k = 1``);
- ``tde_filter = "acceleration"`` or ``"estimate"``: the first-order discrete
  low-pass ``y_k = y_{k−1} + α (x_k − y_{k−1})``, ``α = 1 − exp(−2π f_c L)`` (exactly
  ``y(t_k)`` of ``T ẏ = x − y``, ``T = 1/(2π f_c)``, driven by ``x_k`` held over the
  period before ``t_k``) on the estimated ``q̈(t − L)`` or on ``Ĥ``, started at its
  first input: white noise in, variance ``α/(2 − α)`` of the input's out; a ramp in, a
  steady lag of ``(1 − α)/α`` samples;
- ``tde_cutoff`` = ``f_c`` [Hz], ``0 < f_c < 1/(2L)``.

Filtering ``Ĥ`` slows the estimator: for a scalar plant ``m q̈ + N = τ`` with ``N``
and the feedback term constant, the estimate's error obeys ``ε_k = (1 − α m̄/m) ε_{k−1}``
instead of ``(1 − m̄/m) ε_{k−1}``, so its time constant grows about ``1/α`` times
(:func:`tde_time_constant` with ``α m̄``).  A filter or the rate differentiator runs
its own compiled update (``tdc_filtered_step``, ``tdc_tsm_pid_filtered_step``), so the
paper's estimator keeps its code and its speed.

State of ``cs``: :data:`TDC_LAYOUT` (and :data:`TDC_TSM_PID_LAYOUT`), whose offsets
are the last array of the packed parameters::

    q_prev        n    measured position one sample ago, q(t − L)
    q_prev2       n    q(t − 2L)
    tau_prev      n    τ(t − L), the torque applied over the last period
    count         1    number of samples seen
    mbar_prev     n²   M̄(q(t − L)), only used with M̄ = "model"
    integral      n    ∫e dt (proposed controller only)

With a filter or the velocity differentiator the state is :data:`TDC_FILTERED_LAYOUT`
(:data:`TDC_TSM_PID_FILTERED_LAYOUT`): the same blocks followed by::

    qd_prev       n    measured rate one sample ago, q̇(t − L)
    tde_filtered  n    the filter's output: q̈(t − L) or Ĥ, filtered
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any, ClassVar

import numba as nb
import numpy as np

from uvms.cache import numba_cache_depends_on
from uvms.control.base import (
    GAIN,
    GAIN_POSITIVE,
    Controller,
    PerDof,
    as_array,
    check_period,
    register,
    resolve_mbar,
)
from uvms.errors import ConfigError
from uvms.parts import Layout
from uvms.validation import POSITIVE, Range, Spec, check_choice


def _vector(n: int) -> int:
    return n


#: The history of the estimator (Eq. 27, 29): block -> size for n coordinates.
_HISTORY: dict[str, Any] = {
    "q_prev": _vector,
    "q_prev2": _vector,
    "tau_prev": _vector,
    "count": 1,
    "mbar_prev": lambda n: n * n,
}
#: Blocks a filtered or rate-differentiated estimator adds after the others.
TDE_BLOCKS: dict[str, Any] = {"qd_prev": _vector, "tde_filtered": _vector}
#: State of the conventional TDC (one definition: offsets are packed into ``cp``).
TDC_LAYOUT = Layout(**_HISTORY)
#: State of the proposed controller: the TDC's and the integral of the PID surface.
TDC_TSM_PID_LAYOUT = Layout(**_HISTORY, integral=_vector)
#: State of the conventional TDC with a TDE filter or the rate differentiator.
TDC_FILTERED_LAYOUT = Layout(**_HISTORY, **TDE_BLOCKS)
#: State of the proposed controller with a TDE filter or the rate differentiator.
TDC_TSM_PID_FILTERED_LAYOUT = Layout(**_HISTORY, integral=_vector, **TDE_BLOCKS)

#: ``tde_filter`` values: no filter, a low-pass on q̈(t − L), a low-pass on Ĥ.
TDE_FILTERS = ("none", "acceleration", "estimate")
#: ``differentiator`` values: Eq. 29 from positions, or a backward difference of the rates.
DIFFERENTIATORS = ("position", "velocity")
#: ``tde_cutoff``: a cut-off frequency; its upper bound 1/(2L) is checked with ``L``.
CUTOFF = Range(low=0.0, low_open=True, unit="Hz", why="below the Nyquist frequency 1/(2 controller.L)")
#: Keys of the time-delay estimator shared by both controllers.
TDE_SPECS: dict[str, Spec] = {
    "tde_filter": Spec(
        "choice",
        choices=TDE_FILTERS,
        default="none",
        doc="first-order low-pass on the estimated q̈(t − L) ('acceleration') or on Ĥ ('estimate')",
    ),
    "tde_cutoff": Spec(
        "number",
        CUTOFF,
        default=20.0,
        doc="cut-off f_c of the TDE filter, α = 1 − exp(−2π f_c L); must be < 1/(2L)",
    ),
    "differentiator": Spec(
        "choice",
        choices=DIFFERENTIATORS,
        default="position",
        doc="q̈(t − L) from positions (Eq. 29) or from the measured rates, (q̇(t) − q̇(t − L))/L",
    ),
}


def check_tde(prefix: str, tde_filter: Any, tde_cutoff: Any, differentiator: Any, L: float) -> dict[str, Any]:
    """Check the estimator's keys against each other and the period; return them.

    Parameters
    ----------
    prefix : str
        Dotted table name (``"controller"``).
    tde_filter, tde_cutoff, differentiator
        The values (see :data:`TDE_SPECS`).
    L : float
        Control period [s]; the cut-off must lie below ``1/(2L)`` when a filter is used.

    Returns
    -------
    dict
        ``{"tde_filter", "tde_cutoff", "differentiator"}``, checked.
    """
    out = {
        "tde_filter": check_choice(f"{prefix}.tde_filter", tde_filter, TDE_FILTERS),
        "tde_cutoff": CUTOFF.check(f"{prefix}.tde_cutoff", tde_cutoff),
        "differentiator": check_choice(f"{prefix}.differentiator", differentiator, DIFFERENTIATORS),
    }
    nyquist = 0.5 / L if L > 0.0 else math.inf
    if out["tde_filter"] != "none" and not out["tde_cutoff"] < nyquist:
        raise ConfigError(
            f"{prefix}.tde_cutoff",
            f"out of range, got {out['tde_cutoff']:g} Hz at controller.L = {L:g} s",
            f"(0, {nyquist:g}) Hz: below the Nyquist frequency 1/(2 controller.L)",
        )
    return out


def filter_alpha(cutoff: float, L: float) -> float:
    """Gain ``α = 1 − exp(−2π f_c L)`` of the discrete first-order low-pass.

    Parameters
    ----------
    cutoff : float
        Cut-off frequency ``f_c`` [Hz].
    L : float
        Sample period [s].

    Returns
    -------
    float
        In ``(0, 1)``: the filter ``y_k = y_{k−1} + α (x_k − y_{k−1})`` gives exactly
        ``y(t_k)`` of ``T ẏ = x − y`` (``T = 1/(2π f_c)``) driven by ``x_k`` held over
        the period before ``t_k``.
    """
    return -math.expm1(-2.0 * math.pi * cutoff * L)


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
    _add_tsm_pid(lam, phi, N1, N2, cs, off[5], n, L, q, qd, qr, qdr, gain, tau)
    tdc_commit(use_model, off, cs, q, Mn, tau)


@nb.njit(cache=True, inline="always")
def _add_tsm_pid(
    lam: np.ndarray,
    phi: np.ndarray,
    N1: np.ndarray,
    N2: np.ndarray,
    cs: np.ndarray,
    i0: int,
    n: int,
    L: float,
    q: np.ndarray,
    qd: np.ndarray,
    qr: np.ndarray,
    qdr: np.ndarray,
    gain: np.ndarray,
    tau: np.ndarray,
) -> None:
    """``tau += k1 sat(s/φ) + k2 s`` of Eq. 31, with the PID surface ``s`` (its integral at ``cs[i0:]``)."""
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


@nb.njit(cache=True, inline="always")
def past_acceleration(
    velocity: bool,
    j: int,
    q: np.ndarray,
    qd: np.ndarray,
    cs: np.ndarray,
    q1: int,
    q2: int,
    qdp: int,
    inv_l: float,
    inv_l2: float,
) -> float:
    """Estimated ``q̈_j(t − L)``: ``(q̇_j(t) − q̇_j(t − L))/L``, or Eq. 29 from the positions."""
    from_rates: float = (qd[j] - cs[qdp + j]) * inv_l
    from_positions: float = (q[j] - 2.0 * cs[q1 + j] + cs[q2 + j]) * inv_l2
    return from_rates if velocity else from_positions


@nb.njit(cache=True)
def filtered_core(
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
    flags: np.ndarray,
) -> None:
    """:func:`tdc_core` with a filtered or rate-differentiated estimate (history not yet shifted).

    ``flags = [M̄ is "model", filter (0 none, 1 acceleration, 2 estimate), rate
    differentiator, α, index in off of qd_prev]``.  The estimated ``q̈(t − L)`` is ``x``:
    Eq. 29 from ``q``, or ``(q̇(t) − q̇(t − L))/L``; the low-pass ``y ← y + α (x − y)``
    runs on ``x`` (filter 1) or on ``Ĥ`` (filter 2), its state in the block
    ``tde_filtered``, started at its first input.
    """
    n = q.shape[0]
    q1, q2, tp, count_at, mb0 = off[0], off[1], off[2], off[3], off[4]
    ext = int(flags[4])
    qdp, yf = off[ext], off[ext + 1]
    mode = flags[1]
    velocity = flags[2] != 0.0
    alpha = flags[3]
    count = cs[count_at]
    first = 1.0 if velocity else 2.0  # the first sample with an estimate of q̈(t − L)
    inv_l2 = 1.0 / (L * L)
    inv_l = 1.0 / L
    if mode == 1.0 and count >= first:
        # filter the acceleration in place first: every Ĥ_i reads all of it
        for j in range(n):
            x = past_acceleration(velocity, j, q, qd, cs, q1, q2, qdp, inv_l, inv_l2)
            if count == first:
                cs[yf + j] = x
            else:
                cs[yf + j] += alpha * (x - cs[yf + j])
    for i in range(n):
        h = 0.0
        if count >= first:
            h = cs[tp + i]
            for j in range(n):
                if mode == 1.0:
                    x = cs[yf + j]
                else:
                    x = past_acceleration(velocity, j, q, qd, cs, q1, q2, qdp, inv_l, inv_l2)
                mij = cs[mb0 + i * n + j] if use_model else Mbar[i, j]
                h -= mij * x
            if mode == 2.0:
                if count == first:
                    cs[yf + i] = h
                else:
                    cs[yf + i] += alpha * (h - cs[yf + i])
                h = cs[yf + i]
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
def filtered_commit(
    use_model: bool,
    off: np.ndarray,
    cs: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    Mn: np.ndarray,
    tau: np.ndarray,
    flags: np.ndarray,
) -> None:
    """:func:`tdc_commit`, and keep ``q̇(t − L)`` for the next sample."""
    tdc_commit(use_model, off, cs, q, Mn, tau)
    qdp = off[int(flags[4])]
    for i in range(q.shape[0]):
        cs[qdp + i] = qd[i]


@nb.njit(cache=True)
def tdc_filtered_step(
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
    """:func:`tdc_step` with a filtered or rate-differentiated estimate."""
    Mbar, kD, kP, flags, off = cp
    use_model = flags[0] > 0.5
    filtered_core(Mbar, use_model, kD, kP, off, cs, L, q, qd, qr, qdr, qddr, Mn, tau, flags)
    filtered_commit(use_model, off, cs, q, qd, Mn, tau, flags)


@nb.njit(cache=True)
def tdc_tsm_pid_filtered_step(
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
    """``tdc_tsm_pid_step`` with a filtered or rate-differentiated estimate."""
    Mbar, kD, kP, lam, phi, N1, N2, flags, off = cp
    use_model = flags[0] > 0.5
    filtered_core(Mbar, use_model, kD, kP, off, cs, L, q, qd, qr, qdr, qddr, Mn, tau, flags)
    _add_tsm_pid(lam, phi, N1, N2, cs, off[5], q.shape[0], L, q, qd, qr, qdr, gain, tau)
    filtered_commit(use_model, off, cs, q, qd, Mn, tau, flags)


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
    tde_filter : {"none", "acceleration", "estimate"}
        First-order low-pass on the estimated ``q̈(t − L)`` or on ``Ĥ`` (module docstring).
    tde_cutoff : float
        Its cut-off frequency [Hz], ``0 < f_c < 1/(2L)`` (used only with a filter).
    differentiator : {"position", "velocity"}
        ``q̈(t − L)`` from the positions (Eq. 29) or from the measured rates.
    """

    type_name: ClassVar[str] = "tdc"
    step: ClassVar[Any] = tdc_step
    #: The update with a filtered or rate-differentiated estimate (its own compiled loop).
    filtered_step: ClassVar[Any] = tdc_filtered_step
    special_keys: ClassVar[tuple[str, ...]] = ("M_bar", *TDE_SPECS)
    special_defaults: ClassVar[dict[str, Any]] = {
        "L": 0.001,
        "M_bar": "model",
        **{k: s.default for k, s in TDE_SPECS.items()},
    }
    special_specs: ClassVar[dict[str, Spec]] = {
        "M_bar": Spec("M_bar", POSITIVE, default="model", doc="the constant M̄ of Eq. 22"),
        **TDE_SPECS,
    }
    per_dof: ClassVar[dict[str, PerDof]] = {"k_D": PerDof("k_D", 20.0, GAIN), "k_P": PerDof("k_P", 5.0, GAIN)}
    #: The layouts without and with the estimator's extra blocks.
    plain_layout: ClassVar[Layout] = TDC_LAYOUT
    filtered_layout: ClassVar[Layout] = TDC_FILTERED_LAYOUT

    M_bar: tuple[tuple[float, ...], ...] | str = "model"
    k_D: tuple[float, ...] = ()
    k_P: tuple[float, ...] = ()
    tde_filter: str = "none"
    tde_cutoff: float = 20.0
    differentiator: str = "position"

    def __post_init__(self) -> None:
        checked = check_tde("controller", self.tde_filter, self.tde_cutoff, self.differentiator, self.L)
        object.__setattr__(self, "tde_cutoff", checked["tde_cutoff"])

    @property
    def plain_tde(self) -> bool:
        """Whether the estimator is the paper's (no filter, positions differentiated)."""
        return self.tde_filter == "none" and self.differentiator == "position"

    @property
    def layout(self) -> Layout:  # type: ignore[override]
        """The state's blocks: the estimator's extra ones only when it needs them."""
        return self.plain_layout if self.plain_tde else self.filtered_layout

    @property
    def needs_model(self) -> bool:
        return self.M_bar == "model"

    def functions(self) -> dict[str, Any]:
        """The compiled update: the paper's (:attr:`step`), or :attr:`filtered_step`.

        Returns
        -------
        dict of str to numba dispatcher
        """
        cls = type(self)
        return {"controller_step": cls.step if self.plain_tde else cls.filtered_step}

    def tde_flags(self, use_model: np.ndarray) -> np.ndarray:
        """The last-but-one packed array: ``[M̄ is "model"]``, and the estimator's settings.

        Parameters
        ----------
        use_model : numpy.ndarray
            ``[1.0]`` if ``M̄`` is ``"model"``, else ``[0.0]``.

        Returns
        -------
        numpy.ndarray
            ``use_model`` for the paper's estimator; else ``[M̄ is "model", filter 0/1/2,
            rate differentiator, α, index of the qd_prev block in the offsets]``.
        """
        if self.plain_tde:
            return use_model
        mode = float(TDE_FILTERS.index(self.tde_filter))
        alpha = filter_alpha(self.tde_cutoff, self.L) if mode else 0.0
        ext = float(self.filtered_layout.names.index("qd_prev"))
        return as_array([use_model[0], mode, float(self.differentiator == "velocity"), alpha, ext])

    def pack_gains(self, n: int) -> tuple[np.ndarray, ...]:
        """``(M̄, k_D, k_P, flags)``, flags as :meth:`tde_flags`."""
        mb, flags = _mbar_array(self.M_bar, n)
        return (
            mb,
            as_array(self.k_D, n, "controller.k_D"),
            as_array(self.k_P, n, "controller.k_P"),
            self.tde_flags(flags),
        )

    @classmethod
    def special_fields(cls, cfg: Mapping[str, Any], n: int, prefix: str) -> dict[str, Any]:
        """``M_bar`` (``resolve_mbar``: a diagonal, a matrix, γ or ``"model"``) and the TDE keys."""
        L = check_period(f"{prefix}.L", cls.default(cfg, "L"))
        tde = check_tde(
            prefix,
            cls.default(cfg, "tde_filter"),
            cls.default(cfg, "tde_cutoff"),
            cls.default(cfg, "differentiator"),
            L,
        )
        return {"M_bar": resolve_mbar(f"{prefix}.M_bar", cls.default(cfg, "M_bar"), n), **tde}


@register
@dataclasses.dataclass(frozen=True)
class TDCTSMPID(TDC):
    """The proposed controller's torque law (Eq. 31), without or with a gain tuner.

    ``τ = TDC (Eq. 28) + k1 sat(s/φ) + k2 s``, ``s = ė + λ1 e + (λ1²/2) ∫e dt``,
    ``k1 = N1 g``, ``k2 = N2 g`` where ``g`` is the tuner's ``k_fuzz``
    (``g = 1`` without a tuner, i.e. fixed gains ``N1``, ``N2``).

    Parameters
    ----------
    L, M_bar, k_D, k_P, tde_filter, tde_cutoff, differentiator
        As :class:`TDC`.
    lambda1 : tuple of float
        Surface slope λ1 [1/s] (READING.md §3: 5).
    phi : tuple of float
        Boundary layer φ of ``sat(s/φ)`` (READING.md §3: 0.1).
    N1, N2 : tuple of float
        Normalising factors of the fuzzy gains (Eq. 31, Section 5: 10).
    """

    type_name: ClassVar[str] = "tdc-tsm-pid"
    plain_layout: ClassVar[Layout] = TDC_TSM_PID_LAYOUT
    filtered_layout: ClassVar[Layout] = TDC_TSM_PID_FILTERED_LAYOUT
    step: ClassVar[Any] = tdc_tsm_pid_step
    filtered_step: ClassVar[Any] = tdc_tsm_pid_filtered_step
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
        """``(M̄, k_D, k_P, λ1, φ, N1, N2, flags)``, flags as :meth:`TDC.tde_flags`."""
        mb, flags = _mbar_array(self.M_bar, n)
        vec = {
            k: as_array(getattr(self, k), n, f"controller.{k}")
            for k in ("k_D", "k_P", "lambda1", "phi", "N1", "N2")
        }
        return (
            mb,
            vec["k_D"],
            vec["k_P"],
            vec["lambda1"],
            vec["phi"],
            vec["N1"],
            vec["N2"],
            self.tde_flags(flags),
        )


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
