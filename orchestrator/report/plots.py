"""Figures like the paper's Figs. 3-7, drawn from recorded signals (matplotlib, PNG), in one style: every curve
told apart by its line style as well as its colour (they read in grey print), legends outside the plotting area
so that they never hide a peak, the paper's figure named in the title where there is one.

Each figure is a :class:`~matplotlib.figure.Figure` on its own Agg canvas, never one of pyplot's: pyplot's backend
(a notebook's inline one, a desktop window) is left as the user has it, and no figure of ours shows up in it."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import matplotlib
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

#: one look for every curve of a kind, in every figure
STYLE = {
    "desired": {"color": "black", "linestyle": "--", "linewidth": 1.6},
    "actual": {"color": "tab:blue", "linestyle": "-", "linewidth": 1.1},
    "estimate": {"color": "tab:orange", "linestyle": (0, (1, 1.5)), "linewidth": 1.8},
    "impedance": {"color": "tab:red", "linestyle": "-", "linewidth": 1.1},
    "proposed": {"color": "tab:blue", "linestyle": "--", "linewidth": 1.3},
    "metric": {"color": "tab:green", "linestyle": "-", "marker": "s", "linewidth": 1.1},
}
RC = {
    "font.size": 9,
    "axes.titlesize": 10,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "legend.fontsize": 8,
    "legend.frameon": False,
    "figure.dpi": 110,
}


def plain(text: str) -> str:
    """A user's text drawn as it is written: matplotlib reads text between two '$' as mathematics (and a text such
    as '$\\foo{$' fails the whole figure)."""
    return str(text).replace("$", r"\$")


def title_for(label: str, what: str, paper_figure: str | None) -> str:
    """'case1: what (cf. paper Fig. 5)', or without the reference where the paper has no such figure."""
    return plain(f"{label}: {what}" + (f" (cf. paper {paper_figure})" if paper_figure else ""))


def _legend(axes, columns: int = 3) -> None:
    """Above the plotting area, between the title and the data."""
    axes.legend(loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=columns, borderaxespad=0.2)


def _figure(rows: int = 1, columns: int = 1, *, figsize: tuple[float, float], **subplots):
    """A new figure on an Agg canvas of its own and its axes, as ``pyplot.subplots`` gives them (inside
    ``rc_context(RC)``: the figure takes its dpi from it)."""
    figure = Figure(figsize=figsize)
    FigureCanvasAgg(figure)
    return figure, figure.subplots(rows, columns, **subplots)


def _save(figure: Figure, path: Path) -> Path:
    """The figure as a PNG file, through an atomic write that records its digest as it is written."""
    import io

    from orchestrator.storage.results import atomic_write

    figure.tight_layout()
    png = io.BytesIO()
    figure.savefig(png, format="png", metadata={"Software": None})  # no version stamp: identical runs, identical files
    return atomic_write(path, png.getvalue())


def trajectory(
    path: Path,
    title: str,
    time: np.ndarray,
    intention: np.ndarray,
    position: np.ndarray,
    estimate: np.ndarray | None = None,
) -> Path:
    """Desired x_Hd, actual x (and estimated x̂_Hd) along the interaction axis, and below, their errors, in mm: the
    curves lie within a fraction of a millimetre of each other on a 100 mm scale, so the errors are what shows."""
    with matplotlib.rc_context(RC):
        figure, (top, bottom) = _figure(2, 1, figsize=(7.0, 5.4), sharex=True, gridspec_kw={"height_ratios": [2, 1]})
        figure.suptitle(title, fontsize=10)
        top.plot(time, 1e3 * intention, label="desired $x_{Hd}$ (human)", **STYLE["desired"])
        top.plot(time, 1e3 * position, label="actual $x$ (robot)", **STYLE["actual"])
        if estimate is not None:
            top.plot(time, 1e3 * estimate, label=r"estimated $\hat{x}_{Hd}$", **STYLE["estimate"])
        top.set_ylabel("position on the axis (mm)")
        _legend(top)
        bottom.axhline(0.0, color="black", linewidth=0.6)
        bottom.plot(time, 1e3 * (position - intention), label="$x - x_{Hd}$", **STYLE["actual"])
        if estimate is not None:
            bottom.plot(time, 1e3 * (estimate - intention), label=r"$\hat{x}_{Hd} - x_{Hd}$", **STYLE["estimate"])
        bottom.set_ylabel("error (mm)")
        bottom.set_xlabel("time t (s)")
        _legend(bottom, 2)
        return _save(figure, path)


def force(path: Path, title: str, series: list[tuple[str, str, np.ndarray, np.ndarray]]) -> Path:
    """Interaction force f along the axis, one line per (style, label, time, force)."""
    with matplotlib.rc_context(RC):
        figure, axes = _figure(figsize=(7.0, 3.8))
        figure.suptitle(title, fontsize=10)
        for style, label, time, values in series:
            axes.plot(time, values, label=label, **STYLE[style])
        axes.axhline(0.0, color="black", linewidth=0.6)
        axes.set_xlabel("time t (s)")
        axes.set_ylabel("interaction force f (N)")
        _legend(axes, len(series))
        return _save(figure, path)


def sweep(
    path: Path, title: str, parameter: str, rows: list[dict], metric: str, unit: str = "", others: Sequence[str] = ()
) -> Path:
    """A sweep against one parameter: rms interaction force of both controllers (top), the chosen metric (bottom).

    With other swept parameters (``others``, a grid of several), one curve per combination of their values, told
    apart by its marker and, for the metric, its line style."""
    groups: dict[tuple, list[dict]] = {}
    for row in rows:
        groups.setdefault(tuple(row.get(o) for o in others), []).append(row)
    markers, dashes = ("o", "s", "^", "D", "v", "P", "X"), ("-", "--", ":", "-.")
    # two or more other parameters: a label per curve would not fit above the plot (a legend of every combination
    # twice over ran off the figure), so the controllers are told apart above by their style alone and the
    # combinations, by marker and line style, in one legend to the right
    aside = len(others) >= 2
    with matplotlib.rc_context(RC):
        figure, (top, bottom) = _figure(2, 1, figsize=(10.0 if aside else 7.0, 5.4), sharex=True)
        figure.suptitle(plain(title), fontsize=10)
        x_all = sorted({r[parameter] for r in rows})

        def in_order(item: tuple) -> tuple:  # numbers as numbers (5 before 30), words after them
            return tuple((0, v, "") if isinstance(v, (int, float)) else (1, 0, str(v)) for v in item[0])

        for i, (values, members) in enumerate(sorted(groups.items(), key=in_order)):
            members = sorted(members, key=lambda r: r[parameter])
            x = [r[parameter] for r in members]
            which = plain(
                ", ".join(
                    f"{o} = {v:g}" if isinstance(v, (int, float)) else f"{o} = {v}" for o, v in zip(others, values)
                )
            )
            marker = markers[i % len(markers)]
            for key, style, label in (
                ("impedance.rms_force", "impedance", "impedance control (baseline)"),
                ("proposed.rms_force", "proposed", "estimated intention"),
            ):
                if all(key in r for r in members):
                    top.plot(
                        x,
                        [r[key] for r in members],
                        label=None if aside else f"{label}, {which}" if which else label,
                        **{**STYLE[style], "marker": marker},
                    )
            bottom.plot(
                x,
                [r.get(metric, float("nan")) for r in members],
                label=which or None,
                **{**STYLE["metric"], "marker": marker, "linestyle": dashes[i % len(dashes)]},
            )
        if any(np.nanmax(line.get_ydata(), initial=0.0) > 0 for line in top.lines):
            top.set_yscale("log")
            if aside:
                from matplotlib.lines import Line2D

                top.legend(
                    handles=[
                        Line2D([], [], **STYLE["impedance"], label="impedance control (baseline)"),
                        Line2D([], [], **STYLE["proposed"], label="estimated intention"),
                    ],
                    loc="lower left",
                    bbox_to_anchor=(0.0, 1.0),
                    ncol=2,
                    borderaxespad=0.2,
                )
            else:
                _legend(top, 2)
        else:  # a sweep of a scenario without the two phases (or none of whose runs gave a force): no log axis
            top.text(
                0.5,
                0.5,
                "no rms force of an impedance or a proposed phase in these runs",
                transform=top.transAxes,
                ha="center",
                va="center",
                fontsize=9,
            )
        top.set_ylabel("rms interaction force (N)")
        if aside:
            bottom.legend(fontsize=8, frameon=False, loc="lower left", bbox_to_anchor=(1.02, 0.0))
        elif others:
            bottom.legend(fontsize=8, frameon=False, ncol=min(len(groups), 3))
        bottom.set_ylabel(plain(f"{metric} ({unit})" if unit and unit != "1" else metric))
        bottom.set_xlabel(plain(parameter))
        if min(x_all) > 0 and max(x_all) / min(x_all) >= 4:
            from matplotlib.ticker import NullFormatter, ScalarFormatter

            bottom.set_xscale("log")
            bottom.set_xticks(x_all)
            bottom.xaxis.set_major_formatter(ScalarFormatter())
            bottom.xaxis.set_minor_formatter(NullFormatter())
        return _save(figure, path)


def population(path: Path, name: str, rows: list[dict], parameters: Sequence[str], metric: str) -> Path:
    """A Monte Carlo population in one figure: the chosen metric over the first two parameters (each variant a dot,
    its colour the metric, the lowest marked), every force reduction of a row against the first parameter, and the
    safety check's peak force and power of every run (training included) against it."""
    x_name, y_name = parameters[0], parameters[1]
    x = np.array([r[x_name] for r in rows], dtype=float)
    y = np.array([r[y_name] for r in rows], dtype=float)
    value = np.array([r.get(metric, np.nan) for r in rows], dtype=float)
    reductions = sorted(
        {
            k
            for r in rows
            for k in r
            if k == "force_reduction" or (k.startswith("cases.") and k.endswith(".force_reduction"))
        }
    )
    markers = ("o", "s", "^", "D", "v", "P", "X")
    with matplotlib.rc_context(RC):
        figure, (left, middle, right) = _figure(1, 3, figsize=(12.5, 4.0))
        figure.suptitle(plain(f"{name}: {metric} over {len(rows)} variants"), fontsize=10)
        dots = left.scatter(x, y, c=value, cmap="viridis", s=28, edgecolors="black", linewidths=0.4)
        figure.colorbar(dots, ax=left, label=plain(metric))
        if np.isfinite(value).any():
            worst = int(np.nanargmin(value))
            left.annotate(
                f"{value[worst]:.3f}", (x[worst], y[worst]), textcoords="offset points", xytext=(5, 5), fontsize=8
            )
        left.set_xlabel(plain(x_name))
        left.set_ylabel(plain(y_name))
        for i, key in enumerate(reductions):
            values = np.array([r.get(key, np.nan) for r in rows], dtype=float)
            middle.plot(
                x,
                values,
                linestyle="none",
                marker=markers[i % len(markers)],
                markersize=4.5,
                label=plain(key),
                alpha=0.85,
            )
        middle.set_xlabel(plain(x_name))
        middle.set_ylabel("force reduction (1)")
        if reductions:
            _legend(middle, 1)
        for key, style, label, axes in (
            ("safety.peak_force", "impedance", "peak force (N)", right),
            ("safety.peak_power", "proposed", "peak power (W)", right.twinx()),
        ):
            values = np.array([r.get(key, np.nan) for r in rows], dtype=float)
            axes.plot(
                x,
                values,
                linestyle="none",
                marker="o" if key.endswith("force") else "s",
                markersize=4.5,
                color=STYLE[style]["color"],
                label=label,
            )
            axes.set_ylabel(label, color=STYLE[style]["color"])
            axes.set_ylim(bottom=0.0)
            axes.grid(axes is right)
        right.set_xlabel(plain(x_name))
        right.set_title("peaks of every run from its start, training included", fontsize=9)
        if x.size and x.min() > 0 and x.max() / x.min() >= 3:  # a log axis, ticked at 1, 1.5, 2, 3, 4, 6 of each decade
            from matplotlib.ticker import LogLocator, NullFormatter, ScalarFormatter

            for axes in (left, middle, right):
                axes.set_xscale("log")
                axes.set_xlim(x.min() / 1.05, x.max() * 1.05)  # a panel with no finite value has no limits of its own
                axes.xaxis.set_major_locator(LogLocator(subs=(1.0, 1.5, 2.0, 3.0, 4.0, 6.0)))
                axes.xaxis.set_major_formatter(ScalarFormatter())
                axes.xaxis.set_minor_formatter(NullFormatter())
        return _save(figure, path)
