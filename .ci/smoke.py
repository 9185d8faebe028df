"""Smoke check of an installed uvms, run by .ci/run in the venv that installed the wheel.

It proves that the wheel carries its package data and that nothing depends on the
source tree: it must run from a folder outside the clone, with the wheel's
``uvms`` imported (not ``src/uvms``).  Usage::

    python smoke.py SOURCE_TREE OUT_DIR
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from importlib import resources
from pathlib import Path


def main() -> int:
    source, out = Path(sys.argv[1]).resolve(), Path(sys.argv[2]).resolve()
    import uvms
    from uvms.fuzzy import load_fis
    from uvms.scenarios import available, load

    where = Path(uvms.__file__).resolve()
    if source / "src" in where.parents or Path.cwd().resolve() in where.parents:
        sys.exit(f"smoke: uvms imported from {where}, not from the wheel's site-packages")
    package = resources.files("uvms")
    if not package.joinpath("py.typed").is_file():
        sys.exit("smoke: the wheel has no py.typed")
    names = available()
    shipped = sorted(p.name for p in (source / "src/uvms/scenarios/data").glob("*.toml"))
    if sorted(f"{n}.toml" for n in names) != shipped:
        sys.exit(f"smoke: scenarios in the wheel {names} differ from the source tree's {shipped}")
    for name in names:
        load(name)
    fis_files = sorted(
        p.name for p in package.joinpath("fuzzy", "data").iterdir() if p.name.endswith((".fis", ".fll"))
    )
    data = source / "src/uvms/fuzzy/data"
    expected = sorted(p.name for p in data.iterdir() if p.suffix in (".fis", ".fll"))
    if fis_files != expected:
        sys.exit(f"smoke: FIS files in the wheel {fis_files} differ from the source tree's {expected}")
    for name in fis_files:
        with resources.as_file(package.joinpath("fuzzy", "data", name)) as path:
            fis = load_fis(path)
            y = fis.evaluate(*(0.5 * (v.low + v.high) for v in fis.inputs))
            if not fis.outputs[0].low <= float(y) <= fis.outputs[0].high:
                sys.exit(f"smoke: {name} evaluates outside its output range: {y}")
    print(f"smoke: uvms {uvms.__version__} from {where.parent}")
    print(f"smoke: {len(names)} scenarios and {len(fis_files)} FIS files load")

    def cli(*args: str, env: dict[str, str] | None = None) -> None:
        print("smoke: uvms", " ".join(args), flush=True)
        # the console script of the venv that runs this check (its bin/ need not be on PATH)
        subprocess.run([str(Path(sys.executable).with_name("uvms")), *args], check=True, env=env)

    # Once from an empty cache: the wheel alone derives the model (SymPy), generates and
    # compiles its kernels, the FIS kernel and the loop; nothing made by the source tree.
    with tempfile.TemporaryDirectory() as empty:
        fresh = ["run", "paper-fig10-calibrated", "--set", "duration=0.2", "--out", str(out / "fresh")]
        cli(*fresh, "--no-progress", env=dict(os.environ, UVMS_CACHE_DIR=empty))
        if not (out / "fresh" / "metrics.json").is_file():
            sys.exit("smoke: uvms run from an empty cache wrote no metrics.json")
    cli("run", "paper-fig10-calibrated", "--out", str(out / "fig10"), "--no-progress")
    for f in ("timeseries.csv", "metrics.json", "scenario.toml"):
        if not (out / "fig10" / f).is_file():
            sys.exit(f"smoke: uvms run wrote no {f}")
    cli("reproduce", "--out", str(out / "reproduce"), "--no-progress")
    for f in ("report.md", "report.html"):
        if not (out / "reproduce" / f).is_file():
            sys.exit(f"smoke: uvms reproduce wrote no {f}")
    print("smoke: passed")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
