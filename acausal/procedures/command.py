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
    from acausal.cli import _parameters
    from acausal.procedures import plots, run_procedure

    model = load(arguments.assembly).compile()
    parameters = _parameters(arguments, model)
    options = {}
    if arguments.velocities:
        options["velocities"] = tuple(arguments.velocities)
    if arguments.duration:
        options["duration"] = arguments.duration
    folder = Path(arguments.out)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    if arguments.procedure == "fv":
        from acausal.design import load_force_velocity_band
        from acausal.procedures.force_velocity import force_velocity, write_force_velocity_csv

        # Read the band before the runs, so a bad band file fails at once.
        band = load_force_velocity_band(arguments.band) if arguments.band else None
        result = force_velocity(model, parameters, **options)
        table = result.to_json()
        plots.plot_force_velocity(
            table, folder / "fv.png", tolerance=arguments.tolerance_band, band=band
        )
        plots.plot_force_displacement(result.loops, folder / "fv_loops.png")
        write_force_velocity_csv(table, folder / "fv.csv")
        written += [folder / "fv.png", folder / "fv_loops.png", folder / "fv.csv"]
    else:
        table = run_procedure(model, arguments.procedure, parameters=parameters, **options)
        figure = {"nvh": plots.plot_psd, "stress": plots.plot_stress}.get(arguments.procedure)
        if figure is not None:
            figure(table, folder / f"{arguments.procedure}.png")
            written.append(folder / f"{arguments.procedure}.png")
    from acausal.compile.cache import write_atomically

    table_path = folder / f"{arguments.procedure}.json"
    write_atomically(table_path, json.dumps(table, indent=1) + "\n")
    written.insert(0, table_path)
    if arguments.json:
        print(json.dumps(table))
    else:
        print("wrote " + ", ".join(str(p) for p in written))
    return 0
