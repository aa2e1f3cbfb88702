"""Static holding capacity: can each joint hold the robot against gravity at the ends of its range?

A joint that gravity pushes out of its range with more torque than its motor has cannot be stopped
there by any controller: the QP's viability rows (:mod:`tulip_qp.qp.constraints.joint_limits`) then
promise no deceleration near that limit and the robot must stay clear of it, so the hip strategy
has less room (Del Prete, IEEE RA-L 3(1), 2018: a state is viable only if the joint can still be
stopped inside its range). This module finds such limits from the URDF alone, before any run.

For joint ``i`` at its limit ``q_i = q_lim`` the static torque that holds the robot is the
generalised gravity ``g_i(q)`` (N m, Pinocchio's RNEA at rest). Gravity pushes the joint out of its
range with

    t = g_i(q)   at the lower limit,      t = -g_i(q)   at the upper limit

(``tau = g`` holds it; without it the joint accelerates by ``-M^-1 g``). The motor can hold it there
if ``t <= e_i``, the URDF effort. The configurations checked are those the controller may reach:
the foot flat on the ground, every other joint inside its URDF range (a joint with a mechanical
stop at or above its stop), and the CoM of the bodies above the foot over the sole,
``heel_x <= x_G <= toe_x``; beyond, the robot has fallen (the simulator's criterion on a fixed
foot). ``t`` is maximised over them on a grid of the other joints, refined around the worst point;
the reported configuration is a real one, so a finding is certain, while a limit reported as
holding may still fail between grid points by about the grid's step times ``L_i``.

How to read it (``tulip-qp info``): one line per joint and side,

- ``holds``: the motor can hold the robot at that limit in every configuration checked, with
  ``e_i - t`` N m to spare;
- ``CANNOT HOLD``: in the configuration given gravity pushes the joint out of its range with ``t``
  N m, more than the effort: near that limit no stop is possible, so the QP keeps the joint away
  from it (fewer large pushes recovered with the hip strategy) and a push that drives the joint
  there anyway ends with the joint out of its range. Raise the effort, lighten or shorten what
  the joint carries, or narrow the range in the URDF;
- ``unreachable``: no configuration with the joint at that limit keeps the CoM over the foot (an
  ankle tilted 60 degrees): the robot falls long before, nothing to hold;
- ``mechanical stop``: the stop carries the load there.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from tulip_qp.model import Robot


@dataclass(frozen=True)
class HoldingSide:
    """Holding capacity of one joint at one end of its range (module docstring).

    Attributes
    ----------
    joint, side : str
        Joint name and ``"lower"`` or ``"upper"``.
    limit, effort : float
        The range limit (rad) and the URDF effort (N m).
    status : str
        ``"holds"``, ``"cannot hold"``, ``"unreachable"`` or ``"mechanical stop"``.
    torque : float
        Largest gravity torque pushing the joint out of its range over the reachable configurations
        (N m); NaN when unreachable or on a stop.
    configuration : tuple of float
        Joint angles where ``torque`` is reached (rad); empty when unreachable or on a stop.
    """

    joint: str
    side: str
    limit: float
    effort: float
    status: str
    torque: float = math.nan
    configuration: tuple[float, ...] = ()

    @property
    def holds(self) -> bool:
        """False only where the motor cannot hold the robot (``status == "cannot hold"``)."""
        return self.status != "cannot hold"

    def to_dict(self) -> dict:
        """JSON-ready fields (SI units; NaN as None)."""
        return {
            "joint": self.joint,
            "side": self.side,
            "limit_rad": self.limit,
            "effort_Nm": self.effort,
            "status": self.status,
            "gravity_torque_Nm": None if math.isnan(self.torque) else self.torque,
            "configuration_rad": list(self.configuration),
        }

    def describe(self) -> str:
        """One line for ``tulip-qp info``."""
        head = f"{self.joint} {self.side} limit {self.limit:+.3f} rad"
        if self.status == "holds":
            return f"{head}: holds (gravity {self.torque:.1f} of {self.effort:.1f} N m)"
        if self.status == "cannot hold":
            angles = ", ".join(f"{angle:+.3f}" for angle in self.configuration)
            return (
                f"{head}: CANNOT HOLD: gravity pushes it out with {self.torque:.1f} N m > effort {self.effort:.1f}"
                f" N m at q = [{angles}] rad"
            )
        return f"{head}: {self.status}"


def _worst(robot: Robot, data: pin.Data, index: int, sign: float, grid: list[np.ndarray]) -> tuple[float, np.ndarray]:
    """Largest ``sign * g_index`` over the grid's configurations with the CoM over the sole (-inf if none)."""
    best, where = -math.inf, np.zeros(robot.nq)
    for point in itertools.product(*grid):
        q = np.array(point)
        # Pinocchio's CoM leaves out the fixed base's (the foot's) inertia: the CoM above the foot
        if not robot.heel_x <= pin.centerOfMass(robot.model, data, q)[0] <= robot.toe_x:
            continue
        torque = sign * float(pin.computeGeneralizedGravity(robot.model, data, q)[index])
        if torque > best:
            best, where = torque, q
    return best, where


def holding_sides(
    robot: Robot, stop_joints: tuple[str, ...] = ("knee_pitch",), points: int = 25, refinements: int = 3
) -> list[HoldingSide]:
    """Holding capacity of every joint at both ends of its range (module docstring).

    Parameters
    ----------
    robot
        The robot.
    stop_joints
        Names of joints whose lower limit is a mechanical stop (the controller's default: the knee).
    points
        Grid points per other joint over its range (at least 2).
    refinements
        Times the grid is shrunk around the worst reachable point (each time to two grid steps).
    """
    stops = {robot.joint_names.index(name) for name in stop_joints if name in robot.joint_names}
    data = robot.data()
    sides = []
    for index, name in enumerate(robot.joint_names):
        for side, limit, sign in (("lower", robot.lower[index], 1.0), ("upper", robot.upper[index], -1.0)):
            common = {"joint": name, "side": side, "limit": float(limit), "effort": float(robot.effort_limit[index])}
            if side == "lower" and index in stops:
                sides.append(HoldingSide(status="mechanical stop", **common))
                continue
            low, high = robot.lower.copy(), robot.upper.copy()
            low[index] = high[index] = limit
            steps = (high - low) / (points - 1)
            grid = [np.linspace(low[j], high[j], points if j != index else 1) for j in range(robot.nq)]
            best, where = _worst(robot, data, index, sign, grid)
            for _ in range(refinements if math.isfinite(best) else 0):
                low_box = np.maximum(where - steps, low)
                high_box = np.minimum(where + steps, high)
                steps = (high_box - low_box) / (points - 1)
                grid = [np.linspace(low_box[j], high_box[j], points if j != index else 1) for j in range(robot.nq)]
                torque, point = _worst(robot, data, index, sign, grid)
                if torque > best:
                    best, where = torque, point
            if not math.isfinite(best):
                sides.append(HoldingSide(status="unreachable", **common))
                continue
            status = "holds" if best <= robot.effort_limit[index] else "cannot hold"
            sides.append(HoldingSide(status=status, torque=best, configuration=tuple(map(float, where)), **common))
    return sides


def holding_check(robot: Robot, stop_joints: tuple[str, ...] = ("knee_pitch",)) -> list[HoldingSide]:
    """The joint limits where no torque within the effort holds the robot (empty: every limit holds)."""
    return [side for side in holding_sides(robot, stop_joints) if not side.holds]
