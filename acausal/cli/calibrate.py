"""``acausal calibrate MEASUREMENT_DIR``: fit, write the ``--set-file`` YAML, print the scores.

The calibrated values go to ``--out`` (default ``calibrated.yaml``) as
``{parameter path: SI value}``, written only once the fits have succeeded, and
atomically; the folder is test-written before the fit, and should the write still
fail at the end the file goes to a fresh temporary folder, named on stderr. With
``--json`` stdout holds the report of :func:`acausal.diagnose.calibrate.calibrate`
plus ``"written"``; otherwise a table.
"""

from __future__ import annotations

from pathlib import Path

from acausal.cli.arguments import positive_integer, print_report, write_or_fall_back
from acausal.diagnose.calibrate import MAX_CALIBRATION_EVALUATIONS, calibrate
from acausal.files import prepare_output_folder, write_atomically
from acausal.procedures.force_velocity import DIRECTIONS


def add_parser(commands) -> None:
    """Register the ``calibrate`` subcommand on the ``acausal`` subparsers."""
    parser = commands.add_parser("calibrate", help="fit uncertain parameters to a measurement set")
    parser.add_argument("measurement", help="measurement-set folder (with measurement.yaml)")
    parser.add_argument(
        "--parameters",
        help="comma-separated PATH or PATH=MIN:MAX (default: the assembly's calibration block)",
    )
    parser.add_argument(
        "--out", default="calibrated.yaml", help="--set-file YAML of the calibrated values"
    )
    parser.add_argument(
        "--max-evaluations",
        type=positive_integer,
        default=MAX_CALIBRATION_EVALUATIONS,
        help="least-squares function evaluations per fit (Jacobian differences not counted)",
    )
    parser.add_argument("--json", action="store_true", help="one JSON object on stdout")
    parser.set_defaults(handler=run)


def run(arguments) -> int:
    """Calibrate ``arguments.measurement``; returns the exit status."""
    requested = [item.strip() for item in (arguments.parameters or "").split(",") if item.strip()]
    out = Path(arguments.out)
    folder = prepare_output_folder(out.parent)
    report = calibrate(arguments.measurement, requested or None, arguments.max_evaluations)
    lines = [f"# acausal calibrate {arguments.measurement}: calibrated values [SI]"]
    lines += [f"{path}: {value!r}" for path, value in report["parameters"].items()]

    def write(folder: Path) -> list[Path]:
        write_atomically(folder / out.name, "\n".join(lines) + "\n")
        return [folder / out.name]

    (written,) = write_or_fall_back(folder, write, "calibrate")
    report["written"] = str(written)
    print_report(report, arguments.json, format_report)
    return 0


def format_report(report: dict) -> str:
    """The report as a human-readable table."""
    solver = report["solver"]
    lines = [
        f"calibrated {len(report['parameters'])} parameters in {solver['evaluations']} "
        f"model evaluations ({solver['seconds']:.1f} s)",
        f"  {'parameter':<48} {'start':>12} {'calibrated':>12}  range",
    ]
    for path, value in report["parameters"].items():
        limits = report["ranges"][path]
        lines.append(
            f"  {path:<48} {report['start'][path]:>12.5g} {value:>12.5g}  "
            f"[{limits['min']:g}, {limits['max']:g}]"
        )
    if report["at_bound"]:
        lines.append(
            "  at a bound of its range (the range or the model may be wrong): "
            + ", ".join(report["at_bound"])
        )
    lines.append("in sample (fit = 100·(1 − |measured − predicted| / predicted)):")
    lines += _comparison_lines(report)
    alternate = report["out_of_sample"]["alternate_points"]
    if alternate is not None:
        lines.append("out of sample, fitted on alternate velocities, predicting the others:")
        lines += _comparison_lines(alternate)
    for file, table in report["out_of_sample"]["validation"].items():
        lines.append(f"validation test {file} (not fitted):")
        lines += _comparison_lines(table)
    for file, spectrum in report["spectra"].items():
        lines.append(f"spectrum {file} ({spectrum['use']}): rms {spectrum['rms_dB']:.2f} dB")
    lines.append(f"wrote {report['written']}")
    return "\n".join(lines)


def _comparison_lines(table: dict) -> list[str]:
    lines = [f"  {'direction':<12} {'v [m/s]':>8} {'measured':>10} {'predicted':>10} {'fit %':>7}"]
    for direction in DIRECTIONS:
        for velocity, measured, predicted, fit in zip(
            table["velocity"][direction],
            table["measured"][direction],
            table["predicted"][direction],
            table["fit_percent"][direction],
            strict=True,
        ):
            lines.append(
                f"  {direction:<12} {velocity:>8.3g} {measured:>10.1f} {predicted:>10.1f} {fit:>7.2f}"
            )
    means = ", ".join(
        f"{direction} {mean:.2f} %"
        for direction, mean in table["mean_fit_percent"].items()
        if mean is not None
    )
    lines.append(f"  mean fit: {means}")
    return lines
