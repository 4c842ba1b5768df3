"""Figures of the procedures' tables, written atomically to PNG (matplotlib Agg)."""

from __future__ import annotations

from acausal.simulate.plot import pyplot, save_figure


def finish_axis(
    figure, axis, path, xlabel: str, ylabel: str, title: str, legend: bool = True
) -> None:
    """Label, grid, legend and title, then save atomically."""
    axis.set_xlabel(xlabel)
    axis.set_ylabel(ylabel)
    axis.grid(True, alpha=0.3)
    if legend:
        axis.legend(fontsize="small")
    if title:
        axis.set_title(title)
    save_figure(figure, path)


def plot_force_velocity(
    table: dict, path, tolerance: float | None = None, title: str = "", band=None
) -> None:
    """Rebound and compression force [N] against target velocity [m/s].

    Parameters
    ----------
    table:
        The fv procedure's JSON table.
    path:
        The PNG file to write.
    tolerance:
        A fraction (e.g. 0.1): shades a ± band around each simulated curve.
    title:
        The figure's title.
    band:
        A :class:`acausal.objectives.band.ForceVelocityBand`: its min–max range is shaded
        and its nominal force dotted, per direction, in the colour of that curve.
    """
    figure, axis = pyplot().subplots(figsize=(7, 4.5))
    velocity = table["velocity"]
    for direction, style in (("rebound", "o-"), ("compression", "s--")):
        forces = table[direction]
        (line,) = axis.plot(velocity, forces, style, label=direction, linewidth=1.2)
        if tolerance:
            lower = [f * (1 - tolerance) for f in forces]
            upper = [f * (1 + tolerance) for f in forces]
            axis.fill_between(velocity, lower, upper, alpha=0.15)
        draw_band(axis, band, direction, line.get_color())
    finish_axis(figure, axis, path, "peak velocity [m/s]", "force [N]", title)


def draw_band(axis, band, direction: str, colour, nominal_colour=None) -> None:
    """Shade a band's min–max range of ``direction`` and dot its nominal force; nothing for no band.

    Parameters
    ----------
    axis:
        The matplotlib axes.
    band:
        A :class:`acausal.objectives.band.ForceVelocityBand`, or ``None``.
    direction:
        ``"rebound"`` or ``"compression"``.
    colour, nominal_colour:
        The shade's colour and the nominal line's (default the shade's).
    """
    points = band.direction(direction) if band is not None else ()
    if not points:
        return
    speeds = [p.velocity for p in points]
    axis.fill_between(
        speeds,
        [p.minimum for p in points],
        [p.maximum for p in points],
        color=colour,
        alpha=0.2,
        label=f"{direction} target band",
    )
    axis.plot(
        speeds, [p.nominal for p in points], ":", color=nominal_colour or colour, linewidth=1.0
    )


def plot_force_displacement(loops, path, title: str = "") -> None:
    """Force–displacement loops: ``loops`` = ``[(velocity, stroke [m], force [N]), ...]``."""
    figure, axis = pyplot().subplots(figsize=(7, 4.5))
    for velocity, stroke, force in loops:
        axis.plot(1e3 * stroke, force, linewidth=1.0, label=f"{velocity:g} m/s")
    finish_axis(figure, axis, path, "stroke [mm]", "force − static force [N]", title)


def plot_psd(table: dict, path, title: str = "") -> None:
    """Rod acceleration PSD [dB re 1 (m/s²)²/Hz] against frequency [Hz]."""
    figure, axis = pyplot().subplots(figsize=(7, 4.5))
    axis.plot(table["frequency"], table["psd_dB"], "o-", linewidth=1.2)
    finish_axis(
        figure, axis, path, "frequency [Hz]", "PSD [dB re 1 (m/s²)²/Hz]", title, legend=False
    )


def plot_stress(table: dict, path, title: str = "") -> None:
    """Peak shim stress [MPa] of each stack against velocity [m/s]."""
    figure, axis = pyplot().subplots(figsize=(7, 4.5))
    axis.plot(table["velocity"], table["rebound_MPa"], "o-", label="rebound stack")
    axis.plot(table["velocity"], table["compression_MPa"], "s--", label="compression stack")
    finish_axis(figure, axis, path, "peak velocity [m/s]", "peak bending stress [MPa]", title)
