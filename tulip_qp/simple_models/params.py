"""The simple models' parameters (thesis Tables 5-1 to 5-4): the thesis's own, or a URDF robot's."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tulip_qp.model import GRAVITY
from tulip_qp.validation import check_number, check_numbers


@dataclass(frozen=True)
class SimpleModelParams:
    """Parameters of the LIPM/IPM and LIPFM/IPFM (thesis Tables 5-1 to 5-4).

    Attributes
    ----------
    mass : float
        Total mass m (kg).
    com_height : float
        CoM height above the sole z_Gc (m), also the pendulum length l of the IPM/IPFM.
    toe_x, heel_x : float
        Foot edges l_f and l_r along x (m, foot frame, ankle at 0).
    icp_desired : float
        Desired ICP x_ICP_des (m); the CoM starts above it at rest.
    icp_gain : float
        K_p,ICP of the ICP law (eq. 5-8), dimensionless.
    tau_max : float
        Largest flywheel torque (N m).
    theta_max : float
        Largest flywheel angle from its start (rad).
    flywheel_inertia : float
        Flywheel inertia I_Gy (kg m^2).
    gravity : float
        g (m/s^2).
    """

    mass: float
    com_height: float
    toe_x: float
    heel_x: float
    icp_desired: float
    icp_gain: float
    tau_max: float
    theta_max: float
    flywheel_inertia: float
    gravity: float = GRAVITY

    def __post_init__(self) -> None:
        positive = ("mass", "com_height", "tau_max", "theta_max", "flywheel_inertia", "gravity")
        check_numbers("simple model", positive, self, 0, strict_minimum=True)
        if not self.heel_x < self.icp_desired < self.toe_x:
            raise ValueError(f"need heel_x < icp_desired < toe_x, got {self.heel_x}, {self.icp_desired}, {self.toe_x}")
        check_number("simple model", "icp_gain", self.icp_gain, 0)

    @property
    def omega(self) -> float:
        """omega_0 = sqrt(g / z_Gc) (1/s)."""
        return math.sqrt(self.gravity / self.com_height)

    @classmethod
    def thesis(cls) -> SimpleModelParams:
        """Tables 5-1 to 5-4: 0.7 m, 17.94 kg, foot 0.138 / -0.048 m, ICP 0.045 m, K 3, 24 N m, 1.05 rad, 0.680."""
        return cls(
            mass=17.94,
            com_height=0.7,
            toe_x=0.138,
            heel_x=-0.048,
            icp_desired=0.045,
            icp_gain=3.0,
            tau_max=24.0,
            theta_max=1.05,
            flywheel_inertia=0.680,
            gravity=GRAVITY,
        )

    @classmethod
    def from_robot(cls, robot, icp_desired: float | None = None, icp_gain: float = 3.0) -> SimpleModelParams:
        """Simple-model parameters of a loaded URDF robot (:class:`tulip_qp.model.Robot`).

        - ``mass``: the mass above the ankle (:attr:`tulip_qp.model.Robot.mass_above_ankle`);
        - ``com_height``: Pinocchio CoM height above the sole at the standing
          posture :func:`tulip_qp.posture.nominal_posture` (hip straight, CoM
          above ``icp_desired``);
        - ``toe_x``, ``heel_x``: the URDF's ``toe`` and ``heel`` frames;
        - ``icp_desired``: the foot middle unless given; ``icp_gain``: Table 5-2's 3;
        - ``tau_max``: the hip's URDF effort limit;
        - ``theta_max``: the smaller magnitude of the hip's URDF range
          (the trunk starts at 0 and may have to lean either way);
        - ``flywheel_inertia``: the trunk's pitch inertia **about the hip axis**,
          I_yy,c + m_tr (c_x^2 + c_z^2) from the URDF inertial (Pinocchio).

        Why the inertia about the hip: the flywheel stands for the trunk turned
        by the hip motor. With the legs held, the hip torque tau_h turns the
        trunk about the hip axis, phi'' = tau_h / I_hip, so the angle budget
        theta_max is used up at the rate set by I_hip (eq. 5-17's T_max). The
        inertia about the trunk's own CoM would be right only for a trunk
        spinning about its CoM, which the hip cannot do. For Table 2-1 (trunk
        11.46 kg, CoM 0.225 m above the hip, I_yy 0.20518 kg m^2 about its CoM)
        this gives 0.20518 + 11.46 * 0.225^2 = 0.785 kg m^2 (tulip.urdf); with
        Table 7-1's 0.250 m offset (dipm.urdf) 0.921 kg m^2. The thesis's
        0.680 kg m^2 is neither these nor the 0.205 kg m^2 about the CoM, nor the
        trunk's inertia about the whole-body CoM at the standing posture (0.57
        for tulip.urdf, 0.65 for dipm.urdf); it would need a CoM offset of
        0.204 m. :meth:`thesis` keeps 0.680 to reproduce Table 5-5.
        """
        import pinocchio as pin

        from tulip_qp.posture import nominal_posture

        icp_desired = robot.foot_middle_x if icp_desired is None else float(icp_desired)
        q = nominal_posture(robot, icp_desired)
        com = pin.centerOfMass(robot.model, robot.data(), q)
        trunk = robot.model.inertias[robot.trunk_joint]
        lever = np.asarray(trunk.lever)
        inertia_hip = float(trunk.inertia[1, 1] + trunk.mass * (lever[0] ** 2 + lever[2] ** 2))
        hip = robot.hip
        return cls(
            mass=float(robot.mass_above_ankle),
            com_height=float(com[2] - robot.sole_z),
            toe_x=float(robot.toe_x),
            heel_x=float(robot.heel_x),
            icp_desired=icp_desired,
            icp_gain=float(icp_gain),
            tau_max=float(robot.effort_limit[hip]),
            theta_max=float(min(abs(robot.lower[hip]), abs(robot.upper[hip]))),
            flywheel_inertia=inertia_hip,
            gravity=float(robot.gravity),
        )
