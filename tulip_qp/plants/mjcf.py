"""MJCF for MuJoCo generated from a :class:`tulip_qp.model.Robot`'s Pinocchio numbers.

Nothing here is written per robot: every body, joint and inertia comes from
``robot.model``, so MuJoCo and Pinocchio simulate the same rigid bodies.

Mapping (SI units, world x forward, z up):

- one MuJoCo body per Pinocchio joint i >= 1, named after the Pinocchio body
  (the link attached directly to joint i). Its frame is the Pinocchio joint
  frame: ``pos``/``quat`` of the body are ``model.jointPlacements[i]`` (the
  joint frame in its parent joint's frame); its inertial is
  ``model.inertias[i]`` (mass, ``pos`` = CoM lever in the joint frame,
  ``fullinertia`` = rotational inertia about the CoM in that frame);
- the joint itself sits at the body origin, a hinge (slide for a prismatic
  joint) about Pinocchio's joint axis (``0 -1 0`` in the packaged URDFs), named
  as in ``robot.joint_names``. No range, armature, damping or friction: ranges
  belong to the fall criterion and the stops are applied as torques by the plant;
- fixed foot: the foot is the world, the first joint's body hangs from
  ``worldbody``. Free foot: a body ``foot`` at the world origin with the joints
  ``foot_x`` (slide 1 0 0), ``foot_z`` (slide 0 0 1), ``foot_pitch`` (hinge
  0 1 0), the coordinates and order of ``robot.floating_model``'s PX-PZ-RY root;
  its inertial is ``robot.foot_inertia``, its only geom a box from heel to toe
  whose bottom face is the sole (z = ``sole_z`` in the foot frame), and a floor
  plane at z = ``sole_z`` is the only thing it can touch.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from tulip_qp.model import ModelError, Robot

#: Names of the free foot's joints in MuJoCo, in Pinocchio's floating-root order [x, z, pitch].
FOOT_JOINTS = ("foot_x", "foot_z", "foot_pitch")
FOOT_BODY = "foot"
SOLE_HEIGHT = 0.02  # m, thickness of the foot's collision box (only its bottom face touches the floor)
SOLE_HALF_WIDTH = 0.05  # m, half-width in y; irrelevant to planar motion but a box needs one
AXIS_TOLERANCE = 1e-12


def body_name(model: pin.Model, joint_id: int) -> str:
    """Name of the Pinocchio body carried directly by joint ``joint_id`` (its first BODY frame)."""
    for frame in model.frames:
        if (
            frame.type == pin.FrameType.BODY
            and frame.parentJoint == joint_id
            and model.frames[frame.parentFrame].type == pin.FrameType.JOINT
        ):
            return frame.name
    return model.names[joint_id]  # a joint without a link of its own (cannot come from a URDF)


def _numbers(values) -> str:
    # repr() is the shortest text that parses back to the same double, so no digit is lost to MuJoCo
    return " ".join(repr(float(value)) for value in np.ravel(values))


def _inertial(inertia: pin.Inertia) -> str:
    """``<inertial>`` of a Pinocchio inertia: mass, CoM lever, inertia about the CoM (frame of the body)."""
    matrix = np.asarray(inertia.inertia)
    full = [matrix[0, 0], matrix[1, 1], matrix[2, 2], matrix[0, 1], matrix[0, 2], matrix[1, 2]]
    return f'<inertial pos="{_numbers(inertia.lever)}" mass="{float(inertia.mass)!r}" fullinertia="{_numbers(full)}"/>'


def _joint(model: pin.Model, joint_id: int) -> str:
    """``<joint>`` of a 1-DoF Pinocchio joint: its motion subspace S (local frame) gives type and axis."""
    joint = model.joints[joint_id]
    data = joint.createData()
    joint.calc(data, pin.neutral(model)[joint.idx_q : joint.idx_q + joint.nq])
    motion = np.asarray(data.S).reshape(6)  # [linear, angular] velocity per unit joint rate
    angular, linear = motion[3:], motion[:3]
    kind, axis = ("hinge", angular) if np.linalg.norm(angular) > AXIS_TOLERANCE else ("slide", linear)
    return f'<joint name="{model.names[joint_id]}" type="{kind}" axis="{_numbers(axis)}"/>'


def _body(model: pin.Model, joint_id: int, indent: str) -> list[str]:
    """The MJCF lines of joint ``joint_id``'s body and, nested, of every joint below it."""
    placement = pin.SE3ToXYZQUAT(model.jointPlacements[joint_id])  # [x, y, z, qx, qy, qz, qw]
    quat = [placement[6], placement[3], placement[4], placement[5]]  # MuJoCo wants w first
    lines = [
        f'{indent}<body name="{body_name(model, joint_id)}" pos="{_numbers(placement[:3])}" quat="{_numbers(quat)}">',
        f"{indent}  {_inertial(model.inertias[joint_id])}",
        f"{indent}  {_joint(model, joint_id)}",
    ]
    for child in range(joint_id + 1, model.njoints):
        if model.parents[child] == joint_id:
            lines += _body(model, child, indent + "  ")
    return lines + [f"{indent}</body>"]


def mjcf_from_robot(
    robot: Robot,
    free_foot: bool,
    friction: float = 0.7,
    solref: tuple[float, float] = (0.02, 1.0),
    solimp: tuple[float, float, float, float, float] = (0.9, 0.95, 0.001, 0.5, 2.0),
    timestep: float = 1e-3,
    integrator: str = "RK4",
) -> str:
    """MJCF text of ``robot`` with a fixed foot or a free foot on a floor (module docstring).

    Parameters
    ----------
    robot
        The robot; only its Pinocchio model, foot inertia, foot edges and gravity are read.
    free_foot
        False: the foot is the world. True: a free foot body on the floor plane.
    friction
        Coulomb coefficient mu of the foot-floor contact; torsional 0.005 and rolling 1e-4 (MuJoCo's).
    solref, solimp
        MuJoCo contact softness of the foot-floor contact (MuJoCo's defaults by default).
    timestep, integrator
        MuJoCo ``<option>`` (s, and one of MuJoCo's integrator names).

    Returns
    -------
    str
        The MJCF document.

    Raises
    ------
    ModelError
        For a free foot without mass: MuJoCo rejects a moving body without mass and inertia.
    """
    model = robot.model
    if free_foot and not robot.foot_mass > 0.0:
        raise ModelError(f"{robot.path}: MuJoCo needs a foot link with mass for a free foot; it has none")
    roots = [joint_id for joint_id in range(1, model.njoints) if model.parents[joint_id] == 0]
    lines = [
        f'<mujoco model="{robot.name}">',
        # inertias only from <inertial>: the collision geoms must not add mass
        '  <compiler angle="radian" inertiafromgeom="false"/>',
        f'  <option timestep="{timestep!r}" integrator="{integrator}" gravity="0 0 {-robot.gravity!r}"/>',
        "  <worldbody>",
    ]
    if not free_foot:
        for root in roots:
            lines += _body(model, root, "    ")
    else:
        lines += _floor_and_foot(robot, roots, friction, solref, solimp)
    return "\n".join(lines + ["  </worldbody>", "</mujoco>", ""])


def _floor_and_foot(robot: Robot, roots: list[int], friction: float, solref, solimp) -> list[str]:
    """The floor plane and the free foot body on it, the chain's ``roots`` inside it (MJCF lines)."""
    # The contact pair is mixed from both geoms' parameters: give both the same so they are exact.
    contact = (
        f'condim="3" friction="{_numbers([friction, 0.005, 0.0001])}" '
        f'solref="{_numbers(solref)}" solimp="{_numbers(solimp)}"'
    )
    centre = [0.5 * (robot.toe_x + robot.heel_x), 0.0, robot.sole_z + 0.5 * SOLE_HEIGHT]
    size = [0.5 * (robot.toe_x - robot.heel_x), SOLE_HALF_WIDTH, 0.5 * SOLE_HEIGHT]
    # contype/conaffinity: the sole (1/0) collides with the floor (0/1) and nothing else collides at all
    lines = [
        f'    <geom name="floor" type="plane" pos="0 0 {robot.sole_z!r}" size="0 0 1" '
        f'contype="0" conaffinity="1" {contact}/>',
        f'    <body name="{FOOT_BODY}" pos="0 0 0">',
        f"      {_inertial(robot.foot_inertia)}",
        f'      <joint name="{FOOT_JOINTS[0]}" type="slide" axis="1 0 0"/>',
        f'      <joint name="{FOOT_JOINTS[1]}" type="slide" axis="0 0 1"/>',
        f'      <joint name="{FOOT_JOINTS[2]}" type="hinge" axis="0 1 0"/>',
        f'      <geom name="sole" type="box" pos="{_numbers(centre)}" size="{_numbers(size)}" '
        f'contype="1" conaffinity="0" {contact}/>',
    ]
    for root in roots:
        lines += _body(robot.model, root, "      ")
    return lines + ["    </body>"]
