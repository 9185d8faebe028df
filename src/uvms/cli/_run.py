"""``uvms run``, ``uvms compare`` and ``uvms reproduce``: run scenarios, write files and reports.

- ``uvms run SCENARIO --out DIR [--set key=value ...] [--no-plots]`` runs one scenario (a
  shipped name such as ``paper-fig10`` or a TOML file) and writes ``timeseries.csv``,
  ``metrics.json``, ``scenario.toml`` and the paper-style figures into ``DIR``.
- ``uvms compare A B ... [--out DIR]`` puts runs side by side; each argument is a run folder
  written by ``uvms run`` or a scenario (then it is run).  Prints a metrics table and, with
  ``--out``, writes overlay figures.
- ``uvms reproduce --out DIR`` runs every paper study, literal and calibrated, and writes a
  report (Markdown and one self-contained HTML page).

See ``docs/cli.md``.  Each scenario is loaded once, with its ``--set`` values, by
:func:`uvms.scenarios.load` before anything is written, and that loaded scenario is what
:func:`uvms.runner.run` runs; every file is written atomically.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from uvms.analysis.ocean_studies import OCEAN_STUDIES, robustness_scenarios
from uvms.analysis.reproduce import L_ABLATION as ABLATION
from uvms.analysis.reproduce import REPRODUCE_RUNS
from uvms.errors import ConfigError

if TYPE_CHECKING:
    from uvms.scenarios import Scenario

ABLATION_NAME = ABLATION[0]


# --------------------------------------------------------------------------- running
def check_overrides(items: Sequence[str] | None) -> list[str]:
    """Check that each ``--set`` item has the form ``key=value`` with a dotted key.

    Parameters
    ----------
    items : sequence of str or None
        Raw ``--set`` arguments.

    Returns
    -------
    list of str
        The items, stripped.

    Raises
    ------
    ConfigError
        Naming the malformed item.
    """
    out = []
    for raw in items or ():
        key, sep, value = raw.partition("=")
        key = key.strip()
        if not sep or not key or not value.strip():
            raise ConfigError("--set", f"expected KEY=VALUE, got {raw!r}", "e.g. controller.L=0.007")
        out.append(f"{key}={value.strip()}")
    return out


def load_scenario(scenario: str | Mapping[str, Any], overrides: Sequence[str]) -> Scenario:
    """Load, validate and override a scenario without running it.

    Parameters
    ----------
    scenario : str or mapping
        Shipped name, path to a TOML file, or a scenario dict.
    overrides : sequence of str
        ``key=value`` items.

    Returns
    -------
    uvms.scenarios.Scenario
        What :func:`simulate` runs.

    Raises
    ------
    UVMSError
        From the scenario loader (unknown name, bad file, bad value).
    """
    from uvms import scenarios

    return scenarios.load(scenario, list(overrides) or None)


class _Progress:
    """Adapts the simulator's progress callback to a tqdm bar over simulated seconds."""

    def __init__(self, label: str, duration: float, enabled: bool) -> None:
        self.bar = None
        self.done = 0.0  # simulated seconds reported so far
        self.duration = float(duration or 0.0)
        if enabled and self.duration > 0:
            from tqdm import tqdm

            # disable=None: the bar shows on a terminal and stays silent when piped.
            self.bar = tqdm(
                total=self.duration,
                desc=label,
                unit="s",
                file=sys.stderr,
                leave=False,
                disable=None,
                bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.2f}/{total:.2f} s [{elapsed}<{remaining}]",
            )

    def __call__(self, *args: float) -> None:
        if not args:
            return
        # The simulator reports ``progress(done, total)`` in control samples.
        if len(args) >= 2 and float(args[1]) > 0:
            done = float(args[0]) / float(args[1]) * self.duration
        else:
            done = float(args[0]) * self.duration  # a fraction
        done = min(max(done, 0.0), self.duration)
        if self.bar is not None:
            self.bar.update(max(0.0, done - self.done))
        self.done = max(self.done, done)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def simulate(scenario: Scenario, label: str = "", progress: bool = True) -> Any:
    """Run a loaded scenario with :func:`uvms.runner.run`, with a progress bar.

    Parameters
    ----------
    scenario : uvms.scenarios.Scenario
        From :func:`load_scenario` (run as it is, not loaded again).
    label : str
        Progress-bar label.
    progress : bool
        Show a progress bar on a terminal.

    Returns
    -------
    uvms.sim.Result
    """
    from uvms import runner

    bar = None
    if progress:
        bar = _Progress(
            label or str(scenario.get("name") or ""), float(scenario.get("duration") or 0.0), True
        )
    try:
        return runner.run(scenario, progress=bar)
    finally:
        if bar is not None:
            bar.close()


def _write_outputs(result: Any, folder: Path, label: str, plots: bool) -> list[Path]:
    from uvms.analysis.io import write_run

    paths = list(write_run(result, folder).values())
    if plots:
        from uvms.analysis.plots import plot_run

        paths += plot_run(result, folder, title=label)
    return paths


# --------------------------------------------------------------------------- commands
def cmd_run(args: argparse.Namespace) -> int:
    """``uvms run``: one scenario to files.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed arguments.
    """
    from uvms.analysis.io import prepare_out_dir
    from uvms.analysis.report import summary

    overrides = check_overrides(args.overrides)
    sc = load_scenario(args.scenario, overrides)  # bad input fails before anything is written
    out = prepare_out_dir(args.out)
    label = str(sc.get("name") or Path(args.scenario).stem)
    result = simulate(sc, label=label, progress=not args.no_progress)
    paths = _write_outputs(result, out, label, plots=not args.no_plots)
    print(summary(result, label))
    elapsed = getattr(result, "elapsed", None)
    if elapsed is not None:
        print(f"  simulated in {elapsed:.3g} s (compiled loop)")
    print(f"wrote {len(paths)} files to {out}")
    return 0


def _check_compare_arg(arg: str, overrides: Sequence[str]) -> Scenario | None:
    """The loaded scenario of one ``compare`` argument, or ``None`` for a run folder."""
    from uvms.analysis.io import TIMESERIES

    path = Path(arg)
    if path.is_dir():
        if not (path / TIMESERIES).is_file():
            raise ConfigError(
                "compare",
                f"{arg!r} is a folder but not a uvms run folder (no {TIMESERIES})",
                "run folders or scenario names",
            )
        return None
    return load_scenario(arg, overrides)


def _load_compare_arg(arg: str, sc: Scenario | None, progress: bool) -> tuple[Any, str, bool]:
    """(run, label, was_simulated) for one ``compare`` argument."""
    from uvms.analysis.io import read_run

    if sc is None:
        run = read_run(Path(arg))
        return run, run.label, False
    label = str(sc.get("name") or Path(arg).stem)
    return simulate(sc, label=label, progress=progress), label, True


def cmd_compare(args: argparse.Namespace) -> int:
    """``uvms compare``: side-by-side metrics and overlay figures.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed arguments.
    """
    from uvms.analysis.io import prepare_out_dir, write_text_atomic
    from uvms.analysis.report import metrics_table

    if len(args.runs) < 2:
        raise ConfigError(
            "compare",
            f"needs at least two runs, got {len(args.runs)}",
            "two or more run folders or scenarios",
        )
    overrides = check_overrides(args.overrides)
    # Check every argument and the output folder before running anything.
    scenarios = [_check_compare_arg(arg, overrides) for arg in args.runs]
    out = prepare_out_dir(args.out) if args.out else None
    loaded = [
        _load_compare_arg(arg, sc, not args.no_progress) for arg, sc in zip(args.runs, scenarios, strict=True)
    ]
    results = [r for r, _, _ in loaded]
    labels = _unique([lab for _, lab, _ in loaded], args.runs)
    names = tuple(results[0].names)
    for r, lab in zip(results, labels, strict=True):
        if tuple(r.names) != names:
            raise ConfigError(
                "compare",
                f"{lab} has degrees of freedom {tuple(r.names)}, {labels[0]} has {names}",
                "runs of the same model",
            )
    table = metrics_table(results, labels)
    print(table)
    if out is not None:
        from uvms.analysis.plots import plot_compare

        written = [write_text_atomic(out / "compare.txt", table + "\n")]
        for (r, _, simulated), lab in zip(loaded, labels, strict=True):
            if simulated:  # keep the runs made here, so they can be compared again
                written += _write_outputs(r, out / _safe(lab), lab, plots=False)
        written += plot_compare(results, labels, out)
        print(f"wrote {len(written)} files to {out}")
    return 0


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "-" for c in name)


def _unique(labels: list[str], args: Sequence[str]) -> list[str]:
    out = []
    for i, (lab, arg) in enumerate(zip(labels, args, strict=True)):
        if labels.count(lab) > 1:
            lab = arg if args.count(arg) == 1 else f"{lab}#{i + 1}"
        out.append(lab)
    return out


def cmd_reproduce(args: argparse.Namespace) -> int:
    """``uvms reproduce``: every paper study, literal and calibrated, and the report.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed arguments.
    """
    from uvms.analysis.io import prepare_out_dir
    from uvms.analysis.plots import plot_compare
    from uvms.analysis.report import status
    from uvms.analysis.reproduce import build_report

    overrides = check_overrides(args.overrides)
    plan: list[tuple[str, Any, list[str]]] = [(name, name, []) for name in REPRODUCE_RUNS] + [ABLATION]
    # the robustness table's runs: the ocean study's controllers with and without its ocean
    try:
        ocean = load_scenario(OCEAN_STUDIES[0], overrides).to_dict()
    except ConfigError as exc:
        if exc.field != "scenario":
            raise
    else:
        plan += [(name, sc, []) for name, sc in robustness_scenarios(ocean)]
    if args.only:
        known = [p[0] for p in plan]
        for name in args.only:
            if name not in known:
                raise ConfigError("--only", f"unknown study {name!r}", ", ".join(known))
        plan = [p for p in plan if p[0] in args.only]
    # Check every study before writing anything: a bad --set value is the user's error
    # (exit 2, nothing written); a study whose scenario is not shipped is reported as
    # "not run" in the report.
    failures: dict[str, str] = {}
    loaded: dict[str, Scenario] = {}
    for name, scenario, extra in plan:
        try:
            loaded[name] = load_scenario(scenario, overrides + extra)
        except ConfigError as exc:
            if exc.field != "scenario":
                raise
            failures[name] = str(exc)
    out = prepare_out_dir(args.out)
    runs: dict[str, Any] = {}
    figures: dict[str, dict[str, Path]] = {}
    for i, (name, _, _) in enumerate(plan, 1):
        if name in failures:
            print(f"[{i}/{len(plan)}] {name}: not run: {failures[name]}", file=sys.stderr)
            continue
        result = simulate(loaded[name], label=name, progress=not args.no_progress)
        paths = _write_outputs(result, out / name, name, plots=True)
        runs[name] = result
        figures[name] = {p.stem: p for p in paths if p.suffix == ".png"}
        print(f"[{i}/{len(plan)}] {name}: {status(result)}")
    compare = []
    for a, b, what in (
        ("paper-fig10", "paper-fig10-calibrated", "literal vs calibrated, Fig. 10"),
        ("paper-fig11", "paper-fig11-calibrated", "literal vs calibrated, Fig. 11"),
        ("paper-fig10-calibrated", ABLATION_NAME, "calibrated at L = 0.001 vs 0.007 s"),
    ):
        if a in runs and b in runs and tuple(runs[a].names) == tuple(runs[b].names):
            folder = out / f"compare-{a}-vs-{b}"
            folder.mkdir(exist_ok=True)
            for p in plot_compare([runs[a], runs[b]], [a, b], folder):
                if p.suffix == ".png" and p.stem in ("compare_tracking", "compare_errors"):
                    compare.append((p, f"{what}: {p.stem.removeprefix('compare_')}"))
    report = build_report(runs, out, figures, failures, compare)
    print(f"report: {report['markdown']} and {report['html']}")
    return 1 if failures else 0


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``run``, ``compare`` and ``reproduce`` to the ``uvms`` command.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The dispatcher's sub-command collection.
    """

    def common(p: argparse.ArgumentParser) -> None:
        p.add_argument(
            "--set",
            dest="overrides",
            action="append",
            default=[],
            metavar="KEY=VALUE",
            help="override a scenario value, e.g. controller.L=0.007 (repeatable; values are TOML literals)",
        )
        p.add_argument("--no-progress", action="store_true", help="no progress bar")

    p = subparsers.add_parser(
        "run",
        help="run one scenario and write its files and figures",
        description="Run a scenario (shipped name or TOML file) and write "
        "timeseries.csv, metrics.json, scenario.toml and figures.",
    )
    p.add_argument("scenario", metavar="SCENARIO", help="shipped scenario name or TOML path")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created)")
    p.add_argument("--no-plots", action="store_true", help="write no figures")
    common(p)
    p.set_defaults(func=cmd_run)

    p = subparsers.add_parser(
        "compare",
        help="compare runs side by side",
        description="Print a side-by-side metrics table of run folders "
        "and/or scenarios (which are run) and write overlay figures.",
    )
    p.add_argument("runs", nargs="+", metavar="RUN", help="run folder or scenario")
    p.add_argument("--out", metavar="DIR", help="write compare.txt and overlay figures here")
    common(p)
    p.set_defaults(func=cmd_compare)

    p = subparsers.add_parser(
        "reproduce",
        help="run every paper study and write the report",
        description="Run the paper's studies (literal and calibrated) "
        "and write report.md and a self-contained report.html.",
    )
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created)")
    p.add_argument(
        "--only",
        action="append",
        metavar="STUDY",
        help="run only this study (repeatable): " + ", ".join(REPRODUCE_RUNS + (ABLATION_NAME,)),
    )
    common(p)
    p.set_defaults(func=cmd_reproduce)
