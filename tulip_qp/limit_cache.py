"""Where a largest-push search starts: a stored result of the same settings, or an estimate.

Every search the command line or the main job runs stores its final bracket ``(low, high)`` as
``<urdf stem>_<controller>_<sha256 of the URDF, 16 hex>_<sha256 of the settings, 8 hex>.json`` in
:data:`LIMITS_DIR` (the repository's ``results/limits``). The settings are everything of the
:class:`tulip_qp.sweep.SweepJob` that can change an outcome (controller and its options, push,
simulation and disturbance settings); the search's own parameters (tolerance, maximum, first step)
are not, since any bracket is only a start. A URDF edited by one byte is another key.

A stored bracket is never taken on trust: the search runs both ends and widens when one disagrees
(:mod:`tulip_qp.search`), so a change of code that moves a limit moves the result too, and costs a
few runs more. The record also keeps the outcomes of the search's guards (the pushes below the edge
that check the outcome is monotonic); a search whose stored ends both come out as stored takes them
from there instead of running them again (``guards_from`` in its result says which).

Without a stored result, the start is the **linear estimate of the ankle strategy with the joints
locked** (thesis eqs. 5-6 and 5-7, and Appendix A): the robot turns about the ankle as one rigid
body of inertia M_aa (the ankle's entry of Pinocchio's mass matrix); an impulse I at the push point,
of lever r = dx_push/dq_ankle about the ankle, turns it at I r / M_aa, which moves the CoM at
J_com,x I r / M_aa (J_com,x = dx_CoM/dq_ankle) and the ICP by that over omega = sqrt(g / z_CoM).
The ankle captures it while the ICP stays behind the toe:
I_lin = (x_toe - x_ICP,des) omega M_aa / (J_com,x r). On the packaged robots it lies within 10 % of
the searched limits of every controller.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from dataclasses import asdict
from pathlib import Path
from typing import NamedTuple

import pinocchio as pin

from tulip_qp.model import Robot, resolve_urdf

#: Where searches store their final brackets: ``results/limits`` of the repository, or the folder named
#: by the environment variable ``TULIP_QP_LIMITS_DIR`` (the tests point it at a folder of their own).
LIMITS_DIR = Path(os.environ.get("TULIP_QP_LIMITS_DIR") or Path(__file__).resolve().parents[1] / "results" / "limits")
#: SweepJob fields that only steer the search, not an outcome: left out of the key.
SEARCH_FIELDS = ("step", "maximum", "tolerance")


def settings_key(job) -> str:
    """``<urdf stem>_<controller>_<urdf hash>_<settings hash>`` of a :class:`tulip_qp.sweep.SweepJob`."""
    path = resolve_urdf(job.model)
    urdf = hashlib.sha256(path.read_bytes()).hexdigest()[:16]
    settings = {name: value for name, value in asdict(job).items() if name not in (*SEARCH_FIELDS, "model")}
    if settings["config"].get("sea") is None:  # added later: the default leaves the stored keys as they were
        settings["config"].pop("sea", None)
    digest = hashlib.sha256(json.dumps(settings, sort_keys=True, default=str).encode()).hexdigest()[:8]
    return f"{path.stem}_{job.controller}_{urdf}_{digest}"


class StoredSearch(NamedTuple):
    """What the last search of the same settings left: its final bracket (N s) and its guards' outcomes
    (impulse in N s -> recovered)."""

    low: float
    high: float
    guards: dict[float, bool]


def stored_bracket(job, directory: Path | str) -> StoredSearch | None:
    """The final bracket and the guards of the last search of ``job``'s settings in ``directory``, or None."""
    path = Path(directory) / f"{settings_key(job)}.json"
    try:
        record = json.loads(path.read_text())
        low, high = float(record["low_Ns"]), float(record["high_Ns"])
        guards = {float(impulse): bool(ok) for impulse, ok in record.get("guards", {}).items()}
    except (OSError, ValueError, KeyError, TypeError, AttributeError):  # absent or unreadable: the estimate
        return None
    return StoredSearch(low, high, guards) if 0.0 < low < high and math.isfinite(high) else None


def store_bracket(
    job, low: float, high: float, directory: Path | str, guards: dict[float, bool] | None = None
) -> Path | None:
    """Store a search's final bracket and its guards' outcomes for the next search of the same
    settings; None if it never fell."""
    if not (0.0 < low < high and math.isfinite(high)):
        return None
    path = Path(directory) / f"{settings_key(job)}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    record = {"key": settings_key(job), "model": str(job.model), "controller": job.controller}
    record |= {"low_Ns": low, "high_Ns": high, "guards": {f"{g:g}": ok for g, ok in sorted((guards or {}).items())}}
    path.write_text(json.dumps(record, indent=2) + "\n")
    return path


def linear_estimate(robot: Robot, icp_desired: float, push_frame: str | float = "push") -> float:
    """I_lin = (x_toe - x_ICP,des) omega M_aa / (J_com,x r) (N s, module docstring), at the standing posture."""
    from tulip_qp.dynamics import point_jacobian_x
    from tulip_qp.posture import nominal_posture
    from tulip_qp.push import GaussianPush, PushApplicator

    q = nominal_posture(robot)
    model, data = robot.model, robot.model.createData()
    com = pin.centerOfMass(model, data, q)
    com_row = pin.jacobianCenterOfMass(model, data, q)[0]
    inertia = pin.crba(model, data, q)[robot.ankle, robot.ankle]
    applicator = PushApplicator(robot, GaussianPush(0.0, frame=push_frame))
    lever = point_jacobian_x(robot, data, q, applicator.frame_id, applicator.point)[robot.ankle]
    omega = math.sqrt(robot.gravity / (com[2] - robot.sole_z))
    return max(robot.toe_x - icp_desired, 0.0) * omega * inertia / abs(com_row[robot.ankle] * lever)
