"""Benchmark of the compiled sampled-data loop (prints measured figures; asserts nothing).

1. ``paper-fig10`` and ``paper-fig10-calibrated`` (10 s at L = 1 ms) after warm-up:
   loop time (``Result.elapsed``), whole ``uvms.run`` call, real-time factor.
2. The same calibrated loop written straightforwardly in NumPy/SciPy (Python loop,
   ``Model.forward_dynamics``, ``FIS.evaluate``), timed in the same process; the
   ratio and the largest state difference between the two are printed.
3. A fresh process: ``python -c "import uvms; uvms.run('paper-fig10')"`` wall time
   (compiled code reused from the caches).
4. ``bluerov2-alpha5-station`` (BlueROV2 Heavy + Reach Alpha 5, 10 DOF on the numeric
   kernel) at L = 1 ms with one RK4 step per period: real-time factor, target >= 60x.
5. The ocean (issue 15): ``paper-fig11-ocean`` without and with its environment, side by
   side (target <= 3x), in exact mode, and in waves only; ``paper-8dof-helix`` without and
   with the ocean (``paper-8dof-helix-ocean``, target >= 100x real time).

Run: ``python benchmarks/bench_sim.py [--numpy-seconds S]`` (S: simulated seconds of
the NumPy version, default 1; its time is scaled to 10 s).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time

import numpy as np

import uvms
import uvms.scenarios
from uvms.fuzzy import paper_fis
from uvms.model import paper_4dof
from uvms.sim import reference_rows


def best_of(fn, repeat: int = 7) -> tuple[float, float, object]:
    """Minimum and median of ``repeat`` timings of ``fn()`` (returns the last result)."""
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), statistics.median(times), out


def numpy_loop(duration: float) -> tuple[float, np.ndarray]:
    """paper-fig10-calibrated written plainly: Python loop, NumPy arrays, FIS.evaluate."""
    sc = uvms.scenarios.load("paper-fig10-calibrated").to_dict()
    c, tn = sc["controller"], sc["controller"]["tuner"]
    model = paper_4dof()
    fis = paper_fis()
    n, L, sub = model.n, c["L"], sc["sim"]["substeps"]
    Mbar = np.diag(c["M_bar"])
    kD = np.full(n, c["k_D"])
    kP = np.full(n, c["k_P"])
    lam, phi = np.full(n, c["lambda1"]), np.full(n, c["phi"])
    N1, N2 = np.asarray(c["N1"]), np.asarray(c["N2"])
    ref = reference_rows(sc["reference"], model.names)

    def reference(t):
        a, w, ph, b, T = ref[:, 1], ref[:, 2], ref[:, 3], ref[:, 4], ref[:, 5]
        ex = np.where(T > 0, np.exp(-t / np.where(T > 0, T, 1.0)), 0.0)
        Ts = np.where(T > 0, T, 1.0)
        qr = ref[:, 0] + a * np.sin(w * t + ph) + np.where(T > 0, b * (1 - ex), 0.0)
        qdr = a * w * np.cos(w * t + ph) + np.where(T > 0, b / Ts * ex, 0.0)
        qddr = -a * w * w * np.sin(w * t + ph) - np.where(T > 0, b / Ts**2 * ex, 0.0)
        return qr, qdr, qddr

    def f(t, y, tau):
        return np.concatenate([y[n:], model.forward_dynamics(y[:n], y[n:], tau, t)])

    steps = int(round(duration / L))
    y = np.zeros(2 * n)
    q1 = q2 = tau_prev = None
    integ_c, integ_t, s_prev = np.zeros(n), np.zeros(n), np.zeros(n)
    h = L / sub
    for k in range(steps + 1):
        t = k * L
        q, qd = y[:n], y[n:]
        qr, qdr, qddr = reference(t)
        e, ed = qr - q, qdr - qd
        # fuzzy tuner (its own ∫e and ṡ, as uvms.control.tuner)
        integ_t += e * L
        s_t = ed + lam * e + lam**2 / 2 * integ_t
        sdot = (s_t - s_prev) / L if k > 0 else np.zeros(n)
        s_prev = s_t
        kf = np.array(
            [
                fis.evaluate(
                    float(np.clip(a / tn["s_scale"], -1, 1)), float(np.clip(b / tn["sdot_scale"], -1, 1))
                )
                for a, b in zip(s_t, sdot, strict=True)
            ]
        )
        # Eq. 31
        H = tau_prev - Mbar @ ((q - 2 * q1 + q2) / L**2) if k >= 2 else np.zeros(n)
        tau = H + Mbar @ (qddr + kD * ed + kP * e)
        integ_c += e * L
        s = ed + lam * e + lam**2 / 2 * integ_c
        tau = tau + N1 * kf * np.clip(s / phi, -1, 1) + N2 * kf * s
        q2, q1, tau_prev = q1, q.copy(), tau
        if k == steps:
            break
        for m in range(sub):
            ts = t + m * h
            k1 = f(ts, y, tau)
            k2 = f(ts + h / 2, y + h / 2 * k1, tau)
            k3 = f(ts + h / 2, y + h / 2 * k2, tau)
            k4 = f(ts + h, y + h * k3, tau)
            y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return steps, y


def _loop_times(scenario, repeat: int = 7) -> tuple[float, float, object]:
    """Best and median ``Result.elapsed`` of ``repeat`` runs after a warm-up (and the last run)."""
    uvms.run(scenario)  # warm-up: compile or load from cache
    runs = [uvms.run(scenario) for _ in range(repeat)]
    times = [r.elapsed for r in runs]
    return min(times), statistics.median(times), runs[-1]


def ocean_benchmarks() -> None:
    """Issue 15: the Fig. 11 study without and with its environment, side by side in one run
    (target <= 3x), the exact evaluation's cost, and the 8-DOF helix in the ocean (target
    >= 100x real time)."""
    calm = uvms.scenarios.load("paper-fig11-ocean").to_dict()
    for table in ("current", "waves", "morison", "actuators", "sensors"):
        calm.pop(table)
    exact = uvms.scenarios.load("paper-fig11-ocean").to_dict()
    exact["waves"]["evaluation"] = "exact"
    rows = [
        ("paper-fig11-ocean without its environment", calm),
        ("paper-fig11-ocean (64 components, current, thrusters, sensors)", "paper-fig11-ocean"),
        ("paper-fig11-ocean, exact evaluation", exact),
        ("paper-fig11-waves (waves only)", "paper-fig11-waves"),
    ]
    base = None
    for label, scenario in rows:
        tmin, tmed, res = _loop_times(scenario, repeat=7 if "exact" not in label else 2)
        base = tmin if base is None else base
        print(
            f"{label:62s} {res.t.shape[0] - 1:6d} steps: loop {tmin * 1e3:7.2f} ms "
            f"(median {tmed * 1e3:.2f}); {tmin / base:5.2f}x the study without its environment"
            + ("" if "(64" not in label else f" (target 3x: {'meets' if tmin / base <= 3.0 else 'MISSES'})")
        )
    for name in ("paper-8dof-helix", "paper-8dof-helix-ocean"):
        tmin, tmed, res = _loop_times(name, repeat=5)
        rt = res.t[-1] / tmin
        target = "" if name == "paper-8dof-helix" else f" (target 100x: {'meets' if rt >= 100 else 'MISSES'})"
        print(
            f"{name:62s} {res.t.shape[0] - 1:6d} steps: loop {tmin * 1e3:7.2f} ms (median {tmed * 1e3:.2f}); "
            f"real-time factor {rt:.0f}x{target}"
        )


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--numpy-seconds", type=float, default=1.0)
    args = ap.parse_args()
    print(f"numba {__import__('numba').__version__}, numpy {np.__version__}, python {sys.version.split()[0]}")

    for name, ov in (
        ("paper-fig10", {}),
        ("paper-fig10-calibrated", {}),
        ("paper-fig10-calibrated", {"controller.tuner.surface": "table"}),
    ):
        uvms.run(name, ov)  # warm-up: compile or load from cache
        tmin, tmed, res = best_of(lambda name=name, ov=ov: uvms.run(name, ov))
        loops = [uvms.run(name, ov).elapsed for _ in range(7)]
        steps = res.t.shape[0] - 1
        simulated = res.t[-1]
        label = name + (" (FIS surface table)" if ov else "")
        print(
            f"{label:40s} {steps:6d} steps ({simulated:.3f} s simulated, "
            f"{'diverged' if res.diverged else 'completed'}): loop {min(loops) * 1e3:7.2f} ms "
            f"(median {statistics.median(loops) * 1e3:.2f}), uvms.run {tmin * 1e3:7.2f} ms "
            f"(median {tmed * 1e3:.2f}); real-time factor {simulated / min(loops):.0f}x"
        )

    # Issue 14: BlueROV2 Heavy + Alpha 5 (10 DOF, numeric kernel) at L = 1 ms, one RK4 step
    ov = {"controller.L": 0.001, "sim.substeps": 1}
    uvms.run("bluerov2-alpha5-station", ov)
    loops = [uvms.run("bluerov2-alpha5-station", ov) for _ in range(5)]
    best = min(loops, key=lambda r: r.elapsed)
    print(
        f"{'bluerov2-alpha5-station (10 DOF, L = 1 ms, 1 RK4 step)':40s} {best.t.shape[0] - 1:6d} steps "
        f"({best.t[-1]:.3f} s simulated, {'diverged' if best.diverged else 'completed'}): loop "
        f"{best.elapsed * 1e3:7.2f} ms (median {statistics.median(r.elapsed for r in loops) * 1e3:.2f}); "
        f"real-time factor {best.t[-1] / best.elapsed:.0f}x (target 60x: "
        f"{'meets' if best.t[-1] / best.elapsed >= 60 else 'MISSES'})"
    )

    ocean_benchmarks()

    compiled_exact = uvms.run("paper-fig10-calibrated", {"controller.tuner.surface": "exact"})
    compiled_table = uvms.run("paper-fig10-calibrated", {"controller.tuner.surface": "table"})
    t0 = time.perf_counter()
    steps, y = numpy_loop(args.numpy_seconds)
    t_np = time.perf_counter() - t0
    t_np10 = t_np * (10000 / steps)
    k = steps
    diff = float(np.max(np.abs(compiled_exact.q[k] - y[:4])))
    print(
        f"NumPy/SciPy loop: {steps} steps in {t_np:.2f} s "
        f"(-> {t_np10:.2f} s for 10 000 steps); state difference to the compiled loop "
        f"(exact FIS) at t = {k * 0.001:.3f} s: {diff:.2e}"
    )
    for label, res in (("table FIS", compiled_table), ("exact FIS", compiled_exact)):
        print(f"speed-up of the compiled loop ({label}): {t_np10 / res.elapsed:.0f}x")

    cmd = [sys.executable, "-c", "import uvms; uvms.run('paper-fig10')"]
    walls = []
    for _ in range(3):
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True)
        walls.append(time.perf_counter() - t0)
    print(
        f"fresh process `import uvms; uvms.run('paper-fig10')`: "
        f"min {min(walls):.2f} s, median {statistics.median(walls):.2f} s"
    )


if __name__ == "__main__":
    main()
