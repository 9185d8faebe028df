"""Numpydoc docstrings of the public API, checked the way python-control does.

Every public module of uvms (the package, its top-level modules and its
sub-packages, found by walking the package) must have a docstring and an
``__all__`` naming only what it defines; every public name in an ``__all__``
must have a docstring, and every parameter of a public function must be
documented (and no parameter documented that does not exist).
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil

# A declared test dependency (the ``test`` extra): missing, the test errors instead of
# being skipped, so an environment without it cannot pass unchecked docstrings.
import numpydoc.validate as numpydoc_validate


def _public_modules() -> list[str]:
    """``uvms``, each of its public top-level modules and each public sub-package."""
    import uvms

    names = ["uvms"]
    for info in pkgutil.iter_modules(uvms.__path__):
        if not info.name.startswith("_"):
            names.append(f"uvms.{info.name}")
    return sorted(names)


PACKAGES = _public_modules()

#: Modules the API surface must at least contain (the discovery above must find them).
REQUIRED = {
    "uvms",
    "uvms.errors",
    "uvms.validation",
    "uvms.cache",
    "uvms.fileio",
    "uvms.metrics",
    "uvms.model",
    "uvms.fuzzy",
    "uvms.control",
    "uvms.sim",
    "uvms.scenarios",
    "uvms.runner",
    "uvms.analysis",
    "uvms.sweep",
    "uvms.cli",
}

#: GL08: no docstring; PR01: a parameter is not documented; PR02: a documented
#: parameter does not exist.
CHECKED = {"GL08", "PR01", "PR02"}


def test_every_public_module_is_covered_and_declares_its_api():
    assert set(PACKAGES) >= REQUIRED, REQUIRED - set(PACKAGES)
    problems = []
    for pkg in PACKAGES:
        module = importlib.import_module(pkg)
        if not (module.__doc__ or "").strip():
            problems.append(f"{pkg}: no module docstring")
        names = getattr(module, "__all__", None)
        if names is None:
            problems.append(f"{pkg}: no __all__")
            continue
        for name in names:
            try:
                getattr(module, name)
            except AttributeError:
                problems.append(f"{pkg}: __all__ names {name!r}, which it does not define")
    assert not problems, "\n".join(problems)


def _public_objects():
    seen = set()
    for pkg in PACKAGES:
        module = importlib.import_module(pkg)
        for name in getattr(module, "__all__", ()):  # a missing __all__ fails the test above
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
