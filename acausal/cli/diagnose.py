"""``acausal diagnose``: where the model departs from a measurement set, and which effect explains it.

``acausal diagnose MEASUREMENT_DIR [--effects NAME,...] [--set-file FILE] [--out DIR]
[--json]``: :func:`acausal.diagnose.diagnosis.diagnose`, writing ``diagnosis.json``
and ``residuals.png`` to ``--out``. The JSON holds ``gap_nominal``, ``gap_before``
(the calibrated baseline, held out), ``gap_after``, ``shrink``, ``closed_share``,
``localisation`` (regions with ``view``, ``where``, ``share``), ``effects`` (each
candidate tried, with ``name``, ``kind`` (``effect``, or ``tolerance``: a tolerance
``tolerance:PATH`` released from the nuisance set, with its ``spec`` band),
``heldout_gap``, ``shrink``, ``parameters``, ``accepted``), ``verdict`` (``status``,
``accepted``: the effects, ``out_of_spec``: the tolerances), ``baseline`` and
``final`` (fitted values, nuisance deviations, the calibration set's shift from the
design, tolerances at their bounds and released), ``screening`` (per greedy step, each
candidate's fingerprint ``score``, the ``fitted`` ones and ``confusable`` pairs) and
``cross_view`` (each view's gap predicted by fits on the other views, before and
after the accepted effects), ``cycle_index`` (per sine record and direction, the
drift of the peak force over its cycles: ``drift_z``, ``percent_per_cycle``,
``regions``) and ``cells`` (every view: ``force_velocity``, ``psd``, ``loop``,
``cycle_index``). An effect screened out or whose model failed has ``fitted:
false`` and ``heldout_gap``/``shrink`` null.
"""

from __future__ import annotations

import json
from pathlib import Path

from acausal.cli.arguments import (
    non_negative_number,
    parameter_overrides,
    positive_integer,
    print_report,
    write_or_fall_back,
)
from acausal.diagnose import load_measurement_set
from acausal.diagnose.plots import plot_residual_maps
from acausal.files import prepare_output_folder, write_atomically

DRIFT_Z = 3.0  # a cycle-index trend this many standard errors from none is printed


def add_parser(commands) -> None:
    """Register the ``diagnose`` subcommand on the ``acausal`` subparsers."""
    parser = commands.add_parser(
        "diagnose",
        help="where the model departs from a measurement set, and which effect explains it",
    )
    parser.add_argument("measurement", help="measurement-set folder (with measurement.yaml)")
    parser.add_argument(
        "--effects", help="comma-separated candidate effects (default: every available one)"
    )
    parser.add_argument("--set-file", help="YAML mapping {parameter path: value in SI}, fixed")
    parser.add_argument("--out", default="out/diagnosis", help="folder of the report and figures")
    parser.add_argument(
        "--workers",
        type=positive_integer,
        default=2,
        help="processes fitting the cross-validation folds",
    )
    parser.add_argument(
        "--acceptance-threshold",
        type=non_negative_number,
        default=None,
        metavar="TAU",
        help="held-out evidence (ΔL over the dispersion) an effect must exceed (default: "
        "the provisional 2.0; "
        "set it from null runs of your own rig)",
    )
    parser.add_argument("--json", action="store_true", help="one JSON object on stdout")
    parser.set_defaults(handler=run)


def run(arguments) -> int:
    """Diagnose ``arguments.measurement``; returns the exit status."""
    # deferred: the diagnosis imports scipy, which --help and the other commands do not
    from acausal.diagnose.diagnosis import diagnose

    folder = prepare_output_folder(arguments.out)
    fixed = parameter_overrides(set_file=arguments.set_file)
    names = [n.strip() for n in (arguments.effects or "").split(",") if n.strip()] or None
    measurement = load_measurement_set(arguments.measurement)
    threshold = {}
    if arguments.acceptance_threshold is not None:
        threshold["acceptance_threshold"] = arguments.acceptance_threshold
    report = diagnose(measurement, names, fixed, arguments.workers, **threshold)

    def write(folder: Path) -> list[Path]:
        # The report first: it is the result, the figure only shows it.
        write_atomically(folder / "diagnosis.json", json.dumps(report, indent=2) + "\n")
        plot_residual_maps(report, folder / "residuals.png")
        return [folder / "diagnosis.json", folder / "residuals.png"]

    report["written"] = [str(path) for path in write_or_fall_back(folder, write, "diagnose")]
    print_report(report, arguments.json, format_diagnosis)
    return 0


def format_diagnosis(report: dict) -> str:
    """The diagnosis in a few lines."""
    verdict = report["verdict"]
    lines = [
        f"gap (1 = noise floor): nominal {report['gap_nominal']:.2f}, calibrated baseline "
        f"{report['gap_before']:.2f} held out, after {', '.join(verdict['accepted']) or 'no effect'} "
        f"{report['gap_after']:.2f} (shrink {report['shrink']:.2f}, "
        f"{100 * report['closed_share']:.0f} % of the excess closed)",
        f"verdict: {verdict['status']}",
    ]
    if report["calibration_overfits"]:
        lines.append(
            "  held out, the calibrated baseline predicts worse than the nominal model: "
            "the tests do not support this many calibration and nuisance parameters"
        )
    for region in report["localisation"][:5]:
        lines.append(
            f"  {region['view']} {region['where']}: {100 * region['share']:.0f} % of the excess, "
            f"measured {'above' if region['measured_above_model'] else 'below'} the model"
        )
    for trend in report["cycle_index"]:
        if abs(trend["drift_z"]) > DRIFT_Z:
            lines.append(
                f"  {trend['test']} {trend['direction']}: the peak force drifts "
                f"{trend['percent_per_cycle']:+.2f} % a cycle over {trend['cycles']} cycles "
                f"(z {trend['drift_z']:.1f}): no steady model explains a drift"
            )
    for path in report["final"]["tolerance_out_of_spec"]:
        lines.append(f"  tolerance out of spec: {path} at its bound")
    shifts = report["baseline"]["calibration_shift_percent"]
    if shifts:
        moved = ", ".join(f"{path} {percent:+.0f} %" for path, percent in shifts.items())
        lines.append(f"  calibration set against the design: {moved}")
    for path in report["baseline"]["calibration_at_bound"]:
        lines.append(f"  calibration parameter at a range end: {path} (a compensation?)")
    for path, percent in report["final"]["released_percent"].items():
        lines.append(f"  tolerance out of spec: {path} {percent:+.1f} % from the unit's value")
    for view, gaps in report["cross_view"].items():
        lines.append(
            f"  {view} predicted from the other views: gap {gaps['gap_before']:.2f} before, "
            f"{gaps['gap_after']:.2f} after"
        )
    for screening in report["screening"]:
        scores = ", ".join(f"{c['name']} {c['score']:.2f}" for c in screening["candidates"])
        lines.append(f"  screening, step {screening['step']} (share of Σz² removable): {scores}")
        for pair in screening["confusable"]:
            lines.append(
                f"    {' and '.join(pair['effects'])} look alike on these tests "
                f"(cos {pair['cosine']:.2f}): a test that separates them would help"
            )
    for effect in report["effects"]:
        if not effect["fitted"]:
            why = effect.get("failed") or "screened out"
            lines.append(
                f"  {effect['kind']} {effect['name']} (step {effect['step']}): not fitted, {why}"
            )
            continue
        values = ", ".join(f"{k} = {v:.4g}" for k, v in effect["parameters"].items())
        lines.append(
            f"  {effect['kind']} {effect['name']} (step {effect['step']}): held-out gap "
            f"{effect['heldout_gap']:.2f}, shrink {effect['shrink']:.2f}, ΔL "
            f"{effect['delta_nll']:.1f} (evidence {effect['evidence']:.1f}), "
            f"{'accepted' if effect['accepted'] else 'rejected'}; {values}"
        )
    return "\n".join(lines)
