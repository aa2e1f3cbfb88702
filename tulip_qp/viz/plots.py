"""Thesis-style figures of push runs (matplotlib, Agg backend; PNG and PDF).

- :func:`capture_figure`: ICP, CoM, CoP and desired CoP against time with the
  foot edges and the desired ICP (thesis Fig. 7-5), one panel per signal;
- :func:`joint_angle_figure`: joint angles with their URDF ranges (Fig. 7-10);
- :func:`torque_figure`: applied joint torques with their URDF limits (Fig. 7-7);
- :func:`phase_figure`: x_G against xdot_G with the LIPM ankle-strategy band
  (eq. 5-7) and the LIPFM hip-ankle band (eqs. 5-15 to 5-17) from
  :mod:`tulip_qp.simple_models` (Figs. 5-8, 7-11, 9-8);
- :func:`largest_impulse_figure`: largest allowable impulse per controller
  next to the thesis's value.

Each run is drawn in its controller's colour (:data:`~tulip_qp.viz.colours.CONTROLLER_COLOURS`),
several runs of one controller with different line styles. Positions are
along x in the foot frame, whose origin is the ankle (the thesis's "relative
to the ankle position"). :func:`plot_runs` and :func:`plot_largest_impulse`
write the files and return their paths; the ``*_figure`` functions return
the ``Figure`` for inspection.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from tulip_qp.simple_models import SimpleModelParams, lipfm_band, lipm_band  # noqa: E402
from tulip_qp.simulation import RunLog  # noqa: E402
from tulip_qp.viz.colours import controller_colour  # noqa: E402
from tulip_qp.viz.meshcat_playback import fell, robot_for_log  # noqa: E402

LINE_STYLES = ("-", "--", "-.", ":")
FORMATS = ("png", "pdf")
EDGE_STYLE = {"color": "black", "linestyle": "--", "linewidth": 1.0}
LIMIT_STYLE = {"color": "black", "linestyle": ":", "linewidth": 1.2}


def _styles(logs: Sequence[RunLog]) -> list[dict]:
    """Colour (by controller), line style (by repeat of a controller) and legend label of each run."""
    seen: dict[str, int] = {}
    unknown: dict[str, str] = {}
    styles = []
    for log in logs:
        name = str(log.meta["controller"])
        repeat = seen.get(name, 0)
        seen[name] = repeat + 1
        impulse = float(log.meta["push"]["impulse"])
        outcome = "recovered" if log.meta["outcome"]["recovered"] else ("fell" if fell(log) else "not recovered")
        styles.append(
            {
                "color": controller_colour(name, unknown),
                "linestyle": LINE_STYLES[repeat % len(LINE_STYLES)],
                "label": f"{name}, {Path(str(log.meta['model'])).stem}, {impulse:.2f} N s ({outcome})",
            }
        )
    return styles


def capture_figure(logs: Sequence[RunLog]) -> Figure:
    """ICP, CoM, CoP and desired CoP (m) against time (s), foot edges dashed, desired ICP dotted (Fig. 7-5).

    One panel per signal, one line per run; each panel also has the toe and
    heel lines and the ICP panel the desired ICP, so a panel holds
    ``len(logs) + 2`` lines (+1 in the ICP panel).
    """
    signals = (
        ("icp", "x_ICP (m)", "ICP"),
        ("com", "x_CoM (m)", "CoM"),
        ("cop", "x_CoP (m)", "CoP"),
        ("cop_desired", "x_CoP,des (m)", "desired CoP"),
    )
    styles = _styles(logs)
    figure, axes = plt.subplots(len(signals), 1, figsize=(8, 9), sharex=True)
    for ax, (name, ylabel, title) in zip(axes, signals, strict=True):
        for log, style in zip(logs, styles, strict=True):
            values = log.com[:, 0] if name == "com" else getattr(log, name)
            ax.plot(log.t, values, **style)
        meta = logs[0].meta
        ax.axhline(float(meta["toe_x"]), **EDGE_STYLE, label="toe / heel")
        ax.axhline(float(meta["heel_x"]), **EDGE_STYLE)
        if name == "icp":
            ax.axhline(float(meta["icp_desired"]), color="grey", linestyle=":", label="desired ICP")
        ax.set_ylabel(ylabel)
        ax.set_title(title, fontsize=10)
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7, loc="best")
    axes[-1].set_xlabel("t (s)")
    figure.suptitle("Capture point, CoM and CoP along x (foot frame, origin at the ankle)")
    figure.tight_layout()
    return figure


def _joint_figure(logs: Sequence[RunLog], kind: str) -> Figure:
    names = list(logs[0].meta["joint_names"])
    styles = _styles(logs)
    figure, axes = plt.subplots(len(names), 1, figsize=(8, 2.6 * len(names) + 1), sharex=True, squeeze=False)
    for index, (ax, joint) in enumerate(zip(axes[:, 0], names, strict=True)):
        for log, style in zip(logs, styles, strict=True):
            if joint not in log.meta["joint_names"]:
                continue
            column = list(log.meta["joint_names"]).index(joint)
            values = log.q[:, column] if kind == "angle" else log.tau_applied[:, column]
            ax.plot(log.t, values, **style)
        meta = logs[0].meta
        if kind == "angle":
            low, high = float(meta["lower"][index]), float(meta["upper"][index])
            ax.set_ylabel(f"{joint} angle (rad)")
        else:
            high = float(meta["effort"][index])
            low = -high
            ax.set_ylabel(f"{joint} torque (N m)")
        ax.axhline(low, **LIMIT_STYLE, label="range" if kind == "angle" else "effort limit")
        ax.axhline(high, **LIMIT_STYLE)
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize=7, loc="best")
    axes[-1, 0].set_xlabel("t (s)")
    title = "Joint angles and URDF ranges" if kind == "angle" else "Applied joint torques and URDF effort limits"
    figure.suptitle(title + " (positive tilts backwards)")
    figure.tight_layout()
    return figure


def joint_angle_figure(logs: Sequence[RunLog]) -> Figure:
    """Joint angles (rad) against time with the URDF ranges dotted (Fig. 7-10); ``len(logs) + 2`` lines a panel."""
    return _joint_figure(logs, "angle")


def torque_figure(logs: Sequence[RunLog]) -> Figure:
    """Applied torques (N m, after effort and CoP saturation) with the URDF effort limits (Fig. 7-7)."""
    return _joint_figure(logs, "torque")


def phase_figure(logs: Sequence[RunLog]) -> Figure:
    """x_G (m) against xdot_G (m/s) with the LIPM and LIPFM bands of each robot (Figs. 5-8, 7-11).

    A band is the set of states whose ICP x + xdot / omega_0 lies between
    two bounds, i.e. the strip between two lines of slope -omega_0. Per
    robot: the LIPM band (eq. 5-7, the foot edges; dashed, filled green)
    and the LIPFM band (eqs. 5-15 to 5-17, widened by the flywheel; dotted,
    filled grey). One panel per robot model: ``runs + 4`` lines.
    """
    models: dict[str, list[int]] = {}
    for index, log in enumerate(logs):
        models.setdefault(str(log.meta["model"]), []).append(index)
    styles = _styles(logs)
    figure, axes = plt.subplots(1, len(models), figsize=(7 * len(models), 5.5), squeeze=False)
    for ax, (model, indices) in zip(axes[0], models.items(), strict=True):
        params = SimpleModelParams.from_robot(robot_for_log(logs[indices[0]]))
        x_all = np.concatenate([logs[i].com[:, 0] for i in indices])
        v_all = np.concatenate([logs[i].com_velocity[:, 0] for i in indices])
        lipm, lipfm = lipm_band(params), lipfm_band(params)
        x_range = np.array([min(x_all.min(), lipfm[0]) - 0.02, max(x_all.max(), lipfm[1]) + 0.02])
        v_span = max(np.abs(v_all).max(), 0.1) * 1.2
        v_lines = np.linspace(-v_span, v_span, 2)
        omega = params.omega

        def x_of(bound: float, velocity: np.ndarray, w: float = omega) -> np.ndarray:
            return bound - velocity / w

        ax.fill_betweenx(v_lines, x_of(lipfm[0], v_lines), x_of(lipfm[1], v_lines), color="0.85", zorder=0)
        ax.fill_betweenx(v_lines, x_of(lipm[0], v_lines), x_of(lipm[1], v_lines), color="#c8ecc8", zorder=0)
        for bound in lipm:
            ax.plot(
                x_of(bound, v_lines), v_lines, **EDGE_STYLE, label="LIPM band (eq. 5-7)" if bound == lipm[0] else None
            )
        for bound in lipfm:
            label = "LIPFM band (eqs. 5-15 to 5-17)" if bound == lipfm[0] else None
            ax.plot(x_of(bound, v_lines), v_lines, color="black", linestyle=":", linewidth=1.4, label=label)
        for i in indices:
            ax.plot(logs[i].com[:, 0], logs[i].com_velocity[:, 0], **styles[i])
            ax.plot(logs[i].com[-1, 0], logs[i].com_velocity[-1, 0], "o", color=styles[i]["color"], markersize=4)
        ax.plot(params.icp_desired, 0.0, "x", color="red", markersize=8)
        ax.set_xlim(*x_range)
        ax.set_ylim(-v_span, v_span)
        ax.set_xlabel("x_G (m)")
        ax.set_ylabel("xdot_G (m/s)")
        ax.set_title(f"{Path(model).stem}: omega_0 = {omega:.2f} 1/s", fontsize=10)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
    figure.suptitle("Phase portrait of the CoM with the ankle (LIPM) and hip-ankle (LIPFM) bands")
    figure.tight_layout()
    return figure


def largest_impulse_figure(results: Sequence[dict]) -> Figure:
    """Bars of the largest allowable impulse (N s) per model and controller, the thesis's value hatched beside.

    Parameters
    ----------
    results
        Dicts with ``model``, ``controller``, ``max_impulse_Ns`` and
        optionally ``thesis_Ns`` (None or missing: no thesis bar), as in the
        sweep JSON, and ``bound_Ns``: the physical limit of the controller's hip mode
        (``tulip-qp bound``), drawn as a dashed line over the bars.
    """
    if not results:
        raise ValueError("no sweep results to plot")
    figure, ax = plt.subplots(figsize=(max(6.0, 1.6 * len(results) + 2), 4.8))
    unknown: dict[str, str] = {}
    width = 0.38
    names = []
    for index, row in enumerate(results):
        colour = controller_colour(str(row["controller"]), unknown)
        measured = row.get("max_impulse_Ns")
        thesis = row.get("thesis_Ns")
        names.append(f"{Path(str(row['model'])).stem}\n{row['controller']}")
        if measured is not None:
            bar = ax.bar(
                index - width / 2, float(measured), width, color=colour, label="measured" if index == 0 else None
            )
            ax.bar_label(bar, fmt="%.2f", fontsize=8)
        bound = row.get("bound_Ns")
        if bound is not None:
            seen = "physical limit" in ax.get_legend_handles_labels()[1]
            ax.hlines(
                float(bound),
                index - 0.45,
                index + 0.45,
                colors="black",
                linestyles="--",
                label=None if seen else "physical limit",
            )
        if thesis is not None:
            bar = ax.bar(
                index + width / 2,
                float(thesis),
                width,
                color="white",
                edgecolor=colour,
                hatch="//",
                label="thesis" if "thesis" not in ax.get_legend_handles_labels()[1] else None,
            )
            ax.bar_label(bar, fmt="%.2f", fontsize=8)
    ax.set_xticks(range(len(results)), names, fontsize=8)
    ax.set_ylabel("largest allowable impulse (N s)")
    ax.set_title("Largest allowable push per controller (filled: this code, hatched: thesis)")
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize=8)
    figure.tight_layout()
    return figure


def save_figure(figure: Figure, out_dir: str | Path, name: str) -> list[Path]:
    """Write ``figure`` as ``name.png`` and ``name.pdf`` in ``out_dir`` and close it; returns the paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for extension in FORMATS:
        path = out / f"{name}.{extension}"
        figure.savefig(path, dpi=120)
        paths.append(path)
    plt.close(figure)
    return paths


#: File stem -> figure function of :func:`plot_runs`.
RUN_FIGURES = {
    "capture_point": capture_figure,
    "joint_angles": joint_angle_figure,
    "torques": torque_figure,
    "phase_portrait": phase_figure,
}


def run_figures(logs: Sequence[RunLog]) -> dict[str, Figure]:
    """All run figures of ``logs`` by file stem (open figures; close them with ``plt.close``)."""
    if not logs:
        raise ValueError("no run logs to plot")
    return {name: make(logs) for name, make in RUN_FIGURES.items()}


def plot_runs(logs: Sequence[RunLog], out_dir: str | Path) -> list[Path]:
    """Write the capture-point, joint-angle, torque and phase-portrait figures of ``logs`` (PNG + PDF)."""
    paths = []
    for name, figure in run_figures(logs).items():
        paths += save_figure(figure, out_dir, name)
    return paths


def plot_largest_impulse(results: Sequence[dict], out_dir: str | Path) -> list[Path]:
    """Write the largest-impulse bar chart (``largest_impulse.png`` / ``.pdf``) of sweep ``results``."""
    return save_figure(largest_impulse_figure(results), out_dir, "largest_impulse")
