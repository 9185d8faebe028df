"""``python -m uvms.docs refresh|check [--only NAME ...] [FILE ...]`` (see :mod:`uvms.docs`)."""

from __future__ import annotations

import argparse
import sys

from uvms.docs import check, refresh


def main(argv: list[str] | None = None) -> int:
    """Refresh or check the generated blocks; exit status 1 when the check finds a difference.

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
    """
    parser = argparse.ArgumentParser(
        prog="python -m uvms.docs", description="generated result figures of the docs"
    )
    parser.add_argument("action", choices=("refresh", "check"))
    parser.add_argument("files", nargs="*", help="Markdown files (default: README and docs/)")
    parser.add_argument("--only", action="append", metavar="NAME", help="these figures only")
    args = parser.parse_intermixed_args(argv)
    if args.action == "refresh":
        for path in refresh(args.files or None, args.only):
            print(f"rewrote {path}")
        return 0
    problems = check(args.files or None, args.only)
    for p in problems:
        print(p)
    print(f"{len(problems)} block(s) differ" if problems else "the docs say what the code gives")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
