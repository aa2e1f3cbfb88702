"""Mechanical joint stops (the TULip knee standing straight on its 0 rad stop), as stiff unilateral springs.

Beyond a range end a stop joint feels ``tau = side * max(0, k depth - side d v)``
with ``depth`` the penetration past the limit (rad), ``side`` +1 at the lower
and -1 at the upper end: a spring-damper that pushes the joint back and never
pulls (the damper cannot make the torque change sign). Every engine applies
the same torque, so the stop is part of the robot, not of the engine.
"""

from __future__ import annotations

import numpy as np

from tulip_qp.model import Robot


class MechanicalStops:
    """Stop torques (N m) for the joints named in ``joints``; stiffness (N m/rad), damping (N m s/rad)."""

    def __init__(self, robot: Robot, joints: tuple[str, ...], stiffness: float, damping: float) -> None:
        self.robot = robot
        self.indices = [index for index, name in enumerate(robot.joint_names) if name in joints]
        self.stiffness = stiffness
        self.damping = damping

    def __bool__(self) -> bool:
        return bool(self.indices)

    def torque(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Torque of the stops at joint state (q, v) (module docstring)."""
        tau = np.zeros(self.robot.nq)
        for index in self.indices:
            for limit, side in ((self.robot.lower[index], 1.0), (self.robot.upper[index], -1.0)):
                depth = side * (limit - q[index])
                if depth > 0.0:
                    tau[index] += side * max(0.0, self.stiffness * depth - side * self.damping * v[index])
        return tau
