"""Mamdani fuzzy inference: exact, compiled and vectorised (see docs/fuzzy.md).

>>> from uvms.fuzzy import paper_fis
>>> fis = paper_fis()
>>> round(fis.evaluate(0.0, 0.0), 6)    # s = ZE, sdot = Z -> k_fuzz is S
0.166667
"""

from __future__ import annotations

from uvms.fuzzy.compiled import CompiledFIS, NoFireError
from uvms.fuzzy.model import FIS, Rule, Variable, as_variable
from uvms.fuzzy.paper import paper_fis
from uvms.fuzzy.terms import Term

__all__ = ["FIS", "Rule", "Variable", "Term", "CompiledFIS", "NoFireError", "as_variable", "paper_fis", "load_fis", "save_fis"]


def load_fis(path_or_name, **options):  # noqa: ANN001, ANN201 - defined in uvms.fuzzy.io
    """Load a FIS from a ``.fis`` or ``.fll`` file, or ``"paper"`` (see :func:`uvms.fuzzy.io.load_fis`)."""
    from uvms.fuzzy.io import load_fis as _load

    return _load(path_or_name, **options)


def save_fis(fis, path):  # noqa: ANN001, ANN201
    """Write a FIS as ``.fis`` or ``.fll`` by extension (see :func:`uvms.fuzzy.io.save_fis`)."""
    from uvms.fuzzy.io import save_fis as _save

    return _save(fis, path)
