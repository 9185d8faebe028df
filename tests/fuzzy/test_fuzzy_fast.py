"""The fast lane (uvms.fuzzy._kfast) agrees with the general exact path and the rational oracle."""

from __future__ import annotations

import numpy as np
import pytest
from fuzzy_helpers import exact_centroid, exact_oracle, random_fis

from uvms.fuzzy import _kernel as K
from uvms.fuzzy import paper_fis
from uvms.fuzzy.compiled import CompiledFIS, build_data

LINEAR = ("triangle", "trapezoid", "piecewise_linear")


def _general(fis) -> CompiledFIS:
    """The same system with the fast lane switched off."""
    return CompiledFIS(K.eval_first, build_data(fis, fast=False))


def _batch(kern: CompiledFIS, xs: np.ndarray, n_out: int = 1) -> np.ndarray:
    out = np.empty((xs.shape[0], n_out))
    K.eval_batch(kern.data, np.ascontiguousarray(xs), out)
    return out[:, 0]


def _uses_fast_lane(kern: CompiledFIS) -> list[int]:
    """Per output: 1 if it takes the fast lane (flags at fast_i[fast_i[FI_FLAGS]:])."""
    fi = kern.views().fast_i
    n_out = len(kern.views().out_lo)
    return [int(v) for v in fi[fi[2] : fi[2] + n_out]]


@pytest.mark.parametrize(
    "opts",
    [{}, {"implication": "prod"}, {"and_method": "prod"}, {"and_method": "prod", "implication": "prod"}],
)
def test_paper_fast_lane_matches_general_path(opts):
    fis = paper_fis(**opts)
    kern = fis.compile()
    assert _uses_fast_lane(kern)[0] == 1
    rng = np.random.default_rng(7)
    xs = rng.uniform(-1.3, 1.3, (4000, 2))
    # exact points where vertices, clip levels and crossings coincide
    grid = np.linspace(-1, 1, 41)
    xs = np.vstack([xs, np.array(np.meshgrid(grid, grid)).reshape(2, -1).T])
    gen = _general(fis)
    ref = _batch(gen, xs)
    fast = _batch(kern, xs)
    assert np.max(np.abs(fast - ref)) <= 1e-12
    scalar = np.array([kern.fn(kern.data, x) for x in xs[:300]])
    assert np.max(np.abs(scalar - ref[:300])) <= 1e-12


@pytest.mark.parametrize("seed", range(12))
def test_random_piecewise_linear_fast_lane_matches_general_and_oracle(seed):
    rng = np.random.default_rng(100 + seed)
    imp = "prod" if seed % 3 == 2 else "min"
    fis = random_fis(rng, LINEAR, LINEAR, n_terms=3 + seed % 3, n_rules=5 + seed, implication=imp)
    kern = fis.compile()
    assert _uses_fast_lane(kern)[0] == 1
    xs = np.column_stack([rng.uniform(v.low - 0.2, v.high + 0.2, 600) for v in fis.inputs])
    ref = _batch(_general(fis), xs)
    fast = _batch(kern, xs)
    both = np.isfinite(ref)
    assert np.array_equal(both, np.isfinite(fast))  # no-fire at the same points
    assert np.max(np.abs(fast[both] - ref[both]), initial=0.0) <= 1e-12
    # and against exact rational arithmetic on a few points
    checked = 0
    for x in xs[both][:5]:
        pieces, _ = exact_oracle(fis, [float(v) for v in x])
        if sum((b - a) * (fa + fb) for a, b, fa, fb in pieces) > 0:
            got = kern.fn(kern.data, np.asarray(x, dtype=np.float64))
            assert abs(got - float(exact_centroid(pieces))) <= 1e-12
            checked += 1
    assert checked > 0


def test_fast_lane_only_where_it_applies():
    for opts in (
        {"defuzzifier": "bisector"},
        {"mode": "matlab"},
        {"aggregation": "probor"},
        {"mode": "skfuzzy"},
    ):
        assert _uses_fast_lane(paper_fis(**opts).compile())[0] == 0, opts
    rng = np.random.default_rng(3)
    curved = random_fis(rng, LINEAR, ("gaussian",), n_rules=4)
    assert _uses_fast_lane(curved.compile())[0] == 0
    assert _uses_fast_lane(_general(paper_fis()))[0] == 0


def test_hold_policy_in_fast_batch_is_the_sequence_of_scalar_calls():
    fis = paper_fis(no_fire="hold", no_fire_value=0.25).replace(
        rules=paper_fis().rules[:3]
    )  # sparse rule base: many points fire nothing
    kern = fis.compile()
    assert _uses_fast_lane(kern)[0] == 1
    rng = np.random.default_rng(5)
    xs = rng.uniform(-1, 1, (500, 2))
    batch = fis.evaluate(xs[:, 0], xs[:, 1])
    fis.reset()
    seq = np.array([kern.fn(kern.data, x) for x in xs])
    gen = _general(fis)
    seq_general = np.array([gen.fn(gen.data, x) for x in xs])
    assert np.max(np.abs(batch - seq)) <= 1e-12
    assert np.max(np.abs(seq - seq_general)) <= 1e-12
    assert np.any(seq == 0.25) or np.any(np.diff(seq) == 0.0)  # the policy was exercised


def test_generated_code_for_the_paper_agrees_with_the_table_lane():
    from uvms.fuzzy.compiled import GENERATED_BATCH_MIN, batch_function

    fis = paper_fis()
    kern = fis.compile()
    assert kern.fn.py_func.__module__.startswith("uvms_fis_")  # straight-line code of uvms.fuzzy._codegen
    table = CompiledFIS(K.eval_first, build_data(fis))  # same data, table-driven fast lane
    rng = np.random.default_rng(11)
    xs = rng.uniform(-1.2, 1.2, (GENERATED_BATCH_MIN + 10, 2))
    gen_batch = np.empty((xs.shape[0], 1))
    batch_function(kern)(kern.data, xs, gen_batch)
    tab_batch = _batch(table, xs)
    # the same expressions; the compiled code may round differently in the last bit
    assert np.max(np.abs(gen_batch[:, 0] - tab_batch)) <= 1e-14
    np.testing.assert_array_equal(fis.evaluate(xs[:, 0], xs[:, 1]), gen_batch[:, 0])  # long batch: generated
    np.testing.assert_array_equal(fis.evaluate(xs[:50, 0], xs[:50, 1]), tab_batch[:50])  # short: table
    assert np.max(np.abs(gen_batch[:, 0] - _batch(_general(fis), xs))) <= 1e-12
    scalar = np.array([kern.fn(kern.data, x) for x in xs[:200]])
    np.testing.assert_array_equal(scalar, gen_batch[:200, 0])
