"""The paper's fuzzy gain tuner (Table 2 and the membership functions of READING.md §3).

Inputs ``s`` and ``sdot`` (the sliding variable and its rate, already divided by
their scale factors) on [-1, 1], output ``k_fuzz`` on [0, 1].  Min AND and
implication, max aggregation, centroid defuzzification (Mamdani, Section 4 of
the paper).  The membership functions are the project's reading of the
paper's Figs. 5-6 (images in the paper), fixed in READING.md §3: they are our
choice, not numbers printed in the paper.
"""

from __future__ import annotations

from typing import Any

from uvms.fuzzy.model import FIS, Rule, as_variable

#: Table 2: k_fuzz by s (columns) and sdot (rows).
TABLE2: dict[str, dict[str, str]] = {
    "N": {"NB": "B", "NS": "B", "ZE": "M", "PS": "S", "PB": "B"},
    "Z": {"NB": "B", "NS": "M", "ZE": "S", "PS": "M", "PB": "B"},
    "P": {"NB": "B", "NS": "S", "ZE": "M", "PS": "B", "PB": "B"},
}


def paper_fis(**options: Any) -> FIS:
    """The paper's two-input Mamdani system.

    Parameters
    ----------
    **options
        Any :class:`~uvms.fuzzy.model.FIS` option, e.g. ``defuzzifier="centre_average",
        and_method="prod"`` for the literal Eq. 32, or ``mode="matlab"``.

    Returns
    -------
    FIS
    """
    s = as_variable(
        "s",
        -1.0,
        1.0,
        [
            ("NB", "trapezoid", (-1.0, -1.0, -0.6, -0.3)),
            ("NS", "triangle", (-0.6, -0.3, 0.0)),
            ("ZE", "triangle", (-0.1, 0.0, 0.1)),
            ("PS", "triangle", (0.0, 0.3, 0.6)),
            ("PB", "trapezoid", (0.3, 0.6, 1.0, 1.0)),
        ],
    )
    sdot = as_variable(
        "sdot",
        -1.0,
        1.0,
        [
            ("N", "trapezoid", (-1.0, -1.0, -0.5, 0.0)),
            ("Z", "triangle", (-0.5, 0.0, 0.5)),
            ("P", "trapezoid", (0.0, 0.5, 1.0, 1.0)),
        ],
    )
    k = as_variable(
        "k_fuzz",
        0.0,
        1.0,
        [
            ("S", "triangle", (0.0, 0.0, 0.5)),
            ("M", "triangle", (0.0, 0.5, 1.0)),
            ("B", "triangle", (0.5, 1.0, 1.0)),
        ],
    )
    rules = tuple(
        Rule((("s", sterm, False), ("sdot", dterm, False)), (("k_fuzz", out),))
        for dterm, row in TABLE2.items()
        for sterm, out in row.items()
    )
    kw: dict[str, Any] = {"name": "paper"}
    kw.update(options)
    return FIS(inputs=(s, sdot), outputs=(k,), rules=rules, **kw)
