"""The diagnosis's figure: residual maps and measured against model, before and after.

Top row: z = (measured − predicted)/σ per cell against velocity (per direction),
frequency, a loop's stroke phase or a sine record's cycle, for the nominal model,
the calibrated baseline (held out) and the model with the accepted effects (held
out), with the noise floor ±1 and the ±3 line. Bottom row: the measured values
against the three predictions.
"""

from __future__ import annotations

from acausal.simulate.plot import pyplot, save_figure

__all__ = ["plot_residual_maps"]

AXES = {
    "force_velocity": ("velocity [m/s]", "peak force [N]"),
    "psd": ("frequency [Hz]", "PSD [dB]"),
    "loop": ("stroke phase [°] (0: full extension)", "sector mean / RMS (loop shape)"),
    "cycle_index": ("cycle", "peak force [N]"),
}
STAGES = {
    "nominal": ("nominal", "o", "0.55"),
    "calibrated": ("calibrated baseline (held out)", "s", "tab:blue"),
    "explained": ("with accepted effects (held out)", "^", "tab:red"),
}


def plot_residual_maps(report: dict, path) -> None:
    """Draw the cells of a diagnosis report (``report["cells"]``) to ``path``."""
    panels = sorted({(row["view"], row["direction"]) for row in report["cells"]}, key=str)
    figure, axes = pyplot().subplots(
        2, len(panels), figsize=(5.0 * len(panels), 7.0), squeeze=False
    )
    for column, (view, direction) in enumerate(panels):
        rows = sorted(
            (r for r in report["cells"] if (r["view"], r["direction"]) == (view, direction)),
            key=lambda r: r["coordinate"],
        )
        x = [r["coordinate"] for r in rows]
        residual, values = axes[0][column], axes[1][column]
        # One line per test: loops (or records) of several tests share the phase axis.
        tests = list(dict.fromkeys(r["test"] for r in rows))
        for stage, (label, marker, colour) in STAGES.items():
            if all(f"z_{stage}" in r for r in rows):
                residual.plot(x, [r[f"z_{stage}"] for r in rows], marker, color=colour, label=label)
                for index, test in enumerate(tests):
                    mine = [r for r in rows if r["test"] == test]
                    values.plot(
                        [r["coordinate"] for r in mine],
                        [r[f"predicted_{stage}"] for r in mine],
                        marker + "-",
                        color=colour,
                        label=label if index == 0 else None,
                        linewidth=0.8,
                    )
        values.plot(x, [r["measured"] for r in rows], "k*", label="measured", markersize=8)
        for level, style in ((1.0, ":"), (3.0, "--")):
            for sign in (1, -1):
                residual.axhline(sign * level, color="0.6", linestyle=style, linewidth=0.8)
        abscissa, ordinate = AXES.get(view, ("", ""))
        title = f"{view} {direction or ''}".strip()
        residual.set_title(title)
        residual.set_ylabel("z = (measured − model)/σ")
        values.set_ylabel(ordinate)
        values.set_xlabel(abscissa)
        for axis in (residual, values):
            axis.grid(True, alpha=0.3)
        residual.legend(fontsize="x-small")
    verdict = report["verdict"]
    figure.suptitle(
        f"gap {report['gap_nominal']:.2f} nominal, {report['gap_before']:.2f} calibrated, "
        f"{report['gap_after']:.2f} after {', '.join(verdict['accepted']) or 'no effect'}: "
        f"{verdict['status']}"
    )
    save_figure(figure, path)
