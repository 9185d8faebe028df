"""The result figures of README.md and docs/ are the code's (issue 11).

``uvms.docs.check`` regenerates every generated block from real runs and compares it
with the committed text: words equal, numbers within one unit of their last printed
digit, chaotic figures within their stated sensitivity.  A test here changes a value
on purpose and checks that the comparison names the file, the block and the value.
This module runs last (top-level tests after the folders), on warm caches.
"""

from __future__ import annotations

import pathlib
import re

import pytest

from uvms.docs import DOC_FILES, FIGURES, check, refresh
from uvms.docs.blocks import Num, blocks, compare
from uvms.docs.figures import Runs

ROOT = pathlib.Path(__file__).resolve().parents[1]
RUNS = Runs()  # shared by the tests of this module: each run once


def test_the_docs_say_what_the_code_gives():
    problems = check(runs=RUNS)
    assert not problems, "\n".join(map(str, problems)) + "\nregenerate with: python -m uvms.docs refresh"


def test_every_figure_has_a_block_and_every_block_a_figure():
    names = [b.name for f in DOC_FILES for b in blocks((ROOT / f).read_text(encoding="utf-8"))]
    assert sorted(set(names)) == sorted(FIGURES), set(names) ^ set(FIGURES)


def _copy(tmp_path, name="docs/calibration.md"):
    dest = tmp_path / pathlib.Path(name).name
    dest.write_text((ROOT / name).read_text(encoding="utf-8"), encoding="utf-8")
    return dest


def _edit_block(path, block, old, new):
    text = path.read_text(encoding="utf-8")
    start = text.index(f"<!-- uvms-docs {block} -->")
    end = text.index("<!-- /uvms-docs -->", start)
    body = text[start:end]
    assert old in body, (old, body)
    path.write_text(text[:start] + body.replace(old, new, 1) + text[end:], encoding="utf-8")


def test_a_deliberately_changed_value_is_caught(tmp_path):
    doc = _copy(tmp_path)
    assert check([doc], only=["calibration.margin"], runs=RUNS) == []
    _edit_block(doc, "calibration.margin", "| 2.3e-4 |", "| 2.9e-4 |")
    problems = check([doc], only=["calibration.margin"], runs=RUNS)
    assert len(problems) == 1
    p = problems[0]
    assert (p.path, p.name, p.committed, p.fresh) == (str(doc), "calibration.margin", "2.9e-4", "2.3e-4")
    assert re.match(
        rf"{re.escape(str(doc))}:\d+: calibration.margin: the file says '2.9e-4', "
        r"the code gives '2.3e-4' \(differs by 6e-05, allowed 1e-05\)",
        str(p),
    ), str(p)
    # refresh repairs it
    assert refresh([doc], only=["calibration.margin"], runs=RUNS) == [str(doc)]
    assert check([doc], only=["calibration.margin"], runs=RUNS) == []


def test_chaotic_figures_are_compared_within_their_sensitivity(tmp_path):
    doc = _copy(tmp_path, "README.md")
    text = doc.read_text(encoding="utf-8")
    t11 = re.search(r"`paper-fig11` at t = (\d+\.\d+) s \(±(\S+) s", text)
    assert t11, "README states the paper-fig11 divergence time with its sensitivity"
    t, spread = float(t11.group(1)), float(t11.group(2))
    inside = f"{t + 0.5 * spread:.3f}"
    _edit_block(doc, "readme.divergence", f"at t = {t11.group(1)} s", f"at t = {inside} s")
    assert check([doc], only=["readme.divergence"], runs=RUNS) == []
    outside = f"{t + 3 * spread + 0.01:.3f}"
    _edit_block(doc, "readme.divergence", f"at t = {inside} s", f"at t = {outside} s")
    problems = check([doc], only=["readme.divergence"], runs=RUNS)
    assert [p.committed for p in problems] == [outside]


def test_text_changes_and_unknown_blocks_are_caught(tmp_path):
    doc = tmp_path / "x.md"
    doc.write_text("a <!-- uvms-docs nope -->1<!-- /uvms-docs --> b\n", encoding="utf-8")
    assert [p.why for p in check([doc])] == ["no such figure"]
    assert compare("completes | 1.0", ["diverges | ", Num(1.0, ".1f")])[2] == "the text differs"


@pytest.mark.parametrize(
    "value, fmt, text",
    [
        (367.2, "sig2", "367"),
        (1.97, "sig2", "2.0"),
        (0.0102, "sig2", "0.010"),
        (2.34e-4, "sig2", "2.3e-4"),
        (4.1e-8, "sig2", "4.1e-8"),
        (0.0, "sig2", "0"),
        (168550.0, "sig2", "1.7e5"),
        (17352.4, "sig3", "1.74e4"),
        (0.4897310513447434, ".16g", "0.4897310513447434"),
        (5.1556, ".3f", "5.156"),
    ],
)
def test_numbers_print_as_the_docs_print_them(value, fmt, text):
    assert str(Num(value, fmt)) == text


def test_tolerance_is_one_unit_of_the_last_printed_digit():
    assert compare("x 2.3e-4", ["x ", Num(2.349e-4, "sig2")]) is None  # prints 2.3e-4
    assert compare("x 2.3e-4", ["x ", Num(2.41e-4, "sig2")]) is None  # 2.4e-4: one unit
    assert compare("x 2.3e-4", ["x ", Num(2.51e-4, "sig2")]) is not None
    assert compare("x 1.74e4", ["x ", Num(17352.4, "sig3")]) is None
