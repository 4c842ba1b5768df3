"""Figures of simulation results (matplotlib, written to PNG without a display)."""

from __future__ import annotations

from pathlib import Path


def pyplot():
    """matplotlib.pyplot on the Agg back end (no display needed)."""
    # deferred: matplotlib loads only when a figure is drawn, never for a run without one
    import matplotlib

    matplotlib.use("Agg")
    # deferred: pyplot after use("Agg"), so that no display back end is tried
    import matplotlib.pyplot as plt

    return plt


def save_figure(figure, path) -> None:
    """Write ``figure`` to ``path`` atomically (a reader never sees half a PNG) and close it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_name(path.name + ".tmp.png")
    figure.tight_layout()
    figure.savefig(temporary, dpi=110)
    pyplot().close(figure)
    temporary.replace(path)


def plot_outputs(result, path: Path, title: str = "") -> None:
    """One panel per output against time, written atomically to ``path``."""
    names = list(result.outputs)
    figure, axes = pyplot().subplots(
        max(len(names), 1), 1, sharex=True, figsize=(8, 1.8 + 1.6 * len(names)), squeeze=False
    )
    for axis, name in zip(axes[:, 0], names, strict=False):
        axis.plot(result.time, result[name], linewidth=1.0)
        axis.set_ylabel(name)
        axis.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel("time [s]")
    if title:
        axes[0, 0].set_title(Path(title).name)
    save_figure(figure, path)
