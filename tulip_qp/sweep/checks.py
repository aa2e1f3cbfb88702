"""What a run log's checks summarise: the counts of one push's run, and their sum over a search's pushes."""

from __future__ import annotations

import math

import numpy as np

from tulip_qp.explain.active_constraints import intervals
from tulip_qp.hardware.rod import DisturbanceRod
from tulip_qp.push import GaussianPush
from tulip_qp.run_log import RunLog

#: A free foot "tipped" when a sole edge rose this far above the ground (m): far above the rigid
#: contact's round-off, below a visible lift.
TIP_HEIGHT = 1e-4


def run_checks(log: RunLog, push: GaussianPush | DisturbanceRod, controller, free_foot: bool, friction: float) -> dict:
    """The checks of one push's run (:class:`tulip_qp.sweep.SweepResult`'s ``checks``, before they are added
    up): what the simulator measured independently of ``controller``, the same counts over a recovered run
    only, and with a ``free_foot`` the foot's tipping (``friction`` the contact's mu)."""
    checks = {
        "delivered_impulse_Ns": float(push.impulse),
        "active_intervals": intervals(log.t, log.active, log.meta["constraint_names"]),
        "active_until_s": float(log.t[-1]),
        "ankle_saturated_steps": int(log.ankle_saturated.sum()),
        "torque_saturated_steps": int(log.torque_saturated.sum()),
        "slipping_steps": int(log.slipping.sum()),
        "lift_off_steps": int(log.lift_off.sum()),
        "solver_failed_steps": int(log.solver_failed.sum()),
        "steps": int(len(log.t)),
        "min_normal_force_N": float(log.wrench[:, 1].min()),
        "cop_past_edge_steps": int((log.cop_excess > 1e-9).sum()),
        "max_cop_excess_m": float(log.cop_excess.max()),
        "min_edge_force_N": float(log.edge_force_min.min()),
        "joint_range_exits": int("left its range" in log.outcome.reason),
    }
    recovered = log.outcome.recovered
    if hasattr(controller, "plan_failures"):  # a planning controller: plans that failed, and all
        checks["plan_failures"] = int(controller.plan_failures)
        checks["plans"] = int(controller.plan_count)
        checks["push_detections"] = len(controller.detected_at)
    # the same counts over recovered runs only: a falling robot's last steps say nothing about a
    # controller's guarantees, a recovered run's do
    checks["recovered_runs"] = int(recovered)
    for name in (
        "ankle_saturated_steps",
        "torque_saturated_steps",
        "slipping_steps",
        "lift_off_steps",
        "solver_failed_steps",
        "cop_past_edge_steps",
    ):
        checks[f"{name}_recovered"] = checks[name] if recovered else 0
    checks["max_cop_excess_recovered_m"] = checks["max_cop_excess_m"] if recovered else 0.0
    checks["min_edge_force_recovered_N"] = checks["min_edge_force_N"] if recovered else math.inf
    if "plan_failures" in checks:
        checks["plan_failures_recovered"] = checks["plan_failures"] if recovered else 0
    qp = getattr(controller, "qp", controller)  # a planning controller's 1 kHz QP
    if getattr(qp, "torque_rate", None) is not None:  # steps solved once the torque-rate band was set aside
        checks["torque_band_released"] = int(qp.torque_band_released)
        checks["torque_band_released_recovered"] = checks["torque_band_released"] if recovered else 0
    checks["min_normal_force_recovered_N"] = checks["min_normal_force_N"] if recovered else math.inf
    if free_foot:
        checks["edge_at_cone_steps"] = int(edge_at_cone(log.contact_forces, friction).sum())
        checks["edge_at_cone_steps_recovered"] = checks["edge_at_cone_steps"] if recovered else 0
        lift = float(max(0.0, log.sole_height.max()))
        checks["max_foot_pitch_recovered_rad"] = float(np.abs(log.foot_q[:, 2]).max()) if recovered else 0.0
        checks["max_sole_lift_recovered_m"] = lift if recovered else 0.0
        checks["tipped_recovered_runs"] = int(recovered and lift > TIP_HEIGHT)
    return checks


def edge_at_cone(contact_forces: np.ndarray, mu: float) -> np.ndarray:
    """Steps (rows of ``[f_x_heel, f_z_heel, f_x_toe, f_z_toe]``, N) where a loaded edge's force sits
    on its own friction cone, ``|f_x| >= mu f_z``: the other edge may still hold the foot (the
    slip count is the total force's)."""
    forces = np.asarray(contact_forces, dtype=float).reshape(-1, 2, 2)
    cone = mu * np.maximum(forces[:, :, 1], 0.0) * (1.0 - 1e-9)
    return ((np.abs(forces[:, :, 0]) >= cone) & (forces[:, :, 1] > 0.0)).any(axis=1)


def add_up(checks: dict, point: dict) -> None:
    """Add one push's checks ``point`` into ``checks``: the smallest of the ``min_*``, the largest of the
    ``max_*``, the sum of the counts."""
    for key, value in point.items():
        if key.startswith("min_"):
            checks[key] = min(checks.get(key, math.inf), value)
        elif key.startswith("max_"):
            checks[key] = max(checks.get(key, 0.0), value)
        else:
            checks[key] = checks.get(key, 0) + value


def significant(value: int | float) -> int | float:
    """``value`` with floats rounded to 9 significant digits.

    The same push simulated in two fresh processes can differ in the last bits: with ProxQP one
    process in six gave a minimum F_z 4e-13 N off the others' 164.3 N (DAQP: none in six). Rounded,
    the JSON is the same from run to run.
    """
    return float(f"{value:.9g}") if isinstance(value, float) else value
