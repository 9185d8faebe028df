"""The figures of README.md and docs/*.md that state results of the package.

Each figure is a function registered with :func:`figure` under the name its block
carries in the Markdown (``<!-- uvms-docs NAME -->``).  It computes its numbers from
real runs (through a shared :class:`Runs` cache, so figures that show the same run
run it once) and returns the block's text as parts: strings and
:class:`~uvms.docs.blocks.Num` numbers, each with its tolerance.

Chaotic figures (the divergence time of an unstable run) carry their sensitivity:
how far they move when ``q0`` is perturbed by 1e-12 in each coordinate.  The text
states it and the check allows it.

Speed figures are not here: they depend on the machine.  They carry the date, the
machine and the command that measured them in the docs themselves.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import numpy as np

from uvms.docs.blocks import Num
from uvms.runner import run
from uvms.scenarios import load

__all__ = ["FIGURES", "Figure", "Runs", "figure"]

Parts = list[str | Num]
#: Perturbation of q0 (each coordinate, both signs) that measures a chaotic figure.
PERTURBATION = 1e-12
#: The study of calibration.md §3–4 ran with the FIS surface table and 4 RK4 sub-steps.
STUDY = {"controller.tuner.surface": "table", "sim.substeps": 4}


@dataclasses.dataclass(frozen=True)
class Figure:
    """A registered figure.

    Attributes
    ----------
    name : str
        Block name.
    make : callable
        ``make(runs) -> list of str | Num``.
    on_demand : bool
        Regenerated only when asked by name (sweep-derived; not part of the check).
    command : str
        How to regenerate it, stated next to on-demand figures.
    """

    name: str
    make: Callable[[Runs], Parts]
    on_demand: bool = False
    command: str = ""


#: Every figure by block name.
FIGURES: dict[str, Figure] = {}


def figure(
    name: str, *, on_demand: bool = False, command: str = ""
) -> Callable[[Callable[[Runs], Parts]], Callable[[Runs], Parts]]:
    """Register ``make(runs) -> parts`` as the figure of block ``name``."""

    def deco(make: Callable[[Runs], Parts]) -> Callable[[Runs], Parts]:
        FIGURES[name] = Figure(name, make, on_demand, command)
        return make

    return deco


class Runs:
    """Runs by (scenario, overrides), each run once per refresh or check."""

    def __init__(self) -> None:
        self._cache: dict[tuple[Any, ...], Any] = {}

    def __call__(self, scenario: str, **overrides: Any) -> Any:
        """``uvms.run(scenario, overrides)``, cached."""
        key = (scenario, tuple(sorted((k, repr(v)) for k, v in overrides.items())))
        if key not in self._cache:
            self._cache[key] = run(load(scenario, overrides))
        return self._cache[key]

    def divergence(self, scenario: str, **overrides: Any) -> tuple[float, float]:
        """Divergence time of a run and its spread under ±1e-12 changes of each q0 entry.

        Returns
        -------
        (float, float)
            ``diverged_at`` [s] and the largest move of it over the perturbed runs [s].
        """
        base = self(scenario, **overrides)
        if not base.diverged:
            raise ValueError(f"{scenario} {overrides} does not diverge")
        q0 = np.asarray(base.scenario["plant"]["q0"], dtype=float)
        spread = 0.0
        for i in range(q0.size):
            for sign in (1.0, -1.0):
                q = q0.copy()
                q[i] += sign * PERTURBATION
                other = self(scenario, **overrides, **{"plant.q0": q.tolist()})
                t = other.diverged_at if other.diverged else math.inf
                spread = max(spread, abs(t - base.diverged_at))
        return float(base.diverged_at), spread


def _chaotic(t: float, spread: float) -> Parts:
    """``5.156 s (±0.002 s for 1e-12 in q0)``: the time and its sensitivity."""
    unit = 1e-3
    tol = max(spread, unit)
    return [
        Num(t, ".3f", tol=tol),
        " s (±",
        Num(max(spread, unit), ".1g", tol=10 * tol),
        " s for a 1e-12 change of q0)",
    ]


def _metric(res: Any, name: str) -> list[float]:
    return [res.metrics["dofs"][c][name] for c in res.names]


def _row(values: Iterable[float], fmt: str = "sig2") -> Parts:
    out: Parts = []
    for i, v in enumerate(values):
        out += ([", "] if i else []) + [Num(v, fmt)]
    return out


SHIPPED = (
    "paper-fig9-smc",
    "paper-tdc",
    "paper-fig10",
    "paper-fig11",
    "paper-fig10-calibrated",
    "paper-fig11-calibrated",
)


@figure("readme.divergence")
def _readme_divergence(runs: Runs) -> Parts:
    t10, s10 = runs.divergence("paper-fig10")
    t11, s11 = runs.divergence("paper-fig11")
    return ["`paper-fig10` at t = "] + _chaotic(t10, s10) + [", `paper-fig11` at t = "] + _chaotic(t11, s11)


@figure("calibration.shipped")
def _shipped(runs: Runs) -> Parts:
    out: Parts = ["\n| scenario | outcome | RMSE after 5 s | max error after 5 s |\n|---|---|---|---|\n"]
    for name in SHIPPED:
        res = runs(name)
        if res.diverged:
            t, spread = runs.divergence(name)
            out += [f"| `{name}` | diverges at "] + _chaotic(t, spread) + [" | — | — |\n"]
            continue
        outcome = "completes" if "calibrated" in name or name == "paper-tdc" else "completes, does not track"
        out += (
            [f"| `{name}` | {outcome} | "]
            + _row(_metric(res, "rmse_after_transient"))
            + [" | "]
            + _row(_metric(res, "max_abs_error_after_transient"))
            + [" |\n"]
        )
    return out


@figure("calibration.settling")
def _settling(runs: Runs) -> Parts:
    a = _metric(runs("paper-fig10-calibrated"), "settling_time")
    b = _metric(runs("paper-fig11-calibrated"), "settling_time")
    return (
        _row(a, "sig3") + [" s at L = 1 ms and "] + _row(b, "sig3") + [" s at L = 7 ms with the disturbances"]
    )


@figure("calibration.literal")
def _literal(runs: Runs) -> Parts:
    out: Parts = ["\n| scenario | outcome | per coordinate (x, z, pitch, joint) |\n|---|---|---|\n"]
    labels = {
        "paper-fig9-smc": "`paper-fig9-smc` (rigid-body SMC, λ = 5, K = 10, φ = 0.1)",
        "paper-tdc": "`paper-tdc` (conventional TDC, Eq. 35)",
        "paper-fig10": "`paper-fig10` (proposed, Eq. 35, L = 1 ms)",
        "paper-fig11": "`paper-fig11` (proposed, L = 7 ms, Q_d, m_l(t))",
    }
    for name, label in labels.items():
        res = runs(name, **STUDY)
        if res.diverged:
            t, spread = runs.divergence(name, **STUDY)
            out += (
                [f"| {label} | diverges at "]
                + _chaotic(t, spread)
                + [" | RMSE before that "]
                + _row(_metric(res, "rmse"), "sig3")
                + [" |\n"]
            )
        else:
            outcome = "completes, does not track" if name == "paper-fig9-smc" else "completes"
            out += (
                [f"| {label} | {outcome} | RMSE "]
                + _row(_metric(res, "rmse"), "sig3")
                + ["; max after 5 s "]
                + _row(_metric(res, "max_abs_error_after_transient"), "sig3")
                + [" |\n"]
            )
    return out


def _outcome(runs: Runs, name: str, **over: Any) -> Parts:
    res = runs(name, **over)
    if res.diverged:
        t, spread = runs.divergence(name, **over)
        return ["diverges at "] + _chaotic(t, spread)
    return ["completes"]


@figure("calibration.mbar33")
def _mbar33(runs: Runs) -> Parts:
    from uvms.control import tde_time_constant

    out: Parts = [
        "\n| L | `M̄33` | `T_TDE` (pitch) | outcome | pitch RMSE after 5 s "
        "| z RMSE after 5 s |\n|---|---|---|---|---|---|\n"
    ]
    m_pitch = _diag_m0()[2]
    for L in (0.001, 0.007):
        for m33 in (0.1, 1.0, 10.0, 100.0, 850.0):
            over = {**STUDY, "controller.L": L, "controller.M_bar": [0.7, 0.7, m33, 0.1]}
            res = runs("paper-fig10", **over)
            row: Parts = [
                f"| {L * 1000:g} ms | {m33:g} | ",
                Num(tde_time_constant(L, m_pitch, m33), "sig3"),
                " s | ",
            ]
            row += _outcome(runs, "paper-fig10", **over)
            if res.diverged:
                row += [" | — | — |\n"]
            else:
                rm = res.metrics["dofs"]
                row += [
                    " | ",
                    Num(rm["pitch"]["rmse_after_transient"], "sig2"),
                    " | ",
                    Num(rm["z"]["rmse_after_transient"], "sig2"),
                    " |\n",
                ]
            out += row
    return out


def _diag_m0() -> np.ndarray:
    from uvms.model import paper_4dof

    return np.diag(paper_4dof().mass_matrix(np.zeros(4)))


@figure("calibration.margin")
def _margin(runs: Runs) -> Parts:
    out: Parts = [
        "\n| L | outcome | x | z | pitch | joint | joint settling |\n|---|---|---|---|---|---|---|\n"
    ]
    for L in (0.001, 0.003, 0.005, 0.007, 0.010, 0.015, 0.020, 0.030):
        over = {**STUDY, "controller.L": L}
        res = runs("paper-fig11-calibrated", **over)
        out += [f"| {L * 1000:g} ms | "] + _outcome(runs, "paper-fig11-calibrated", **over)
        if res.diverged:
            out += [" | — | — | — | — | — |\n"]
            continue
        rm = _metric(res, "rmse_after_transient")
        settle = res.metrics["dofs"]["joint"]["settling_time"]
        out += [" | "] + [x for v in rm for x in (Num(v, "sig2"), " | ")]
        out += ["never" if settle is None or not math.isfinite(settle) else Num(settle, "sig3")]
        out += ["" if settle is None or not math.isfinite(settle) else " s", " |\n"]
    return out


@figure("calibration.measured")
def _measured(runs: Runs) -> Parts:
    out: Parts = [
        "\n| scenario | coord. | RMSE | RMSE after 5 s | max after 5 s "
        "| settling (2 cm / 0.02 rad) | max \\|τ\\| |\n|---|---|---|---|---|---|---|\n"
    ]
    for name, label in (
        ("paper-fig10-calibrated", "fig10-calibrated (L = 1 ms)"),
        ("paper-fig11-calibrated", "fig11-calibrated (L = 7 ms, Q_d, m_l(t))"),
    ):
        res = runs(name, **STUDY)
        tau = np.max(np.abs(res.tau), axis=0)
        for i, c in enumerate(res.names):
            m = res.metrics["dofs"][c]
            unit = "kN" if i < 2 else "kN m"
            out += [
                f"| {label if i == 0 else ''} | {c} | ",
                Num(m["rmse"], "sig2"),
                " | ",
                Num(m["rmse_after_transient"], "sig2"),
                " | ",
                Num(m["max_abs_error_after_transient"], "sig2"),
                " | ",
                Num(m["settling_time"], "sig3"),
                " s | ",
                Num(tau[i] / 1000, "sig3"),
                f" {unit} |\n",
            ]
    return out


def _spectral_radius(mbar: np.ndarray) -> float:
    """Largest spectral radius of ``I − M(q)⁻¹ M̄`` over 13 × 13 pitch/joint angles in
    [0, 2π] and ``m_l ∈ {15, 20, 25}`` kg (calibration.md §2)."""
    from uvms.model import paper_4dof

    angles = np.linspace(0.0, 2 * np.pi, 13)
    rho = 0.0
    for m_l in (15.0, 20.0, 25.0):
        model = paper_4dof().with_params(m_l=m_l)
        for a in angles:
            for b in angles:
                M = model.mass_matrix(np.array([0.0, 0.0, a, b]))
                A = np.eye(4) - np.linalg.solve(M, np.asarray(mbar, dtype=float))
                rho = max(rho, float(np.max(np.abs(np.linalg.eigvals(A)))))
    return rho


@figure("calibration.spectral")
def _spectral(runs: Runs) -> Parts:
    from uvms.model import paper_4dof

    base = paper_4dof()
    d0 = np.diag(base.mass_matrix(np.zeros(4)))
    cases = (
        ("literal (0.7, 0.7, 0.1, 0.1)", np.diag([0.7, 0.7, 0.1, 0.1])),
        ("(0.7, 0.7, 100, 0.1)", np.diag([0.7, 0.7, 100.0, 0.1])),
        ("(0.7, 0.7, 1000, 1)", np.diag([0.7, 0.7, 1000.0, 1.0])),
        ("diag M(0)", np.diag(d0)),
        ("½ diag M(0)", np.diag(d0 / 2)),
        ("(60, 60, 850, 3) (calibrated)", np.diag([60.0, 60.0, 850.0, 3.0])),
        ("full M(q = 0) (constant)", base.mass_matrix(np.zeros(4))),
    )
    out: Parts = ["\n| `M̄` | max spectral radius | samples to forget by 1/e |\n|---|---|---|\n"]
    for label, mbar in cases:
        rho = _spectral_radius(mbar)
        forget: Parts = ["—"] if rho >= 1 else [Num(-1.0 / math.log(rho), "sig3")]
        cells: Parts = [f"| {label} | ", Num(rho, ".4f")]
        out += cells + ([" (unstable)"] if rho >= 1 else []) + [" | "] + forget + [" |\n"]
    return out


@figure("fuzzy.paper_eval")
def _paper_eval(runs: Runs) -> Parts:
    from uvms.fuzzy import paper_fis

    return [Num(paper_fis().evaluate(0.2, -0.1), ".16g", tol=1e-13)]


CALIBRATED_MBAR = [60.0, 60.0, 850.0, 3.0]


def _literal_n(mbar: Sequence[float]) -> list[float]:
    """``N_i = 10 M̄_ii / 0.7`` (x, z) and ``10 M̄_ii / 0.1`` (pitch, joint): the literal N/M̄."""
    return [10 * m / 0.7 if i < 2 else 10 * m / 0.1 for i, m in enumerate(mbar)]


@figure("calibration.search")
def _search(runs: Runs) -> Parts:
    out: Parts = ["\n| `M̄` | `N1 = N2` | fig10 | fig11 |\n|---|---|---|---|\n"]
    for label, mbar in (
        ("literal", [0.7, 0.7, 0.1, 0.1]),
        ("(0.7, 0.7, 100, 0.1)", [0.7, 0.7, 100.0, 0.1]),
        ("(122, 122, 1700, 5)", [122.0, 122.0, 1700.0, 5.0]),
        ("(60, 60, 850, 3)", CALIBRATED_MBAR),
    ):
        for n_label, n in (("10", 10.0), ("100", 100.0), ("N/M̄ as literal", _literal_n(mbar))):
            if label == "literal" and n_label == "N/M̄ as literal":
                continue  # the same as N = 10
            row: Parts = [f"| {label} | {n_label} |"]
            for base in ("paper-fig10", "paper-fig11"):
                over = {**STUDY, "controller.M_bar": mbar, "controller.N1": n, "controller.N2": n}
                res = runs(base, **over)
                row += [" "]
                if res.diverged:
                    t, spread = runs.divergence(base, **over)
                    row += ["diverges at "] + _chaotic(t, spread)
                else:
                    row += _row(_metric(res, "rmse_after_transient"))
                row += [" |"]
            out += row + ["\n"]
    return out


@figure("calibration.smc_full")
def _smc_full(runs: Runs) -> Parts:
    a = _metric(runs("paper-fig9-smc", **STUDY, **{"controller.model": "full"}), "rmse_after_transient")
    b = _metric(
        runs("paper-fig9-smc", **STUDY, **{"controller.model": "full", "controller.L": 0.007}),
        "rmse_after_transient",
    )
    return _row(a) + [" (L = 1 ms; "] + _row(b) + [" at 7 ms)"]


@figure("calibration.tdc_calibrated")
def _tdc_calibrated(runs: Runs) -> Parts:
    res = runs("paper-tdc", **STUDY, **{"controller.M_bar": CALIBRATED_MBAR})
    return _row(_metric(res, "rmse_after_transient"))


@figure("calibration.exact_fis")
def _exact_fis(runs: Runs) -> Parts:
    from uvms.metrics import total_variation

    table = runs("paper-fig11-calibrated", **STUDY)
    exact = runs("paper-fig11-calibrated", **{**STUDY, "controller.tuner.surface": "exact"})
    tv = [float(total_variation(r.tau[:, 3])) for r in (exact, table)]
    m = exact.metrics["dofs"]
    text: Parts = [
        "total variation of the joint torque ",
        Num(tv[0], "sig2"),
        " vs ",
        Num(tv[1], "sig2"),
        " N m) and its error after 5 s grows to ",
        Num(m["joint"]["rmse_after_transient"], "sig2"),
        " rad RMS (max ",
        Num(m["joint"]["max_abs_error_after_transient"], "sig2"),
        "); x, z, pitch: ",
    ]
    return text + _row([m[c]["rmse_after_transient"] for c in ("x", "z", "pitch")])


@figure("calibration.model0")
def _model0(runs: Runs) -> Parts:
    from uvms.model import paper_4dof

    model = paper_4dof()
    d = np.diag(model.mass_matrix(np.zeros(4)))
    h = model.restoring(np.zeros(4))
    p = dict(zip(model.param_names, model.p, strict=True))
    head: Parts = ["`diag M = ("]
    return (
        head
        + _row(d, "sig4")
        + [
            ")` (kg, kg, kg m², kg m²; `I_v = (8/15)πρ l_v⁵ = ",
            Num(p["I_v"], ".1f"),
            "` dominates pitch), and the net buoyancy is `h_z = ",
            Num(h[1] / 1000, ".1f"),
            " kN`",
        ]
    )


@figure("calibration.tde_table")
def _tde_table(runs: Runs) -> Parts:
    from uvms.control import tde_time_constant

    d = _diag_m0()
    lit = (0.7, 0.7, 0.1, 0.1)
    out: Parts = ["\n| coordinate | `M_ii / M̄_ii` | `T_TDE` at L = 1 ms | at L = 7 ms |\n|---|---|---|---|\n"]
    for label, i in (("x, z", 0), ("pitch", 2), ("joint", 3)):
        out += [
            f"| {label} | ",
            Num(d[i] / lit[i], "sig3"),
            " | ",
            Num(tde_time_constant(0.001, d[i], lit[i]), "sig3"),
            " s | ",
            Num(tde_time_constant(0.007, d[i], lit[i]), "sig3"),
            " s |\n",
        ]
    return out


@figure("calibration.test_margins")
def _test_margins(runs: Runs) -> Parts:
    worst_rmse = worst_max = 0.0
    for name in ("paper-fig10-calibrated", "paper-fig11-calibrated"):
        for over in ({}, {"controller.L": 0.001}):
            res = runs(name, **over)
            worst_rmse = max(worst_rmse, *_metric(res, "rmse_after_transient"))
            worst_max = max(worst_max, *_metric(res, "max_abs_error_after_transient"))
    return ["measured: at most ", Num(worst_rmse, "sig2"), " and ", Num(worst_max, "sig2")]


@figure("calibration.substeps")
def _substeps(runs: Runs) -> Parts:
    one = runs("paper-fig10-calibrated")
    sixteen = runs("paper-fig10-calibrated", **{"sim.substeps": 16})
    return ["within ", Num(float(np.max(np.abs(one.q - sixteen.q))), "sig2")]


@figure("readme.tde")
def _readme_tde(runs: Runs) -> Parts:
    from uvms.control import tde_time_constant

    m33 = _diag_m0()[2]
    return [
        "`M33 = ",
        Num(m33, "sig3"),
        " kg m²` the time-delay estimator forgets its error with a time constant `L·M33/M̄33 = ",
        Num(tde_time_constant(0.001, m33, 0.1), "sig3"),
        " s`",
    ]


@figure("readme.buoyancy")
def _readme_buoyancy(runs: Runs) -> Parts:
    from uvms.model import paper_4dof

    return [Num(-paper_4dof().restoring(np.zeros(4))[1] / 1000, "sig3"), " kN"]


@figure("simulation.substeps")
def _sim_substeps(runs: Runs) -> Parts:
    out: Parts = []
    for name in ("paper-fig10-calibrated", "paper-fig11-calibrated"):
        ref = runs(name, **{"sim.substeps": 16})
        diffs = [float(np.max(np.abs(runs(name, **{"sim.substeps": k}).q - ref.q))) for k in (1, 2, 4)]
        out += [f"`{name}` differs by at most " if not out else f"; `{name}` by "]
        out += [
            Num(diffs[0], "sig2"),
            " (1 sub-step), ",
            Num(diffs[1], "sig2"),
            " (2) and ",
            Num(diffs[2], "sig2"),
            " (4) in q",
        ]
    return out


@figure("simulation.fig10_substeps")
def _fig10_substeps(runs: Runs) -> Parts:
    a = runs("paper-fig10", **{"sim.substeps": 4})
    b = runs("paper-fig10", **{"sim.substeps": 16})
    k = int(np.searchsorted(a.t, 5.0))
    return ["differ by ", Num(float(np.max(np.abs(a.q[:k] - b.q[:k]))), "sig2"), " rad over the first 5 s"]


@figure("simulation.table_error")
def _table_error(runs: Runs) -> Parts:
    from uvms.fuzzy import paper_fis, surface_table
    from uvms.fuzzy.table import table_eval

    fis = paper_fis()
    table = surface_table(fis)
    rng = np.random.default_rng(2015)
    x = rng.uniform(-1.0, 1.0, size=(20000, 2))
    exact = np.asarray(fis.evaluate(x[:, 0], x[:, 1]), dtype=float)
    approx = np.array([table_eval(table.data, xi) for xi in x])
    d = approx - exact
    return [
        "largest difference ",
        Num(float(np.max(np.abs(d))), "sig2"),
        " and RMS ",
        Num(float(np.sqrt(np.mean(d**2))), "sig2"),
    ]


@figure("calibration.calibrated_radius")
def _calibrated_radius(runs: Runs) -> Parts:
    rho = _spectral_radius(np.diag(CALIBRATED_MBAR))
    lit = _spectral_radius(np.diag([0.7, 0.7, 0.1, 0.1]))
    return [
        "at most ",
        Num(rho, "sig2"),
        " over all angles and `m_l ∈ [15, 25]` kg (`T_TDE` ≈ ",
        Num(-1.0 / math.log(rho), "sig2"),
        " samples instead of ",
        Num(-1.0 / math.log(lit), "sig3"),
        ")",
    ]


@figure("calibration.displaced")
def _displaced(runs: Runs) -> Parts:
    from uvms.model import paper_4dof

    p = paper_4dof().params
    return [Num(4.0 / 3.0 * math.pi * p.l_v**3 * p.rho / 1000, "sig3"), " t"]


@figure("calibration.sliding_ratio")
def _sliding_ratio(runs: Runs) -> Parts:
    d = _diag_m0()
    return [
        "With `N1 = N2 = 10` that is ",
        Num(10 / 0.7, "sig3"),
        " s⁻¹ on x, z and ",
        Num(10 / 0.1, "sig3"),
        " s⁻¹ on pitch and joint for the literal `M̄`, and almost nothing (",
        Num(10 / d[0], "sig1"),
        " s⁻¹ on x, z) for `M̄ ≈ M`",
    ]


def _k_fuzz_range(res: Any, until: float) -> tuple[float, float]:
    k = int(np.searchsorted(res.t, until))
    kf = np.asarray(res.k_fuzz)[:k]
    return float(np.nanmin(kf)), float(np.nanmax(kf))


@figure("calibration.claim2")
def _claim2(runs: Runs) -> Parts:
    res = runs("paper-fig10-calibrated", **STUDY)
    worst = max(_metric(res, "max_abs_error_after_transient"))
    lo, hi = _k_fuzz_range(res, 5.0)
    return [
        "the largest error after the transient is ",
        Num(worst * 1000, "sig2"),
        " mm (heave). Heave carries the 1 m initial error and settles in ",
        Num(res.metrics["dofs"]["z"]["settling_time"], "sig2"),
        " s. `k_fuzz` varies between ",
        Num(lo, "sig2"),
        " and ",
        Num(hi, "sig2"),
        " during the transient",
    ]


def _pairs(
    a: Sequence[float], b: Sequence[float], names: Sequence[str], fmt: str = "sig2", unit: str = ""
) -> Parts:
    out: Parts = []
    for i, (x, y, c) in enumerate(zip(a, b, names, strict=True)):
        out += ([", "] if i else []) + [f"{c} ", Num(x, fmt), " vs ", Num(y, fmt), unit]
    return out


@figure("calibration.claim3")
def _claim3(runs: Runs) -> Parts:
    seven = runs("paper-fig11-calibrated", **STUDY)
    one = runs("paper-fig11-calibrated", **STUDY, **{"controller.L": 0.001})
    calm = runs("paper-fig10-calibrated", **STUDY)
    e7 = _metric(seven, "max_abs_error_after_transient")
    head: Parts = [
        "errors after 5 s stay below ",
        Num(max(e7[:2]) * 1000, "sig2"),
        " mm / ",
        Num(max(e7[2:]), "sig2"),
        " rad. With the same disturbances at L = 1 ms the "
        "errors after 5 s are close to the undisturbed L = 1 ms run (",
    ]
    return (
        head
        + _pairs(_metric(one, "rmse_after_transient"), _metric(calm, "rmse_after_transient"), one.names)
        + [")"]
    )


@figure("calibration.claim3_slower")
def _claim3_slower(runs: Runs) -> Parts:
    seven = runs("paper-fig11-calibrated", **STUDY)
    one = runs("paper-fig11-calibrated", **STUDY, **{"controller.L": 0.001})
    s7, s1 = _metric(seven, "settling_time"), _metric(one, "settling_time")
    r7, r1 = _metric(seven, "rmse_after_transient"), _metric(one, "rmse_after_transient")
    idx = (0, 2, 3)  # x, pitch, joint
    ratios = [r7[i] / r1[i] for i in idx]
    return (
        ["settling "]
        + _pairs([s7[i] for i in idx], [s1[i] for i in idx], ["x", "pitch", "joint"], "sig3", " s")
        + [
            " (same disturbances at both L), and ",
            Num(min(ratios), "sig2"),
            "–",
            Num(max(ratios), "sig2"),
            "× larger errors after 5 s (",
        ]
        + _pairs([r7[i] for i in idx], [r1[i] for i in idx], ["x", "pitch", "joint"])
        + [
            "); not for heave, which settles in ",
            Num(s7[1], "sig3"),
            " vs ",
            Num(s1[1], "sig3"),
            " s with a residual of ",
            Num(r7[1], "sig2"),
            " vs ",
            Num(r1[1], "sig2"),
        ]
    )


REGION_SPEC = {
    "base": "paper-fig10",
    "seed": 1,
    "metrics": ["rmse_after_transient_*", "max_abs_error_*", "diverged"],
    "grid": {
        "controller.L": {"logspace": [0.0005, 0.02, 6]},
        "controller.M_bar": {"scale": [0.1, 1, 10, 100, 1000, 10000]},
    },
}


@figure(
    "sweep.region", on_demand=True, command="python -m uvms.docs refresh --only sweep.region docs/sweep.md"
)
def _sweep_region(runs: Runs) -> Parts:
    """The success map of docs/sweep.md's ``region.toml`` (36 runs on every local core)."""
    import tempfile

    from uvms.sweep import make_report, run_sweep

    with tempfile.TemporaryDirectory() as tmp:
        run_sweep(REGION_SPEC, f"{tmp}/region")
        rep = make_report(
            f"{tmp}/region", f"{tmp}/report", success="rmse_after_transient_pitch<=0.05", plots=False
        )
    assert rep.success_map is not None
    table = "\n".join(
        line.rstrip() for line in rep.success_map.to_string(float_format=lambda v: f"{v:.2f}").splitlines()
    )
    return ["\n```\n", table, "\n```\n"]


@figure("calibration.smc_rates")
def _smc_rates(runs: Runs) -> Parts:
    d = _diag_m0()
    return [
        "`K/M = ",
        Num(10 / d[1], "sig1"),
        " m/s²` in heave (`M_zz = ",
        Num(d[1], "sig3"),
        " kg`, `s(0) = 5 m/s`) and `",
        Num(10 / d[2], "sig1"),
        " rad/s²` in\n  pitch (`M_θθ = ",
        Num(d[2], "sig3"),
        " kg m²`)",
    ]
