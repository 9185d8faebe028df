"""``uvms sweep``: run, check and summarise parameter sweeps.

::

    uvms sweep run SPEC.toml --out DIR [--resume] [--workers N | --scheduler tcp://HOST:PORT | --dask-local N]
    uvms sweep SPEC.toml --out DIR ...          (shorthand for "run")
    uvms sweep check SPEC.toml                  (validate, print the number of runs)
    uvms sweep report DIR [--success "rmse_after_transient_x<=0.05"] [--x COL --y COL]
"""

from __future__ import annotations

import argparse
import signal
import sys
from typing import Any

from uvms.errors import ConfigError

ACTIONS = ("run", "report", "check")


def register(subparsers: Any) -> None:
    """Add the ``sweep`` sub-command.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The dispatcher's sub-parsers.
    """
    p = subparsers.add_parser(
        "sweep",
        help="run a Monte Carlo / grid sweep, or report on one",
        description="Run a sweep of scenario runs (every local core by default, or a Dask "
        "cluster), streamed to a Parquet table; or summarise a sweep folder.",
        usage="uvms sweep [run] SPEC.toml --out DIR [options]\n"
        "       uvms sweep check SPEC.toml\n"
        "       uvms sweep report DIR [options]",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("first", metavar="ACTION|SPEC", help="run, check, report, or a spec file (= run)")
    p.add_argument("path", nargs="?", metavar="PATH", help="spec file (run, check) or sweep folder (report)")
    run = p.add_argument_group("run")
    run.add_argument("--out", metavar="DIR", help="output folder of the sweep (required to run)")
    run.add_argument(
        "--resume", action="store_true", help="continue the sweep in DIR, skipping finished runs"
    )
    where = run.add_mutually_exclusive_group()
    where.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="worker processes of the embedded executor (default: every core)",
    )
    where.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run on an existing Dask scheduler")
    where.add_argument(
        "--dask-local", type=int, metavar="N", help="start a loopback Dask cluster of N workers"
    )
    run.add_argument(
        "--batch-size", type=int, metavar="N", help="runs per task (default: sized automatically)"
    )
    run.add_argument(
        "--chunk-rows", type=int, default=1000, metavar="N", help="rows per Parquet part (default 1000)"
    )
    run.add_argument(
        "--flush-seconds",
        type=float,
        default=10.0,
        metavar="S",
        help="write a part at least every S seconds (default 10)",
    )
    run.add_argument(
        "--max-retries",
        type=int,
        default=3,
        metavar="N",
        help="retries of a run that killed its worker while running alone (default 3)",
    )
    run.add_argument(
        "--run-fn",
        metavar="MODULE:FUNC",
        help="run function instead of uvms.run "
        "(module:function or file.py:function; for testing and extensions)",
    )
    run.add_argument(
        "--loader",
        metavar="MODULE:FUNC",
        help="scenario loader checking the spec, with --run-fn "
        "(loader(base, overrides) -> dict; default uvms.scenarios.load with uvms.run)",
    )
    run.add_argument("--no-progress", action="store_true", help="no progress bar")
    rep = p.add_argument_group("report")
    rep.add_argument("--metrics", metavar="NAMES", help="comma-separated metric names/patterns to summarise")
    rep.add_argument(
        "--success", metavar="COND", help='extra success conditions, e.g. "rmse_after_transient_x<=0.05"'
    )
    rep.add_argument(
        "--x", metavar="COL", help="parameter on the success map's x axis (default: first grid axis)"
    )
    rep.add_argument(
        "--y", metavar="COL", help="parameter on the success map's y axis (default: second grid axis)"
    )
    rep.add_argument("--report-dir", metavar="DIR", help="where to write the report (default DIR/report)")
    rep.add_argument("--no-plots", action="store_true", help="statistics only")
    p.set_defaults(func=handle)


def _interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def _split(args: argparse.Namespace) -> tuple[str, str]:
    if args.first in ACTIONS:
        if not args.path:
            raise ConfigError(
                args.first, "missing PATH", "uvms sweep run SPEC.toml | report DIR | check SPEC.toml"
            )
        return args.first, args.path
    if args.path is not None:
        raise ConfigError("ACTION", f"unknown action {args.first!r}", ", ".join(ACTIONS))
    return "run", args.first


def _loader(args: argparse.Namespace) -> Any:
    from uvms.sweep.engine import default_loader
    from uvms.sweep.worker import resolve_run_fn

    if args.loader:
        return resolve_run_fn(args.loader)
    return default_loader() if args.run_fn is None else None


def handle(args: argparse.Namespace) -> int:
    """Run ``uvms sweep``.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed arguments.

    Returns
    -------
    int
        Exit status.
    """
    action, path = _split(args)
    if action == "report":
        from uvms.sweep.report import make_report

        metrics = [m.strip() for m in args.metrics.split(",") if m.strip()] if args.metrics else None
        report = make_report(
            path,
            args.report_dir,
            metrics=metrics,
            success=args.success,
            x=args.x,
            y=args.y,
            plots=not args.no_plots,
        )
        print(report.text())
        return 0
    from uvms.sweep.engine import run_sweep
    from uvms.sweep.spec import load_spec

    if action == "check":
        spec = load_spec(path, loader=_loader(args))
        shape = " x ".join(f"{a.column}[{len(a.values)}]" for a in spec.grid) or "no grid"
        print(
            f"{path}: valid; {spec.n_runs} runs ({shape}, {spec.n} samples per point); "
            f"digest {spec.digest()[:12]}"
        )
        return 0
    if not args.out:
        raise ConfigError("--out", "required: the sweep's output folder")
    # A batch system stops jobs with SIGTERM: turn it into KeyboardInterrupt so that
    # the rows already computed but still buffered are written before exiting.
    try:
        previous = signal.signal(signal.SIGTERM, _interrupt)
    except ValueError:  # not the main thread (embedded use): leave signals alone
        previous = None
    try:
        summary = run_sweep(
            path,
            args.out,
            run_fn=args.run_fn,
            loader=_loader(args),
            workers=args.workers,
            scheduler=args.scheduler,
            dask_local=args.dask_local,
            resume=args.resume,
            batch_size=args.batch_size,
            chunk_rows=args.chunk_rows,
            flush_seconds=args.flush_seconds,
            max_retries=args.max_retries,
            progress=not args.no_progress and sys.stderr.isatty(),
        )
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    print(summary.line())
    return 0
