"""The report's ocean section: the shipped ocean studies and the robustness table.

``uvms reproduce`` runs :data:`OCEAN_STUDIES` (the Fig. 11 study in the ocean, and in waves
only) and, for the robustness table, each controller of :data:`VARIANTS` on the Fig. 11
ocean study with and without its environment (:func:`robustness_scenarios`): "without" is the
same scenario with the current, the waves, the Morison table, the thrusters and the sensor
channels taken out (the paper's ``Q_d`` and ``m_l(t)`` stay in both).
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from uvms.analysis.doc import Document
from uvms.analysis.io import ResultLike
from uvms.analysis.report import fmt, status

__all__ = ["OCEAN_STUDIES", "VARIANTS", "ocean_section", "robustness_scenarios"]

#: The ocean studies ``uvms reproduce`` runs, in report order.
OCEAN_STUDIES = ("paper-fig11-ocean", "paper-fig11-waves")
#: The environment's tables: what "without the environment" takes out.
ENVIRONMENT_TABLES = ("current", "waves", "morison", "actuators", "sensors")


def _proposed(c: dict[str, Any]) -> dict[str, Any]:
    return c


def _no_tuner(c: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in c.items() if k != "tuner"}


def _tdc(c: dict[str, Any]) -> dict[str, Any]:
    keep = ("L", "M_bar", "k_D", "k_P", "tde_filter", "tde_cutoff", "differentiator")
    return {"type": "tdc", **{k: c[k] for k in keep if k in c}}


#: Controllers of the robustness table: (label, description, the controller table made from
#: the ocean study's own).
VARIANTS: tuple[tuple[str, str, Callable[[dict[str, Any]], dict[str, Any]]], ...] = (
    ("proposed", "TDC + TSM + PID with the fuzzy tuner (Eq. 31), as the study", _proposed),
    ("no-tuner", "TDC + TSM + PID with fixed gains (no tuner)", _no_tuner),
    ("tdc", "conventional TDC (Eq. 28), the same M̄, k_D, k_P and estimator", _tdc),
)


def robustness_scenarios(ocean: Mapping[str, Any]) -> list[tuple[str, dict[str, Any]]]:
    """The robustness table's runs: every variant with (``-ocean``) and without (``-calm``).

    Parameters
    ----------
    ocean : mapping
        The resolved ocean study (``paper-fig11-ocean``'s ``Scenario.to_dict()``).

    Returns
    -------
    list of (str, dict)
        ``(run name, scenario)``; the proposed controller in the ocean is the study itself
        and is not repeated.
    """
    out = []
    for label, _, make in VARIANTS:
        for where in ("calm", "ocean"):
            if label == "proposed" and where == "ocean":
                continue  # the study itself
            sc = copy.deepcopy(dict(ocean))
            sc["controller"] = make(copy.deepcopy(sc["controller"]))
            sc["name"] = f"robust-{label}-{where}"
            if where == "calm":
                for table in ENVIRONMENT_TABLES:
                    sc.pop(table, None)
            out.append((sc["name"], sc))
    return out


def _run_name(label: str, where: str) -> str:
    return OCEAN_STUDIES[0] if (label, where) == ("proposed", "ocean") else f"robust-{label}-{where}"


def _worst(r: ResultLike) -> float | None:
    vals = [
        v
        for k, v in r.metrics.get("dofs", {}).items()
        if isinstance(v, dict) and (v.get("rmse_after_transient") is not None)
    ]
    finite = [float(v["rmse_after_transient"]) for v in vals if np.isfinite(v["rmse_after_transient"])]
    return max(finite) if finite else None


def ocean_section(
    doc: Document,
    runs: Mapping[str, ResultLike],
    figures: Mapping[str, Mapping[str, Path]] | None = None,
    failures: Mapping[str, str] | None = None,
) -> None:
    """Append the section "The ocean (beyond the paper)" to a report.

    Parameters
    ----------
    doc : Document
        The report.
    runs : mapping of str to Result-like
        The ocean studies' and the robustness table's runs by name.
    figures : mapping, optional
        ``{run name: {figure stem: PNG path}}``.
    failures : mapping, optional
        ``{run name: error message}`` for runs that could not be started.
    """
    figures = figures or {}
    failures = failures or {}
    doc.heading("The ocean (beyond the paper)")
    doc.para(
        "The paper names wave disturbances as its future work. These runs put its Fig. 11 study "
        "(Q_d = sin 8πt and m_l(t) = 20 + 5 cos t kept) in the ocean of docs/environment.md: a "
        "Gauss–Markov current, a JONSWAP sea with Morison loads on the vehicle and on the link's "
        "strip points, thrusters with allocation and lag, and noisy sensors; and in waves alone. "
        "Every number below is computed from the runs."
    )
    rows = []
    for name in OCEAN_STUDIES:
        if name in runs:
            r = runs[name]
            sat = r.metrics.get("saturated_fraction")
            rows.append([f"`{name}`", status(r), fmt(_worst(r), 3) if _worst(r) is not None else "–",
                         "–" if sat is None else f"{100 * sat:.1f} %"])  # fmt: skip
        elif name in failures:
            rows.append([f"`{name}`", f"not run: {failures[name]}", "–", "–"])
    doc.table(["study", "status", "largest RMSE after transient (m or rad)", "saturated"], rows)
    doc.heading("Robustness: each controller with and without the environment", level=3)
    doc.para(
        'The Fig. 11 ocean study with each controller; "calm" is the same scenario without '
        "the current, the waves, the thrusters and the sensor channels (exact measurement, ideal "
        "actuators). RMSE after the transient, per coordinate, in m or rad."
    )
    table = []
    names: tuple[str, ...] = ()
    for label, what, _ in VARIANTS:
        for where in ("calm", "ocean"):
            rn = _run_name(label, where)
            got = runs.get(rn)
            if got is None:
                table.append([what, where, failures.get(rn, "not run")])
                continue
            names = tuple(got.names)
            dofs = got.metrics.get("dofs", {})
            cells = [fmt(dofs.get(c, {}).get("rmse_after_transient"), 3) for c in names]
            sat = got.metrics.get("saturated_fraction")
            table.append([what, where, status(got), *cells, "–" if sat is None else f"{100 * sat:.1f} %"])
    width = max(len(row) for row in table) if table else 3
    table = [row + ["–"] * (width - len(row)) for row in table]
    doc.table(["controller", "environment", "status", *names, "saturated"][:width], table)
    for name in OCEAN_STUDIES:
        for stem, caption in (
            ("ocean", "the wave elevation and the water's velocity at the vehicle"),
            ("thrusters", "thrust commands against delivered thrust"),
            ("measured", "measured minus true state"),
            ("tracking", "tracking"),
        ):
            path = figures.get(name, {}).get(stem)
            if path is not None:
                doc.figure(path, f"`{name}`: {caption}")
