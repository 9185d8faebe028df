"""``uvms keys``: print the key table (every scenario key, its type, range and default).

``uvms keys`` prints it as a Markdown table (what docs/keys.md holds), ``uvms keys
--json`` as JSON for programs: a list of ``{"key", "when", "shape", "range",
"allowed", "choices", "default", "doc"}`` (:func:`uvms.scenarios.keys.table_json`).
"""

from __future__ import annotations

import argparse
import sys


def _cmd_keys(args: argparse.Namespace) -> int:
    from uvms.scenarios.keys import table_json, table_markdown

    sys.stdout.write(table_json() if args.json else table_markdown())
    return 0


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``keys`` sub-command.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The ``uvms`` sub-command parsers.
    """
    p = subparsers.add_parser(
        "keys",
        help="every scenario key with its type, range and default",
        description=__doc__.split("\n\n")[0],
    )
    p.add_argument("--json", action="store_true", help="JSON instead of a Markdown table")
    p.set_defaults(func=_cmd_keys)
