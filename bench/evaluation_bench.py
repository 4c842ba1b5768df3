"""CPU time of one full design evaluation on the coupled damper + rig model, per procedure.

One evaluation (of the paper's case-2 design) is the six force–velocity tests, the 26 s NVH run and the three stress
tests (issue 3's target: under 1 s warm, on one core). The first evaluation runs in a
fresh process right after compiling (the compile is reported apart); "repeated" runs it
again in the same process. Also: how a shorter NVH record trades PSD accuracy (dB against the
26 s record) and a looser NVH tolerance (dB against rtol 1e-6) for time. Run: ``python bench/evaluation_bench.py``.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import acausal  # noqa: E402
from acausal import run_procedure  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
ASSEMBLY = ROOT / "assemblies" / "monotube_on_rig.yaml"
DESIGN = ROOT / "catalogs" / "paper_case2.yaml"  # the paper's case 2, decoded from Table 6


def _cpu(function):
    started = time.process_time()
    value = function()
    return time.process_time() - started, value


def main() -> None:
    with tempfile.TemporaryDirectory() as folder:
        os.environ["ACAUSAL_CACHE_DIR"] = folder
        compile_seconds, model = _cpu(lambda: acausal.load(ASSEMBLY).compile())
        rows = []
        for label in ("first after compiling", "repeated"):
            fv, _ = _cpu(lambda: run_procedure(model, "fv", design=DESIGN))
            nvh, reference = _cpu(lambda: run_procedure(model, "nvh", design=DESIGN))
            stress, _ = _cpu(lambda: run_procedure(model, "stress", design=DESIGN))
            rows.append((label, fv, nvh, stress))
        print(
            f"compile (cold model cache, integrator already compiled): {compile_seconds:.2f} s CPU"
        )
        print(
            "| evaluation | fv (6 velocities) [s] | nvh (26 s) [s] | stress (3 velocities) [s] | total [s] |"
        )
        print("|---|---:|---:|---:|---:|")
        for label, fv, nvh, stress in rows:
            print(f"| {label} | {fv:.2f} | {nvh:.2f} | {stress:.2f} | {fv + nvh + stress:.2f} |")
        print()
        print("| NVH record [s] | CPU [s] | max |ΔdB| vs 26 s | mean |ΔdB| |")
        print("|---:|---:|---:|---:|")
        full = np.array(reference["psd_dB"])
        for duration in (26.0, 13.0, 8.0, 5.0, 3.0):
            seconds, table = _cpu(
                lambda d=duration: run_procedure(model, "nvh", design=DESIGN, duration=d)
            )
            difference = np.abs(np.array(table["psd_dB"]) - full)
            print(
                f"| {duration:g} | {seconds:.2f} | {difference.max():.2f} | {difference.mean():.2f} |"
            )
        print()
        print("| NVH rtol (26 s) | CPU [s] | max |ΔdB| vs rtol 1e-6 | mean |ΔdB| |")
        print("|---:|---:|---:|---:|")
        tight = None
        for rtol in (1e-6, 1e-5, 1e-4):
            seconds, table = _cpu(lambda r=rtol: run_procedure(model, "nvh", design=DESIGN, rtol=r))
            levels = np.array(table["psd_dB"])
            tight = levels if tight is None else tight
            difference = np.abs(levels - tight)
            print(
                f"| {rtol:g} | {seconds:.2f} | {difference.max():.3f} | {difference.mean():.3f} |"
            )


if __name__ == "__main__":
    main()
