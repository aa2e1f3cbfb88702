"""What a fallen robot does after its log ends: rigid tipping about the foot edge.

A run log stops at the fall. To keep a fall visible in the playback, the last
logged posture is frozen and the whole robot, foot included, is turned as one
rigid body about the edge it tips over under gravity:

    I_p theta'' = m g (x_G(theta) - x_p),     theta about +y, at the edge p,

with I_p the composite inertia about the edge and the initial rate from the
angular momentum about the edge, both from Pinocchio (``ccrba``). The ground
stops it turning the other way (theta keeps the tipping sign), and it stops
when the CoM comes down to the edge's height (lying on the ground). This is a
picture of the fall, not a simulation of it.

On the fixed foot the edge is the toe if the last ICP lies ahead of the foot's
middle, else the heel, at the sole height; the model is ``robot.model``. With
a free foot (``foot_q`` given) the motion continues from the logged floating
state: ``robot.floating_model`` at ``[foot_q, q]`` (its mass and momentum
include the foot's), turned about the world position of the edge the foot
tips over (the toe if its pitch is positive, the heel if negative, the ICP
rule while the foot is flat).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from tulip_qp.model import Robot


@dataclass(frozen=True)
class Tipping:
    """A rigid tipping motion about the edge at (``pivot_x``, ``pivot_z``) (m, world frame).

    Attributes
    ----------
    t : ndarray
        Time since the end of the log (s).
    theta : ndarray
        Rotation about +y of the whole robot about the edge (rad); > 0 tips forward.
    pivot_x : float
        x of the edge (toe or heel) (m); on the fixed foot, in the foot frame.
    pivot_z : float
        Height of the edge (m): the sole height on the fixed foot.
    edge : str
        Which edge it is, ``"toe"`` or ``"heel"``.
    """

    t: np.ndarray
    theta: np.ndarray
    pivot_x: float
    pivot_z: float
    edge: str = "toe"

    def transform(self, time: float) -> np.ndarray:
        """Homogeneous 4x4 transform of the robot ``time`` s after the log's end (world frame)."""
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


#: Foot pitch (rad) above which a free foot tips over the edge it has turned towards.
FOOT_TIPPED = 1e-3


def tipping_motion(
    robot: Robot,
    q: np.ndarray,
    v: np.ndarray,
    icp_x: float,
    duration: float = 1.0,
    dt: float = 1e-3,
    foot_q: np.ndarray | None = None,
    foot_v: np.ndarray | None = None,
) -> Tipping:
    """Rigid tipping of ``robot`` frozen at (q, v) about the toe or heel (module docstring).

    Parameters
    ----------
    robot
        The robot.
    q, v
        Last logged joint positions (rad) and velocities (rad/s).
    icp_x
        Last logged ICP (m, from the foot's x): ahead of the foot's middle tips over the toe, else the heel
        (with a free foot only while it is flat).
    duration
        Length of the motion (s).
    dt
        Integration step (s).
    foot_q, foot_v
        Last logged free-foot pose [x, z, pitch] and its velocity (m, rad, m/s, rad/s); None: the fixed foot.

    Returns
    -------
    Tipping
        The rotation angle over time and the edge it turns about.
    """
    if foot_q is None:
        model, data = robot.model, robot.data()
        forward = icp_x >= robot.foot_middle_x
        pivot_x = robot.toe_x if forward else robot.heel_x
        pivot = np.array([pivot_x, 0.0, robot.sole_z])
        mass = robot.mass_above_ankle
        pin.ccrba(model, data, q, v)
    else:
        model = robot.floating_model
        data = model.createData()
        pitch = float(foot_q[2])
        forward = pitch > 0.0 if abs(pitch) > FOOT_TIPPED else icp_x >= robot.foot_middle_x
        configuration = robot.floating_configuration(q, foot_q)
        velocity = np.concatenate([np.zeros(robot.base_dofs) if foot_v is None else foot_v, v])
        pin.framesForwardKinematics(model, data, configuration)
        pivot = np.array(data.oMf[model.getFrameId("toe" if forward else "heel")].translation)
        pivot[1] = 0.0
        mass = float(pin.computeTotalMass(model))
        pin.ccrba(model, data, configuration, velocity)
    com = np.array(data.com[0])
    com_velocity = np.array(data.vcom[0])
    lever = com - pivot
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
        if z <= 0.0:  # the CoM came down to the edge's height: lying on the ground
            rate = 0.0
        else:
            rate += dt * mass * robot.gravity * x / inertia
        angle += dt * rate
        if sign * angle < 0.0:
            angle, rate = 0.0, 0.0
        theta[k + 1] = angle
    edge = "toe" if forward else "heel"
    return Tipping(np.arange(steps + 1) * dt, theta, pivot_x=float(pivot[0]), pivot_z=float(pivot[2]), edge=edge)
