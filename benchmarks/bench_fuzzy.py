"""Benchmark of the fuzzy engine on the paper's FIS (prints measured figures).

Run: ``python benchmarks/bench_fuzzy.py [--n 1000000] [--sk 200]``.

- compiled: ``kern.fn(kern.data, x)`` called from a Numba loop (how the simulator
  calls it), per evaluation, best of several repeats;
- scikit-fuzzy: ``ControlSystemSimulation.compute`` on the same system (its
  universes: 201 points per input, 101 for the output; cache disabled, as inputs
  never repeat in a control loop), mean per call, in the same process;
- batch: ``fis.evaluate(s_array, sdot_array)`` from Python, evaluations per second.

Targets (issue 3): compiled <= 0.2 us, >= 10 000x scikit-fuzzy, batch >= 5 million/s.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "fuzzy"))

from uvms.fuzzy import paper_fis  # noqa: E402


@numba.njit(cache=True)
def compiled_loop(fn, data, xs):
    s = 0.0
    for i in range(xs.shape[0]):
        s += fn(data, xs[i])
    return s


def best_of(f, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1_000_000, help="evaluations per compiled/batch repeat")
    ap.add_argument("--sk", type=int, default=200, help="scikit-fuzzy compute() calls")
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()

    fis = paper_fis()
    kern = fis.compile()
    rng = np.random.default_rng(0)
    xs = rng.uniform(-1, 1, (args.n, 2))
    compiled_loop(kern.fn, kern.data, xs[:100])  # compile / load from cache
    t_comp = best_of(lambda: compiled_loop(kern.fn, kern.data, xs), args.repeats) / args.n

    from fuzzy_helpers import sk_eval, skfuzzy_twin

    universes = {"s": np.linspace(-1, 1, 201), "sdot": np.linspace(-1, 1, 201), "k_fuzz": np.linspace(0, 1, 101)}
    sim = skfuzzy_twin(fis, universes)
    pts = rng.uniform(-1, 1, (args.sk, 2))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sk_eval(sim, fis, pts[0])
        t0 = time.perf_counter()
        ref = [sk_eval(sim, fis, p) for p in pts]
        t_sk = (time.perf_counter() - t0) / args.sk
    err = float(np.max(np.abs(np.array(ref) - fis.evaluate(pts[:, 0], pts[:, 1]))))

    s, sd = xs[:, 0].copy(), xs[:, 1].copy()
    fis.evaluate(s[:100], sd[:100])
    t_batch = best_of(lambda: fis.evaluate(s, sd), args.repeats)

    print(f"numba {numba.__version__}, numpy {np.__version__}, n = {args.n}")
    print(f"compiled (paper FIS, exact centroid): {t_comp * 1e6:.4f} us per evaluation  (target <= 0.2 us)")
    print(f"scikit-fuzzy compute():               {t_sk * 1e6:.1f} us per evaluation  "
          f"(|difference| <= {err:.2e} on its 101-point output universe)")
    print(f"ratio scikit-fuzzy / compiled:        {t_sk / t_comp:,.0f}x  (target >= 10,000x)")
    print(f"batch fis.evaluate from Python:       {args.n / t_batch / 1e6:.2f} million evaluations/s  (target >= 5)")


if __name__ == "__main__":
    main()
