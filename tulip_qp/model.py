"""Robot model: load a planar humanoid URDF through Pinocchio and name its parts.

The URDF is the only source of robot numbers. This module reads it, checks the
parts every other module relies on, and returns a :class:`Robot` with the
Pinocchio model and the quantities read off it (foot edges, limits, masses).

Conventions (SI units; world frame = foot frame, x forward, z up):

- the foot is the fixed base, its sole lies in the plane of the ``toe`` and
  ``heel`` frames;
- the sagittal joints ``ankle_pitch`` and ``hip_pitch`` are required,
  ``knee_pitch`` is optional (``dipm.urdf`` has none);
- a frame ``push`` names the default push point;
- joint axes are ``0 -1 0`` in the packaged models so that a positive angle
  tilts a segment backwards, the thesis's convention. Code that needs a
  planar angle uses :meth:`Robot.pitch_sign` instead of assuming this.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
import pinocchio as pin

#: Packaged URDFs: ``tulip_qp/urdf`` in an installed wheel, the repository's ``urdf/`` in a checkout.
URDF_DIR = next(
    (
        path
        for path in (Path(__file__).resolve().parent / "urdf", Path(__file__).resolve().parent.parent / "urdf")
        if (path / "dipm.urdf").is_file()
    ),
    Path(__file__).resolve().parent.parent / "urdf",
)
PACKAGED_MODELS = ("dipm", "tulip")
REQUIRED_FRAMES = ("toe", "heel", "push")
REQUIRED_JOINTS = ("ankle_pitch", "hip_pitch")
GRAVITY = 9.81  # m/s^2, the thesis's value; overrides Pinocchio's 9.81 default


class ModelError(ValueError):
    """A URDF that cannot serve as a planar balancing robot; the message names file and element."""


@dataclass
class Robot:
    """A planar fixed-foot robot loaded from a URDF.

    Attributes
    ----------
    name : str
        Robot name from the URDF.
    path : Path
        The URDF file.
    model : pinocchio.Model
        Pinocchio model, gravity set to ``(0, 0, -GRAVITY)``.
    joint_names : list of str
        Actuated joints in configuration order.
    ankle, hip, knee : int or None
        Index of each sagittal joint in ``q`` (``knee`` is None when absent).
    lower, upper, velocity_limit, effort_limit : ndarray
        Joint ranges (rad), speed limits (rad/s) and torque limits (N m) from the URDF.
    toe_x, heel_x, sole_z : float
        Foot edges along x and the sole height (m, foot frame).
    mass_above_ankle : float
        Mass carried by the ankle (kg): the sum of every body's mass but the foot's (the robot's
        mass less :attr:`foot_mass`), the thesis's m. Its weight is what the ankle and a welded foot
        carry; a free foot's ground force carries the foot too.
    foot_inertia : pinocchio.Inertia
        The foot link's inertia in the foot frame (zero for a massless foot). The fixed-foot model
        leaves it to the ground; the foot-contact mode (:attr:`floating_model`) moves it.
    floating_model : pinocchio.Model
        The same chain with the foot free in the sagittal plane: a root joint of x, z translation
        and pitch about +y (Pinocchio composite PX-PZ-RY, coordinates ``[x, z, pitch, q...]`` in m,
        m, rad; positive pitch about +y lowers the toe) ahead of the joints of :attr:`model`.
    frame_ids : dict
        Pinocchio frame ids of ``toe``, ``heel``, ``push`` and the trunk body.
    trunk_joint : int
        Pinocchio joint id of ``hip_pitch`` (the trunk is its child body).
    """

    name: str
    path: Path
    model: pin.Model
    joint_names: list[str]
    ankle: int
    hip: int
    knee: int | None
    lower: np.ndarray
    upper: np.ndarray
    velocity_limit: np.ndarray
    effort_limit: np.ndarray
    toe_x: float
    heel_x: float
    sole_z: float
    mass_above_ankle: float
    foot_inertia: pin.Inertia = field(default_factory=pin.Inertia.Zero)
    floating_model: pin.Model | None = None
    frame_ids: dict[str, int] = field(default_factory=dict)
    trunk_joint: int = 0

    @cached_property
    def nq(self) -> int:
        """Number of actuated joints."""
        return self.model.nq

    @cached_property
    def foot_mass(self) -> float:
        """Mass of the foot link (kg); 0 for a massless foot."""
        return float(self.foot_inertia.mass)

    @property
    def base_dofs(self) -> int:
        """Coordinates of the free foot in :attr:`floating_model` (x, z, pitch)."""
        return 3

    def floating_configuration(self, q: np.ndarray, foot: np.ndarray | None = None) -> np.ndarray:
        """``[x, z, pitch, q...]`` of :attr:`floating_model` from joint q and the foot's [x, z, pitch] (default 0)."""
        base = np.zeros(self.base_dofs) if foot is None else np.asarray(foot, dtype=float)
        return np.concatenate([base, np.asarray(q, dtype=float)])

    @cached_property
    def gravity(self) -> float:
        """Gravity magnitude (m/s^2)."""
        return float(-self.model.gravity.linear[2])

    @property
    def foot_middle_x(self) -> float:
        """Middle of the support polygon along x (m): the thesis's desired ICP."""
        return 0.5 * (self.toe_x + self.heel_x)

    def data(self) -> pin.Data:
        """A fresh Pinocchio data object (one per user; data is not shared)."""
        return self.model.createData()

    def pitch_sign(self, joint_index: int) -> float:
        """+1 if joint ``joint_index`` turns about -y (thesis convention: positive tilts back), -1 about +y."""
        axis = self._axes[joint_index]
        return 1.0 if axis[1] < 0 else -1.0

    @property
    def trunk_com_offset(self) -> np.ndarray:
        """Trunk CoM in the hip joint frame (m)."""
        return np.array(self.model.inertias[self.trunk_joint].lever)

    @property
    def trunk_mass(self) -> float:
        """Mass of the trunk body (kg)."""
        return float(self.model.inertias[self.trunk_joint].mass)

    @cached_property
    def ankle_joint_id(self) -> int:
        """Pinocchio joint id of ``ankle_pitch`` in :attr:`model` (the foot is its parent body)."""
        return self.model.getJointId("ankle_pitch")

    @cached_property
    def foot_lever(self) -> tuple[float, float]:
        """The foot's CoM ``(x, z)`` in the foot frame (m)."""
        lever = self.foot_inertia.lever
        return float(lever[0]), float(lever[2])

    @cached_property
    def foot_weight_wrench(self) -> np.ndarray:
        """Ground wrench ``[0, m_f g, -m_f g x_f]`` (N, N, N m) that holds the resting foot (foot CoM at x_f)."""
        weight = self.foot_mass * self.gravity
        wrench = np.array([0.0, weight, -weight * float(self.foot_inertia.lever[0])])
        wrench.flags.writeable = False  # shared by every caller
        return wrench

    _axes: list[np.ndarray] = field(default_factory=list, repr=False)


def resolve_urdf(model: str | Path) -> Path:
    """Path of a packaged model name (``dipm``, ``tulip``) or of a user's URDF file."""
    if str(model) in PACKAGED_MODELS:
        return URDF_DIR / f"{model}.urdf"
    path = Path(model)
    if not path.is_file():
        raise ModelError(f"model '{model}': not a packaged model ({', '.join(PACKAGED_MODELS)}) and no such URDF file")
    return path


def _number(path: Path, element: str, key: str, text: str | None) -> float:
    """The finite number of attribute ``key`` of ``element``; ModelError naming both otherwise."""
    try:
        value = float(text)
    except (TypeError, ValueError) as error:
        raise ModelError(f"{path}: {element} {key} '{text}' is not a number") from error
    if not math.isfinite(value):
        raise ModelError(f"{path}: {element} {key} {value} is not finite")
    return value


def _check_xml(path: Path) -> ET.Element:
    """Parse the URDF as XML and check what Pinocchio does not (finite positive masses, limits)."""
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as error:
        raise ModelError(f"{path}: malformed XML ({error})") from error
    if root.tag != "robot":
        raise ModelError(f"{path}: root element is <{root.tag}>, expected <robot>")
    # every pose and axis a finite vector: urdfdom prints its own errors on stderr before failing
    for owner in root:
        for node in owner.iter():
            for key in ("xyz", "rpy"):
                text = node.get(key)
                if text is not None:
                    element = f"{owner.tag} '{owner.get('name')}'"
                    for part in text.split():
                        _number(path, element, f"<{node.tag} {key}>", part)
    for link in root.findall("link"):
        mass = link.find("inertial/mass")
        if mass is None:
            continue
        element = f"link '{link.get('name')}'"
        value = _number(path, element, "<mass value>", mass.get("value"))
        if not value > 0.0:
            raise ModelError(f"{path}: {element} has non-positive mass {value} kg")
        inertia = link.find("inertial/inertia")
        if inertia is not None:
            for key in ("ixx", "iyy", "izz"):
                moment = _number(path, element, f"<inertia {key}>", inertia.get(key, "0"))
                if moment < 0.0:
                    raise ModelError(f"{path}: {element} has negative inertia {key} = {moment} kg m^2")
    for joint in root.findall("joint"):
        if joint.get("type") not in ("revolute", "prismatic"):
            continue
        element = f"joint '{joint.get('name')}'"
        limit = joint.find("limit")
        if limit is None:
            raise ModelError(f"{path}: {element} has no <limit> element")
        for key in ("lower", "upper", "effort", "velocity"):
            if limit.get(key) is None:
                raise ModelError(f"{path}: {element} <limit> lacks attribute '{key}'")
        lower, upper, effort, velocity = (
            _number(path, element, f"<limit {key}>", limit.get(key)) for key in ("lower", "upper", "effort", "velocity")
        )
        if lower >= upper:
            raise ModelError(f"{path}: {element} has lower limit {lower} >= upper limit {upper}")
        if not effort > 0.0:
            raise ModelError(f"{path}: {element} has non-positive effort limit {effort}")
        if not velocity > 0.0:
            raise ModelError(f"{path}: {element} has non-positive velocity limit {velocity}")
    return root


def _floating_model(path: Path) -> pin.Model:
    """The URDF's chain on a sagittal free-flyer: PX, PZ, RY joints composed at the foot (root)."""
    root = pin.JointModelComposite()
    root.addJoint(pin.JointModelPX())
    root.addJoint(pin.JointModelPZ())
    root.addJoint(pin.JointModelRY())
    model = pin.buildModelFromUrdf(str(path), root)
    model.gravity.linear = np.array([0.0, 0.0, -GRAVITY])
    return model


def load_robot(model: str | Path = "dipm") -> Robot:
    """Load a planar robot from a packaged model name or a URDF path.

    Parameters
    ----------
    model
        ``"dipm"``, ``"tulip"`` or the path of a URDF with the same joint and
        frame names (see module docstring).

    Returns
    -------
    Robot
        The loaded robot.

    Raises
    ------
    ModelError
        If the file is missing or malformed, a mass is not positive, a limit is
        missing, or a required joint or frame is absent; the message names the
        file and the element.
    """
    path = resolve_urdf(model)
    _check_xml(path)
    try:
        pin_model = pin.buildModelFromUrdf(str(path))
    except (RuntimeError, ValueError) as error:
        raise ModelError(f"{path}: Pinocchio could not build the model ({error})") from error
    pin_model.gravity.linear = np.array([0.0, 0.0, -GRAVITY])

    names = list(pin_model.names)[1:]
    for joint in REQUIRED_JOINTS:
        if joint not in names:
            raise ModelError(f"{path}: required joint '{joint}' not found (joints: {names})")
    for joint_id in range(1, pin_model.njoints):
        if pin_model.joints[joint_id].nq != 1:
            raise ModelError(f"{path}: joint '{pin_model.names[joint_id]}' is not a 1-DoF joint")
    frame_names = [frame.name for frame in pin_model.frames]
    for frame in REQUIRED_FRAMES:
        if frame not in frame_names:
            raise ModelError(f"{path}: required frame '{frame}' not found (a link or fixed joint)")

    def index(joint: str) -> int:
        return pin_model.joints[pin_model.getJointId(joint)].idx_q

    data = pin_model.createData()
    q0 = pin.neutral(pin_model)
    pin.framesForwardKinematics(pin_model, data, q0)
    toe = data.oMf[pin_model.getFrameId("toe")].translation
    heel = data.oMf[pin_model.getFrameId("heel")].translation
    if not toe[0] > heel[0]:
        raise ModelError(f"{path}: frame 'toe' (x={toe[0]:.3f}) must lie ahead of 'heel' (x={heel[0]:.3f})")
    if abs(toe[2] - heel[2]) > 1e-9:
        raise ModelError(f"{path}: frames 'toe' and 'heel' must lie on one sole height")
    if not heel[0] <= 0.0 <= toe[0]:
        raise ModelError(f"{path}: the ankle must lie above the sole, between 'heel' and 'toe'")

    axes = []
    root = ET.parse(path).getroot()
    xml_axes = {
        joint.get("name"): joint.find("axis").get("xyz") if joint.find("axis") is not None else "1 0 0"
        for joint in root.findall("joint")
    }
    for name in names:
        axis = np.array([float(value) for value in xml_axes[name].split()])
        if abs(abs(axis[1]) - np.linalg.norm(axis)) > 1e-9:
            raise ModelError(f"{path}: joint '{name}' axis {xml_axes[name]} is not along y (planar pitch)")
        axes.append(axis)

    knee = index("knee_pitch") if "knee_pitch" in names else None
    hip_id = pin_model.getJointId("hip_pitch")
    frame_ids = {frame: pin_model.getFrameId(frame) for frame in REQUIRED_FRAMES}
    # inertias[0] is the fixed base's (the foot's) own inertia: the ground carries it, the ankle does not
    mass = float(sum(inertia.mass for inertia in pin_model.inertias[1:]))
    if not math.isfinite(mass) or mass <= 0.0:
        raise ModelError(f"{path}: the mass above the ankle (every link but the foot) is {mass} kg, not positive")
    floating_model = _floating_model(path)
    return Robot(
        name=pin_model.name,
        path=path,
        model=pin_model,
        joint_names=names,
        ankle=index("ankle_pitch"),
        hip=index("hip_pitch"),
        knee=knee,
        lower=np.array(pin_model.lowerPositionLimit),
        upper=np.array(pin_model.upperPositionLimit),
        velocity_limit=np.array(pin_model.velocityLimit),
        effort_limit=np.array(pin_model.effortLimit),
        toe_x=float(toe[0]),
        heel_x=float(heel[0]),
        sole_z=float(toe[2]),
        mass_above_ankle=mass,
        foot_inertia=pin.Inertia(pin_model.inertias[0]),
        floating_model=floating_model,
        frame_ids=frame_ids,
        trunk_joint=hip_id,
        _axes=axes,
    )
