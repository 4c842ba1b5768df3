"""The 50-chamber ladder: generated code against the hand-written baseline and scipy LSODA.

All three are measured in one run on identical terms (same equations, same sample grid,
same tolerances, the same compiled integrator for generated and hand-written code):
a work–precision table over rtol 1e-3 … 1e-7 with the achieved error against a Radau
reference at rtol 1e-10 (``bench/ladder_common.py``), and the ratios the targets are
stated in: generated / hand-written time (target <= 1.3) and LSODA / generated time
(target >= 30) at equal achieved error.

Run: ``python bench/ladder_generated.py [--repeats 5]``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import acausal  # noqa: E402
from acausal.simulate import integrator  # noqa: E402
from acausal.simulate.initialise import initial_state  # noqa: E402
from bench import ladder_common as common  # noqa: E402
from bench import ladder_handwritten as handwritten  # noqa: E402
from bench.models import ladder, write  # noqa: E402


class GeneratedLadder:
    """The compiled ladder with everything the integrator needs, prepared once."""

    def __init__(self, folder: Path):
        started = time.perf_counter()
        self.model = acausal.load(write(ladder(common.CHAMBERS), folder, "ladder")).compile()
        self.compile_seconds = time.perf_counter() - started
        model = self.model
        self.p = model.parameter_vector()
        self.tab = model.input_tables(None, common.START_TIME, common.END_TIME)
        self.mode, self.x0, self.work, _ = initial_state(model, self.p, self.tab, common.START_TIME)
        self.output_index = np.array(
            [model.metadata["outputs"][f"p{i}"] for i in range(1, common.CHAMBERS + 1)],
            dtype=np.int64,
        )
        module = model.module
        self.functions = (module.rhs, module.jac, module.observe, module.select_mode)

    def run(self, method, rtol, t_eval):
        out, stats = integrator.run_integrator(
            self.functions,
            method,
            t_eval,
            self.x0,
            mode0=self.mode,
            p=self.p,
            tab=self.tab,
            work=self.work.copy(),
            rtol=rtol,
            atol=np.full(self.x0.size, common.absolute_tolerance(rtol)),
            output_index=self.output_index,
            state_map=self.model.state_map,
            n_values=len(self.model.metadata["values"]),
        )
        if stats[0] != integrator.SUCCESS:
            raise RuntimeError(f"generated ladder failed at rtol {rtol}: status {stats[0]}")
        return out, stats


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--method", type=int, default=integrator.DEFAULT_METHOD)
    arguments = parser.parse_args(argv)
    method = arguments.method
    with tempfile.TemporaryDirectory() as folder:
        generated = GeneratedLadder(Path(folder))
        error_times = common.output_times(common.ERROR_RATE)
        timed_times = common.output_times(common.OUTPUT_RATE)
        reference = common.reference_solution(error_times)
        handwritten.run(method, 1e-3, error_times)  # load or compile outside the timings
        generated.run(method, 1e-3, error_times)
        rows = []
        for rtol in common.RELATIVE_TOLERANCES:
            row = {"rtol": rtol}
            for name, runner in (("hand", handwritten.run), ("generated", generated.run)):
                pressures, stats = runner(method, rtol, error_times)
                row[f"{name}_ms"] = 1e3 * common.median_time(
                    lambda runner=runner, rtol=rtol: runner(method, rtol, timed_times),
                    arguments.repeats,
                )
                row[f"{name}_error"] = common.ladder_error(pressures, reference)
                row[f"{name}_steps"] = int(stats[4])
            pressures, _ = common.run_lsoda(rtol, error_times)
            row["lsoda_ms"] = 1e3 * common.median_time(
                lambda rtol=rtol: common.run_lsoda(rtol, timed_times),
                max(2, arguments.repeats // 2),
            )
            row["lsoda_error"] = common.ladder_error(pressures, reference)
            row["generated_over_hand"] = row["generated_ms"] / row["hand_ms"]
            rows.append(row)
        # At equal achieved error: the cheapest generated run at least as accurate as LSODA.
        for row in rows:
            good = [r["generated_ms"] for r in rows if r["generated_error"] <= row["lsoda_error"]]
            if good:
                row["lsoda_over_generated"] = row["lsoda_ms"] / min(good)
    print(
        f"50-chamber ladder, {common.END_TIME:g} s, {integrator.METHOD_NAMES[method]}, output "
        f"{common.OUTPUT_RATE:g} Hz, atol = rtol * {common.ATOL_SCALE:g} Pa; generated model "
        f"compiled or loaded in {generated.compile_seconds:.2f} s"
    )
    columns = (
        ("rtol", "rtol", ".0e"),
        ("hand_ms", "hand [ms]", ".2f"),
        ("hand_error", "hand error", ".1e"),
        ("generated_ms", "generated [ms]", ".2f"),
        ("generated_error", "generated error", ".1e"),
        ("generated_steps", "steps", "d"),
        ("lsoda_ms", "LSODA [ms]", ".1f"),
        ("lsoda_error", "LSODA error", ".1e"),
        ("generated_over_hand", "generated/hand", ".2f"),
        ("lsoda_over_generated", "LSODA/generated at equal error", ".0f"),
    )
    print(common.format_table(rows, columns))


if __name__ == "__main__":
    main()
