"""Joint position and velocity limits as bounds on the acceleration (Del Prete 2018).

A. Del Prete, "Joint position and velocity bounds in discrete-time
acceleration/torque control of robot manipulators", IEEE RA-L 3(1), 2018.
With the control period ``dt`` and the acceleration ``a`` held over it, the
next state is ``q1 = q + dt v + dt^2 a / 2``, ``v1 = v + dt a``. Per joint,
``a`` must satisfy (upper side shown; the lower side is the mirror image):

1. position: ``q1 <= q_max``  =>  ``a <= 2 (q_max - q - dt v) / dt^2``;
2. velocity: ``v1 <= v_max``  =>  ``a <= (v_max - v) / dt``;
3. viability: the joint must still be able to stop before ``q_max`` with its
   deceleration capacity ``a_dec`` (rad/s^2), ``v1^2 <= 2 a_dec (q_max - q1)``
   for ``v1 > 0``. Substituting ``q1, v1`` gives a quadratic in ``a`` whose
   larger root is the bound (the paper's viability constraint, Sec. IV):

       a <= ( -(2 v + a_dec dt) + sqrt(a_dec^2 dt^2 - 4 a_dec dt v + 8 a_dec (q_max - q)) ) / (2 dt),

   or ``-a_dec`` if the square root is imaginary (no viable acceleration:
   brake as hard as assumed possible).

Without 3, a lunge at full hip torque reaches the end of the range too fast
to be stopped; with it the QP brakes the trunk just in time, so the hip can
be used hard. ``q_max`` is the URDF limit minus ``position_margin``, the
margin absorbing what the controller does not see (the push). The rows are
*relaxable*: the relaxed problem (:mod:`tulip_qp.controllers.qp`) puts a
slack on them when they conflict with the physical constraints (CoP, torque),
since ``a_dec`` is a constant and not the true, state-dependent capacity.

Joints on a mechanical stop (``stop_joints``) have no bound on the stop's
side: the stop carries the load (:mod:`.knee_stop`).
"""

from __future__ import annotations

import math

import numpy as np

from tulip_qp.model import Robot
from tulip_qp.step_state import StepState


def viability_upper_bound(q: float, v: float, q_max: float, a_dec: float, dt: float) -> float:
    """Largest acceleration (rad/s^2) after which the joint can still stop before ``q_max`` (rule 3)."""
    discriminant = a_dec * a_dec * dt * dt - 4.0 * a_dec * dt * v + 8.0 * a_dec * (q_max - q)
    if discriminant < 0.0:
        return -a_dec
    return (-(2.0 * v + a_dec * dt) + math.sqrt(discriminant)) / (2.0 * dt)


def acceleration_bounds(
    q: float, v: float, q_min: float, q_max: float, v_max: float, a_dec: float, dt: float
) -> tuple[float, float]:
    """(lower, upper) acceleration bounds (rad/s^2) of rules 1-3 for one joint."""
    upper = min(
        2.0 * (q_max - q - dt * v) / (dt * dt),
        (v_max - v) / dt,
        viability_upper_bound(q, v, q_max, a_dec, dt),
    )
    lower = max(
        2.0 * (q_min - q - dt * v) / (dt * dt),
        (-v_max - v) / dt,
        -viability_upper_bound(-q, -v, -q_min, a_dec, dt),
    )
    return lower, upper


class JointLimitConstraint:
    """Position, velocity and viability bounds on each joint's acceleration (module docstring).

    Parameters
    ----------
    robot
        The robot (URDF ranges and velocity limits).
    dt
        Control period (s).
    deceleration
        ``a_dec`` (rad/s^2), a scalar or one value per joint.
    position_margin
        Inset of the URDF range (rad).
    stop_joints
        Indices of joints whose lower limit is a mechanical stop (no lower bound).
    """

    name = "joint_limits"

    def __init__(
        self,
        robot: Robot,
        dt: float = 1e-3,
        deceleration: float | np.ndarray = 40.0,
        position_margin: float = 0.02,
        stop_joints: tuple[int, ...] = (),
    ) -> None:
        self.robot = robot
        self.dt = dt
        self.deceleration = np.broadcast_to(np.asarray(deceleration, dtype=float), (robot.nq,)).copy()
        self.position_margin = position_margin
        self.stop_joints = tuple(stop_joints)
        self.variables = np.arange(robot.nq)  # the accelerations lead x

    def bounds(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per-joint (lower, upper) acceleration bounds (rad/s^2)."""
        robot = self.robot
        lower = np.empty(robot.nq)
        upper = np.empty(robot.nq)
        for i in range(robot.nq):
            q_min = -math.inf if i in self.stop_joints else robot.lower[i] + self.position_margin
            q_max = robot.upper[i] - self.position_margin
            lower[i], upper[i] = acceleration_bounds(
                q[i], v[i], q_min, q_max, robot.velocity_limit[i], self.deceleration[i], self.dt
            )
        return lower, upper

    def compute(self, state: StepState) -> tuple[np.ndarray, np.ndarray]:
        """Bounds on every joint's acceleration; none for a joint resting on its stop (the stop's rows
        hold it, :mod:`.knee_stop`). Relaxable: the relaxed problem puts a slack on them."""
        lower, upper = self.bounds(state.q, state.v)
        for index, joint in enumerate(self.stop_joints):
            if state.on_stop[index]:
                lower[joint], upper[joint] = -math.inf, math.inf
        return lower, upper
