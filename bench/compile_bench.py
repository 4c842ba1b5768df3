"""Cold and warm start, per compiler pass, for three models, each in a fresh process.

Cold: an empty ACAUSAL_CACHE_DIR (the integrator and kernels stay compiled, as they
are once per installation). Warm: the same cache again. Next to each, the cost of
``python -c "import numba, sympy"`` measured in the same run, the floor any
process that compiles pays. Run: ``python bench/compile_bench.py``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bench.models import ladder, mass_chain, write  # noqa: E402

REPOSITORY = Path(__file__).resolve().parent.parent

PROBE = r"""
import json, sys, time
start = time.perf_counter()
import acausal
model = acausal.load(sys.argv[1]).compile()
compiled = time.perf_counter()
result = model.simulate(1.0, rtol=1e-5)
finished = time.perf_counter()
print(json.dumps({
    "passes": model.metadata.get("load_seconds") if model.from_cache else model.metadata["compile_seconds"],
    "cached": model.from_cache,
    "load_and_compile": compiled - start,
    "first_simulation": finished - compiled,
    "total": finished - start,
    "sympy_imported": "sympy" in sys.modules,
    "equations": model.metadata["counts"]["equations"],
    "states": model.metadata["states"],
}))
"""


def _run(path: Path, cache: Path) -> dict:
    environment = dict(os.environ, ACAUSAL_CACHE_DIR=str(cache))
    started = time.perf_counter()
    output = subprocess.run(
        [sys.executable, "-c", PROBE, str(path)],
        env=environment,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    data = json.loads(output.strip().splitlines()[-1])
    data["process"] = time.perf_counter() - started
    return data


def _import_floor() -> float:
    started = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import numba, sympy"], check=True)
    return time.perf_counter() - started


def main() -> None:
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        models = {
            "pendulum": REPOSITORY / "assemblies" / "examples" / "pendulum.yaml",
            "chain20": write(mass_chain(20), folder, "chain20"),
            "ladder50": write(ladder(50), folder, "ladder50"),
        }
        # Compile the integrator and kernels once (per installation), outside the timings.
        _run(models["pendulum"], folder / "warmup")
        rows = []
        for name, path in models.items():
            cache = folder / f"cache_{name}"
            floor = _import_floor()
            cold = _run(path, cache)
            warm = _run(path, cache)
            rows.append((name, floor, cold, warm))

    print(
        "| model | equations | states | import numba+sympy [s] | cold process [s] | cold: passes [s] | warm process [s] | warm: sympy imported |"
    )
    print("|---|---:|---:|---:|---:|---|---:|---|")
    for name, floor, cold, warm in rows:
        passes = ", ".join(f"{k} {v:.2f}" for k, v in cold["passes"].items() if v >= 0.005)
        print(
            f"| {name} | {cold['equations']} | {cold['states']} | {floor:.2f} | {cold['process']:.2f} | {passes} "
            f"| {warm['process']:.2f} | {warm['sympy_imported']} |"
        )


if __name__ == "__main__":
    main()
