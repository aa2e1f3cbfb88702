"""Time plots under the playback, synced with it: why a robot fell, as it happens.

Four panels over the playback's time, one line per run in its controller's colour (all values
scaled so that the limits are the panels' edges):

- **CoP and ICP against the sole**: 0 = heel, 1 = toe (the ICP dashed);
- **joint angles against their ranges**: 0 = lower, 1 = upper URDF limit, each joint;
- **torques against their efforts**: -1 .. 1 of the URDF effort, each joint (as commanded);
- **heel and toe forces**: the normal force of each edge in units of the robot's weight (free
  foot; on a fixed foot the two from the ground wrench's CoP split).

Below them, a strip per run of its active constraints (:mod:`tulip_qp.active_constraints`): dark
where any constraint was active. A cursor marks the playback's time, and each run's fall is a red
tick. The page's layer (:mod:`tulip_qp.viz.meshcat_overlay`) draws them on a canvas; ``tulip.plots()``
gives the cursor's position for tests.
"""

from __future__ import annotations

import math

import numpy as np

from tulip_qp.run_log import RunLog
from tulip_qp.viz.run_info import fell

#: The panels, top to bottom.
PANELS = ("CoP, ICP (heel 0, toe 1)", "joints (range 0..1)", "torques (effort +-1)", "F_z heel, toe / weight")


def _scaled(values: np.ndarray, low: float, high: float) -> list[float | None]:
    span = high - low
    return [None if not math.isfinite(v) else round((v - low) / span, 4) if span > 0 else 0.0 for v in values]


def plot_series(log: RunLog, fps: float, frames: int) -> dict:
    """A run's series at the playback's frames (its log's steps; None after the log ends) and its fall."""
    meta = log.meta
    dt = float(meta["config"]["dt"])
    times = np.arange(frames) / fps
    inside = times <= float(log.t[-1]) + 1e-9
    steps = np.minimum(np.round(times / dt).astype(int), len(log.t) - 1)[inside]
    heel, toe = float(meta["heel_x"]), float(meta["toe_x"])
    lower, upper, effort = (np.asarray(meta[key], dtype=float) for key in ("lower", "upper", "effort"))
    weight = max(float(np.median(log.wrench[: max(1, min(len(log.wrench), 50)), 1])), 1e-9)
    forces = np.asarray(log.contact_forces, dtype=float)[steps]
    if not np.any(forces):  # the fixed foot: the ground wrench split at its CoP between heel and toe
        share = np.clip((np.asarray(log.cop)[steps] - heel) / (toe - heel), 0.0, 1.0)
        normal = np.asarray(log.wrench)[steps, 1]
        forces = np.column_stack([np.zeros_like(share), normal * (1 - share), np.zeros_like(share), normal * share])
    outcome = meta["outcome"]
    return {
        "cop": _scaled(np.asarray(log.cop)[steps], heel, toe),
        "icp": _scaled(np.asarray(log.icp)[steps], heel, toe),
        "joints": [_scaled(np.asarray(log.q)[steps, j], lower[j], upper[j]) for j in range(len(lower))],
        "torques": [_scaled(np.asarray(log.tau_command)[steps, j], -effort[j], effort[j]) for j in range(len(lower))],
        "edges": [_scaled(forces[:, k], 0.0, weight) for k in (1, 3)],
        "active": [int(mask != 0) for mask in np.asarray(log.active)[steps].tolist()],
        "fall_time": float(outcome["time"]) if fell(log) else None,
        "fall_reason": str(outcome["reason"]) if fell(log) else "",
    }


PLOTS_JS = """
function TulipPlots(parent, spec) {
    "use strict";
    var PANEL = 34, STRIP = 5, LEFT = 150, PAD = 4;
    var runs = spec.runs, names = spec.plot_panels;
    var box = document.createElement("div");
    box.className = "tulip-plots";
    parent.appendChild(box);
    var canvas = document.createElement("canvas"), cursor = document.createElement("canvas");
    [canvas, cursor].forEach(function (c) { c.className = "tulip-plot-layer"; box.appendChild(c); });
    var width = 0, windowHeight = 0, height = 0, x0 = LEFT, span = 1;
    function resize() {  // the panels take a share of the window's height: the robots keep most of it
        windowHeight = window.innerHeight;
        PANEL = Math.max(14, Math.min(34, Math.round(0.03 * windowHeight)));
        STRIP = PANEL > 20 ? 5 : 3;
        height = names.length * (PANEL + PAD) + runs.length * (STRIP + 1) + PAD;
        canvas.height = height; cursor.height = height;
        box.style.height = height + "px";
    }
    resize();
    function px(time) { return x0 + time / spec.duration * span; }
    function line(context, values, top, colour, dashed) {
        context.strokeStyle = colour; context.lineWidth = 1.2; context.setLineDash(dashed ? [3, 2] : []);
        context.beginPath();
        var drawing = false;
        values.forEach(function (value, k) {
            if (value === null) { drawing = false; return; }
            var y = top + PANEL - Math.max(-0.2, Math.min(1.2, value)) * PANEL;
            var x = px(k / spec.fps);
            if (drawing) { context.lineTo(x, y); } else { context.moveTo(x, y); drawing = true; }
        });
        context.stroke();
    }
    function draw() {
        width = Math.max(200, box.clientWidth);
        canvas.width = width; cursor.width = width;
        span = width - x0 - PAD;
        var c = canvas.getContext("2d");
        c.clearRect(0, 0, width, height);
        c.font = "11px sans-serif"; c.fillStyle = "#333";
        names.forEach(function (name, p) {
            var top = PAD + p * (PANEL + PAD);
            c.fillStyle = "#f4f4f4"; c.fillRect(x0, top, span, PANEL);
            c.strokeStyle = "#aaa"; c.setLineDash([]); c.lineWidth = 1;
            c.strokeRect(x0, top, span, PANEL);  // the panel's edges are the limits
            if (p === 2) {  // zero torque
                c.beginPath(); c.moveTo(x0, top + PANEL / 2); c.lineTo(x0 + span, top + PANEL / 2); c.stroke();
            }
            c.fillStyle = "#333"; c.fillText(name, 4, top + PANEL / 2 + 4);
            runs.forEach(function (run) {
                var s = run.plots, colour = run.colour;
                if (p === 0) { line(c, s.cop, top, colour, false); line(c, s.icp, top, colour, true); }
                if (p === 1) { s.joints.forEach(function (v, j) { line(c, v, top, colour, j % 2 === 1); }); }
                if (p === 2) { s.torques.forEach(function (v, j) { line(c, v, top, colour, j % 2 === 1); }); }
                if (p === 3) { line(c, s.edges[0], top, colour, true); line(c, s.edges[1], top, colour, false); }
            });
        });
        var strips = PAD + names.length * (PANEL + PAD);
        runs.forEach(function (run, i) {
            var top = strips + i * (STRIP + 1);
            c.fillStyle = "#333"; c.fillText(i === 0 ? "active constraints" : "", 4, top + STRIP + 2);
            run.plots.active.forEach(function (on, k) {
                c.fillStyle = on ? run.colour : "#e8e8e8";
                c.fillRect(px(k / spec.fps), top, Math.max(1, span / spec.frames + 0.5), STRIP);
            });
        });
        c.fillStyle = "#e0102f";
        runs.forEach(function (run) {
            if (run.plots.fall_time !== null) { c.fillRect(px(run.plots.fall_time) - 1, 0, 2, PAD + 2); }
        });
    }
    var shown = -1;
    function update(time) {
        if (window.innerHeight !== windowHeight) { resize(); width = -1; }
        if (box.clientWidth !== width) { draw(); shown = -1; }
        if (time === shown) { return; }
        var c = cursor.getContext("2d");
        c.clearRect(0, 0, width, height);
        c.strokeStyle = "#000"; c.lineWidth = 1.5; c.setLineDash([]);
        c.beginPath(); c.moveTo(px(time), 0); c.lineTo(px(time), height); c.stroke();
        shown = time;
    }
    return {
        box: box,
        update: update,
        state: function () { return {cursor: px(shown), left: x0, width: span, panels: names.length}; },
        show: function (visible) { box.style.display = visible ? "" : "none"; }
    };
}
"""
