"""Kernels as first-class arguments of jitted code, and caching across processes."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
from model_helpers import christoffel_coriolis, closed_form_D, closed_form_h, closed_form_M, closed_form_u

from uvms.model import paper_4dof

CALLER = '''
import numba
import numpy as np


@numba.njit(cache=True)
def euler_run(fd, q, qd, tau, p, dt, steps, m_index, m_amp):
    """Semi-implicit Euler with a time-varying parameter, no allocation per step."""
    n = q.shape[0]
    acc = np.empty(n)
    pp = p.copy()
    for k in range(steps):
        pp[m_index] = p[m_index] + m_amp * np.cos(k * dt)
        fd(q, qd, tau, pp, acc)
        for i in range(n):
            qd[i] += dt * acc[i]
            q[i] += dt * qd[i]
    return q
'''

SCRIPT = """
import json, sys
sys.path.insert(0, {folder!r})
import numpy as np
from uvms.model import paper_4dof
import caller_mod
m = paper_4dof(m_v=4100.0)
q, qd = np.zeros(4), np.zeros(4)
caller_mod.euler_run(m.kernels.forward_dynamics, q, qd, np.ones(4), m.p, 1e-3, 500,
                     m.param_index("m_l"), 5.0)
st = caller_mod.euler_run.stats
print(json.dumps({{"q": q.tolist(), "hits": sum(st.cache_hits.values()),
                  "misses": sum(st.cache_misses.values()),
                  "model_from_cache": m.structure.from_cache,
                  "sympy_imported": "sympy" in sys.modules}}))
"""


def _run(folder):
    out = subprocess.run(
        [sys.executable, "-c", SCRIPT.format(folder=str(folder))],
        capture_output=True,
        text=True,
        env=dict(os.environ),
        check=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_kernel_passed_to_jitted_loop_is_cached_across_processes(tmp_path):
    (tmp_path / "caller_mod.py").write_text(textwrap.dedent(CALLER))
    paper_4dof(m_v=4100.0)  # make sure the model's module exists in the cache
    first = _run(tmp_path)
    second = _run(tmp_path)
    assert second["model_from_cache"] and not second["sympy_imported"]
    assert second["hits"] == 1 and second["misses"] == 0
    assert first["q"] == second["q"]

    # same result as the numpy-facing API stepping the same scheme in Python
    m = paper_4dof(m_v=4100.0)
    q, qd = np.zeros(4), np.zeros(4)
    i = m.param_index("m_l")
    for k in range(500):
        mk = m.with_params(m_l=float(m.p[i] + 5.0 * np.cos(k * 1e-3)))
        acc = mk.forward_dynamics(q, qd, np.ones(4))
        qd = qd + 1e-3 * acc
        q = q + 1e-3 * qd
    np.testing.assert_allclose(second["q"], q, rtol=1e-9, atol=1e-12)


def test_kernels_write_into_given_arrays():
    """Each kernel fills the array it is given, with values of independent closed forms.

    Oracles (none calls the model code): M, h, D and u written out by hand
    (``model_helpers``), T = ½ q̇ᵀ M q̇, the Coriolis vector from the Christoffel
    identity with central differences of the closed-form M, and the forward
    dynamics through the residual M q̈ + C + D + h − τ.
    """
    m = paper_4dof()
    k = m.kernels
    rng = np.random.default_rng(11)
    states = [(np.array([0.1, -0.2, 0.3, 0.4]), np.array([0.5, 0.1, -0.3, 0.2]), np.zeros(4))]
    states += [(rng.uniform(-3, 3, 4), rng.normal(size=4), 100 * rng.normal(size=4)) for _ in range(4)]
    for q, qd, tau in states:
        M = closed_form_M(q)
        c = christoffel_coriolis(closed_form_M, q, qd)
        d = closed_form_D(qd)
        h = closed_form_h(q)

        out_nn = np.full((4, 4), np.nan)
        k.mass_matrix(q, m.p, out_nn)
        np.testing.assert_allclose(out_nn, M, rtol=1e-14, atol=1e-14 * np.abs(M).max())

        out_n = np.full(4, np.nan)
        k.coriolis(q, qd, m.p, out_n)
        # the oracle's finite-difference error is ~4e-11 here (|c| up to ~18)
        np.testing.assert_allclose(out_n, c, rtol=0, atol=1e-9 * max(1.0, np.abs(c).max()))

        out_n = np.full(4, np.nan)
        k.drag(q, qd, m.p, out_n)
        np.testing.assert_allclose(out_n, d, rtol=1e-14, atol=0)

        out_n = np.full(4, np.nan)
        k.restoring(q, m.p, out_n)
        np.testing.assert_allclose(out_n, h, rtol=1e-13, atol=1e-14 * np.abs(h).max())

        out_n = np.full(4, np.nan)
        k.forward_dynamics(q, qd, tau, m.p, out_n)
        assert np.isfinite(out_n).all()
        residual = M @ out_n + c + d + h - tau
        scale = max(np.abs(M @ out_n).max(), np.abs(h).max(), np.abs(tau).max())
        assert np.abs(residual).max() <= 1e-13 * scale + 1e-9, residual  # + the oracle C's error

        T = k.kinetic_energy(q, qd, m.p)
        assert abs(T - 0.5 * qd @ M @ qd) <= 1e-12 * max(1.0, abs(T))
        u = k.potential_energy(q, m.p)
        assert abs(u - closed_form_u(q)) <= 1e-12 * max(1.0, abs(u))


def test_forward_dynamics_allocates_nothing():
    """The compiled forward dynamics contains no call into Numba's allocator."""
    import numba

    m = paper_4dof()
    fresh = numba.njit(m.kernels.forward_dynamics.py_func)  # uncached copy: inspectable
    z = np.zeros(4)
    out = np.empty(4)
    fresh(z, z, z, m.p, out)
    ir = "\n".join(fresh.inspect_llvm().values())
    assert "define" in ir and "@llvm.cos.f64" in ir  # the IR is really there
    for allocator in ("NRT_MemInfo_alloc", "NRT_Allocate", "NRT_MemInfo_new"):
        assert allocator not in ir


def test_cache_is_written_reused_and_rebuilt_when_damaged(tmp_path, monkeypatch):
    import uvms.cache as uc
    import uvms.model.model as mm

    key = paper_4dof().key  # from the usual cache: the key does not depend on the folder
    name = f"uvms_model_{key}"
    monkeypatch.setenv("UVMS_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(mm, "_STRUCTURES", {})
    monkeypatch.setattr(uc, "_LOADED", {})
    monkeypatch.delitem(sys.modules, name, raising=False)
    try:
        first = paper_4dof()
        assert not first.structure.from_cache and first.structure.derived_in > 0
        folder = next(tmp_path.glob("v*/models"))
        assert sorted(p.name for p in folder.iterdir() if p.is_file()) == [f"{name}.py", f"{name}.sym.pickle"]
        mm._STRUCTURES.clear()
        uc._LOADED.clear()
        sys.modules.pop(name, None)
        assert paper_4dof().structure.from_cache
        src = folder / f"{name}.py"
        src.write_text(src.read_text()[: len(src.read_text()) // 2])  # truncated
        mm._STRUCTURES.clear()
        uc._LOADED.clear()
        sys.modules.pop(name, None)
        again = paper_4dof()
        assert not again.structure.from_cache
        np.testing.assert_array_equal(again.p, first.p)
        q = np.array([0.1, -0.2, 0.3, 0.4])
        np.testing.assert_array_equal(again.mass_matrix(q), first.mass_matrix(q))
        assert again.symbolic().M.shape == (4, 4)
    finally:
        sys.modules.pop(name, None)
