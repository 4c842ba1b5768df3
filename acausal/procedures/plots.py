"""Figures of the procedures' tables, written atomically to PNG (matplotlib Agg)."""

from __future__ import annotations

from pathlib import Path


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(figure, path) -> None:
    plt = _pyplot()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_name(path.name + ".tmp.png")
    figure.tight_layout()
    figure.savefig(temporary, dpi=110)
    plt.close(figure)
    temporary.replace(path)


def plot_force_velocity(table: dict, path, tolerance: float | None = None, title: str = "") -> None:
    """Rebound and compression force [N] against target velocity [m/s].

    ``tolerance`` (a fraction, e.g. 0.1) shades a ± band around each curve.
    """
    plt = _pyplot()
    figure, axis = plt.subplots(figsize=(7, 4.5))
    velocity = table["velocity"]
    for direction, style in (("rebound", "o-"), ("compression", "s--")):
        forces = table[direction]
        axis.plot(velocity, forces, style, label=direction, linewidth=1.2)
        if tolerance:
            lower = [f * (1 - tolerance) for f in forces]
            upper = [f * (1 + tolerance) for f in forces]
            axis.fill_between(velocity, lower, upper, alpha=0.15)
    axis.set_xlabel("peak velocity [m/s]")
    axis.set_ylabel("force [N]")
    axis.grid(True, alpha=0.3)
    axis.legend()
    if title:
        axis.set_title(title)
    _save(figure, path)


def plot_force_displacement(loops, path, title: str = "") -> None:
    """Force–displacement loops: ``loops`` = ``[(velocity, stroke [m], force [N]), ...]``."""
    plt = _pyplot()
    figure, axis = plt.subplots(figsize=(7, 4.5))
    for velocity, stroke, force in loops:
        axis.plot(1e3 * stroke, force, linewidth=1.0, label=f"{velocity:g} m/s")
    axis.set_xlabel("stroke [mm]")
    axis.set_ylabel("force − static force [N]")
    axis.grid(True, alpha=0.3)
    axis.legend(fontsize="small")
    if title:
        axis.set_title(title)
    _save(figure, path)


def plot_psd(table: dict, path, title: str = "") -> None:
    """Rod acceleration PSD [dB re 1 (m/s²)²/Hz] against frequency [Hz]."""
    plt = _pyplot()
    figure, axis = plt.subplots(figsize=(7, 4.5))
    axis.plot(table["frequency"], table["psd_dB"], "o-", linewidth=1.2)
    axis.set_xlabel("frequency [Hz]")
    axis.set_ylabel("PSD [dB re 1 (m/s²)²/Hz]")
    axis.grid(True, alpha=0.3)
    if title:
        axis.set_title(title)
    _save(figure, path)


def plot_stress(table: dict, path, title: str = "") -> None:
    """Peak shim stress [MPa] of each stack against velocity [m/s]."""
    plt = _pyplot()
    figure, axis = plt.subplots(figsize=(7, 4.5))
    axis.plot(table["velocity"], table["rebound_MPa"], "o-", label="rebound stack")
    axis.plot(table["velocity"], table["compression_MPa"], "s--", label="compression stack")
    axis.set_xlabel("peak velocity [m/s]")
    axis.set_ylabel("peak bending stress [MPa]")
    axis.grid(True, alpha=0.3)
    axis.legend()
    if title:
        axis.set_title(title)
    _save(figure, path)
