"""Metrics tables and the reproduction report of ``uvms reproduce``.

Everything the report states about our runs is computed here, at report time, from the
runs themselves (their arrays, ``metrics`` and resolved scenarios) and from the model's
mass matrix — nothing measured is written into this file.  What *is* fixed here is the
paper's side: its claims (READING.md §1, last paragraph) and our thresholds for
"acceptable precision", which are ours and say so in the report.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from uvms.analysis.io import ResultLike, is_angular
from uvms.errors import ConfigError

if TYPE_CHECKING:
    from uvms.model import Model

#: Our reading of "acceptable precision" (the paper gives no number): RMSE of the
#: tracking error after the transient, per kind of coordinate.
ACCEPTABLE_RMSE = {"linear": 0.05, "angular": 0.05}  # [m], [rad]

#: Metric rows of the side-by-side table, per degree of freedom.
TABLE_METRICS = (
    "rmse",
    "rmse_after_transient",
    "max_abs_error_after_transient",
    "iae",
    "energy",
    "total_variation",
    "settling_time",
)


# --------------------------------------------------------------------------- small helpers
def _get(d: Mapping[str, Any] | None, dotted: str, default: Any = None) -> Any:
    cur: Any = d or {}
    for part in dotted.split("."):
        if not isinstance(cur, Mapping) or part not in cur:
            return default
        cur = cur[part]
    return cur


def _flatten(d: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


def fmt(x: Any, digits: int = 4) -> str:
    """Format a metric value for tables: numbers with ``digits`` significant digits.

    Parameters
    ----------
    x : object
        Value (number, bool, None or anything else).
    digits : int
        Significant digits.

    Returns
    -------
    str
    """
    if x is None:
        return "–"
    if isinstance(x, (bool, np.bool_)):
        return "yes" if x else "no"
    if isinstance(x, (int, float, np.integer, np.floating)):
        x = float(x)
        if math.isnan(x):
            return "–"
        return f"{x:.{digits}g}"
    return str(x)


def is_linear(dof: str, result: ResultLike | None = None) -> bool:
    """Whether a degree of freedom is a translation [m] (else a rotation [rad]).

    Asked of the model registry through the run's ``plant.model``
    (:func:`uvms.analysis.io.is_angular`).

    Parameters
    ----------
    dof : str
        Degree-of-freedom name.
    result : Result-like, optional
        The run; without it, every registered model is consulted.

    Returns
    -------
    bool
    """
    return not is_angular(dof, result)


def status(result: ResultLike) -> str:
    """``"ok"`` or ``"diverged at t=… s"``.

    Parameters
    ----------
    result : Result-like
        The run.
    """
    if getattr(result, "diverged", False):
        at = getattr(result, "diverged_at", None)
        return f"diverged at t={at:.4g} s" if at is not None else "diverged"
    return "ok"


def dof_metric(result: ResultLike, dof: str, key: str) -> Any:
    """One per-dof metric of a run (``None`` when absent).

    Parameters
    ----------
    result : Result-like
        The run.
    dof : str
        Degree-of-freedom name.
    key : str
        Metric name, e.g. ``"rmse"``.
    """
    return _get(getattr(result, "metrics", None), f"dofs.{dof}.{key}")


def window_max_abs(t: np.ndarray, y: np.ndarray, t0: float, t1: float) -> float:
    """``max |y|`` over samples with ``t0 <= t <= t1`` (NaN if there are none).

    Parameters
    ----------
    t : ndarray, shape (K,)
        Times.
    y : ndarray, shape (K,)
        Signal.
    t0, t1 : float
        Window.

    Returns
    -------
    float
    """
    mask = (t >= t0) & (t <= t1) & np.isfinite(y)
    return float(np.max(np.abs(y[mask]))) if mask.any() else math.nan


def variation_rate(t: np.ndarray, y: np.ndarray, t0: float, t1: float) -> float:
    """Total variation of ``y`` per second over ``[t0, t1]`` (NaN if too few samples).

    Parameters
    ----------
    t : ndarray, shape (K,)
        Times.
    y : ndarray, shape (K,)
        Signal.
    t0, t1 : float
        Window.

    Returns
    -------
    float
    """
    mask = (t >= t0) & (t <= t1)
    tt, yy = t[mask], y[mask]
    ok = np.isfinite(yy)
    tt, yy = tt[ok], yy[ok]
    if tt.size < 2 or tt[-1] <= tt[0]:
        return math.nan
    return float(np.sum(np.abs(np.diff(yy))) / (tt[-1] - tt[0]))


# --------------------------------------------------------------------------- text tables
def metrics_table(
    results: Sequence[ResultLike], labels: Sequence[str], keys: Sequence[str] = TABLE_METRICS
) -> str:
    """A side-by-side plain-text table of per-dof metrics, one column per run.

    Parameters
    ----------
    results : sequence of Result-like
        Runs with ``names`` and ``metrics``.
    labels : sequence of str
        Column headers.
    keys : sequence of str
        Per-dof metric names to show.

    Returns
    -------
    str
    """
    if len(labels) != len(results):
        raise ConfigError("labels", f"{len(labels)} labels for {len(results)} runs", "one label per run")
    rows: list[list[str]] = [["status"] + [status(r) for r in results]]
    names: list[str] = []
    for r in results:
        names += [n for n in r.names if n not in names]
    for dof in names:
        for key in keys:
            rows.append([f"{key}_{dof}"] + [fmt(dof_metric(r, dof, key)) for r in results])
    header = ["metric"] + list(labels)
    widths = [max(len(str(row[i])) for row in rows + [header]) for i in range(len(header))]
    lines = [
        "  ".join(
            str(c).ljust(w) if i == 0 else str(c).rjust(w)
            for i, (c, w) in enumerate(zip(row, widths, strict=True))
        )
        for row in [header] + rows
    ]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def summary(result: ResultLike, label: str = "") -> str:
    """A short summary of one run for the terminal: status and the key metrics per dof.

    Parameters
    ----------
    result : Result-like
        The run.
    label : str
        Name shown in the first line.

    Returns
    -------
    str
    """
    transient = _get(result.metrics, "transient")
    head = f"{label or 'run'}: {status(result)}"
    msg = getattr(result, "message", "")
    if msg:
        head += f" — {msg}"
    lines = [head]
    after = f" (after {fmt(transient)} s)" if transient is not None else ""
    lines.append(f"  {'dof':<8}{'rmse':>12}{'rmse' + after:>24}{'max|e|' + after:>26}{'energy':>12}")
    for dof in result.names:
        lines.append(
            f"  {dof:<8}{fmt(dof_metric(result, dof, 'rmse')):>12}"
            f"{fmt(dof_metric(result, dof, 'rmse_after_transient')):>24}"
            f"{fmt(dof_metric(result, dof, 'max_abs_error_after_transient')):>26}"
            f"{fmt(dof_metric(result, dof, 'energy')):>12}"
        )
    return "\n".join(lines)


# --------------------------------------------------------------------------- TDE analysis
def m_bar_matrix(value: Any, n: int) -> np.ndarray | None:
    """``controller.M_bar`` as an ``(n, n)`` matrix: a scalar γ (γI), a diagonal list or a matrix.

    Parameters
    ----------
    value : object
        The scenario value.
    n : int
        Number of degrees of freedom.

    Returns
    -------
    ndarray or None
        ``None`` when the value has none of these shapes.
    """
    if value is None:
        return None
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        return None
    if arr.ndim == 0:
        return float(arr) * np.eye(n)
    if arr.shape == (n,):
        return np.diag(arr)
    if arr.shape == (n, n):
        return arr
    return None


def model_for(scenario: Mapping[str, Any]) -> Model:
    """Build the plant model a scenario describes (without its time schedules).

    The registry's construction (:meth:`uvms.model.ModelEntry.build`), the one the
    runner uses, so the report sees the plant the run used.

    Parameters
    ----------
    scenario : mapping
        Resolved scenario dict (its ``[plant]`` table).

    Returns
    -------
    uvms.model.Model

    Raises
    ------
    uvms.errors.ConfigError
        If the scenario has no ``[plant]`` table or names an unknown model or key
        (the report catches it and says so).
    """
    from uvms.model import model_entry

    plant = _get(scenario, "plant")
    if not isinstance(plant, Mapping):
        raise ConfigError("plant", "missing from the scenario", "a [plant] table")
    return model_entry(plant.get("model")).build(plant)


def tde_analysis(M: np.ndarray, M_bar: np.ndarray, L: float) -> dict[str, Any]:
    """How ``M̄`` and ``L`` set the convergence of the time-delay estimate (Eq. 27–30).

    With ``τ_k = τ_{k−1} − M̄ q̈_{k−1} + M̄ u_k`` on the plant ``M q̈ + N = τ``, the error
    ``ε = u − q̈`` of the commanded acceleration obeys
    ``ε_k = (I − M⁻¹M̄)(ε_{k−1} + u_k − u_{k−1}) + M⁻¹ (N_k − N_{k−1})``: each sample the
    previous error is multiplied by ``A = I − M⁻¹M̄``.  It shrinks if the spectral radius
    of ``A`` is below one (Eq. 30's condition ``‖I − M⁻¹M̄‖ < 1``), with time constants
    ``−L / ln|λ_j(A)|``; per degree of freedom, neglecting the coupling of ``M``, the
    factor is ``1 − M̄_ii/M_ii`` and the time constant ``≈ L·M_ii/M̄_ii``.

    Parameters
    ----------
    M : ndarray, shape (n, n)
        Mass matrix at the state of interest.
    M_bar : ndarray, shape (n, n)
        The controller's constant estimate.
    L : float
        Sample time [s].

    Returns
    -------
    dict
        ``ratio`` (M̄_ii/M_ii), ``factor`` (1 − ratio), ``tau`` (exact discrete time
        constant per dof, s), ``tau_approx`` (L·M_ii/M̄_ii), ``spectral_radius`` and
        ``norm2`` of ``A = I − M⁻¹M̄``, ``eig_tau`` (time constants ``−L/ln|λ_j(A)|``,
        slowest first) and ``alpha`` (smallest eigenvalue of M; Eq. 30 asks
        ``0 < γ < 2 alpha`` for ``M̄ = γI``).
    """
    n = M.shape[0]
    A = np.eye(n) - np.linalg.solve(M, M_bar)
    d = np.diag(M)
    db = np.diag(M_bar)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = db / d
        factor = 1.0 - ratio
        tau = np.where(np.abs(factor) < 1.0, -L / np.log(np.abs(factor)), np.inf)
        tau_approx = np.where(db > 0, L * d / db, np.inf)
        lam = np.linalg.eigvals(A)
        mod = np.abs(lam)
        eig_tau = np.where((mod < 1.0) & (mod > 0.0), -L / np.log(mod), np.where(mod == 0.0, 0.0, np.inf))
    return {
        "ratio": ratio,
        "factor": factor,
        "tau": tau,
        "tau_approx": tau_approx,
        "spectral_radius": float(np.max(np.abs(lam))),
        "eig_tau": np.sort(eig_tau)[::-1],
        "norm2": float(np.linalg.norm(A, 2)),
        "alpha": float(np.min(np.linalg.eigvalsh(0.5 * (M + M.T)))),
    }


def tde_along_run(
    model: Model, result: ResultLike, M_bar: np.ndarray, samples: int = 200
) -> dict[str, float]:
    """Extremes of the TDE criteria over the states a run visited.

    Parameters
    ----------
    model : uvms.model.Model
        Plant model (``mass_matrix(q)``).
    result : Result-like
        The run (``q``).
    M_bar : ndarray
        Constant estimate.
    samples : int
        Number of recorded states examined (evenly spaced).

    Returns
    -------
    dict
        ``max_norm2`` and ``max_spectral_radius`` of ``I − M⁻¹M̄``, ``min_alpha``.
    """
    q = np.asarray(result.q)
    q = q[np.all(np.isfinite(q), axis=1)]
    if q.shape[0] == 0:
        return {"max_norm2": math.nan, "max_spectral_radius": math.nan, "min_alpha": math.nan}
    idx = np.unique(np.linspace(0, q.shape[0] - 1, min(samples, q.shape[0])).astype(int))
    norms, radii, alphas = [], [], []
    for i in idx:
        a = tde_analysis(model.mass_matrix(q[i]), M_bar, 1.0)
        norms.append(a["norm2"])
        radii.append(a["spectral_radius"])
        alphas.append(a["alpha"])
    return {"max_norm2": max(norms), "max_spectral_radius": max(radii), "min_alpha": min(alphas)}


# --------------------------------------------------------------------------- claims
def _names(result: ResultLike | None) -> tuple[str, ...]:
    return tuple(result.names) if result is not None else ()


def threshold(dof: str, result: ResultLike | None = None) -> float:
    """Our "acceptable precision": RMSE after the transient [m or rad] for ``dof``.

    Parameters
    ----------
    dof : str
        Degree-of-freedom name.
    result : Result-like, optional
        The run (which model's coordinate ``dof`` is; see :func:`is_linear`).

    Returns
    -------
    float
    """
    return ACCEPTABLE_RMSE["linear" if is_linear(dof, result) else "angular"]


def unit(dof: str, result: ResultLike | None = None) -> str:
    """``"m"`` for translations, ``"rad"`` for rotations.

    Parameters
    ----------
    dof : str
        Degree-of-freedom name.
    result : Result-like, optional
        The run (which model's coordinate ``dof`` is; see :func:`is_linear`).

    Returns
    -------
    str
    """
    return "m" if is_linear(dof, result) else "rad"


def tracks(result: ResultLike) -> tuple[bool, list[str]]:
    """Whether a run meets our "acceptable precision" on every dof, and the failures.

    Parameters
    ----------
    result : Result-like
        The run.

    Returns
    -------
    ok : bool
    failures : list of str
        One phrase per failing dof (or the divergence).
    """
    bad: list[str] = []
    if getattr(result, "diverged", False):
        bad.append(status(result))
    for dof in result.names:
        value = dof_metric(result, dof, "rmse_after_transient")
        limit = threshold(dof, result)
        if value is None or not math.isfinite(float(value)) or float(value) > limit:
            bad.append(f"{dof} RMSE after transient {fmt(value)} {unit(dof, result)} > {fmt(limit)}")
    return not bad, bad


def _rmse_phrase(result: ResultLike) -> str:
    return ", ".join(
        f"{d} {fmt(dof_metric(result, d, 'rmse_after_transient'), 3)} {unit(d, result)}" for d in result.names
    )


def _transient(result: ResultLike) -> float:
    value = _get(result.metrics, "transient")
    return float(value) if value is not None else 0.0


def _t_end(result: ResultLike) -> float:
    t = np.asarray(result.t)
    return float(t[-1]) if t.size else 0.0


def _error(result: ResultLike, dof: str) -> np.ndarray:
    i = list(result.names).index(dof)
    e: np.ndarray = np.asarray(result.q_ref)[:, i] - np.asarray(result.q)[:, i]
    return e


def _verdict(parts: Sequence[bool]) -> str:
    if parts and all(parts):
        return "reproduced"
    if any(parts):
        return "partly reproduced"
    return "not reproduced"


def _poles(kd: Any, kp: Any, n: int) -> list[tuple[float, float]] | None:
    """Roots of ``s² + k_D s + k_P`` (Eq. 26) per dof, as (slow, fast) real parts."""
    try:
        kd_v = np.broadcast_to(np.asarray(kd, dtype=np.float64), (n,))
        kp_v = np.broadcast_to(np.asarray(kp, dtype=np.float64), (n,))
    except (TypeError, ValueError):
        return None
    out = []
    for a, b in zip(kd_v, kp_v, strict=True):
        r = np.roots([1.0, a, b]).real
        out.append((float(np.max(r)), float(np.min(r))))
    return out


def claim_smc(r: ResultLike) -> tuple[list[str], str]:
    """Fig. 9: the SMC cannot track; pitch diverges between 2 and 5 s; the joint leaves
    its reference after 3 s.  Returns (measured phrases, verdict).

    Parameters
    ----------
    r : Result-like
        The SMC run (``paper-fig9-smc``).
    """
    ok, bad = tracks(r)
    measured = [f"Status: {status(r)}. RMSE after the {fmt(_transient(r))} s transient: {_rmse_phrase(r)}."]
    parts = [not ok]
    measured.append(
        "Cannot track (some dof misses our precision): "
        + ("yes — " + "; ".join(bad) if not ok else "no, every dof tracks")
        + "."
    )
    t = np.asarray(r.t)
    end = _t_end(r)
    if "pitch" in r.names:
        e = _error(r, "pitch")
        in_win, after = window_max_abs(t, e, 2.0, 5.0), window_max_abs(t, e, 5.0, end)
        temporary = (
            math.isfinite(in_win)
            and in_win > threshold("pitch", r)
            and (not math.isfinite(after) or after < in_win)
            and not (r.diverged and (r.diverged_at or 0) > 5.0)
        )
        parts.append(bool(temporary))
        u = unit("pitch", r)
        measured.append(
            f"Pitch: max |e| {fmt(in_win, 3)} {u} on [2, 5] s, {fmt(after, 3)} {u} "
            f"after 5 s — a temporary excursion between 2 and 5 s: "
            f"{'yes' if temporary else 'no'}."
        )
    if "joint" in r.names:
        e = _error(r, "joint")
        at3 = window_max_abs(t, e, 2.95, 3.05)
        after3 = window_max_abs(t, e, 3.0, end)
        leaves = math.isfinite(after3) and after3 > threshold("joint", r) and after3 > 1.5 * at3
        parts.append(bool(leaves))
        u = unit("joint", r)
        measured.append(
            f"Joint: |e| {fmt(at3, 3)} {u} near t = 3 s, max {fmt(after3, 3)} {u} "
            f"after 3 s — leaves its reference after 3 s: {'yes' if leaves else 'no'}."
        )
    return measured, _verdict(parts)


def claim_tracks(runs: Sequence[tuple[str, ResultLike]]) -> tuple[list[str], str]:
    """Figs. 10/11: the proposed controller tracks every reference with acceptable precision.

    Parameters
    ----------
    runs : sequence of (str, Result-like)
        Named runs.
    """
    measured, parts = [], []
    for name, r in runs:
        ok, bad = tracks(r)
        parts.append(ok)
        measured.append(
            f"`{name}`: {status(r)}; RMSE after transient {_rmse_phrase(r)} — "
            + ("tracks all references" if ok else "does not: " + "; ".join(bad))
            + "."
        )
    verdict = {True: "reproduced", False: "not reproduced"}
    if len(runs) > 1 and any(parts) and not all(parts):
        labels = [f"{'yes' if p else 'no'} for `{n}`" for (n, _), p in zip(runs, parts, strict=True)]
        return measured, "reproduced only by some runs: " + ", ".join(labels)
    return measured, verdict[bool(parts) and all(parts)]


def claim_fluctuations(runs: Sequence[tuple[str, ResultLike]]) -> tuple[list[str], str]:
    """Fig. 10: early fluctuations from the PID sliding surface and the fuzzy gains.

    Measured as the total variation per second of τ and of ``k_fuzz`` during the
    transient against after it (median over the dofs).

    Parameters
    ----------
    runs : sequence of (str, Result-like)
        Named runs.
    """
    measured, parts = [], []
    for name, r in runs:
        t = np.asarray(r.t)
        t0, end = _transient(r), _t_end(r)
        if getattr(r, "diverged", False):
            measured.append(
                f"`{name}`: {status(r)}, so its late fluctuations are those of the divergence; not compared."
            )
            continue
        if t0 <= 0 or t0 >= end:
            measured.append(f"`{name}`: no transient window to compare ({fmt(t0)} s).")
            continue
        ratios = {}
        for label, arr in (("τ", np.asarray(r.tau)), ("k_fuzz", np.asarray(r.k_fuzz))):
            vals = []
            for i in range(arr.shape[1]):
                early, late = variation_rate(t, arr[:, i], 0.0, t0), variation_rate(t, arr[:, i], t0, end)
                if math.isfinite(early) and math.isfinite(late):
                    vals.append(early / late if late > 0 else (math.inf if early > 0 else 1.0))
            if vals:
                ratios[label] = float(np.median(vals))
        if not ratios:
            measured.append(f"`{name}`: no finite τ or k_fuzz to compare.")
            continue
        parts.append(all(v > 1.0 for v in ratios.values()))
        text = (
            f"`{name}`: variation per second during the first {fmt(t0)} s over after it "
            "(median over dofs): " + ", ".join(f"{k} {fmt(v, 3)}×" for k, v in ratios.items())
        )
        k = np.asarray(r.k_fuzz)
        early_k = k[(t < t0)]
        late_k = k[(t >= t0)]
        if np.isfinite(early_k).any() and np.isfinite(late_k).any():
            text += (
                f"; k_fuzz spans [{fmt(np.nanmin(early_k), 3)}, {fmt(np.nanmax(early_k), 3)}]"
                f" during the transient and [{fmt(np.nanmin(late_k), 3)}, "
                f"{fmt(np.nanmax(late_k), 3)}] after it"
            )
        measured.append(text + ".")
    return measured, _verdict(parts) if parts else "not measured"


def claim_slower(pairs: Sequence[tuple[str, ResultLike, str, ResultLike]]) -> tuple[list[str], str]:
    """Fig. 11 vs 10: the larger L = 0.007 s converges more slowly than L = 0.001 s.

    Compared per degree of freedom by the settling time (``metrics``; a dof that never
    settles counts as infinitely slow).  A pair supports the claim on the dofs that settle
    later at the larger L.

    Parameters
    ----------
    pairs : sequence of (str, Result-like, str, Result-like)
        (name, run at the smaller L, name, run at the larger L).

    Returns
    -------
    measured : list of str
    verdict : str
    """
    measured, parts = [], []
    for n1, r1, n7, r7 in pairs:
        if getattr(r1, "diverged", False) or getattr(r7, "diverged", False):
            measured.append(f"`{n1}` vs `{n7}`: {status(r1)} / {status(r7)}, so no speed comparison.")
            continue
        slower, cells, which = [], [], []
        for dof in r1.names:
            a, b = (dof_metric(r, dof, "settling_time") for r in (r1, r7))
            a = math.inf if a is None or not math.isfinite(float(a)) else float(a)
            b = math.inf if b is None or not math.isfinite(float(b)) else float(b)
            if math.isinf(a) and math.isinf(b):
                cells.append(f"{dof} never settles in either")
                continue
            slower.append(b > a)
            if b > a:
                which.append(dof)
            cells.append(f"{dof} {fmt(a, 3)} → {fmt(b, 3)} s")
        parts += slower
        measured.append(
            f"`{n1}` (L = {fmt(_get(r1.scenario, 'controller.L'))} s) → `{n7}` "
            f"(L = {fmt(_get(r7.scenario, 'controller.L'))} s), settling time: "
            + ", ".join(cells)
            + " — slower at the larger L on "
            + (", ".join(which) if which else "no coordinate")
            + "."
        )
    return measured, _verdict(parts) if parts else "not measured"
