"""Generated blocks in Markdown files, and their comparison number by number.

A generated block sits between two HTML comments, which Markdown does not show::

    <!-- uvms-docs NAME -->TEXT<!-- /uvms-docs -->

``TEXT`` may be a table over several lines or a few words inside a sentence; the
prose around it stays hand-written.  :func:`blocks` finds them, :func:`replace`
rewrites them, and :func:`compare` tells whether a committed text still says what a
fresh one says: the words must be equal, and each number within its tolerance (one
unit of its last printed digit, unless the generator gave another, as it does for
chaotic figures).
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Sequence

__all__ = ["Block", "Num", "Mismatch", "blocks", "compare", "render", "replace"]

_BLOCK = re.compile(r"<!-- uvms-docs ([\w.:-]+) -->(.*?)<!-- /uvms-docs -->", re.S)
# A number as printed in the docs: 1.4e-5, 3.9·10⁻⁶ is not used; "−" is not a minus.
_NUMBER = re.compile(r"(?<![\w.])-?\d+(?:\.\d+)?(?:e[+-]?\d+)?(?![\w.])")


@dataclasses.dataclass(frozen=True)
class Num:
    """A number in generated text, with how far a fresh value may move from it.

    Parameters
    ----------
    value : float
        The value.
    fmt : str
        Its format (``".3g"``, ``".2e"``...).
    tol : float or None
        Absolute tolerance of the check; ``None``: one unit of the last printed digit.
    """

    value: float
    fmt: str = ".3g"
    tol: float | None = None

    def __str__(self) -> str:
        if self.fmt.startswith("sig"):
            return _significant(self.value, int(self.fmt[3:]))
        text = format(self.value, self.fmt)
        # 1.4e-05 -> 1.4e-5: the form the docs use
        return re.sub(r"e([+-])0*(\d)", lambda m: f"e{'' if m.group(1) == '+' else '-'}{m.group(2)}", text)


def _significant(x: float, n: int) -> str:
    """``n`` significant digits the way the docs print them: 367, 2.0, 0.010, 2.3e-4."""
    if x == 0 or not math.isfinite(x):
        return "0" if x == 0 else str(x)
    if 10**n <= abs(x) < 1e4:
        return f"{x:.0f}"
    if 1e-3 <= abs(x) < 1e4:
        return f"{x:#.{n}g}".rstrip(".")
    mant, exp = f"{x:.{n - 1}e}".split("e")
    return f"{mant}e{int(exp)}"


def render(parts: Sequence[str | Num]) -> str:
    """Join text and numbers into the block's text."""
    return "".join(str(p) for p in parts)


def tolerances(parts: Sequence[str | Num]) -> list[float | None]:
    """The tolerance of every number of :func:`render`'s text, in order.

    Numbers are found in the joined text, as :func:`compare` finds them; a number
    overlapping a :class:`Num` has that Num's tolerance (so a Num that renders as
    ``nan``, or joins the text before it, shifts nothing).
    """
    spans: list[tuple[int, int, float | None]] = []
    pos = 0
    for p in parts:
        width = len(str(p))
        if isinstance(p, Num):
            spans.append((pos, pos + width, p.tol))
        pos += width
    return [
        next((tol for a, b, tol in spans if a < m.end() and m.start() < b), None)
        for m in _NUMBER.finditer(render(parts))
    ]


@dataclasses.dataclass(frozen=True)
class Block:
    """One generated block of a file.

    Attributes
    ----------
    name : str
        The figure's name.
    text : str
        What the file holds between the markers.
    line : int
        Line of the opening marker (1-based).
    """

    name: str
    text: str
    line: int


def blocks(text: str) -> list[Block]:
    """Every generated block of a Markdown text, in order."""
    return [Block(m.group(1), m.group(2), text.count("\n", 0, m.start()) + 1) for m in _BLOCK.finditer(text)]


def replace(text: str, fresh: dict[str, str]) -> str:
    """The text with the blocks named in ``fresh`` rewritten (others kept)."""

    def sub(m: re.Match[str]) -> str:
        name = m.group(1)
        body = fresh.get(name, m.group(2))
        return f"<!-- uvms-docs {name} -->{body}<!-- /uvms-docs -->"

    return _BLOCK.sub(sub, text)


@dataclasses.dataclass(frozen=True)
class Mismatch:
    """Where a committed block no longer says what the code gives.

    Attributes
    ----------
    path : str
        The file.
    name : str
        The block (figure) name.
    line : int
        Line of the block.
    committed, fresh : str
        The differing value (or text) in the file and from the code.
    why : str
        How they differ.
    """

    path: str
    name: str
    line: int
    committed: str
    fresh: str
    why: str

    def __str__(self) -> str:
        return (
            f"{self.path}:{self.line}: {self.name}: the file says {self.committed!r}, "
            f"the code gives {self.fresh!r} ({self.why})"
        )


def _unit(token: str) -> float:
    """One unit of the last printed digit of a number token."""
    mant, _, exp = token.lower().partition("e")
    decimals = len(mant.split(".")[1]) if "." in mant else 0
    return 10.0 ** (-decimals + (int(exp) if exp else 0))


def compare(committed: str, parts: Sequence[str | Num]) -> tuple[str, str, str] | None:
    """Compare a committed block with freshly generated parts.

    Returns
    -------
    tuple of (committed, fresh, why) or None
        The first difference, or ``None`` when the words are equal and every number
        is within its tolerance.
    """
    fresh = render(parts)
    tols = tolerances(parts)
    a_nums, b_nums = _NUMBER.findall(committed), _NUMBER.findall(fresh)
    a_words, b_words = _NUMBER.split(committed), _NUMBER.split(fresh)
    if a_words != b_words or len(a_nums) != len(b_nums):
        for x, y in zip(a_words, b_words, strict=False):
            if x != y:
                return x.strip() or committed, y.strip() or fresh, "the text differs"
        return committed, fresh, "the text differs"
    for a, b, tol in zip(a_nums, b_nums, tols, strict=True):
        allowed = tol if tol is not None else _unit(a)
        if not math.isclose(float(a), float(b), rel_tol=0.0, abs_tol=allowed * (1 + 1e-9)):
            return a, b, f"differs by {abs(float(a) - float(b)):.3g}, allowed {allowed:.3g}"
    return None
