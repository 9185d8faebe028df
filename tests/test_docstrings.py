"""Numpydoc docstrings of the public API, checked the way python-control does.

Every public name exported by a uvms sub-package (its ``__all__``) must have a
docstring, and every parameter of a public function must be documented (and no
parameter documented that does not exist).
"""

from __future__ import annotations

import importlib
import inspect

import pytest

numpydoc_validate = pytest.importorskip("numpydoc.validate")

PACKAGES = [
    "uvms",
    "uvms.errors",
    "uvms.validation",
    "uvms.cache",
    "uvms.model",
    "uvms.fuzzy",
    "uvms.control",
    "uvms.sim",
    "uvms.scenarios",
    "uvms.analysis",
    "uvms.sweep",
]

#: GL08: no docstring; PR01: a parameter is not documented; PR02: a documented
#: parameter does not exist.
CHECKED = {"GL08", "PR01", "PR02"}


def _public_objects():
    seen = set()
    for pkg in PACKAGES:
        module = importlib.import_module(pkg)
        names = getattr(module, "__all__", None)
        if names is None:
            names = [n for n in vars(module) if not n.startswith("_")]
        for name in names:
            obj = getattr(module, name, None)
            if obj is None or inspect.ismodule(obj) or not callable(obj):
                continue
            mod_name = getattr(obj, "__module__", "") or ""
            if not mod_name.startswith("uvms"):
                continue  # re-exported third-party names
            key = f"{mod_name}.{getattr(obj, '__qualname__', name)}"
            if key in seen:
                continue
            seen.add(key)
            yield key, obj


def _problems(qualified: str) -> list[str]:
    try:
        report = numpydoc_validate.validate(qualified)
    except Exception as exc:  # an object numpydoc cannot import by name
        return [f"cannot validate: {exc}"]
    return [f"{code}: {msg}" for code, msg in report["errors"] if code in CHECKED]


def test_public_api_has_numpydoc_docstrings():
    failures = {}
    for qualified, obj in _public_objects():
        if inspect.isclass(obj) and getattr(obj, "_fields", None) is not None:
            continue  # NamedTuple: fields are documented in the class docstring
        probs = _problems(qualified)
        if probs:
            failures[qualified] = probs
    assert not failures, "\n".join(f"{k}: {v}" for k, v in sorted(failures.items()))
