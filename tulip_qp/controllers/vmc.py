"""The thesis's Virtual Model Control with a Virtual Toe Point (chapter 6).

One step, all quantities SI, planar angles in the thesis's sign (positive
tilts backwards, about -y):

1. ICP from the Pinocchio CoM and CoM velocity, x_ICP = x_G + xdot_G / omega_0
   with omega_0 = sqrt(g / z_G) at the current CoM height (eq. 6-3).
2. Desired CoP x_CoP_des = x_ICP - K_p,ICP (x_ICP_des - x_ICP), projected
   into the foot (eq. 6-4).
3. Virtual torque on the trunk: hip lock tau_tr = K_pa (phi_h_des - phi_h) +
   K_da (phidot_h_des - phidot_h) (eq. 6-5), or, for ``vmc-hip-ankle`` while
   lunging, tau_tr = K_ph (x_ICP_des - x_ICP) (eq. 6-6).
4. Gravity compensation f_z = m g (eq. 6-7), m the mass above the ankle
   (:attr:`tulip_qp.model.Robot.mass_above_ankle`: the URDF's, less the foot's).
5. VTP at the desired CoP: the virtual toe joint carries no torque, which by
   the top row of eq. (6-11) gives f_x = -(J_21 f_z + tau_tr) / J_11. (Eq.
   6-12 as printed is garbled: it multiplies a 2x2 matrix by a 2-vector and
   calls the result a scalar.)
6. Joint torques tau = J^T W (eq. 6-13), J the Jacobian of frame {B} from
   Pinocchio, W = [f_x, f_z, tau_tr].

Frame {B} is a point on the trunk; the thesis does not say where (l_2 in
eq. 6-8 is "the length between the hip joint and frame {B}"). We put it at
the trunk CoM read from the URDF; ``body_point`` changes it.

A knee, if the robot has one, is held slightly bent (``knee_desired``) by a
stiff joint PD added to the VMC torque (the thesis locks the knees straight,
chapter 6-2; a straight knee would sit on its 0 rad mechanical stop, which
we do not model, so the standing posture bends it by KNEE_BEND).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from tulip_qp.capture import desired_cop, icp, omega
from tulip_qp.controllers.base import ControllerStatus
from tulip_qp.controllers.gains import VmcGains, preset
from tulip_qp.model import Robot
from tulip_qp.posture import KNEE_BEND


class VmcController:
    """VMC/VTP balance controller: ``vmc-ankle`` (hip always locked) or ``vmc-hip-ankle``.

    Parameters
    ----------
    robot
        The robot.
    lunging
        False for the ankle strategy (hip always locked), True for the
        hip-ankle strategy (lunge between the thresholds, chapter 6-2-3).
    gains
        A :class:`VmcGains` or a preset name (default ``"table-7-2"``).
    dt
        Control period (s); the controller's own clock for the transition.
    icp_desired
        Desired ICP (m); default the middle of the foot.
    hip_desired
        Desired hip angle phi_h_des (rad, thesis sign); default 0.
    knee_desired
        Knee flexion the knee PD holds (rad); default
        :data:`tulip_qp.posture.KNEE_BEND`, the standing posture's bend.
    body_point
        Frame {B} in the trunk body frame (m); default the trunk CoM.
    """

    def __init__(
        self,
        robot: Robot,
        lunging: bool,
        gains: VmcGains | str = "table-7-2",
        dt: float = 1e-3,
        icp_desired: float | None = None,
        hip_desired: float = 0.0,
        knee_desired: float = KNEE_BEND,
        body_point: np.ndarray | None = None,
    ) -> None:
        self.robot = robot
        self.lunging = lunging
        self.gains = preset(gains) if isinstance(gains, str) else gains
        self.dt = dt
        self.name = "vmc-hip-ankle" if lunging else "vmc-ankle"
        self.icp_desired = robot.foot_middle_x if icp_desired is None else icp_desired
        self.hip_desired = hip_desired
        self.knee_desired = 0.0
        if robot.knee is not None:
            self.knee_desired = robot.pitch_sign(robot.knee) * knee_desired
        self.body_point = robot.trunk_com_offset if body_point is None else np.asarray(body_point, float)
        self.data = robot.data()
        # its saturations in the QP's vocabulary: the desired CoP clipped at a sole edge (eq. 6-4), a
        # torque beyond the URDF effort (clipped by the actuators, not by the controller)
        torque_names = [(f"{name} torque min", f"{name} torque max") for name in robot.joint_names]
        self.constraint_names = ("cop at toe", "cop at heel", *(name for pair in torque_names for name in pair))
        self.reset()

    def reset(self) -> None:
        """Back to the ankle mode with a fresh clock."""
        self.status = ControllerStatus()
        self.mode = "ankle"
        self.lunge_side = 0
        self.transition_step = 0
        self.last_wrench = np.zeros(3)

    def _lock_torque(self, q: np.ndarray, v: np.ndarray) -> float:
        """Hip lock PD, eq. (6-5), on the hip angle in the thesis's sign."""
        robot = self.robot
        sign = robot.pitch_sign(robot.hip)
        hip, hip_velocity = sign * q[robot.hip], sign * v[robot.hip]
        gains = self.gains
        return gains.upper_body_stiffness * (self.hip_desired - hip) + gains.upper_body_damping * (0.0 - hip_velocity)

    def _trunk_torque(self, q: np.ndarray, v: np.ndarray, icp_x: float) -> float:
        """Virtual trunk torque tau_tr (N m, thesis sign) and the mode switching of chapter 6-2-3."""
        robot, gains = self.robot, self.gains
        lock = self._lock_torque(q, v)
        if not self.lunging:
            self.mode = "ankle"
            return lock
        outside = 1 if icp_x > robot.toe_x else (-1 if icp_x < robot.heel_x else 0)
        if outside != 0 and self.mode != "lunge":
            self.mode, self.lunge_side = "lunge", outside
        lunge = gains.lunging_gain * (self.icp_desired - icp_x)
        if self.mode == "lunge":
            back_inside = (
                icp_x < robot.toe_x - gains.stop_inset
                if self.lunge_side > 0
                else icp_x > robot.heel_x + gains.stop_inset
            )
            if not back_inside:
                return lunge
            self.mode, self.transition_step = "transition", 0
        if self.mode == "transition":
            self.transition_step += 1
            blend = min(1.0, self.transition_step * self.dt / max(gains.transition_time, 1e-12))
            if blend >= 1.0:
                self.mode = "ankle"
                return lock
            return (1.0 - blend) * lunge + blend * lock
        return lock

    def __call__(
        self, q: np.ndarray, v: np.ndarray, foot: tuple | None = None, torque: np.ndarray | None = None
    ) -> np.ndarray:
        """Joint torques (N m) from the joint state only.

        ``foot`` (the foot's pose and rates, where the simulator offers it) is ignored: the thesis's
        VMC assumes a flat foot on the ground and measures everything from the ankle. So is the
        measured ``torque``: VMC is a feed-forward torque law, its torque loops are the actuators'.
        """
        robot, model, data = self.robot, self.robot.model, self.data
        pin.centerOfMass(model, data, q, v)
        com, com_velocity = data.com[0], data.vcom[0]
        omega0 = omega(com[2] - robot.sole_z, robot.gravity)
        icp_x = icp(com[0], com_velocity[0], omega0)
        cop_des = desired_cop(icp_x, self.icp_desired, self.gains.icp_gain, robot.heel_x, robot.toe_x)
        trunk_torque = self._trunk_torque(q, v, icp_x)

        force_z = robot.mass_above_ankle * robot.gravity  # eq. (6-7)
        jacobian, point = self.body_jacobian(q)
        lever_x, lever_z = point[0] - cop_des, point[2] - robot.sole_z
        # top row of eq. (6-11): 0 = J_11 f_x + J_21 f_z + tau_tr, J_11 = -lever_z, J_21 = lever_x
        force_x = (lever_x * force_z + trunk_torque) / lever_z
        wrench = np.array([force_x, force_z, trunk_torque])
        tau = jacobian.T @ wrench  # eq. (6-13)
        if robot.knee is not None:
            gains = self.gains
            tau[robot.knee] += (
                gains.knee_stiffness * (self.knee_desired - q[robot.knee]) - gains.knee_damping * v[robot.knee]
            )
        self.last_wrench = wrench
        active = (cop_des >= robot.toe_x) | (cop_des <= robot.heel_x) << 1
        for joint, (torque, effort) in enumerate(zip(tau.tolist(), robot.effort_limit.tolist(), strict=True)):
            active |= (torque < -effort) << (2 + 2 * joint) | (torque > effort) << (3 + 2 * joint)
        self.status = ControllerStatus(mode=self.mode, desired_cop=cop_des, icp=icp_x, active=int(active))
        return tau

    def body_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Planar Jacobian of frame {B}, rows (x, z, phi) with phi about -y, and the point (m).

        Built from Pinocchio's LOCAL_WORLD_ALIGNED frame Jacobian; the thesis's
        closed form is eq. (6-9) without the VTP column.
        """
        robot, model, data = self.robot, self.robot.model, self.data
        pin.computeJointJacobians(model, data, q)
        joint = robot.trunk_joint
        placement = data.oMi[joint]
        point = placement.act(self.body_point)
        full = pin.getJointJacobian(model, data, joint, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        lever = point - placement.translation
        linear_x = full[0] + full[4] * lever[2] - full[5] * lever[1]
        linear_z = full[2] + full[3] * lever[1] - full[4] * lever[0]
        return np.vstack([linear_x, linear_z, -full[4]]), point
