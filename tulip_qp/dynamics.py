"""Rigid-body dynamics through Pinocchio: external pushes, ground wrench, the CoM above the foot.

Frames and units: world = foot frame (x forward, z up), SI units. Planar
wrenches are ``[F_x, F_z, M_y]`` with ``M_y`` about +y at the foot-frame
origin (the ankle's projection on the ground in the packaged models).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from tulip_qp.model import Robot


def push_forces(
    robot: Robot,
    data: pin.Data,
    frame_id: int,
    force_world: np.ndarray,
    point_local: np.ndarray | None = None,
    model: pin.Model | None = None,
) -> list:
    """External forces for Pinocchio (one ``pin.Force`` per joint, local frames).

    A pure force ``force_world`` (N, world frame) acts at ``point_local`` (m, in frame
    ``frame_id``; default its origin). ``data`` must hold the forward kinematics of the current q
    of ``model`` (default ``robot.model``; ``robot.floating_model`` for a free foot).
    """
    model = robot.model if model is None else model
    fext = pin.StdVec_Force()
    fext.extend(pin.Force.Zero() for _ in range(model.njoints))
    frame = model.frames[frame_id]
    set_push_force(data, frame.parentJoint, frame.placement, force_world, point_local, fext)
    return fext


def set_push_force(
    data: pin.Data,
    joint: int,
    placement: pin.SE3,
    force_world: np.ndarray,
    point_local: np.ndarray | None,
    fext: pin.StdVec_Force,
) -> None:
    """Write :func:`push_forces`' one non-zero entry into ``fext`` (a vector reused step after step).

    ``joint`` and ``placement`` are the push frame's parent joint and its placement there. Each
    read of a Pinocchio object from Python builds one (0.6-2 us), so the caller keeps them; and
    Pinocchio takes a ``StdVec_Force`` as it is, where a Python list is converted on every call.
    """
    joint_placement = data.oMi[joint]
    placement = joint_placement * placement
    point = placement.translation if point_local is None else placement.act(point_local)
    world = pin.Force(force_world, cross(point, force_world))
    fext[joint] = joint_placement.actInv(world)


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x b`` of two 3-vectors (numpy's general ``np.cross`` costs ~20 us a call in the inner loop)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def point_jacobian_x(robot: Robot, data: pin.Data, q: np.ndarray, frame_id: int, point_local: np.ndarray) -> np.ndarray:
    """Row d x / d q (m/rad) of a point fixed in the parent body of frame ``frame_id``.

    ``point_local`` is given in that frame. Used for generalised forces.
    """
    model = robot.model
    pin.computeJointJacobians(model, data, q)
    frame = model.frames[frame_id]
    joint = frame.parentJoint
    placement = data.oMi[joint] * frame.placement
    jacobian = pin.getJointJacobian(model, data, joint, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    lever = placement.act(point_local) - data.oMi[joint].translation
    # velocity of the point = v_joint_origin + omega x lever
    return jacobian[0] + jacobian[4] * lever[2] - jacobian[5] * lever[1]


def ground_wrench(
    robot: Robot,
    data: pin.Data,
    q: np.ndarray,
    v: np.ndarray,
    a: np.ndarray,
    fext: list | None = None,
    ankle_torque_correction: float = 0.0,
) -> np.ndarray:
    """Ground-reaction wrench ``[F_x, F_z, M_y]`` on the fixed foot, by RNEA.

    The foot does not move, so the ground's wrench on it is the wrench the
    ankle joint transmits into the leg, ``data.f`` of the ankle after RNEA with
    the realised accelerations ``a`` and the external forces ``fext``, plus
    the foot's own weight at its CoM (:attr:`tulip_qp.model.Robot.foot_weight_wrench`).

    RNEA does not update the placements ``data.oMi``: this function runs the
    forward kinematics of ``q`` itself first.

    ``ankle_torque_correction`` (N m) removes a generalised torque that acts
    on the ankle without passing through the foot; only the thesis's printed
    push model (``tulip_qp.push``) needs it.
    """
    model = robot.model
    pin.forwardKinematics(model, data, q)
    if fext is None:
        pin.rnea(model, data, q, v, a)
    else:
        pin.rnea(model, data, q, v, a, fext)
    ankle_id = robot.ankle_joint_id
    local = data.f[ankle_id]
    if ankle_torque_correction:
        # the joint torque is axis . moment: remove the correction along the axis
        local = pin.Force(local)
        local.angular = local.angular - ankle_torque_correction * _joint_axis(robot, robot.ankle)
    world = data.oMi[ankle_id].act(local)
    linear, angular = world.linear, world.angular
    weight = robot.foot_weight_wrench
    return np.array([linear[0] + weight[0], linear[2] + weight[1], angular[1] + weight[2]])


def _joint_axis(robot: Robot, index: int) -> np.ndarray:
    """Unit axis of joint ``index`` in its local frame (planar pitch: +-y)."""
    return np.array([0.0, -robot.pitch_sign(index), 0.0])


def com_above_foot(
    robot: Robot, model: pin.Model, data: pin.Data, q: np.ndarray, v: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """World CoM ``[x, z]`` (m) and velocity (m/s) of the bodies above the foot, on the free-foot model.

    The thesis's m and CoM: the whole model's CoM minus the foot's. The foot is the root, its
    coordinates ``[x, z, pitch]`` (pitch about +y), so its CoM at lever ``l`` (foot frame) is
    ``[x, z] + R_y(pitch) l`` in closed form. Runs the forward kinematics of (q, v) on ``data``.
    """
    pin.centerOfMass(model, data, q, v)
    foot_x, foot_z, pitch = q[:3].tolist()
    foot_vx, foot_vz, pitch_rate = v[:3].tolist()
    lever_x, lever_z = robot.foot_lever
    c, s = math.cos(pitch), math.sin(pitch)
    offset_x, offset_z = c * lever_x + s * lever_z, -s * lever_x + c * lever_z
    com_x, _, com_z = data.com[0].tolist()
    com_vx, _, com_vz = data.vcom[0].tolist()
    foot_mass, mass = robot.foot_mass, robot.mass_above_ankle
    total = mass + foot_mass
    com = (
        (total * com_x - foot_mass * (foot_x + offset_x)) / mass,
        (total * com_z - foot_mass * (foot_z + offset_z)) / mass,
    )
    com_velocity = (
        (total * com_vx - foot_mass * (foot_vx + pitch_rate * offset_z)) / mass,
        (total * com_vz - foot_mass * (foot_vz - pitch_rate * offset_x)) / mass,
    )
    return np.array(com), np.array(com_velocity)
