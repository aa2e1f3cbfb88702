"""The state quantities one QP step is built from, computed by one Pinocchio pass into fixed buffers.

The controller's model is Pinocchio's ``robot.floating_model``: the foot free in the sagittal plane
(coordinates ``[x, z, pitch]``, pitch about +y) with its URDF mass, the joints above it (the role
pink's ``Configuration`` plays for pink's tasks). One ``computeAllTerms`` per step gives the mass
matrix ``M``, the nonlinear effects ``h = C v + g``, the gravity torques, the joint Jacobians and the
whole robot's CoM and its Jacobian; the momentum observer adds the Coriolis matrix (one more pass).
The rest is closed-form planar kinematics of the foot, whose pose is the root joint's coordinates:

    foot point p (in the foot's frame)  ->  world offset from the foot's origin  R_y(pitch) p,
    R_y(pitch) p = [cos p_x + sin p_z,  -sin p_x + cos p_z]   (x, z; c, s of the foot pitch)

Frames and units: world axes x forward, z up; SI units. Every array is allocated once; ``update``
overwrites them, so a caller that keeps a value across steps must copy it.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
from numba import njit

from tulip_qp.model import Robot

FOOT = 3  # foot coordinates [x, z, pitch] ahead of the joints in the free-foot model
CONTACT_FORCES = 4  # [f_x_heel, f_z_heel, f_x_toe, f_z_toe]


def chain_below_trunk(robot: Robot) -> list[int]:
    """Indices in q of the joints between the foot and the trunk (the hip included)."""
    model = robot.model
    joints = []
    joint = robot.trunk_joint
    while joint > 0:
        joints.append(model.joints[joint].idx_q)
        joint = model.parents[joint]
    return joints


@njit(cache=True)
def state_kernel(
    upper_mass: np.ndarray,
    nonlinear_in: np.ndarray,
    gravity_in: np.ndarray,
    com_world: np.ndarray,
    com_jacobian: np.ndarray,
    configuration: np.ndarray,
    velocity: np.ndarray,
    constants: np.ndarray,
    trunk_row: np.ndarray,
    mass: np.ndarray,
    nonlinear: np.ndarray,
    gravity: np.ndarray,
    bias: np.ndarray,
    contact_matrix: np.ndarray,
    com: np.ndarray,
    com_velocity: np.ndarray,
    scalars: np.ndarray,
) -> None:
    """Everything :meth:`StepState.update` derives from Pinocchio's pass, in place (module docstring).

    ``constants``: heel x, z, toe x, z, the foot's CoM lever x, z (m, foot frame), the mass above
    the foot and the foot's (kg), the trunk pitch at q = 0 less its linear part (rad). ``trunk_row``:
    d trunk pitch / d [foot_q, q]. ``scalars`` receives the trunk's pitch and rate. Compiled
    (numba): as Python it cost eight times the Pinocchio pass it follows.
    """
    nv = len(configuration)
    for i in range(nv):  # computeAllTerms fills the upper triangle only
        for j in range(nv):
            mass[i, j] = upper_mass[i, j] if j >= i else upper_mass[j, i]
        nonlinear[i] = nonlinear_in[i]
        gravity[i] = gravity_in[i]
        bias[i] = nonlinear_in[i]
    heel_x, heel_z, toe_x, toe_z, lever_x, lever_z, mass_above, foot_mass, pitch_offset = constants
    foot_x, foot_z, pitch = configuration[0], configuration[1], configuration[2]
    foot_vx, foot_vz, pitch_rate = velocity[0], velocity[1], velocity[2]
    c, s = math.cos(pitch), math.sin(pitch)
    contact_matrix[2, 0] = -s * heel_x + c * heel_z  # r_z: moment of f_x
    contact_matrix[2, 1] = -(c * heel_x + s * heel_z)  # -r_x: moment of f_z
    contact_matrix[2, 2] = -s * toe_x + c * toe_z
    contact_matrix[2, 3] = -(c * toe_x + s * toe_z)
    # the foot's CoM taken out of the whole robot's
    offset_x, offset_z = c * lever_x + s * lever_z, -s * lever_x + c * lever_z
    com_vx = com_vz = 0.0
    for j in range(nv):
        com_vx += com_jacobian[0, j] * velocity[j]
        com_vz += com_jacobian[2, j] * velocity[j]
    total = mass_above + foot_mass
    com[0] = (total * com_world[0] - foot_mass * (foot_x + offset_x)) / mass_above - foot_x
    com[1] = (total * com_world[2] - foot_mass * (foot_z + offset_z)) / mass_above
    com_velocity[0] = (total * com_vx - foot_mass * (foot_vx + pitch_rate * offset_z)) / mass_above
    com_velocity[1] = (total * com_vz - foot_mass * (foot_vz - pitch_rate * offset_x)) / mass_above
    pitch_sum = rate_sum = 0.0
    for j in range(nv):
        pitch_sum += trunk_row[j] * configuration[j]
        rate_sum += trunk_row[j] * velocity[j]
    scalars[0] = pitch_offset + pitch_sum
    scalars[1] = rate_sum


class StepState:
    """Dynamic and kinematic quantities of the current state (world axes, SI units).

    Attributes (valid after :meth:`update`)
    ---------------------------------------
    q, v : ndarray
        Joint positions (rad) and velocities (rad/s) (views into ``configuration``, ``velocity``).
    foot_q, foot_v : ndarray
        Foot ``[x, z, pitch]`` and rates (zeros on the fixed foot).
    configuration, velocity : ndarray
        ``[foot_q, q]`` and ``[foot_v, v]``, the floating model's coordinates.
    mass : ndarray
        The floating model's symmetric ``M`` (kg, kg m, kg m^2).
    mass_matrix, foot_matrix : ndarray
        Views of ``M``: the joint block ``M_jj`` (nq x nq) and the foot rows ``M_fj`` (3 x nq).
    nonlinear, gravity_torque : ndarray
        ``h = C v + g`` and ``g`` of the floating model (N, N m).
    external : ndarray
        The observed push's generalised force (floating coordinates) last given to :meth:`set_external`;
        :meth:`update` takes it out of ``bias`` until it is set again.
    bias, foot_bias : ndarray
        ``h_j - tau_ext,j`` (N m) and ``h_f - tau_ext,f``: ``tau = M_jj a_j + bias - S^T lambda`` and
        the foot rows ``M_fj a_j + foot_bias = B f``.
    external_force_x : float
        Observed horizontal push (N); the CoM accelerates with F_x + external_force_x.
    contact_matrix : ndarray
        ``B`` (3 x 4): the ground wrench ``[F_x, F_z, M_y]`` about the foot's origin is ``B f``.
    com, com_velocity : ndarray
        CoM [x, z] of the bodies above the foot (x relative to the foot's origin) and its world
        velocity (m, m/s): the thesis's m and CoM, the foot taken out of the whole robot's.
    trunk_pitch, trunk_rate : float
        Trunk angle in the world and its rate (rad, rad/s, thesis sign: positive tilts back).
    trunk_row : ndarray
        ``d trunk_pitch / d q`` over the joints (pitch signs of the joints below the trunk).
    on_stop : list of bool
        For each of ``stop_joints``, whether it rests on its stop this step (within ``stop_band``,
        rad, of its lower limit).
    q_values, v_values : list of float
        ``q`` and ``v`` as Python floats, for the scalar code of the tasks and constraints (at
        nq = 2-3 a Python float operation costs a tenth of a numpy call).
    """

    def __init__(self, robot: Robot, stop_joints: tuple[int, ...] = (), stop_band: float = 0.01) -> None:
        self.robot = robot
        self.model = robot.floating_model
        self.data = self.model.createData()
        nq, nv = robot.nq, self.model.nv
        self.stop_joints = tuple(stop_joints)
        self.configuration = np.zeros(nv)
        self.velocity = np.zeros(nv)
        self.q, self.v = self.configuration[FOOT:], self.velocity[FOOT:]
        self.foot_q, self.foot_v = self.configuration[:FOOT], self.velocity[:FOOT]
        self.mass = np.zeros((nv, nv))
        self.mass_matrix = self.mass[FOOT:, FOOT:]
        self.foot_matrix = self.mass[:FOOT, FOOT:]
        self.nonlinear = np.zeros(nv)
        self.gravity_torque = np.zeros(nv)
        self.external = np.zeros(nv)
        self._foot_moved = False
        self._bias = np.zeros(nv)
        self.bias, self.foot_bias = self._bias[FOOT:], self._bias[:FOOT]
        self.external_force_x = 0.0
        self.contact_matrix = np.zeros((3, CONTACT_FORCES))
        self.contact_matrix[0, [0, 2]] = 1.0
        self.contact_matrix[1, [1, 3]] = 1.0
        self.com = np.zeros(2)
        self.com_velocity = np.zeros(2)
        self.trunk_pitch = 0.0
        self.trunk_rate = 0.0
        below = chain_below_trunk(robot)
        self.trunk_row = np.array([robot.pitch_sign(j) if j in below else 0.0 for j in range(nq)])
        self.on_stop = [False] * len(self.stop_joints)
        self.q_values: list[float] = [0.0] * nq
        self.v_values: list[float] = [0.0] * nq
        self._stop_levels = [float(robot.lower[j]) + stop_band for j in self.stop_joints]
        # constants of the closed-form foot kinematics (module docstring), in :func:`state_kernel`'s order
        model = self.model
        heel, toe = (model.frames[model.getFrameId(name)].placement.translation for name in ("heel", "toe"))
        foot = robot.foot_inertia
        self._trunk_row = np.concatenate([np.zeros(FOOT), self.trunk_row])
        self._trunk_row[2] = -1.0  # the foot's pitch (about +y) tilts the trunk forward
        self._constants = np.array(
            [
                heel[0],
                heel[2],
                toe[0],
                toe[2],
                foot.lever[0],
                foot.lever[2],
                robot.mass_above_ankle,
                float(foot.mass),
                self._rotation_pitch(np.zeros(nv)),
            ]
        )
        self._scalars = np.zeros(2)

    def _rotation_pitch(self, configuration: np.ndarray) -> float:
        """Trunk pitch from the trunk joint's world rotation (thesis sign), minus the linear part."""
        pin.forwardKinematics(self.model, self.data, configuration)
        rotation = self.data.oMi[self.robot.trunk_joint + 1].rotation
        # positive tilts back = rotation about -y; R[0, 2] = sin(pitch about +y)
        return -math.atan2(rotation[0, 2], rotation[2, 2]) - float(self.trunk_row @ configuration[FOOT:])

    def update(
        self, q: np.ndarray, v: np.ndarray, foot_q: np.ndarray | None = None, foot_v: np.ndarray | None = None
    ) -> None:
        """Compute every quantity of (q, v) and the foot's state (None: at rest at the origin)."""
        configuration, velocity = self.configuration, self.velocity
        configuration[FOOT:] = q
        velocity[FOOT:] = v
        if foot_q is not None:
            configuration[:FOOT] = foot_q
            velocity[:FOOT] = foot_v
            self._foot_moved = True
        elif self._foot_moved:  # the fixed foot: at rest at the origin
            configuration[:FOOT] = 0.0
            velocity[:FOOT] = 0.0
            self._foot_moved = False
        data = self.data
        pin.computeAllTerms(self.model, data, configuration, velocity)
        scalars = self._scalars
        state_kernel(
            data.M,
            data.nle,
            data.g,
            data.com[0],
            data.Jcom,
            configuration,
            velocity,
            self._constants,
            self._trunk_row,
            self.mass,
            self.nonlinear,
            self.gravity_torque,
            self._bias,
            self.contact_matrix,
            self.com,
            self.com_velocity,
            scalars,
        )
        self.trunk_pitch, self.trunk_rate = float(scalars[0]), float(scalars[1])
        self.external_force_x = 0.0
        q_values = self.q_values = configuration[FOOT:].tolist()
        self.v_values = velocity[FOOT:].tolist()
        for index, joint in enumerate(self.stop_joints):
            self.on_stop[index] = q_values[joint] <= self._stop_levels[index]

    def set_external(self, external: np.ndarray | None, force_x: float) -> None:
        """Put an observed push in the dynamics: its generalised force (None: none) and its size F_x (N).

        :meth:`update` clears it; ``external`` is then stale until set again."""
        if external is None:
            self.external[:] = 0.0
            self._bias[:] = self.nonlinear
        else:
            self.external[:] = external
            np.subtract(self.nonlinear, external, out=self._bias)
        self.external_force_x = float(force_x)

    def coriolis(self) -> np.ndarray:
        """Coriolis matrix ``C(q, v)`` of the floating model (one more Pinocchio pass)."""
        return pin.computeCoriolisMatrix(self.model, self.data, self.configuration, self.velocity)

    def trunk_jacobian(self) -> np.ndarray:
        """Trunk joint's Jacobian (6 x nv, world-aligned at its origin), from the step's pass."""
        return pin.getJointJacobian(
            self.model, self.data, self.robot.trunk_joint + 1, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
