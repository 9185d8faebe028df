"""Scalar, batch and compiled evaluation agree; the no-fire policy is the same in all;
the compiled kernel is callable from user Numba code and allocates nothing."""

from __future__ import annotations

import numba
import numpy as np
import pytest

from fuzzy_helpers import random_fis
from uvms.errors import ConfigError
from uvms.fuzzy import FIS, NoFireError, Rule, Term, Variable, paper_fis


@numba.njit(cache=True)
def _user_loop(fn, data, xs, out):
    # a user's compiled loop taking the kernel and its data as arguments
    for i in range(xs.shape[0]):
        out[i] = fn(data, xs[i])


OPTION_SETS = [
    {},
    {"defuzzifier": "bisector"},
    {"defuzzifier": "mom"},
    {"defuzzifier": "centre_average", "and_method": "prod"},
    {"mode": "matlab"},
    {"mode": "skfuzzy"},
    {"aggregation": "probor", "implication": "prod"},
]


@pytest.mark.parametrize("opts", OPTION_SETS)
def test_three_paths_agree_paper(opts):
    fis = paper_fis(**opts)
    rng = np.random.default_rng(1)
    xs = rng.uniform(-1.3, 1.3, (300, 2))
    batch = fis.evaluate(xs[:, 0], xs[:, 1])
    scalar = np.array([fis.evaluate(float(a), float(b)) for a, b in xs])
    kern = fis.compile()
    out = np.empty(len(xs))
    _user_loop(kern.fn, kern.data, xs, out)
    direct = np.array([kern.fn(kern.data, x) for x in xs])
    assert np.max(np.abs(batch - scalar)) <= 1e-12
    assert np.max(np.abs(batch - out)) <= 1e-12
    assert np.max(np.abs(batch - direct)) <= 1e-12
    assert np.all((batch >= 0) & (batch <= 1))


@pytest.mark.parametrize("seed", range(4))
def test_three_paths_agree_random_curved(seed):
    rng = np.random.default_rng(seed)
    kinds = ("triangle", "gaussian", "bell", "sigmoid", "piecewise_linear")
    fis = random_fis(rng, kinds, kinds, n_rules=6)
    xs = np.column_stack([rng.uniform(v.low, v.high, 40) for v in fis.inputs])
    batch = fis.evaluate(*xs.T)
    scalar = np.array([fis.evaluate(*row) for row in xs])
    kern = fis.compile()
    out = np.empty(len(xs))
    _user_loop(kern.fn, kern.data, np.ascontiguousarray(xs), out)
    assert np.max(np.abs(batch - scalar)) <= 1e-12
    assert np.max(np.abs(batch - out)) <= 1e-12


def test_inputs_clipped_broadcast_and_named():
    fis = paper_fis()
    assert fis.evaluate(5.0, -7.0) == fis.evaluate(1.0, -1.0)
    grid = fis.evaluate(np.linspace(-1, 1, 4)[:, None], np.linspace(-1, 1, 3)[None, :])
    assert grid.shape == (4, 3)
    assert grid[1, 2] == fis.evaluate(np.linspace(-1, 1, 4)[1], 1.0)
    assert fis.evaluate(sdot=0.1, s=0.2) == fis.evaluate(0.2, 0.1)
    assert isinstance(fis.evaluate(0.2, 0.1), float)
    with pytest.raises(ConfigError, match="missing sdot"):
        fis.evaluate(0.2)
    with pytest.raises(ConfigError, match="unknown input 'q'"):
        fis.evaluate(0.2, q=1)
    with pytest.raises(ConfigError, match="finite"):
        fis.evaluate(np.nan, 0.0)


def _gappy(**opts) -> FIS:
    """One input term covering only [0, 0.4]: nothing fires for x > 0.4."""
    x = Variable("x", 0.0, 1.0, (Term("A", "triangle", (0.0, 0.2, 0.4)),))
    y = Variable("y", 0.0, 2.0, (Term("B", "triangle", (0.0, 0.5, 1.0)),))
    return FIS((x,), (y,), (Rule((("x", "A", False),), (("y", "B"),)),), **opts)


def test_no_fire_default():
    assert _gappy().evaluate(0.8) == 1.0  # middle of the output range
    assert _gappy(no_fire_value=0.25).evaluate(0.8) == 0.25
    kern = _gappy(no_fire_value=0.25).compile()
    assert kern.fn(kern.data, np.array([0.8])) == 0.25


def test_no_fire_hold_same_in_scalar_batch_and_compiled():
    seq = np.array([0.9, 0.1, 0.8, 0.7, 0.3, 0.95])
    fis = _gappy(no_fire="hold", no_fire_value=1.5)
    batch = fis.evaluate(seq)
    fis2 = _gappy(no_fire="hold", no_fire_value=1.5)
    scalar = np.array([fis2.evaluate(v) for v in seq])
    kern = _gappy(no_fire="hold", no_fire_value=1.5).compile()
    compiled = np.array([kern.fn(kern.data, np.array([v])) for v in seq])
    fired = _gappy().evaluate(seq)
    expect = [1.5, fired[1], fired[1], fired[1], fired[4], fired[4]]
    np.testing.assert_array_equal(batch, expect)
    np.testing.assert_array_equal(scalar, expect)
    np.testing.assert_array_equal(compiled, expect)
    fis.reset()
    assert fis.evaluate(0.9) == 1.5


def test_no_fire_raise_everywhere():
    fis = _gappy(no_fire="raise")
    with pytest.raises(NoFireError, match="x=0.8"):
        fis.evaluate(0.8)
    with pytest.raises(NoFireError, match="x=0.8"):
        fis.evaluate(np.array([0.1, 0.8]))
    assert np.isfinite(fis.evaluate(np.array([0.1, 0.2]))).all()
    kern = fis.compile()
    with pytest.raises(ValueError, match="no rule fired"):
        kern.fn(kern.data, np.array([0.8]))
    out = np.empty(2)
    with pytest.raises(ValueError, match="no rule fired"):
        _user_loop(kern.fn, kern.data, np.array([[0.1], [0.8]]), out)


def test_compiled_call_allocates_nothing():
    from numba.core.runtime import nrt, rtsys

    kern = paper_fis().compile()
    xs = np.random.default_rng(0).uniform(-1, 1, (2000, 2))
    out = np.empty(2000)
    _user_loop(kern.fn, kern.data, xs[:10], out[:10])  # compile
    nrt._nrt.memsys_enable_stats()

    def allocations(n):
        before = rtsys.get_allocation_stats()
        _user_loop(kern.fn, kern.data, xs[:n], out[:n])
        return rtsys.get_allocation_stats().alloc - before.alloc

    # the call boundary (Python -> Numba) may allocate a constant amount; the
    # evaluations themselves must not: the count does not grow with n
    assert allocations(2000) == allocations(10)
    # the check can see allocations: a loop that allocates is counted
    before = rtsys.get_allocation_stats()
    _allocating(xs)
    assert rtsys.get_allocation_stats().alloc > before.alloc


@numba.njit(cache=True)
def _allocating(xs):
    s = 0.0
    for i in range(xs.shape[0]):
        s += np.sum(xs[i] * 2.0)
    return s


def test_data_is_tuple_of_arrays_and_copy_is_independent():
    fis = _gappy(no_fire="hold", no_fire_value=1.5)
    kern = fis.compile()
    assert isinstance(kern.data, tuple) and all(isinstance(a, np.ndarray) for a in kern.data)
    other = kern.copy()
    kern.fn(kern.data, np.array([0.1]))
    held = kern.fn(kern.data, np.array([0.9]))
    assert held != 1.5
    assert other.fn(other.data, np.array([0.9])) == 1.5
    assert kern.views().rule_w.tolist() == [1.0]


def test_two_outputs_match_single_output_systems():
    base = paper_fis()
    k = base.outputs[0]
    flipped = Variable("g", 0.0, 1.0, tuple(Term(t.name, t.kind, t.params) for t in k.terms))
    rules = tuple(Rule(r.antecedent, r.consequent + (("g", {"S": "B", "M": "M", "B": "S"}[r.consequent[0][1]]),))
                  for r in base.rules)
    two = FIS(base.inputs, (k, flipped), rules)
    only_g = FIS(base.inputs, (flipped,), tuple(Rule(r.antecedent, (r.consequent[1],)) for r in rules))
    s = np.linspace(-1, 1, 11)
    d = np.linspace(-1, 1, 11)[::-1]
    res = two.evaluate(s, d)
    assert set(res) == {"k_fuzz", "g"}
    np.testing.assert_array_equal(res["k_fuzz"], base.evaluate(s, d))
    np.testing.assert_array_equal(res["g"], only_g.evaluate(s, d))
    np.testing.assert_array_equal(two.evaluate(s, d, output="g"), res["g"])
    kern = two.compile()  # the compiled function returns the first output
    assert kern.fn(kern.data, np.array([s[3], d[3]])) == res["k_fuzz"][3]


def test_universes_are_validated_and_comparable():
    u = {"s": np.linspace(-1, 1, 11), "sdot": np.linspace(-1, 1, 21), "k_fuzz": np.linspace(0, 1, 31)}
    a = paper_fis(mode="skfuzzy", universes=u)
    b = paper_fis(mode="skfuzzy", universes={k: list(v) for k, v in u.items()})
    assert a == b
    with pytest.raises(ConfigError, match="strictly increasing"):
        paper_fis(mode="skfuzzy", universes={"s": [0.0, 0.0, 1.0]})
    with pytest.raises(ConfigError, match="unknown variable 'q'"):
        paper_fis(mode="skfuzzy", universes={"q": [0.0, 1.0]})
