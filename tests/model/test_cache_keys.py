"""Model cache keys cover the derivation's code; unreadable cache files are made again."""

from __future__ import annotations

import dataclasses
import json
import os
import pickle
import subprocess
import sys

import numpy as np
import pytest

import uvms.cache as uc
import uvms.model.model as mm
from uvms.errors import ConfigError
from uvms.model import Paper4DOFParams, Paper8DOFParams, paper_4dof
from uvms.model.factory import BUILDER_DEPS
from uvms.model.paper4 import PAPER4_DEPS

Q = np.array([0.1, -0.2, 0.3, 0.4])


@pytest.fixture
def fresh(tmp_path, monkeypatch):
    """An empty cache folder and no structure loaded in this process."""
    monkeypatch.setenv("UVMS_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(mm, "_STRUCTURES", {})
    monkeypatch.setattr(uc, "_LOADED", {})
    # The generated model modules of the rest of the session are set aside and put back
    # after: a module of the same name (the key does not depend on the folder) is generated
    # and imported from the test's folder, and whatever the test does to it (``_forget``
    # drops it from sys.modules) stays in that folder.  Were the session's module handed to
    # the test and then dropped, a kernel compiled while it was gone would be written to
    # the session's Numba cache under the module '<dynamic>', which later tests fail to load.
    saved = {k: v for k, v in sys.modules.items() if k.startswith("uvms_model_")}
    for name in saved:
        del sys.modules[name]
    yield tmp_path
    for name in [n for n in sys.modules if n.startswith("uvms_model_")]:
        del sys.modules[name]
    sys.modules.update(saved)


def _forget():
    """As in a new process: nothing memoised, no generated module imported."""
    mm._STRUCTURES.clear()
    uc._LOADED.clear()
    for name in [n for n in sys.modules if n.startswith("uvms_model_")]:
        del sys.modules[name]


def _edited(monkeypatch, filename):
    """Pretend ``filename`` was edited: its digest changes."""
    real = uc.file_digest
    monkeypatch.setattr(
        uc, "file_digest", lambda p: real(p) + ("-edited" if os.path.basename(p) == filename else "")
    )


def test_key_covers_the_code_of_each_derivation(monkeypatch):
    s4 = Paper4DOFParams().structure()
    s8 = Paper8DOFParams().structure()
    k4, k8 = mm.structure_key(s4, PAPER4_DEPS), mm.structure_key(s8, BUILDER_DEPS)
    for name, changes4, changes8 in (
        ("symbolic.py", True, True),
        ("codegen.py", True, True),
        ("paper4.py", True, False),
        ("builder.py", False, True),
        ("description.py", False, True),
        ("model.py", False, False),  # loads kernels, derives nothing
    ):
        with monkeypatch.context() as m:
            _edited(m, name)
            assert (mm.structure_key(s4, PAPER4_DEPS) != k4) is changes4, name
            assert (mm.structure_key(s8, BUILDER_DEPS) != k8) is changes8, name
    assert mm.structure_key(s4, PAPER4_DEPS) == k4


def test_edited_derivation_gives_new_kernels(fresh, monkeypatch):
    first = paper_4dof()
    assert not first.structure.from_cache
    _forget()
    assert paper_4dof().structure.from_cache  # unchanged code: reused
    _forget()
    _edited(monkeypatch, "paper4.py")
    edited = paper_4dof()
    assert not edited.structure.from_cache and edited.key != first.key
    np.testing.assert_array_equal(edited.mass_matrix(Q), first.mass_matrix(Q))
    folder = next(fresh.glob("v*/models"))
    assert {p.name for p in folder.glob("*.py")} == {
        f"uvms_model_{first.key}.py",
        f"uvms_model_{edited.key}.py",
    }


@pytest.mark.parametrize(
    "content",
    [
        b"",
        b"\x80\x04garbage",
        b"cno_such_sympy_module\nSymbol\n(tR.",  # a module of another SymPy version
        b"csympy.core.symbol\nNoSuchClass\n(tR.",  # a class it no longer has
        pickle.dumps({"not": "a SymbolicModel"}),
    ],
)
def test_unreadable_symbolic_pickle_is_derived_again(fresh, content):
    from uvms.model.symbolic import SymbolicModel

    m = paper_4dof()
    path = next(fresh.glob("v*/models")) / f"uvms_model_{m.key}.sym.pickle"
    assert path.exists()
    path.write_bytes(content)
    sym = m.symbolic()
    assert isinstance(sym, SymbolicModel) and sym.M.shape == (4, 4)
    assert [s.name for s in sym.q] == list(m.names)
    assert isinstance(pickle.loads(path.read_bytes()), SymbolicModel)  # written again


def test_missing_symbolic_pickle_is_derived_again(fresh):
    m = paper_4dof(energy="literal")
    path = next(fresh.glob("v*/models")) / f"uvms_model_{m.key}.sym.pickle"
    path.unlink()
    assert m.symbolic().extra["energy"] == "literal"
    assert path.exists()


@pytest.mark.parametrize("damage", ["truncate", "garbage", "other-model"])
def test_damaged_generated_model_is_generated_again(fresh, damage):
    first = paper_4dof()
    folder = next(fresh.glob("v*/models"))
    src = folder / f"uvms_model_{first.key}.py"
    good = src.read_text()
    if damage == "truncate":
        src.write_text(good[: 2 * len(good) // 3])
    elif damage == "garbage":
        src.write_text("\x00 not python")
    else:  # a complete module of another structure under this name
        other = paper_4dof(restoring="paper")
        src.write_text((folder / f"uvms_model_{other.key}.py").read_text())
    _forget()
    again = paper_4dof()
    assert not again.structure.from_cache
    assert src.read_text() == good
    np.testing.assert_array_equal(again.mass_matrix(Q), first.mass_matrix(Q))
    np.testing.assert_array_equal(again.restoring(Q), first.restoring(Q))


SCRIPT = """
import json
import numpy as np
from uvms.model import paper_4dof
m = paper_4dof()
q = np.array([0.1, -0.2, 0.3, 0.4])
print(json.dumps({"key": m.key, "M": m.mass_matrix(q).tolist(),
                  "qdd": m.forward_dynamics(q, q, np.ones(4)).tolist(),
                  "sym": m.symbolic().M.shape[0]}))
"""


def test_two_processes_on_an_empty_cache(tmp_path):
    env = dict(os.environ, UVMS_CACHE_DIR=str(tmp_path))
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", SCRIPT], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        for _ in range(2)
    ]
    outs = [p.communicate(timeout=600) for p in procs]
    for p, (_, err) in zip(procs, outs, strict=True):
        assert p.returncode == 0, err
    results = [json.loads(out.strip().splitlines()[-1]) for out, _ in outs]
    assert results[0] == results[1]
    assert results[0]["sym"] == 4
    m = paper_4dof()
    assert results[0]["key"] == m.key
    np.testing.assert_array_equal(results[0]["M"], m.mass_matrix(Q))


def test_4dof_structural_fields_through_with_params():
    m = paper_4dof()
    lit = m.with_params(energy="literal")
    assert lit.key == paper_4dof(energy="literal").key != m.key
    assert lit.params.energy == "literal" and lit.params == dataclasses.replace(m.params, energy="literal")
    assert not np.array_equal(lit.mass_matrix(Q), m.mass_matrix(Q))
    np.testing.assert_array_equal(lit.p, m.p)
    back = lit.with_params(energy="exact", m_l=25.0)
    assert back.key == m.key
    np.testing.assert_array_equal(back.mass_matrix(Q), paper_4dof(m_l=25.0).mass_matrix(Q))
    rest = m.with_params(restoring="paper")
    assert rest.key == paper_4dof(restoring="paper").key != m.key
    np.testing.assert_array_equal(rest.restoring(Q), paper_4dof(restoring="paper").restoring(Q))
    assert m.with_params(m_l=30.0).structure is m.structure  # runtime only: same kernels
    with pytest.raises(ConfigError, match="^energy: unknown choice"):
        m.with_params(energy="bogus")
    with pytest.raises(ConfigError, match="^restoring: unknown choice"):
        paper_4dof(restoring="bogus")
    # params= carries the switches; explicit keywords win
    assert paper_4dof(params=Paper4DOFParams(energy="literal")).key == lit.key
    assert paper_4dof(energy="exact", params=Paper4DOFParams(energy="literal")).key == m.key


def test_4dof_defaults_and_runtime_vector_unchanged():
    prm = Paper4DOFParams()
    assert (prm.energy, prm.restoring) == ("exact", "full")
    m = paper_4dof()
    assert m.param_names == (
        "m_v",
        "m_l",
        "l_v",
        "l_l",
        "dia",
        "I_v",
        "E1",
        "E2",
        "E3",
        "E4",
        "F1",
        "F2",
        "F3",
        "F4",
        "rho",
        "g",
    )
    expected = [
        100.0,
        20.0,
        1.0,
        1.0,
        0.1,
        8.0 / 15.0 * np.pi * 1000.0,
        2.0,
        2.0,
        1.0,
        1.0,
        5.0,
        5.0,
        1.0,
        1.0,
        1000.0,
        9.81,
    ]
    np.testing.assert_array_equal(m.p, expected)
    assert "energy" not in prm.runtime_values() and "restoring" not in prm.runtime_values()


def test_kernel_names_are_the_model_kernels():
    from uvms.model.codegen import KERNEL_NAMES

    assert sorted(KERNEL_NAMES) == sorted(mm.ModelKernels._fields)
