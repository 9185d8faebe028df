"""``uvms model``: inspect the dynamics models.

``uvms model show paper-4dof|paper-8dof [--mbar 0.7,0.7,0.1,0.1] [--set m_l=25]
[--energy exact|literal] [--restoring full|paper] [--samples N]`` prints the
parameters, ``M(0)``, the eigenvalue bounds of ``M(q)`` over the joint ranges
(``α`` of Eq. 30) and, for ``M̄``, the TDC condition ``max_q ‖I − M⁻¹M̄‖``
with a verdict.  For ``paper-4dof`` the default ``M̄`` is Eq. 35's.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from uvms.errors import ConfigError

MODEL_NAMES = ("paper-4dof", "paper-8dof")
#: Eq. 35: M̄ = diag(0.7, 0.7, 0.1, 0.1) for the 4-DOF case study.
DEFAULT_MBAR = {"paper-4dof": (0.7, 0.7, 0.1, 0.1)}
UNITS = {
    "m_v": "kg", "m_l": "kg", "m_d": "kg", "l_v": "m", "l_l": "m", "dia": "m", "I_v": "kg m^2",
    "V_v": "m^3", "I_x": "kg m^2", "I_y": "kg m^2", "I_z": "kg m^2", "rho": "kg/m^3",
    "g": "m/s^2", "d_t": "kg/m", "d1": "kg m^2", "d2": "kg m^2/s",
    "A1": "kg", "A2": "kg", "A3": "kg", "A4": "kg m^2", "A5": "kg m^2", "A6": "kg m^2",
    "E1": "kg", "E2": "kg", "E3": "kg m^2", "E4": "kg m^2",
    "F1": "kg/m", "F2": "kg/m", "F3": "kg m^2", "F4": "kg m^2",
}


def _unit(name: str) -> str:
    if name in UNITS:
        return UNITS[name]
    prefix = name.split("_", 1)[0]
    return {"m": "kg", "a": "m", "d": "m", "dia": "m", "cd": ""}.get(prefix, "")


def _parse_numbers(flag: str, text: str) -> list[float]:
    vals = []
    for part in text.split(","):
        part = part.strip()
        try:
            x = float(part)
        except ValueError:
            raise ConfigError(flag, f"not a number: {part!r}", "comma-separated numbers") from None
        if not math.isfinite(x):
            raise ConfigError(flag, f"must be finite, got {part!r}")
        vals.append(x)
    return vals


def _parse_sets(items: list[str] | None) -> dict[str, object]:
    out: dict[str, object] = {}
    for raw in items or ():
        name, sep, text = raw.partition("=")
        name = name.strip()
        if not sep or not name:
            raise ConfigError("--set", f"expected NAME=VALUE, got {raw!r}", "e.g. m_l=25")
        vals = _parse_numbers(f"--set {name}", text)
        out[name] = vals[0] if len(vals) == 1 else tuple(vals)
    return out


def _fmt_vec(v: np.ndarray) -> str:
    return "[" + ", ".join(f"{x + 0.0:.6g}" for x in v) + "]"


def _cmd_show(args: argparse.Namespace) -> int:
    from uvms.model import model_by_name
    from uvms.model.analysis import angle_ranges, mass_matrix_bounds, tdc_condition

    overrides = _parse_sets(args.set)
    if args.energy:
        overrides["energy"] = args.energy
    if args.restoring:
        overrides["restoring"] = args.restoring
    if args.samples < 1:
        raise ConfigError("--samples", f"got {args.samples}", "integer >= 1")
    model = model_by_name(args.model, **overrides)
    names = model.names
    mbar = _parse_numbers("--mbar", args.mbar) if args.mbar else DEFAULT_MBAR.get(args.model)
    if mbar is not None and len(mbar) not in (1, model.n):
        raise ConfigError("--mbar", f"has {len(mbar)} values", f"1 (gamma) or {model.n}")
    print(f"model {args.model}: n = {model.n}, q = ({', '.join(names)})")
    print(f"  energy = {overrides.get('energy', 'exact')}, "
          f"restoring = {overrides.get('restoring', 'full')}")
    print("parameters (runtime vector p):")
    for name, value in zip(model.param_names, model.p):
        unit = _unit(name)
        print(f"  {name:<7} = {value:.6g} {unit}".rstrip())
    M0 = model.mass_matrix(np.zeros(model.n))
    print("M(0) =")
    width = max(len(f"{x + 0.0:.6g}") for x in M0.ravel())
    for row in M0:
        print("  " + "  ".join(f"{x + 0.0:>{width}.6g}" for x in row))
    ranges = angle_ranges(model)
    desc = ", ".join(f"{k} in [{a:.3g}, {b:.3g}]" for k, (a, b) in ranges.items()) or "none"
    bounds = mass_matrix_bounds(model, samples=args.samples)
    print(f"eigenvalues of M(q) over {bounds.samples} configurations ({desc} rad):")
    print(f"  lower bound alpha (Eq. 30) = {bounds.alpha:.6g}   at q = {_fmt_vec(bounds.q_alpha)}")
    print(f"  upper bound                = {bounds.beta:.6g}   at q = {_fmt_vec(bounds.q_beta)}")
    print(f"  Eq. 30: M_bar = gamma I needs 0 < gamma < 2 alpha = {2 * bounds.alpha:.6g}")
    if mbar is None:
        print("TDC condition: give --mbar to evaluate max_q ||I - M(q)^-1 M_bar||")
        return 0
    cond = tdc_condition(model, mbar, samples=args.samples)
    verdict = ("satisfied" if cond.satisfied else "VIOLATED")
    print(f"TDC condition for M_bar = {'diag' if len(mbar) > 1 else ''}({', '.join(f'{x:g}' for x in mbar)}):")
    print(f"  max_q ||I - M(q)^-1 M_bar||_2 = {cond.worst:.9g}   at q = {_fmt_vec(cond.q_worst)}")
    if cond.satisfied:
        print(f"  {verdict}: < 1 (margin {1 - cond.worst:.3g}; the estimation error shrinks by "
              f"this fraction per sample at best)")
    else:
        print(f"  {verdict}: >= 1, time-delay estimation is not guaranteed to converge")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``uvms model show``.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The ``uvms`` sub-command parsers.
    """
    model = subparsers.add_parser("model", help="inspect the UVMS dynamics models")
    sub = model.add_subparsers(dest="model_command", metavar="SUBCOMMAND")
    show = sub.add_parser("show", help="parameters, M(0), eigenvalue bounds, TDC condition")
    show.add_argument("model", choices=MODEL_NAMES, help="built-in model")
    show.add_argument("--mbar", help="M_bar as gamma or n comma-separated diagonal entries "
                      "(default for paper-4dof: Eq. 35, 0.7,0.7,0.1,0.1)")
    show.add_argument("--set", action="append", metavar="NAME=VALUE",
                      help="parameter override, e.g. m_l=25 or E=2,2,1,1 (repeatable)")
    show.add_argument("--energy", choices=("exact", "literal"), help="rotational energy (Eq. 2)")
    show.add_argument("--restoring", choices=("full", "paper"), help="full h or only h3, h8")
    show.add_argument("--samples", type=int, default=4096,
                      help="configurations sampled over the joint ranges (default 4096)")
    show.set_defaults(func=_cmd_show)
    model.set_defaults(func=lambda args: (model.print_help(), 2)[1])
