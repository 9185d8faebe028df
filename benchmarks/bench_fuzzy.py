"""Benchmark of the fuzzy engine on the paper's FIS (prints measured figures).

Run: ``python benchmarks/bench_fuzzy.py [--n 1000000] [--sk 200]``.

- compiled: ``kern.fn(kern.data, x)`` called from a Numba loop (how the simulator
  calls it), per evaluation, best of several repeats (``kern.fn`` is the code
  generated for the paper FIS by ``uvms.fuzzy._codegen``; its module is printed);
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


def best_of(f, repeats: int, clock=time.perf_counter) -> float:
    best = np.inf
    for _ in range(repeats):
        t0 = clock()
        f()
        best = min(best, clock() - t0)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1_000_000, help="evaluations per compiled/batch repeat")
    ap.add_argument("--sk", type=int, default=200, help="scikit-fuzzy compute() calls")
    ap.add_argument("--repeats", type=int, default=15, help="best of this many repeats")
    args = ap.parse_args()

    fis = paper_fis()
    kern = fis.compile()
    rng = np.random.default_rng(0)
    xs = rng.uniform(-1, 1, (args.n, 2))
    compiled_loop(kern.fn, kern.data, xs[:100])  # compile / load from cache
    t_comp = best_of(lambda: compiled_loop(kern.fn, kern.data, xs), args.repeats) / args.n
    # CPU time of this process: on a shared, oversubscribed machine wall time also
    # counts the time other processes hold the core
    t_comp_cpu = (
        best_of(lambda: compiled_loop(kern.fn, kern.data, xs), args.repeats, time.process_time) / args.n
    )

    from fuzzy_helpers import sk_eval, skfuzzy_twin

    universes = {
        "s": np.linspace(-1, 1, 201),
        "sdot": np.linspace(-1, 1, 201),
        "k_fuzz": np.linspace(0, 1, 101),
    }
    sim = skfuzzy_twin(fis, universes)
    pts = rng.uniform(-1, 1, (args.sk, 2))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sk_eval(sim, fis, pts[0])
        t0 = time.perf_counter()
        c0 = time.process_time()
        ref = [sk_eval(sim, fis, p) for p in pts]
        t_sk = (time.perf_counter() - t0) / args.sk
        t_sk_cpu = (time.process_time() - c0) / args.sk
    err = float(np.max(np.abs(np.array(ref) - fis.evaluate(pts[:, 0], pts[:, 1]))))

    s, sd = xs[:, 0].copy(), xs[:, 1].copy()
    fis.evaluate(s[:100], sd[:100])
    t_batch = best_of(lambda: fis.evaluate(s, sd), args.repeats)
    t_batch_cpu = best_of(lambda: fis.evaluate(s, sd), args.repeats, time.process_time)
    import os

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")

    print(
        f"numba {numba.__version__}, numpy {np.__version__}, n = {args.n}, load average {load:.2f}, "
        f"{os.cpu_count()} CPUs"
    )
    print(f"kern.fn: {kern.fn.py_func.__module__}.{kern.fn.py_func.__name__}")
    print("                                      wall clock          process CPU time")
    print(
        f"compiled (paper FIS, exact centroid): {t_comp * 1e6:8.4f} us/eval      "
        f"{t_comp_cpu * 1e6:8.4f} us/eval"
        "   (target <= 0.2 us)"
    )
    print(
        f"scikit-fuzzy compute():               {t_sk * 1e6:8.1f} us/eval      {t_sk_cpu * 1e6:8.1f} us/eval"
        f"   (|difference| <= {err:.2e}: its 101-point output universe)"
    )
    print(
        f"ratio scikit-fuzzy / compiled:        {t_sk / t_comp:8,.0f}x             "
        f"{t_sk_cpu / t_comp_cpu:8,.0f}x"
        "   (target >= 10,000x)"
    )
    print(
        f"batch fis.evaluate from Python:       {args.n / t_batch / 1e6:8.2f} M evals/s   "
        f"{args.n / t_batch_cpu / 1e6:8.2f} M evals/s   (target >= 5 million/s)"
    )


if __name__ == "__main__":
    main()
