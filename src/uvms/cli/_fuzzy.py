"""``uvms fuzzy``: evaluate and plot fuzzy inference systems.

- ``uvms fuzzy eval FILE|paper --input s=0.2 --input sdot=-0.1 [--defuzzifier D] [--mode M]``
  prints each output as ``name = value``.
- ``uvms fuzzy plot FILE|paper --out DIR`` writes the membership functions of every
  variable and the control surface (two inputs) as PNG and SVG (the paper's Figs. 5-7).

Counts are bounded and checked before anything is allocated or created:
``--n-samples`` 2..10**6 (:data:`uvms.fuzzy.model.N_SAMPLES_MAX`), ``--resolution``
2..2001 per axis (:data:`uvms.fuzzy.plots.RESOLUTION_MAX`).  They are read here rather
than by argparse so that a bad value is the usual one-line error.
"""

from __future__ import annotations

import argparse
import math
from typing import TYPE_CHECKING, cast

from uvms.errors import ConfigError
from uvms.fuzzy.model import DEFUZZIFIERS, MODES, N_SAMPLES_MAX, NO_FIRE
from uvms.fuzzy.plots import RESOLUTION_MAX

if TYPE_CHECKING:
    from uvms.fuzzy.model import FIS


def _count(option: str, text: str | None, low: int, high: int) -> int | None:
    """``text`` as an integer in ``low..high`` (``1e3`` is accepted as 1000)."""
    if text is None:
        return None
    allowed = f"integer {low}..{high}"
    t = text.strip()
    shown = repr(t) if len(t) <= 30 else repr(t[:27]) + "..."
    value: float | int
    if t.lstrip("+-").isdigit() and t.isascii():
        if len(t.lstrip("+-")) > 18:
            raise ConfigError(option, f"{shown} is too large", allowed)
        value = int(t)
    else:
        try:
            value = float(t)
        except ValueError:
            raise ConfigError(option, f"not an integer: {shown}", allowed) from None
        if not math.isfinite(value) or value != int(value):
            raise ConfigError(option, f"not an integer: {shown}", allowed)
    if not low <= value <= high:
        raise ConfigError(option, f"{shown} is out of range", allowed)
    return int(value)


def _load(args: argparse.Namespace) -> FIS:
    from uvms.fuzzy.io import load_fis

    options = {}
    for key in ("defuzzifier", "mode", "no_fire"):
        value = getattr(args, key, None)
        if value is not None:
            options[key] = value
    n = _count("--n-samples", args.n_samples, 2, N_SAMPLES_MAX)
    if n is not None:
        options["n_samples"] = n
    return load_fis(args.fis, **options)


def _parse_inputs(items: list[str] | None) -> dict[str, float]:
    values: dict[str, float] = {}
    for raw in items or ():
        name, sep, text = raw.partition("=")
        name = name.strip()
        if not sep or not name:
            raise ConfigError("--input", f"expected NAME=VALUE, got {raw!r}", "e.g. s=0.2")
        try:
            x = float(text)
        except ValueError:
            raise ConfigError(f"--input {name}", f"not a number: {text.strip()!r}") from None
        if not math.isfinite(x):
            raise ConfigError(f"--input {name}", f"must be finite, got {text.strip()!r}")
        if name in values:
            raise ConfigError(f"--input {name}", "given twice")
        values[name] = x
    return values


def _cmd_eval(args: argparse.Namespace) -> int:
    fis = _load(args)
    values = _parse_inputs(args.input)
    # mypy: an input named `output` would bind evaluate's `output` keyword (str | int | None)
    result = fis.evaluate(**values)  # type: ignore[arg-type]
    if not isinstance(result, dict):
        result = {fis.outputs[0].name: result}
    for name, value in result.items():
        print(f"{name} = {float(value):.17g}")
    return 0


def _cmd_plot(args: argparse.Namespace) -> int:
    from uvms.analysis.io import prepare_out_dir
    from uvms.fuzzy.plots import check_out_dir, plot_fis

    # everything is checked before the output folder is created
    resolution = _count("--resolution", args.resolution, 2, RESOLUTION_MAX)
    check_out_dir(args.out, "--out")
    fis = _load(args)
    out = prepare_out_dir(args.out, "--out")
    # the option has a default, so the count is never None
    for p in plot_fis(fis, out, resolution=cast(int, resolution)):
        print(p)
    return 0


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("fis", metavar="FILE", help="'paper' or a .fis / .fll file")
    p.add_argument("--defuzzifier", choices=DEFUZZIFIERS, help="override the file's defuzzifier")
    p.add_argument("--mode", choices=MODES, help="exact (default), matlab or skfuzzy sampling")
    p.add_argument(
        "--n-samples",
        dest="n_samples",
        metavar="N",
        help=f"samples of the matlab/skfuzzy modes (integer 2..{N_SAMPLES_MAX})",
    )
    p.add_argument("--no-fire", dest="no_fire", choices=NO_FIRE, help="policy when no rule fires")


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``uvms fuzzy eval`` and ``uvms fuzzy plot``."""
    fuzzy = subparsers.add_parser("fuzzy", help="evaluate and plot fuzzy inference systems")
    sub = fuzzy.add_subparsers(dest="fuzzy_command", metavar="ACTION")

    def usage(args: argparse.Namespace) -> int:
        fuzzy.print_help()
        return 2

    fuzzy.set_defaults(func=usage)

    ev = sub.add_parser("eval", help="evaluate a FIS at one input point")
    _common(ev)
    ev.add_argument("--input", "-i", action="append", metavar="NAME=VALUE", help="an input value (repeat)")
    ev.set_defaults(func=_cmd_eval)

    pl = sub.add_parser("plot", help="membership functions and control surface (PNG and SVG)")
    _common(pl)
    pl.add_argument("--out", required=True, help="output folder (created if missing; not an existing file)")
    pl.add_argument(
        "--resolution",
        default="81",
        metavar="N",
        help=f"surface grid points per axis (integer 2..{RESOLUTION_MAX}, default 81)",
    )
    pl.set_defaults(func=_cmd_plot)
