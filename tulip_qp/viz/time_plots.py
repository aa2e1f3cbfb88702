"""Time plots under the playback, synced with it: why a robot fell, as it happens.

Four panels over the playback's time, one line per run in its controller's colour (all values
scaled so that the limits are the panels' edges):

- **CoP and ICP against the sole**: 0 = heel, 1 = toe (the ICP dashed);
- **joint angles against their ranges**: 0 = lower, 1 = upper URDF limit, each joint;
- **torques against their efforts**: -1 .. 1 of the URDF effort, each joint (as commanded);
- **heel and toe forces**: the normal force of each edge in units of the robot's weight (free
  foot; on a fixed foot the two from the ground wrench's CoP split).

Below them, a strip per run of its active constraints (:mod:`tulip_qp.explain.active_constraints`): dark
where any constraint was active. A cursor marks the playback's time, and each run's fall is a red
tick. The page's layer (:mod:`tulip_qp.viz.meshcat_overlay`) draws them on a canvas; ``tulip.plots()``
gives the cursor's position for tests.
"""

from __future__ import annotations

import math

import numpy as np

from tulip_qp.run_log import RunLog
from tulip_qp.viz import asset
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


PLOTS_JS = asset("plots.js")
