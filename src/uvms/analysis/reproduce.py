"""The reproduction report of ``uvms reproduce``: paper claims against our runs.

:func:`build_report` takes the runs (results or run folders read back), the figures
already written for them, and writes ``report.md`` and a self-contained ``report.html``,
with each run's animation (:mod:`uvms.analysis.animate`, ``<run>/animation.html``) linked
from the Markdown and embedded in the page.
Every number in the report is computed here from the runs and from the plant model's mass
matrix; the paper's side (its claims, READING.md §1) is quoted.  The runs of
``uvms.analysis.studies.STUDIES_3D`` (the proposed controller on 3-D models, beyond the
paper) have a section of their own, after the paper's.
"""

from __future__ import annotations

import datetime as _dt
import html
import math
import os
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from uvms.analysis.doc import Document
from uvms.analysis.io import ResultLike, package_versions, write_text_atomic
from uvms.analysis.ocean_studies import OCEAN_STUDIES, ocean_section
from uvms.analysis.report import (
    ACCEPTABLE_RMSE,
    _flatten,
    _get,
    _poles,
    claim_fluctuations,
    claim_slower,
    claim_smc,
    claim_tracks,
    dof_metric,
    fmt,
    m_bar_matrix,
    model_for,
    status,
    tde_along_run,
    tde_analysis,
)
from uvms.analysis.studies import STUDIES_3D, studies_section

#: The paper's studies that ``uvms reproduce`` runs, in report order.
PAPER_RUNS = (
    "paper-fig9-smc",
    "paper-tdc",
    "paper-fig10",
    "paper-fig10-calibrated",
    "paper-fig11",
    "paper-fig11-calibrated",
)

#: Shipped scenarios that ``uvms reproduce`` runs, in report order: the paper's, then the
#: 3-D studies beyond the paper (``uvms.analysis.studies.STUDIES_3D``), then the ocean
#: studies (``uvms.analysis.ocean_studies.OCEAN_STUDIES``; the robustness table's runs are
#: made from the first of them: ``robustness_scenarios``).
REPRODUCE_RUNS = PAPER_RUNS + STUDIES_3D + OCEAN_STUDIES

#: Extra run of ``uvms reproduce`` that isolates the effect of L: (run name, scenario,
#: overrides) — the calibrated Fig. 10 set (no disturbance) at Fig. 11's sample time.
L_ABLATION = ("paper-fig10-calibrated-L0.007", "paper-fig10-calibrated", ["controller.L=0.007"])

#: File name of a study's animation in its run folder (:func:`uvms.analysis.animate.html_page`).
ANIMATION = "animation.html"

#: The paper's claims, quoted from READING.md §1 (last paragraph), with the runs that test them.
CLAIMS = (
    (
        "C1",
        "Fig. 9",
        "The SMC with saturation cannot track: pitch diverges temporarily between "
        "2 and 5 s and the joint leaves its reference after 3 s.",
    ),
    (
        "C2",
        "Fig. 10",
        'The proposed controller tracks all four references "with acceptable '
        'precision" (L = 0.001 s, no disturbance).',
    ),
    ("C3", "Fig. 10", "... with early fluctuations from the PID surface and fuzzy gains."),
    ("C4", "Fig. 11", "It stays robust with Q_d = sin(8πt) and varying m_l = 20 + 5 cos t at L = 0.007 s."),
    ("C5", "Fig. 11", "... converging more slowly than at L = 0.001 s."),
)

_PANEL_CAPTIONS = {
    "tracking": "(a) trajectory tracking",
    "errors": "(b) tracking errors",
    "tau": "(c) input forces and torques",
    "kfuzz": "(d) fuzzy gains",
}


class _Report(Document):
    """The report's document with animations: an iframe in HTML, a link in Markdown.

    An animation is its own page (:func:`uvms.analysis.animate.html_page`), embedded whole in
    a sandboxed ``<iframe srcdoc=...>``: the report still loads nothing from elsewhere, and
    each animation's script and element ids stay apart from the report's and the others'.
    """

    def animation(self, path: Path, page: str, caption: str) -> None:
        """Append an animation page, also written to ``path`` (the Markdown links it)."""
        self.blocks.append(("animation", (Path(path), page, caption)))

    def to_markdown(self, base: str | os.PathLike[str]) -> str:
        blocks: list[tuple[str, Any]] = []
        for kind, data in self.blocks:
            if kind == "animation":
                path, _, caption = data
                rel = os.path.relpath(path, base).replace(os.sep, "/")
                blocks.append(("para", f"[{caption}]({rel})"))
            else:
                blocks.append((kind, data))
        return Document(self.title, blocks).to_markdown(base)

    def to_html(self) -> str:
        blocks: list[tuple[str, Any]] = []
        frames: dict[str, str] = {}
        for kind, data in self.blocks:
            if kind == "animation":
                _, page, caption = data
                token = f"uvms-animation-{len(frames)}"  # a paragraph replaced below
                frames[f"<p>{token}</p>"] = (
                    f'<figure><iframe title="{html.escape(caption)}" sandbox="allow-scripts" '
                    'style="width: 100%; max-width: 760px; height: 560px; '
                    f'border: 1px solid #ddd" srcdoc="{html.escape(page, quote=True)}"></iframe>'
                    f"<figcaption>{html.escape(caption)}</figcaption></figure>"
                )
                blocks.append(("para", token))
            else:
                blocks.append((kind, data))
        text = Document(self.title, blocks).to_html()
        for token, frame in frames.items():
            text = text.replace(token, frame, 1)
        return text


def _add_animation(doc: _Report, name: str, run: ResultLike, out: Path) -> None:
    """The study's animation page, written into its run folder and embedded in the report."""
    from uvms.analysis.animate import html_page, scene_from_run

    try:
        page = html_page(scene_from_run(run, where=name))
    except Exception as exc:  # the report states what it could not draw
        doc.para(f"`{name}`: animation not available ({exc}).")
        return
    folder = out / name
    folder.mkdir(exist_ok=True)
    path = write_text_atomic(folder / ANIMATION, page)
    doc.animation(
        path,
        page,
        f"{name}: the vehicle and the arm over time, with the reference (dashed) and the "
        "actual end-effector paths",
    )


def _calibration_notes() -> Path | None:
    """``docs/calibration.md`` of a source checkout, if there is one."""
    here = Path(__file__).resolve()
    for parent in here.parents:
        cand = parent / "docs" / "calibration.md"
        if cand.is_file():
            return cand
    return None


def _scenario_diff(a: Mapping[str, Any], b: Mapping[str, Any]) -> list[tuple[str, Any, Any]]:
    fa, fb = _flatten(a), _flatten(b)
    skip = {"name", "description"}
    keys = sorted(k for k in set(fa) | set(fb) if k not in skip and fa.get(k) != fb.get(k))
    return [(k, fa.get(k), fb.get(k)) for k in keys]


def _disturbance(scenario: Mapping[str, Any]) -> str:
    """``Q_d`` type and the plant's parameter schedules, e.g. ``sine; m_l(t) = 20 + 5*cos(t)``."""
    parts = [_val(_get(scenario, "disturbance.type"))]
    schedule = _get(scenario, "plant.schedule") or {}
    if isinstance(schedule, Mapping):
        parts += [f"{k}(t) = {v}" for k, v in schedule.items()]
    return "; ".join(parts)


def _val(x: Any) -> str:
    if isinstance(x, (list, tuple)):
        return "[" + ", ".join(_val(v) for v in x) + "]"
    return "–" if x is None else fmt(x) if isinstance(x, (int, float)) else str(x)


def _tde_section(doc: Document, runs: Mapping[str, ResultLike]) -> None:
    doc.heading("How M̄ and L set the time-delay estimator's convergence")
    doc.para(
        "The TDC laws (Eq. 28 and 31) estimate the unknown dynamics from the previous sample, "
        "`Ĥ = τ(t−L) − M̄ q̈(t−L)` (Eq. 27). Inserting the law into the plant `M q̈ + N = τ` gives, "
        "for the error `ε = u − q̈` between the commanded and the actual acceleration, "
        "`ε_k = (I − M⁻¹M̄)(ε_{k−1} + u_k − u_{k−1}) + M⁻¹(N_k − N_{k−1})`: each sample the "
        "previous error is multiplied by `A = I − M⁻¹M̄`. The estimate converges when the "
        "spectral radius of A is below 1 (Eq. 30), with time constants `−L/ln|λ(A)|`; per "
        "degree of freedom, ignoring the coupling in M, `≈ L·M_ii/M̄_ii`. A small M̄ is always "
        "stable but slow; M̄ > 2M diverges. The tables evaluate this with the mass matrix of "
        "the model each run used, at its initial state q(0), and along the states it visited."
    )
    for name, r in runs.items():
        M_bar = m_bar_matrix(_get(r.scenario, "controller.M_bar"), len(r.names))
        L = _get(r.scenario, "controller.L")
        if M_bar is None or L is None:
            continue
        try:
            model = model_for(r.scenario)
            q0 = np.asarray(r.q)[0] if np.asarray(r.q).shape[0] else np.zeros(len(r.names))
            M = model.mass_matrix(q0)
        except Exception as exc:  # the report states what it could not compute
            doc.para(f"`{name}`: mass matrix not available ({exc}).")
            continue
        a = tde_analysis(M, M_bar, float(L))
        along = tde_along_run(model, r, M_bar)
        duration = _get(r.scenario, "duration")
        doc.heading(f"`{name}` (L = {fmt(L)} s)", 3)
        rows = []
        for i, dof in enumerate(r.names):
            rows.append(
                [
                    dof,
                    fmt(M[i, i]),
                    fmt(M_bar[i, i]),
                    fmt(a["ratio"][i], 3),
                    fmt(a["factor"][i], 6),
                    fmt(a["tau_approx"][i], 3),
                    fmt(a["tau"][i], 3),
                    "yes" if 0 < M_bar[i, i] < 2 * M[i, i] else "no",
                ]
            )
        doc.table(
            [
                "dof",
                "M_ii(q0)",
                "M̄_ii",
                "M̄_ii/M_ii",
                "factor per sample",
                "L·M_ii/M̄_ii [s]",
                "−L/ln|1−M̄_ii/M_ii| [s]",
                "0 < M̄_ii < 2M_ii",
            ],
            rows,
        )
        slow = a["eig_tau"][0] if len(a["eig_tau"]) else math.nan
        text = (
            f"Spectral radius of A at q(0): {fmt(a['spectral_radius'], 6)}, ‖A‖₂ = "
            f"{fmt(a['norm2'], 6)}; slowest estimator time constant {fmt(slow, 3)} s"
        )
        if duration:
            text += f" against a {fmt(duration)} s run ({fmt(slow / float(duration), 3)} run lengths)"
        text += (
            f". Along the run: max spectral radius {fmt(along['max_spectral_radius'], 6)}, "
            f"max ‖A‖₂ {fmt(along['max_norm2'], 6)}; smallest eigenvalue of M "
            f"α = {fmt(along['min_alpha'], 4)}, so `M̄ = γI` needs 0 < γ < "
            f"{fmt(2 * along['min_alpha'], 4)} (Eq. 30)."
        )
        doc.para(text)
        poles = _poles(_get(r.scenario, "controller.k_D"), _get(r.scenario, "controller.k_P"), len(r.names))
        if poles:
            slowest = max(p[0] for p in poles)
            doc.para(
                f"Target error dynamics `ë + k_D ė + k_P e = 0` (Eq. 26): slowest pole "
                f"{fmt(slowest, 3)} s⁻¹ (time constant {fmt(-1 / slowest if slowest < 0 else math.inf, 3)} s)"
                ", so even with a perfect estimate an initial error decays that slowly "
                "unless the sliding terms act."
            )


def _tde_at_start(r: ResultLike) -> tuple[dict[str, Any], np.ndarray, np.ndarray, float] | None:
    """``(tde_analysis, M(q0), M̄, L)`` of a TDC run; ``None`` without ``M̄`` or ``L``.

    Raises whatever building the model raises (the callers report it or skip).
    """
    M_bar = m_bar_matrix(_get(r.scenario, "controller.M_bar"), len(r.names))
    L = _get(r.scenario, "controller.L")
    if M_bar is None or L is None:
        return None
    M = model_for(r.scenario).mass_matrix(np.asarray(r.q)[0])
    return tde_analysis(M, M_bar, float(L)), M, M_bar, float(L)


def _slowest_estimate(r: ResultLike) -> tuple[str, float, float | None] | None:
    """(dof, L·M_ii/M̄_ii, duration) of the slowest per-dof estimate of a TDC run."""
    try:
        found = _tde_at_start(r)
    except Exception:  # reported by the estimator section
        return None
    if found is None:
        return None
    a = found[0]
    i = int(np.argmax(a["tau_approx"]))
    duration = _get(r.scenario, "duration")
    return r.names[i], float(a["tau_approx"][i]), float(duration) if duration else None


def _estimator_sentence(name: str, r: ResultLike) -> str | None:
    """One sentence: the slowest per-dof estimator time constant of a TDC run, from M(q0)."""
    try:
        found = _tde_at_start(r)
    except Exception as exc:  # the report states what it could not compute
        return f"`{name}`: mass matrix not available ({exc})."
    if found is None:
        return None
    a, M, M_bar, L = found
    i = int(np.argmax(a["tau_approx"]))
    dof = r.names[i]
    duration = _get(r.scenario, "duration")
    text = (
        f"`{name}`: M̄ = {_val(_get(r.scenario, 'controller.M_bar'))}, L = {fmt(L)} s. "
        f"The slowest time-delay estimate is {dof}'s: M_{i + 1}{i + 1}(q0) = {fmt(M[i, i])} "
        f"against M̄ = {fmt(M_bar[i, i])}, so L·M/M̄ = {fmt(a['tau_approx'][i], 3)} s"
    )
    if duration:
        text += f" ({fmt(a['tau_approx'][i] / float(duration), 3)} × the {fmt(duration)} s run)"
    text += f"; spectral radius of I − M⁻¹M̄ = {fmt(a['spectral_radius'], 6)}."
    if getattr(r, "diverged", False):
        text += f" The run {status(r)}."
    return text


def _why(claim: str, runs: Mapping[str, ResultLike]) -> list[str]:
    """Explanations, with numbers computed from the runs and the model."""
    out: list[str] = []
    if claim == "C1" and "paper-fig9-smc" in runs:
        r = runs["paper-fig9-smc"]
        ctrl = _get(r.scenario, "controller", {}) or {}
        out.append(
            "Our SMC baseline is designed on the rigid-body model without hydrodynamic "
            "and restoring terms (READING.md §3, our default), as the paper argues: the "
            "switching gain must then cover everything left out."
        )
        try:
            model = model_for(r.scenario)
            h = model.restoring(np.asarray(r.q)[0])
            parts = [f"{d} {fmt(h[i], 4)}" for i, d in enumerate(r.names)]
            out.append(
                "Restoring forces at q(0) that the SMC does not model: "
                + ", ".join(parts)
                + " (N or N·m)"
                + (f"; its switching gain K = {_val(ctrl.get('K'))}." if "K" in ctrl else ".")
            )
            if "K" in ctrl:
                K = np.broadcast_to(np.asarray(ctrl["K"], dtype=np.float64), h.shape)
                short = [d for i, d in enumerate(r.names) if K[i] < abs(h[i])]
                if short:
                    out.append(
                        "K is smaller than the unmodelled restoring force on "
                        + ", ".join(short)
                        + ", so the sliding condition cannot hold "
                        "there: those coordinates are pushed off s = 0 by a force the "
                        "switching term cannot cancel."
                    )
        except Exception as exc:
            out.append(f"(model not available: {exc})")
        out.append(
            "The paper's model and SMC gains are not fully given (Figs. 5–6 and the SMC "
            "design are images or missing), so the time of the excursions is not "
            "expected to match to the second."
        )
    if claim in ("C2", "C4"):
        lit = "paper-fig10" if claim != "C4" else "paper-fig11"
        cal = lit + "-calibrated"
        for name in (lit, cal):
            if name in runs:
                line = _estimator_sentence(name, runs[name])
                if line:
                    out.append(line)
        if lit in runs and cal in runs:
            diff = _scenario_diff(runs[lit].scenario, runs[cal].scenario)
            if diff:
                out.append(
                    f"`{cal}` differs from `{lit}` in: "
                    + "; ".join(f"`{k}` {_val(a)} → {_val(b)}" for k, a, b in diff)
                    + "."
                )
    if claim == "C3":
        out.append(
            "Part of the early activity is the 1 m initial heave error (q(0) = 0, z_d(0) = 1) "
            "and the fast start of the pitch/joint references, not only the sliding "
            "terms; the paper does not separate the two."
        )
    if claim == "C5":
        out.append(
            "Figs. 10 and 11 differ in L *and* in the disturbances, so the literal pair "
            f"confounds them; the extra run `{L_ABLATION[0]}` changes only L. With the same "
            "M̄, the estimator's time constants scale with L (analysis below)."
        )
        parts = []
        for name in (
            "paper-fig10",
            "paper-fig11",
            "paper-fig10-calibrated",
            "paper-fig11-calibrated",
            L_ABLATION[0],
        ):
            slow = _slowest_estimate(runs[name]) if name in runs else None
            if slow is not None:
                dof, tau, _ = slow
                parts.append(
                    f"`{name}` (L = {fmt(_get(runs[name].scenario, 'controller.L'))} s) "
                    f"{fmt(tau, 3)} s ({dof})"
                )
        if parts:
            out.append(
                "Slowest estimator time constant L·M_ii/M̄_ii at q(0): "
                + "; ".join(parts)
                + ". A larger L slows convergence visibly only when this time constant is "
                "comparable with the references' time scale (2 s rise, 1 rad/s circle), "
                "i.e. with M̄ far below M."
            )
    return out


def build_report(
    runs: Mapping[str, ResultLike],
    out_dir: str | os.PathLike[str],
    figures: Mapping[str, Mapping[str, Path]] | None = None,
    failures: Mapping[str, str] | None = None,
    compare_figures: Sequence[tuple[Path, str]] = (),
    animations: bool = True,
) -> dict[str, Path]:
    """Write ``report.md`` and the self-contained ``report.html`` into ``out_dir``.

    Parameters
    ----------
    runs : mapping of str to Result-like
        Runs by scenario name (``paper-fig9-smc`` … and :data:`L_ABLATION`'s name; those
        of ``uvms.analysis.studies.STUDIES_3D`` go to the section "3-D studies (beyond the
        paper)").
    out_dir : path-like
        Existing folder; run folders are expected as its sub-folders.
    figures : mapping, optional
        ``{run name: {panel stem: PNG path}}``.
    failures : mapping, optional
        ``{run name: error message}`` for runs that could not be started.
    compare_figures : sequence of (Path, str)
        Overlay PNGs with captions.
    animations : bool
        Write each run's animation page (``<run>/animation.html``, see
        ``uvms.analysis.animate``) and embed it under the run's figures.

    Returns
    -------
    dict
        ``{"markdown": path, "html": path}``.
    """
    out = Path(out_dir)
    figures = figures or {}
    failures = failures or {}

    # The 3-D studies and the ocean have their own sections; everything before is the paper's.
    def is_ocean(name: str) -> bool:
        return name in OCEAN_STUDIES or name.startswith("robust-")

    ocean_runs = {k: v for k, v in runs.items() if is_ocean(k)}
    ocean_figures = {k: v for k, v in figures.items() if is_ocean(k)}
    ocean_failures = {k: v for k, v in failures.items() if is_ocean(k)}
    runs = {k: v for k, v in runs.items() if not is_ocean(k)}
    figures = {k: v for k, v in figures.items() if not is_ocean(k)}
    failures = {k: v for k, v in failures.items() if not is_ocean(k)}
    studies = {k: v for k, v in runs.items() if k in STUDIES_3D}
    study_figures = {k: v for k, v in figures.items() if k in STUDIES_3D}
    study_failures = {k: v for k, v in failures.items() if k in STUDIES_3D}
    runs = {k: v for k, v in runs.items() if k not in STUDIES_3D}
    figures = {k: v for k, v in figures.items() if k not in STUDIES_3D}
    failures = {k: v for k, v in failures.items() if k not in STUDIES_3D}
    doc = _Report("Reproduction of Esfahani, Azimirad & Danesh (2015) with uvms")
    versions = package_versions()
    doc.para(
        f"Generated {_dt.datetime.now(_dt.UTC).strftime('%Y-%m-%d %H:%M UTC')} by "
        "`uvms reproduce` with "
        + ", ".join(f"{k} {v}" for k, v in versions.items())
        + ". Every number below is computed from the runs in this folder at report time."
    )
    doc.para(
        'Our threshold for the paper\'s "acceptable precision" (the paper gives none): '
        + ", ".join(
            f"RMSE after the transient ≤ {fmt(v)} {'m' if k == 'linear' else 'rad'} for {k} coordinates"
            for k, v in ACCEPTABLE_RMSE.items()
        )
        + "."
    )

    doc.heading("Runs")
    rows = []
    all_dofs: list[str] = []
    for r in runs.values():
        all_dofs += [d for d in r.names if d not in all_dofs]
    for name, r in runs.items():
        rows.append(
            [
                f"`{name}`",
                _val(_get(r.scenario, "controller.type")),
                fmt(_get(r.scenario, "controller.L")),
                _val(_get(r.scenario, "controller.M_bar")),
                _disturbance(r.scenario),
                status(r),
            ]
            + [fmt(dof_metric(r, d, "rmse_after_transient"), 3) for d in all_dofs]
        )
    for name, msg in failures.items():
        rows.append([f"`{name}`", "–", "–", "–", "–", f"not run: {msg}"] + ["–"] * len(all_dofs))
    doc.table(
        ["scenario", "controller", "L [s]", "M̄", "disturbance", "status"]
        + [f"RMSE after transient {d}" for d in all_dofs],
        rows,
    )

    doc.heading("Claims of the paper and what we measured")
    tests: dict[str, Callable[[], tuple[list[str], str] | None]] = {
        "C1": lambda: claim_smc(runs["paper-fig9-smc"]) if "paper-fig9-smc" in runs else None,
        "C2": lambda: _maybe(claim_tracks, runs, ("paper-fig10", "paper-fig10-calibrated")),
        "C3": lambda: _maybe(claim_fluctuations, runs, ("paper-fig10", "paper-fig10-calibrated")),
        "C4": lambda: _maybe(claim_tracks, runs, ("paper-fig11", "paper-fig11-calibrated")),
        "C5": lambda: _slower(runs),
    }
    for cid, fig, text in CLAIMS:
        doc.heading(f"{cid} ({fig})", 3)
        doc.para(f"**Paper:** {text}")
        res = tests[cid]()
        if res is None:
            doc.para("**Measured:** the runs this claim needs are missing.")
            continue
        measured, verdict = res
        doc.para("**Measured:**")
        doc.bullets(measured)
        doc.para(f"**Verdict:** {verdict}.")
        why = _why(cid, runs)
        if why:
            doc.para("**Why they differ / what explains it:**")
            doc.bullets(why)

    _tde_section(doc, runs)

    notes = _calibration_notes()
    if notes is not None:
        doc.heading("Calibration notes (docs/calibration.md, written with the calibrated set)")
        doc.markdown(notes.read_text(encoding="utf-8"), shift=2)

    doc.heading("Figures")
    for name in dict.fromkeys([*figures, *(runs if animations else ())]):
        doc.heading(f"`{name}` — {status(runs[name]) if name in runs else ''}", 3)
        for stem, path in figures.get(name, {}).items():
            doc.figure(
                path,
                f"{name}: {_PANEL_CAPTIONS.get(stem, stem)} (shaded: the "
                "transient, excluded from the after-transient metrics)",
            )
        if animations and name in runs:
            _add_animation(doc, name, runs[name], out)
    for path, caption in compare_figures:
        doc.figure(path, caption)

    if studies or study_failures:

        def animation(part: Document, name: str) -> None:
            if animations and name in studies and isinstance(part, _Report):
                _add_animation(part, name, studies[name], out)

        studies_section(doc, studies, study_figures, study_failures, animation)
    if ocean_runs or ocean_failures:
        ocean_section(doc, ocean_runs, ocean_figures, ocean_failures)

    md = write_text_atomic(out / "report.md", doc.to_markdown(out))
    page = write_text_atomic(out / "report.html", doc.to_html())
    return {"markdown": md, "html": page}


def _maybe(
    fn: Callable[[Sequence[tuple[str, ResultLike]]], tuple[list[str], str]],
    runs: Mapping[str, ResultLike],
    names: Sequence[str],
) -> tuple[list[str], str] | None:
    present = [(n, runs[n]) for n in names if n in runs]
    return fn(present) if present else None


def _slower(runs: Mapping[str, ResultLike]) -> tuple[list[str], str] | None:
    pairs = []
    for a, b in (
        ("paper-fig10", "paper-fig11"),
        ("paper-fig10-calibrated", "paper-fig11-calibrated"),
        ("paper-fig10-calibrated", L_ABLATION[0]),
    ):
        if a in runs and b in runs:
            pairs.append((a, runs[a], b, runs[b]))
    return claim_slower(pairs) if pairs else None
