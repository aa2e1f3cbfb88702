"""Thesis-style plots: files written, and the figures carry the expected lines and bars."""

from __future__ import annotations

import json
import math
from pathlib import Path

import matplotlib.colors as mcolors
import matplotlib.pyplot as plt
import numpy as np
import pinocchio as pin
import pytest
from viz_logs import four_runs, run

from tulip_qp.model import load_robot
from tulip_qp.viz.cli import main
from tulip_qp.viz.colours import CONTROLLER_COLOURS
from tulip_qp.viz.plots import (
    capture_figure,
    joint_angle_figure,
    largest_impulse_figure,
    phase_figure,
    plot_largest_impulse,
    torque_figure,
)

SWEEP = [
    {"model": "dipm", "controller": "vmc-ankle", "max_impulse_Ns": 5.65, "thesis_Ns": 7.82},
    {"model": "dipm", "controller": "vmc-hip-ankle", "max_impulse_Ns": 5.75, "thesis_Ns": 9.12},
    {"model": "dipm", "controller": "qp", "max_impulse_Ns": 6.0, "thesis_Ns": None},
]


@pytest.fixture(scope="module")
def dipm_runs():
    return [run("dipm", "vmc-ankle", 5.0), run("dipm", "vmc-ankle", 6.0), run("dipm", "vmc-hip-ankle", 6.0)]


@pytest.fixture(autouse=True)
def close_figures():
    yield
    plt.close("all")


def same_colour(a, b) -> bool:
    return np.allclose(mcolors.to_rgba(a), mcolors.to_rgba(b))


def test_capture_figure_lines_and_edges(dipm_runs):
    robot = load_robot("dipm")
    figure = capture_figure(dipm_runs)
    axes = figure.axes
    assert len(axes) == 4
    for index, ax in enumerate(axes):
        lines = ax.get_lines()
        assert len(lines) == len(dipm_runs) + 2 + (1 if index == 0 else 0)
        levels = {round(float(line.get_ydata()[0]), 9) for line in lines[len(dipm_runs) :]}
        assert {round(robot.toe_x, 9), round(robot.heel_x, 9)} <= levels
        assert "(m)" in ax.get_ylabel()
    assert axes[-1].get_xlabel() == "t (s)"
    icp_lines = axes[0].get_lines()
    np.testing.assert_allclose(icp_lines[1].get_ydata(), dipm_runs[1].icp)
    # one colour per controller: both vmc-ankle runs share it (different line styles), vmc-hip-ankle has its own
    assert same_colour(icp_lines[0].get_color(), CONTROLLER_COLOURS["vmc-ankle"])
    assert same_colour(icp_lines[1].get_color(), CONTROLLER_COLOURS["vmc-ankle"])
    assert icp_lines[0].get_linestyle() != icp_lines[1].get_linestyle()
    assert same_colour(icp_lines[2].get_color(), CONTROLLER_COLOURS["vmc-hip-ankle"])


@pytest.mark.parametrize("kind", ["angle", "torque"])
def test_joint_figures_show_urdf_limits(dipm_runs, kind):
    robot = load_robot("dipm")
    figure = joint_angle_figure(dipm_runs) if kind == "angle" else torque_figure(dipm_runs)
    assert len(figure.axes) == robot.nq
    for joint, ax in enumerate(figure.axes):
        lines = ax.get_lines()
        assert len(lines) == len(dipm_runs) + 2
        limits = sorted(float(line.get_ydata()[0]) for line in lines[-2:])
        expected = (
            [robot.lower[joint], robot.upper[joint]]
            if kind == "angle"
            else [-robot.effort_limit[joint], robot.effort_limit[joint]]
        )
        np.testing.assert_allclose(limits, expected)
        data = dipm_runs[0].q[:, joint] if kind == "angle" else dipm_runs[0].tau_applied[:, joint]
        np.testing.assert_allclose(lines[0].get_ydata(), data)
        assert ("(rad)" if kind == "angle" else "(N m)") in ax.get_ylabel()


def test_phase_portrait_bands_are_capture_point_lines(dipm_runs):
    robot = load_robot("dipm")
    figure = phase_figure(dipm_runs)
    (ax,) = figure.axes
    assert ax.get_xlabel() == "x_G (m)" and ax.get_ylabel() == "xdot_G (m/s)"
    lines = ax.get_lines()
    assert len(lines) == 4 + 2 * len(dipm_runs) + 1  # bands, trajectory + end dot per run, desired ICP
    bands = lines[:4]
    # omega_0 of the standing robot, recomputed from its CoM height (Pinocchio, first logged posture)
    data = robot.data()
    pin.centerOfMass(robot.model, data, dipm_runs[0].q[0])
    omega = math.sqrt(robot.gravity / (data.com[0][2] - robot.sole_z))
    constants = []
    for line in bands:
        x, v = np.asarray(line.get_xdata()), np.asarray(line.get_ydata())
        slope = (v[-1] - v[0]) / (x[-1] - x[0])
        assert slope == pytest.approx(-omega, rel=0.03)  # a line x + xdot / omega_0 = const
        constants.append(float(np.mean(x + v / -slope)))
    lipm, lipfm = sorted(constants[:2]), sorted(constants[2:])
    np.testing.assert_allclose(lipm, [robot.heel_x, robot.toe_x], atol=1e-9)  # eq. 5-7: the foot edges
    widening = robot.heel_x - lipfm[0]
    assert widening > 0.0 and lipfm[1] - robot.toe_x == pytest.approx(widening)  # eq. 5-15: widened both ways
    # the trajectories are the logged CoM states
    np.testing.assert_allclose(lines[4].get_xdata(), dipm_runs[0].com[:, 0])
    np.testing.assert_allclose(lines[4].get_ydata(), dipm_runs[0].com_velocity[:, 0])


def test_phase_portrait_one_panel_per_model():
    figure = phase_figure(four_runs())  # three DIPM runs and one TULip run
    assert len(figure.axes) == 2
    assert [len(ax.get_lines()) for ax in figure.axes] == [4 + 2 * 3 + 1, 4 + 2 * 1 + 1]


def test_largest_impulse_bars(tmp_path):
    figure = largest_impulse_figure(SWEEP)
    (ax,) = figure.axes
    bars = [patch for container in ax.containers for patch in container]
    assert len(bars) == 5  # three measured, two thesis values (the qp controller has none)
    heights = sorted(round(bar.get_height(), 6) for bar in bars)
    assert heights == sorted([5.65, 7.82, 5.75, 9.12, 6.0])
    measured = [bar for bar in bars if bar.get_hatch() is None]
    assert len(measured) == 3
    for bar, row in zip(measured, SWEEP, strict=True):
        assert same_colour(bar.get_facecolor(), CONTROLLER_COLOURS[row["controller"]])
        assert bar.get_height() == pytest.approx(row["max_impulse_Ns"])
    assert "(N s)" in ax.get_ylabel()
    paths = plot_largest_impulse(SWEEP, tmp_path)
    assert [path.name for path in paths] == ["largest_impulse.png", "largest_impulse.pdf"]
    with pytest.raises(ValueError, match="no sweep results"):
        largest_impulse_figure([])


def test_plot_command_writes_png_and_pdf_and_a_json_summary(tmp_path):
    """``plot`` of four logs and a sweep's results: ``plot_runs``' figures and the largest-impulse chart, each
    as PNG and PDF, listed in the JSON summary (one test for the function and the command: the figures are
    drawn once)."""
    logs = [str(log.save(tmp_path / f"run_{index}.npz")) for index, log in enumerate(four_runs())]
    sweep = tmp_path / "sweep.json"
    sweep.write_text(json.dumps(SWEEP))
    summary_path = tmp_path / "summary.json"
    code = main(["plot", *logs, "--out", str(tmp_path / "out"), "--results", str(sweep), "--json", str(summary_path)])
    assert code == 0
    summary = json.loads(summary_path.read_text())
    assert summary["command"] == "plot" and summary["inputs"] == logs
    paths = [Path(entry["path"]) for entry in summary["files"]]
    assert sorted(path.name for path in paths) == sorted(
        f"{stem}.{ext}"
        for stem in ("capture_point", "joint_angles", "torques", "phase_portrait", "largest_impulse")
        for ext in ("png", "pdf")
    )
    for entry, path in zip(summary["files"], paths, strict=True):
        head = path.read_bytes()[:8]
        assert head.startswith(b"\x89PNG" if path.suffix == ".png" else b"%PDF")
        assert entry["bytes"] == path.stat().st_size > 5000
    assert main(["plot", str(tmp_path / "missing.npz"), "--out", str(tmp_path)]) == 2
