"""What a fallen robot does after its log ends: rigid tipping about the foot edge.

A run log stops at the fall. To keep a fall visible in the playback, the last
logged posture is frozen and the whole robot, foot included, is turned as one
rigid body about the edge it tips over (the toe if the last ICP lies ahead of
the foot's middle, else the heel) under gravity:

    I_p theta'' = m g (x_G(theta) - x_p),     theta about +y, at the edge p,

with I_p the composite inertia about the edge and the initial rate from the
angular momentum about the edge, both from Pinocchio (``ccrba``). The ground
stops it turning the other way (theta keeps the tipping sign), and it stops
when the CoM comes down to the sole height (lying on the ground). This is a
picture of the fall, not a simulation of it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from tulip_qp.model import Robot


@dataclass(frozen=True)
class Tipping:
    """A rigid tipping motion about the edge ``pivot_x`` (m, foot frame, at the sole height).

    Attributes
    ----------
    t : ndarray
        Time since the end of the log (s).
    theta : ndarray
        Rotation about +y of the whole robot about the edge (rad); > 0 tips forward.
    pivot_x : float
        x of the edge (toe or heel) (m).
    pivot_z : float
        Sole height (m).
    """

    t: np.ndarray
    theta: np.ndarray
    pivot_x: float
    pivot_z: float

    def transform(self, time: float) -> np.ndarray:
        """Homogeneous 4x4 transform of the robot ``time`` s after the log's end (foot frame)."""
        angle = float(np.interp(time, self.t, self.theta))
        return rotation_about_edge(angle, self.pivot_x, self.pivot_z)


def rotation_about_edge(theta: float, pivot_x: float, pivot_z: float) -> np.ndarray:
    """4x4 rotation by ``theta`` (rad) about the y axis through (pivot_x, *, pivot_z)."""
    c, s = math.cos(theta), math.sin(theta)
    rotation = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    pivot = np.array([pivot_x, 0.0, pivot_z])
    matrix = np.eye(4)
    matrix[:3, :3] = rotation
    matrix[:3, 3] = pivot - rotation @ pivot
    return matrix


def tipping_motion(
    robot: Robot, q: np.ndarray, v: np.ndarray, icp_x: float, duration: float = 1.0, dt: float = 1e-3
) -> Tipping:
    """Rigid tipping of ``robot`` frozen at (q, v) about the toe or heel (module docstring).

    Parameters
    ----------
    robot
        The robot.
    q, v
        Last logged joint positions (rad) and velocities (rad/s).
    icp_x
        Last logged ICP (m): ahead of the foot's middle tips over the toe, else the heel.
    duration
        Length of the motion (s).
    dt
        Integration step (s).
    """
    model, data = robot.model, robot.data()
    forward = icp_x >= robot.foot_middle_x
    pivot_x = robot.toe_x if forward else robot.heel_x
    pivot = np.array([pivot_x, 0.0, robot.sole_z])
    pin.ccrba(model, data, q, v)
    com = np.array(data.com[0])
    com_velocity = np.array(data.vcom[0])
    lever = com - pivot
    mass = robot.mass
    inertia = float(data.Ig.inertia[1, 1]) + mass * (lever[0] ** 2 + lever[2] ** 2)
    momentum = float(data.hg.angular[1]) + mass * float(np.cross(lever, com_velocity)[1])
    sign = 1.0 if forward else -1.0
    steps = max(1, int(round(duration / dt)))
    theta = np.zeros(steps + 1)
    rate = momentum / inertia
    angle = 0.0
    for k in range(steps):
        c, s = math.cos(angle), math.sin(angle)
        x = lever[0] * c + lever[2] * s
        z = -lever[0] * s + lever[2] * c
        if z <= 0.0:  # the CoM came down to the sole: lying on the ground
            rate = 0.0
        else:
            rate += dt * mass * robot.gravity * x / inertia
        angle += dt * rate
        if sign * angle < 0.0:
            angle, rate = 0.0, 0.0
        theta[k + 1] = angle
    return Tipping(t=np.arange(steps + 1) * dt, theta=theta, pivot_x=pivot_x, pivot_z=robot.sole_z)
