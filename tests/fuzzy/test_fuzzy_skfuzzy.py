"""scikit-fuzzy as an independent oracle (test-only dependency).

- the ``skfuzzy`` mode reproduces ``ControlSystemSimulation.compute`` to 1e-9 on
  random systems with off-grid vertices, random universes and random inputs;
- the exact centroid agrees with scikit-fuzzy on a 100 001-point output universe
  to 1e-6 (scikit-fuzzy's own discretisation error is below that).
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("skfuzzy")

from fuzzy_helpers import SkEmpty, random_fis, sk_eval, skfuzzy_twin  # noqa: E402

from uvms.fuzzy import NoFireError, paper_fis  # noqa: E402

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")

LINEAR = ("triangle", "trapezoid")
CURVED = ("gaussian", "gaussian2", "bell", "sigmoid")
ALL = LINEAR + CURVED + ("piecewise_linear",)


def _universes(rng, fis, n_out=None):
    u = {}
    for v in fis.inputs:
        u[v.name] = np.linspace(v.low, v.high, int(rng.integers(101, 402)))
    for v in fis.outputs:
        n = n_out or int(rng.integers(101, 402))
        u[v.name] = np.linspace(v.low, v.high, n)
    return u


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("defuzz", ["centroid", "bisector", "mom", "som", "lom"])
def test_skfuzzy_mode_matches_skfuzzy(seed, defuzz):
    rng = np.random.default_rng(1000 * seed + len(defuzz))
    kinds = (LINEAR, ALL, CURVED)[seed % 3]
    ops = {}
    if seed % 4 == 1:
        ops["and_method"] = "prod"
    if seed % 4 == 2:
        ops["or_method"] = "probor"
    if seed % 5 == 3:
        ops["aggregation"] = "probor"
    base = random_fis(
        rng, kinds, kinds, n_in=2 + seed % 2, n_rules=7, defuzzifier=defuzz, no_fire="raise", **ops
    )
    universes = _universes(rng, base)
    ours = base.replace(mode="skfuzzy", universes=universes)
    sim = skfuzzy_twin(base, universes)
    compared = 0
    for _ in range(25):
        x = [rng.uniform(v.low - 0.2, v.high + 0.2) for v in base.inputs]
        try:
            ref = sk_eval(sim, base, x)
        except SkEmpty:
            with pytest.raises(NoFireError):
                ours.evaluate(*x)
            continue
        if defuzz in ("mom", "som", "lom") and not np.isfinite(ref):
            continue
        got = ours.evaluate(*x)
        assert abs(got - ref) <= 1e-9 * max(1.0, abs(ref)), (x, got, ref)
        compared += 1
    assert compared >= 10


@pytest.mark.parametrize("seed", range(6))
def test_exact_centroid_matches_fine_skfuzzy(seed):
    rng = np.random.default_rng(77 + seed)
    kinds = LINEAR if seed < 3 else ALL
    fis = random_fis(rng, kinds, kinds, n_rules=6, no_fire="raise")
    universes = _universes(rng, fis, n_out=100_001)
    for v in fis.inputs:  # inputs on a fine grid too, so only the output is discretised
        universes[v.name] = np.linspace(v.low, v.high, 20001)
    sim = skfuzzy_twin(fis, universes)
    compared = 0
    for _ in range(6):
        x = [rng.uniform(v.low, v.high) for v in fis.inputs]
        try:
            ref = sk_eval(sim, fis, x)
        except SkEmpty:
            continue
        # scikit-fuzzy samples the output (and interpolates the inputs on their fine
        # grids); the exact result must agree within its discretisation error
        got = fis.evaluate(*x)
        assert abs(got - ref) <= 1e-6, (x, got, ref)
        compared += 1
    assert compared >= 3


def test_paper_fis_matches_skfuzzy_fine():
    fis = paper_fis()
    universes = {
        "s": np.linspace(-1, 1, 2001),
        "sdot": np.linspace(-1, 1, 2001),
        "k_fuzz": np.linspace(0, 1, 100_001),
    }
    sim = skfuzzy_twin(fis, universes)
    rng = np.random.default_rng(5)
    xs = rng.uniform(-1, 1, (30, 2))
    ref = np.array([sk_eval(sim, fis, x) for x in xs])
    got = fis.evaluate(xs[:, 0], xs[:, 1])
    # input terms of the paper have vertices on the 2001-point grid, so the only
    # difference is the output discretisation
    assert np.max(np.abs(got - ref)) <= 1e-6
