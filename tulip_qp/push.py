"""Gaussian pushes (thesis eq. 4-3) and how they enter the dynamics.

F_d(t) = a exp(-(t - c)^2 / (2 sigma^2)), horizontal, in N. Its impulse over
all time is a sigma sqrt(2 pi) (N s). Defaults: centre c = 0.1 s, sigma =
0.08 / 6 s, so that +-3 sigma spans the thesis's 0.08 s push.

Two push models:

- ``"force"`` (correct physics): a horizontal force at a push point, passed to
  Pinocchio as an external force.
- ``"thesis-printed"``: the generalised force of thesis Appendix B-7d as
  printed, Q = [-P l1 cos(phi_a), -P (l2 / 2) cos(phi_a + phi_h)]. Its first
  row is the moment of P about the ankle with the lever of the *hip* (l1 cos
  phi_a) instead of the lever of the trunk CoM (l1 cos phi_a + l2/2 cos(phi_a
  + phi_h)), so the push turns the robot less about the ankle than a force at
  the trunk CoM would. Generalised to any chain: joints below the hip see the
  push with the hip's lever, the hip and above with the push point's lever.
  It exists only to explain the thesis's numbers.

The push point is a frame of the URDF (its origin), ``"trunk_com"``, or a height
h in m above the hip: the point (0, 0, h) of the trunk's frame (the hip joint's),
on the trunk's axis, given as a number or as a string that reads as one
(``"0.3"``, as the command line passes it). A frame of the URDF keeps its
meaning even if its name reads as a number. A height must lie on the trunk: within
the z extent of the trunk link's box, cylinder and sphere geometry in the URDF.
"""

from __future__ import annotations

import math
import numbers
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from tulip_qp.dynamics import point_jacobian_x, push_forces, set_push_force
from tulip_qp.model import ModelError, Robot
from tulip_qp.validation import check_choice, check_number

PUSH_MODELS = ("force", "thesis-printed")
DEFAULT_SIGMA = 0.08 / 6.0
DEFAULT_CENTRE = 0.1


@dataclass(frozen=True)
class GaussianPush:
    """A horizontal Gaussian push.

    Attributes
    ----------
    peak : float
        Amplitude a (N), >= 0; the direction is given by ``direction``.
    centre : float
        Time of the peak c (s).
    sigma : float
        Width sigma (s).
    direction : int
        +1 pushes forward (towards the toe, +x), -1 backward.
    frame : str or float
        Push point (module docstring): a frame name (``"push"`` by default), ``"trunk_com"``, or a
        height above the hip in m.
    model : str
        ``"force"`` or ``"thesis-printed"`` (see module docstring).
    """

    peak: float
    centre: float = DEFAULT_CENTRE
    sigma: float = DEFAULT_SIGMA
    direction: int = 1
    frame: str | float = "push"
    model: str = "force"

    def __post_init__(self) -> None:
        _check_sigma(self.sigma)
        check_number("push", "peak force", self.peak, 0, unit="N")
        check_number("push", "centre", self.centre, why="s")
        check_choice("push", "direction", self.direction, (1, -1))
        check_choice("push", "model", self.model, PUSH_MODELS)

    @classmethod
    def from_impulse(cls, impulse: float, **kwargs) -> GaussianPush:
        """Push whose total impulse is ``impulse`` (N s): a = I / (sigma sqrt(2 pi))."""
        check_number("push", "impulse", impulse, 0, MAX_IMPULSE, unit="N s")
        sigma = kwargs.get("sigma", DEFAULT_SIGMA)
        _check_sigma(sigma)  # before dividing by it: a bad sigma would otherwise surface as a bad peak
        return cls(peak=impulse / (sigma * math.sqrt(2.0 * math.pi)), **kwargs)

    @property
    def impulse(self) -> float:
        """Total impulse a sigma sqrt(2 pi) (N s)."""
        return self.peak * self.sigma * math.sqrt(2.0 * math.pi)

    @property
    def end_time(self) -> float:
        """c + 3 sigma (s): the push is over for practical purposes."""
        return self.centre + 3.0 * self.sigma

    def force(self, t: float) -> float:
        """Signed horizontal force F_d(t) (N)."""
        return self.direction * self.peak * math.exp(-((t - self.centre) ** 2) / (2.0 * self.sigma**2))


#: Push directions by name: forward towards the toe (+1), backward towards the heel (-1).
DIRECTIONS = {"forward": 1, "backward": -1}

#: Widest push (s): +-3 sigma = 6 s is a lean, not a push, and a run's length grows with it.
MAX_SIGMA = 1.0

#: Largest push impulse (N s) any command takes: ten times the largest limit of the packaged robots
#: and the bound (about 9 N s), five times a search's default maximum (20 N s).
MAX_IMPULSE = 100.0


def _check_sigma(sigma: float) -> None:
    """Raise ``ValueError`` naming ``sigma`` unless it is a finite width in (0, MAX_SIGMA] s."""
    check_number("push", "sigma", sigma, 0, MAX_SIGMA, strict_minimum=True, unit="s", why="a push, not a lean")


def push_height(frame: str | float) -> float | None:
    """The height above the hip (m) that a push point names, or None if it names a frame.

    Parameters
    ----------
    frame
        A push point (module docstring): a real number or a string that reads as one is a height.
    """
    if isinstance(frame, bool):
        return None
    if isinstance(frame, numbers.Real):
        return float(frame)
    try:
        return float(frame)
    except (TypeError, ValueError):
        return None


def trunk_extent(robot: Robot) -> tuple[float, float]:
    """Lowest and highest z (m) of the trunk link's geometry in its frame (the hip joint's).

    Reads the ``<visual>`` and ``<collision>`` boxes, cylinders and spheres of the trunk link (the
    child of ``hip_pitch``) in the URDF, with their origins' offsets and rotations.

    Raises
    ------
    ModelError
        If the trunk link has no such geometry: a push height could not be checked against it.
    """
    link_name = robot.model.frames[_body_frame(robot)].name
    link = next(
        (link for link in ET.parse(robot.path).getroot().findall("link") if link.get("name") == link_name), None
    )
    spans = []
    for element in [] if link is None else link.findall("visual") + link.findall("collision"):
        origin = element.find("origin")
        xyz = np.array((origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split(), dtype=float)
        rpy = np.array((origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split(), dtype=float)
        vertical = pin.rpy.rpyToMatrix(*rpy)[2]  # z of the world-in-link axes: row 2 of the rotation
        geometry = element.find("geometry")
        shape = None if geometry is None else next(iter(geometry), None)
        if shape is None:
            continue
        if shape.tag == "box":
            reach = float(np.abs(vertical) @ (0.5 * np.array(shape.get("size").split(), dtype=float)))
        elif shape.tag == "cylinder":
            radius, length = float(shape.get("radius")), float(shape.get("length"))
            reach = abs(vertical[2]) * 0.5 * length + radius * math.sqrt(max(0.0, 1.0 - vertical[2] ** 2))
        elif shape.tag == "sphere":
            reach = float(shape.get("radius"))
        else:
            continue
        spans.append((xyz[2] - reach, xyz[2] + reach))
    if not spans:
        raise ModelError(
            f"{robot.path}: link '{link_name}' has no box, cylinder or sphere geometry to check a push height "
            "against; push at a frame instead"
        )
    return float(min(low for low, _ in spans)), float(max(high for _, high in spans))


class PushApplicator:
    """Turns a push force into Pinocchio inputs for one robot (external forces or a generalised force).

    Raises
    ------
    ModelError
        If the push point is neither a frame of the URDF, ``"trunk_com"`` nor a height on the trunk
        (:func:`trunk_extent`); the message names the point.
    """

    def __init__(self, robot: Robot, push: GaussianPush) -> None:
        model = robot.model
        names = [frame.name for frame in model.frames]
        height = None if push.frame in names else push_height(push.frame)
        if push.frame == "trunk_com":
            self.frame_id = _body_frame(robot)
            self.point = robot.trunk_com_offset
        elif push.frame in names:
            self.frame_id = model.getFrameId(push.frame)
            self.point = np.zeros(3)
        elif height is not None:
            low, high = trunk_extent(robot)
            if not low <= height <= high:
                raise ModelError(
                    f"{robot.path}: push height {height} m above the hip is outside the trunk "
                    f"({low:.3f} to {high:.3f} m above the hip)"
                )
            self.frame_id = _body_frame(robot)
            self.point = np.array([0.0, 0.0, height])
        else:
            raise ModelError(f"{robot.path}: push frame '{push.frame}' not found")
        self.robot = robot
        self.push = push
        self.floating_frame_id = robot.floating_model.getFrameId(model.frames[self.frame_id].name)
        #: the push frame's parent joint and its placement there, in each model, read once
        self.parent = _parent(model, self.frame_id)
        self.floating_parent = _parent(robot.floating_model, self.floating_frame_id)

    def generalised_force(self, data: pin.Data, q: np.ndarray, force_x: float) -> np.ndarray:
        """Generalised force of the push (N m per joint) for the chosen push model.

        For ``"force"`` this is J_x^T F (the same as the external force); for
        ``"thesis-printed"`` it is eq. B-7d as printed (see module docstring).
        """
        robot = self.robot
        row = point_jacobian_x(robot, data, q, self.frame_id, self.point)
        if self.push.model == "force":
            return row * force_x
        hip_frame = _hip_frame(robot)
        hip_row = point_jacobian_x(robot, data, q, hip_frame, np.zeros(3))
        row = row.copy()
        row[: robot.hip] = hip_row[: robot.hip]
        return row * force_x

    def generalised_force_physical(self, data: pin.Data, q: np.ndarray, force_x: float) -> np.ndarray:
        """Generalised force J_x^T F of the horizontal force at the push point (N m per joint)."""
        return point_jacobian_x(self.robot, data, q, self.frame_id, self.point) * force_x

    def external_forces(self, data: pin.Data, force_x: float, out: pin.StdVec_Force | None = None):
        """Pinocchio external forces of a horizontal force at the push point (needs forward kinematics).

        ``out``: a vector of ``model.njoints`` forces, zero but at the push's joint, filled in place
        (the plants reuse one) and returned; default a new one."""
        force = np.array([force_x, 0.0, 0.0])
        if out is None:
            return push_forces(self.robot, data, self.frame_id, force, self.point)
        set_push_force(data, *self.parent, force, self.point, out)
        return out

    def floating_external_forces(self, data: pin.Data, force_x: float, out: pin.StdVec_Force | None = None):
        """The same for ``robot.floating_model`` (free foot); ``data`` of that model with its kinematics."""
        model, force = self.robot.floating_model, np.array([force_x, 0.0, 0.0])
        if out is None:
            return push_forces(self.robot, data, self.floating_frame_id, force, self.point, model)
        set_push_force(data, *self.floating_parent, force, self.point, out)
        return out

    def point_world(self, data: pin.Data) -> np.ndarray:
        """World position of the push point (needs forward kinematics)."""
        frame = self.robot.model.frames[self.frame_id]
        return (data.oMi[frame.parentJoint] * frame.placement).act(self.point)


def _parent(model: pin.Model, frame_id: int) -> tuple[int, pin.SE3]:
    """The parent joint of frame ``frame_id`` and the frame's placement in it."""
    frame = model.frames[frame_id]
    return frame.parentJoint, pin.SE3(frame.placement)


def _body_frame(robot: Robot) -> int:
    """Frame id of the trunk body (the child link of ``hip_pitch``)."""
    model = robot.model
    for frame_id, frame in enumerate(model.frames):
        if frame.type == pin.FrameType.BODY and frame.parentJoint == robot.trunk_joint:
            return frame_id
    raise ModelError(f"{robot.path}: no body frame attached to 'hip_pitch'")


def _hip_frame(robot: Robot) -> int:
    """Frame id of the hip joint."""
    return robot.model.getFrameId("hip_pitch")
