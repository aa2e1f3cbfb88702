"""Figures of a push-recovery atlas (``tulip-qp atlas``), drawn from its rows (:mod:`tulip_qp.atlas.table`).

- :func:`impulse_vs_height_figure`: the largest allowable impulse against the push's height above
  the hip, one panel per model and direction, one line per controller (and VMC gain preset), the
  stored bounds dotted when the atlas has them (``--bound``);
- :func:`heatmap_figure`: one model's atlas as a heat map, controllers by rows, push heights by
  columns, one panel per direction, every cell annotated in N s (``err`` / ``t/o``: the job failed
  or timed out, ``atlas.csv`` has its error).
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import Normalize  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from tulip_qp.viz.colours import controller_colour  # noqa: E402

#: Line styles of the VMC gain presets, in the order they appear in the atlas.
GAIN_STYLES = ("-", "--", "-.", ":")
#: Cell text of a job that did not finish.
FAILED_TEXT = {"error": "err", "timeout": "t/o"}


def _label(row: dict) -> str:
    return f"{row['controller']} {row['gains']}" if row["gains"] else row["controller"]


def _directions(rows: list[dict]) -> list[str]:
    return list(dict.fromkeys(row["direction"] for row in rows))


def _heights(rows: list[dict]) -> list[float]:
    return sorted(dict.fromkeys(row["push_height_m"] for row in rows))


def _finished(rows: list[dict]) -> list[dict]:
    return [row for row in rows if row["status"] == "ok"]


def impulse_vs_height_figure(rows: list[dict]) -> Figure:
    """Largest allowable impulse (N s) against push height above the hip (m): models by rows, directions by columns.

    Raises
    ------
    ValueError
        If ``rows`` is empty.
    """
    if not rows:
        raise ValueError("no atlas rows to plot")
    models, directions = list(dict.fromkeys(row["model"] for row in rows)), _directions(rows)
    gains = list(dict.fromkeys(row["gains"] for row in rows if row["gains"]))
    figure, axes = plt.subplots(
        len(models),
        len(directions),
        figsize=(4.8 * len(directions), 3.6 * len(models)),
        squeeze=False,
        sharey=True,
        layout="constrained",
    )
    for ax_row, model in zip(axes, models, strict=True):
        for ax, direction in zip(ax_row, directions, strict=True):
            cell = [row for row in rows if row["model"] == model and row["direction"] == direction]
            for label in dict.fromkeys(_label(row) for row in cell):
                line = sorted(
                    (row for row in _finished(cell) if _label(row) == label), key=lambda row: row["push_height_m"]
                )
                first = next(row for row in cell if _label(row) == label)
                style = GAIN_STYLES[gains.index(first["gains"]) % len(GAIN_STYLES)] if first["gains"] else "-"
                failed = sum(row["status"] != "ok" for row in cell if _label(row) == label)
                ax.plot(
                    [row["push_height_m"] for row in line],
                    [row["max_impulse_Ns"] for row in line],
                    style,
                    marker="o",
                    markersize=4,
                    color=controller_colour(first["controller"]),
                    label=label + (f" ({failed} failed)" if failed else ""),
                )
            for hip, style in (("free", ":"), ("locked", (0, (1, 3)))):
                bounded = sorted(
                    {
                        row["push_height_m"]: row["bound_Ns"]
                        for row in cell
                        if row.get("bound_Ns") is not None and row["bound_hip"] == hip
                    }.items()
                )
                if bounded:
                    heights, values = zip(*bounded, strict=True)
                    ax.plot(heights, values, linestyle=style, color="0.3", label=f"bound, hip {hip}")
            ax.set_title(f"{model}, {direction}", fontsize=10)
            ax.grid(True, alpha=0.3)
            ax.set_xlabel("push height above the hip (m)")
        ax_row[0].set_ylabel("largest allowable impulse (N s)")
    axes[0][-1].legend(fontsize=7, loc="best")
    figure.suptitle("Largest allowable push against push height", fontsize=11)
    return figure


def heatmap_figure(rows: list[dict], model: str) -> Figure:
    """One model's largest allowable impulses (N s): controllers by rows, push heights by columns, per direction.

    Raises
    ------
    ValueError
        If the atlas has no row of ``model``.
    """
    mine = [row for row in rows if row["model"] == model]
    if not mine:
        raise ValueError(f"no atlas rows of model {model!r}")
    labels, heights, directions = list(dict.fromkeys(map(_label, mine))), _heights(mine), _directions(mine)
    values = [row["max_impulse_Ns"] for row in _finished(mine)]
    norm = Normalize(min(values, default=0.0), max(values, default=1.0))
    colours = plt.get_cmap("viridis").with_extremes(bad="0.88")  # grey: cells of failed jobs
    figure, axes = plt.subplots(
        1,
        len(directions),
        figsize=(1.0 + 0.8 * len(heights) * len(directions) + 1.6, 0.9 + 0.45 * len(labels)),
        squeeze=False,
        sharey=True,
        layout="constrained",
    )
    for ax, direction in zip(axes[0], directions, strict=True):
        grid = np.full((len(labels), len(heights)), np.nan)
        text = [["" for _ in heights] for _ in labels]
        for row in mine:
            if row["direction"] != direction:
                continue
            i, j = labels.index(_label(row)), heights.index(row["push_height_m"])
            if row["status"] == "ok":
                grid[i, j] = row["max_impulse_Ns"]
                text[i][j] = f"{row['max_impulse_Ns']:.2f}"
            else:
                text[i][j] = FAILED_TEXT[row["status"]]
        image = ax.imshow(grid, cmap=colours, norm=norm, aspect="auto")
        for i, j in np.ndindex(grid.shape):
            light = not math.isnan(grid[i, j]) and norm(grid[i, j]) < 0.6
            ax.text(j, i, text[i][j], ha="center", va="center", fontsize=8, color="white" if light else "black")
        ax.set_xticks(range(len(heights)), [f"{height:g}" for height in heights])
        ax.set_yticks(range(len(labels)), labels)
        ax.set_xlabel("push height above the hip (m)")
        ax.set_title(direction, fontsize=10)
    figure.colorbar(image, ax=axes[0].tolist(), label="largest allowable impulse (N s)")
    figure.suptitle(f"{model}: largest allowable push", fontsize=11)
    return figure


def save_atlas_figures(rows: list[dict], directory: str | Path) -> list[Path]:
    """Write ``impulse_vs_height.png`` and ``heatmap_<model>.png`` (model: the URDF's file stem) to ``directory``."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    paths = []
    figures = [("impulse_vs_height", impulse_vs_height_figure(rows))]
    for model in dict.fromkeys(row["model"] for row in rows):
        figures.append((f"heatmap_{Path(model).stem}", heatmap_figure(rows, model)))
    for name, figure in figures:
        paths.append(directory / f"{name}.png")
        figure.savefig(paths[-1], dpi=120, bbox_inches="tight")
        plt.close(figure)
    return paths
