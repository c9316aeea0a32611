"""Figures like the paper's Figs. 3-7, drawn from recorded signals (matplotlib, PNG)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only, no screen
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

#: figure kind → (default file name, the paper's figure it corresponds to)
FIGURES: dict[str, tuple[str, str]] = {
    "impedance_trajectory": ("fig3_impedance_trajectory.png", "Fig. 3"),
    "impedance_force": ("fig4_impedance_force.png", "Fig. 4"),
    "proposed_trajectory": ("fig5_proposed_trajectory.png", "Fig. 5"),
    "proposed_force": ("fig6_proposed_force.png", "Fig. 6"),
    "force_comparison": ("force_comparison.png", "Figs. 4 and 6 together"),
}


def _axes(title: str, ylabel: str):
    figure, axes = plt.subplots(figsize=(7.0, 3.6), dpi=110)
    axes.set_title(title, fontsize=10)
    axes.set_xlabel("time t (s)")
    axes.set_ylabel(ylabel)
    axes.grid(True, alpha=0.3)
    return figure, axes


def _save(figure, path: Path) -> Path:
    figure.tight_layout()
    tmp = path.with_name(path.stem + ".tmp.png")
    figure.savefig(tmp, metadata={"Software": None})  # no version stamp: identical runs give identical files
    plt.close(figure)
    tmp.replace(path)
    return path


def trajectory(path: Path, title: str, time: np.ndarray, intention: np.ndarray, position: np.ndarray,
               estimate: np.ndarray | None = None) -> Path:  # fmt: skip
    """Desired x_Hd, actual x (and estimated x̂_Hd) along the interaction axis, and below, their errors, in mm."""
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(7.0, 5.0), dpi=110, sharex=True,
                                         gridspec_kw={"height_ratios": [2, 1]})  # fmt: skip
    top.set_title(title, fontsize=10)
    top.plot(time, 1e3 * intention, "k--", linewidth=1.4, label="desired $x_{Hd}$ (human)")
    if estimate is not None:
        top.plot(time, 1e3 * estimate, color="tab:orange", linewidth=1.0, label=r"estimated $\hat{x}_{Hd}$")
    top.plot(time, 1e3 * position, color="tab:blue", linewidth=1.0, label="actual $x$ (robot)")
    top.set_ylabel("position on the axis (mm)")
    top.margins(y=0.3)  # room for the legend above the curves
    top.legend(loc="upper center", fontsize=8, ncol=3)
    bottom.plot(time, 1e3 * (position - intention), color="tab:blue", linewidth=1.0, label="$x - x_{Hd}$")
    if estimate is not None:
        bottom.plot(time, 1e3 * (estimate - intention), color="tab:orange", linewidth=1.0,
                    label=r"$\hat{x}_{Hd} - x_{Hd}$")  # fmt: skip
    bottom.set_ylabel("error (mm)")
    bottom.set_xlabel("time t (s)")
    bottom.margins(y=0.3)
    bottom.legend(loc="upper center", fontsize=8, ncol=2)
    for axes in (top, bottom):
        axes.grid(True, alpha=0.3)
    return _save(figure, path)


def force(path: Path, title: str, series: list[tuple[str, np.ndarray, np.ndarray]]) -> Path:
    """Interaction force f along the axis, one line per (label, time, force)."""
    figure, axes = _axes(title, "interaction force f (N)")
    for label, time, values in series:
        axes.plot(time, values, linewidth=1.0, label=label)
    axes.legend(loc="upper right", fontsize=8)
    return _save(figure, path)


def sweep(path: Path, title: str, parameter: str, rows: list[dict], metric: str) -> Path:
    """A sweep against one parameter: rms interaction force of both controllers (top), the chosen metric (bottom)."""
    rows = sorted(rows, key=lambda r: r[parameter])
    x = [r[parameter] for r in rows]
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(7.0, 5.0), dpi=110, sharex=True)
    top.set_title(title, fontsize=10)
    for key, label in (("impedance.rms_force", "impedance control (baseline)"),
                       ("proposed.rms_force", "estimated intention")):  # fmt: skip
        if all(key in r for r in rows):
            top.plot(x, [r[key] for r in rows], "o-", label=label)
    top.set_yscale("log")
    top.set_ylabel("rms interaction force (N)")
    top.legend(fontsize=8)
    bottom.plot(x, [r.get(metric, float("nan")) for r in rows], "o-", color="tab:green")
    bottom.set_ylabel(metric)
    bottom.set_xlabel(parameter)
    for axes in (top, bottom):
        axes.grid(True, alpha=0.3)
    if min(x) > 0 and max(x) / min(x) >= 8:
        from matplotlib.ticker import NullFormatter, ScalarFormatter

        bottom.set_xscale("log")
        bottom.set_xticks(x)
        bottom.xaxis.set_major_formatter(ScalarFormatter())
        bottom.xaxis.set_minor_formatter(NullFormatter())
    return _save(figure, path)
