"""Figures of simulation results (matplotlib, written to PNG without a display)."""

from __future__ import annotations

from pathlib import Path


def plot_outputs(result, path: Path, title: str = "") -> None:
    """One panel per output against time, written atomically to ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(result.outputs)
    figure, axes = plt.subplots(
        max(len(names), 1), 1, sharex=True, figsize=(8, 1.8 + 1.6 * len(names)), squeeze=False
    )
    for axis, name in zip(axes[:, 0], names, strict=False):
        axis.plot(result.time, result[name], linewidth=1.0)
        axis.set_ylabel(name)
        axis.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel("time [s]")
    if title:
        axes[0, 0].set_title(Path(title).name)
    figure.tight_layout()
    path = Path(path)
    temporary = path.with_name(path.name + ".tmp.png")
    figure.savefig(temporary, dpi=110)
    plt.close(figure)
    temporary.replace(path)
