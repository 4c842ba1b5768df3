"""``acausal simulate ASSEMBLY``: simulate an assembly, or run a test procedure on it.

``--stop-time T`` simulates from 0 to ``T`` and writes ``results.csv`` and
``results.png`` to ``--out``; ``--input NAME=FILE.csv`` drives a declared input
from a table. ``--procedure fv|nvh|stress`` runs a procedure instead and writes
``DIR/NAME.json``, its figures (PNG) and, for ``fv``, ``DIR/fv.csv`` (the
``velocity,direction,force`` table, readable back as a measurement set); with
``--json`` stdout holds the procedure's dict alone. Parameters come from
``--design``, then ``--set-file``, then ``--set`` (later wins); ``--band FILE``
draws a force–velocity target band on the fv figure.
"""

from __future__ import annotations

import json
from pathlib import Path

import acausal
from acausal.cli.arguments import (
    fraction,
    input_files,
    input_tables,
    parameter_overrides,
    positive_number,
    write_or_fall_back,
)
from acausal.errors import InputDataError
from acausal.files import prepare_output_folder, write_atomically
from acausal.objectives.band import load_force_velocity_band
from acausal.procedures import plots, run_procedure
from acausal.procedures.force_velocity import force_velocity, write_force_velocity_csv
from acausal.simulate.plot import plot_outputs


def add_parser(commands) -> None:
    """Register the ``simulate`` subcommand on the ``acausal`` subparsers."""
    parser = commands.add_parser(
        "simulate", help="simulate an assembly and write results.csv and a plot"
    )
    parser.add_argument("assembly")
    parser.add_argument(
        "--stop-time", type=positive_number, help="end time [s] (not with --procedure)"
    )
    parser.add_argument(
        "--procedure", help="run a test procedure instead: fv, nvh, stress (or a registered one)"
    )
    parser.add_argument("--design", help="design file (decoded through its design space)")
    parser.add_argument(
        "--velocities",
        type=positive_number,
        nargs="+",
        help="target peak velocities [m/s] (fv, stress)",
    )
    parser.add_argument("--duration", type=positive_number, help="noise record length [s] (nvh)")
    parser.add_argument(
        "--tolerance-band", type=positive_number, help="± fraction shaded on the fv figure"
    )
    parser.add_argument(
        "--band", help="force-velocity band file drawn on the fv figure (e.g. paper_fv_band.yaml)"
    )
    parser.add_argument(
        "--set", action="append", default=[], metavar="PATH=VALUE", help="set a parameter (SI)"
    )
    parser.add_argument("--set-file", help="YAML mapping {parameter path: value in SI}")
    parser.add_argument(
        "--input",
        action="append",
        default=[],
        metavar="NAME=FILE.csv",
        help="drive a declared input from a CSV table: time [s] and a column NAME (SI)",
    )
    parser.add_argument(
        "--sample-rate", type=positive_number, default=1000.0, help="output samples per second"
    )
    parser.add_argument("--rtol", type=fraction, default=1e-6, help="relative tolerance")
    parser.add_argument("--out", default="out", help="output folder")
    parser.add_argument("--json", action="store_true")
    parser.set_defaults(handler=run)


def run(arguments) -> int:
    """Simulate ``arguments.assembly``, or run its ``--procedure``; returns the exit status."""
    if arguments.band and arguments.procedure != "fv":
        raise InputDataError(
            "--band is drawn on the force-velocity figure: use it with --procedure fv"
        )
    tables = input_files(arguments.input)
    if arguments.procedure:
        if tables:
            name = (
                "displacement_command" if "displacement_command" in tables else next(iter(tables))
            )
            raise InputDataError(
                f"--input {name}=... does not go with --procedure"
                + (
                    " (the procedure drives displacement_command)"
                    if name == "displacement_command"
                    else " (a procedure takes inputs only as constants)"
                ),
                hint=f"use --set {name}=VALUE to hold an input constant",
            )
        if arguments.stop_time is not None:
            raise InputDataError("--stop-time does not go with --procedure (the procedure sets it)")
        return _run_procedure(arguments)
    if arguments.stop_time is None:
        raise InputDataError("simulate needs --stop-time T, or --procedure fv|nvh|stress")

    folder = prepare_output_folder(arguments.out)
    model = acausal.load(arguments.assembly).compile()
    result = model.simulate(
        arguments.stop_time,
        parameters=_parameters(arguments, model),
        inputs=input_tables(tables, model, arguments.stop_time),
        sample_rate=arguments.sample_rate,
        rtol=arguments.rtol,
    )

    def write(folder: Path) -> list[Path]:
        result.to_csv(folder / "results.csv")
        plot_outputs(result, folder / "results.png", title=model.metadata["title"])
        return [folder / "results.csv", folder / "results.png"]

    csv_path, plot_path = write_or_fall_back(folder, write, "simulate")
    summary = {
        "results": str(csv_path),
        "plot": str(plot_path),
        "outputs": list(result.outputs),
        "samples": int(result.time.size),
        "statistics": result.statistics,
        "initial": result.initial,
    }
    if arguments.json:
        print(json.dumps(summary))
    else:
        print(
            f"wrote {csv_path} ({result.time.size} samples of {', '.join(result.outputs)}) and {plot_path}"
        )
    return 0


def _parameters(arguments, model) -> dict[str, float]:
    """The run's ``--design``, ``--set-file`` and ``--set`` overrides, checked against ``model``."""
    return parameter_overrides(
        design=arguments.design, set_file=arguments.set_file, settings=arguments.set, model=model
    )


def _run_procedure(arguments) -> int:
    """Run ``arguments.procedure`` on ``arguments.assembly``; returns the exit status."""
    if arguments.procedure == "nvh" and arguments.duration is not None:
        # deferred: the noise procedure imports scipy and numba, which no other run needs
        from acausal.procedures.nvh import check_record

        check_record(arguments.duration)  # before the compile, which may take a minute
    folder = prepare_output_folder(arguments.out)
    model = acausal.load(arguments.assembly).compile()
    parameters = _parameters(arguments, model)
    options = {}
    if arguments.velocities is not None:
        options["velocities"] = tuple(arguments.velocities)
    if arguments.duration is not None:
        options["duration"] = arguments.duration
    if arguments.procedure == "fv":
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
