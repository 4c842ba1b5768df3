"""``acausal simulate ASSEMBLY --procedure fv|nvh|stress``: run a procedure, write its files.

Writes ``DIR/NAME.json``, its figures (PNG) and, for ``fv``, ``DIR/fv.csv`` (the
``velocity,direction,force`` table, readable back as a measurement set). With
``--json`` stdout holds the procedure's dict alone. Parameters come from
``--design``, then ``--set-file``, then ``--set`` (later wins); ``--band FILE``
draws a force–velocity target band on the fv figure.
"""

from __future__ import annotations

import json
from pathlib import Path


def run_procedure_command(arguments) -> int:
    """Run ``arguments.procedure`` on ``arguments.assembly``; returns the exit status."""
    from acausal import load
    from acausal.cli import _parameters, write_or_fall_back
    from acausal.compile.cache import write_atomically
    from acausal.files import prepare_output_folder
    from acausal.procedures import plots, run_procedure

    if arguments.procedure == "nvh" and arguments.duration is not None:
        from acausal.procedures.nvh import check_record

        check_record(arguments.duration)  # before the compile, which may take a minute
    folder = prepare_output_folder(arguments.out)
    model = load(arguments.assembly).compile()
    parameters = _parameters(arguments, model)
    options = {}
    if arguments.velocities is not None:
        options["velocities"] = tuple(arguments.velocities)
    if arguments.duration is not None:
        options["duration"] = arguments.duration
    if arguments.procedure == "fv":
        from acausal.design import load_force_velocity_band
        from acausal.procedures.force_velocity import force_velocity, write_force_velocity_csv

        # Read the band before the runs, so a bad band file fails at once.
        band = load_force_velocity_band(arguments.band) if arguments.band else None
        result = force_velocity(model, parameters, **options)
        table = result.to_json()

        def write_figures(folder: Path) -> list[Path]:
            plots.plot_force_velocity(
                table, folder / "fv.png", tolerance=arguments.tolerance_band, band=band
            )
            plots.plot_force_displacement(result.loops, folder / "fv_loops.png")
            write_force_velocity_csv(table, folder / "fv.csv")
            return [folder / "fv.png", folder / "fv_loops.png", folder / "fv.csv"]

    else:
        table = run_procedure(model, arguments.procedure, parameters=parameters, **options)
        figure = {"nvh": plots.plot_psd, "stress": plots.plot_stress}.get(arguments.procedure)

        def write_figures(folder: Path) -> list[Path]:
            if figure is None:
                return []
            figure(table, folder / f"{arguments.procedure}.png")
            return [folder / f"{arguments.procedure}.png"]

    def write(folder: Path) -> list[Path]:
        table_path = folder / f"{arguments.procedure}.json"
        # The table first: it is the result, the figures only show it.
        write_atomically(table_path, json.dumps(table, indent=1) + "\n")
        return [table_path, *write_figures(folder)]

    written = write_or_fall_back(folder, write, arguments.procedure)
    if arguments.json:
        print(json.dumps(table))
    else:
        print("wrote " + ", ".join(str(p) for p in written))
    return 0
