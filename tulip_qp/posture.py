"""Standing postures: the CoM over the desired ICP, at rest, held by the controller.

How the initial posture is found (the same CoM position for every controller):

1. nominal posture: hip at 0 (trunk in line with the legs), knee (if any)
   bent by :data:`KNEE_BEND`, ankle angle solved (Brent's method) so that the
   Pinocchio CoM lies above the desired ICP, x_G = x_ICP_des;
2. controller equilibrium: starting from the nominal posture, solve
   controller(q, 0) = g(q) (torques that hold q against gravity, Pinocchio)
   with the ankle angle re-solved so that x_G stays at x_ICP_des. The
   unknowns are the other joints; the residual is the torque error of those
   joints. A controller whose torques at rest are exact gravity compensation
   (the QP) keeps the nominal posture; a knee resting on its stop settles
   where the stop (:class:`tulip_qp.simulation.Simulator`) carries its load; the VMC's hip PD settles a little away
   from 0 because f_z = m g at frame {B} is not the trunk's own gravity.
   The ankle-torque error left by step 2 is below 1e-6 N m for the VMC
   because its ICP law places the CoP at x_G when x_G = x_ICP_des.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from tulip_qp.model import Robot

#: Knee flexion of the standing posture (rad): 0, straight against its stop, as in the thesis.
KNEE_BEND = 0.0


def com_x(robot: Robot, data: pin.Data, q: np.ndarray) -> float:
    """CoM position along x (m) at configuration q."""
    return float(pin.centerOfMass(robot.model, data, q)[0])


def place_com(robot: Robot, q: np.ndarray, target_x: float) -> np.ndarray:
    """Copy of q with the ankle angle chosen so that the CoM is at ``target_x`` (m)."""
    data = robot.data()
    q = np.array(q, dtype=float)

    def error(angle: float) -> float:
        q[robot.ankle] = angle
        return com_x(robot, data, q) - target_x

    low, high = robot.lower[robot.ankle], robot.upper[robot.ankle]
    from scipy.optimize import brentq  # here: scipy.optimize costs 0.9 s to import

    q[robot.ankle] = brentq(error, low, high, xtol=1e-14)
    return q


def nominal_posture(robot: Robot, target_x: float | None = None, knee_bend: float = KNEE_BEND) -> np.ndarray:
    """Hip straight, knee bent by ``knee_bend``, CoM above ``target_x`` (default the foot middle)."""
    target_x = robot.foot_middle_x if target_x is None else target_x
    q = np.zeros(robot.nq)
    if robot.knee is not None:
        q[robot.knee] = robot.pitch_sign(robot.knee) * knee_bend
    return place_com(robot, q, target_x)


def equilibrium_posture(robot: Robot, controller, target_x: float | None = None, stop_torque=None) -> np.ndarray:
    """Posture at rest that ``controller`` holds without drift, CoM above ``target_x`` (see module docstring).

    ``stop_torque(q, v)`` adds the simulator's mechanical-stop torques (N m).
    """
    target_x = robot.foot_middle_x if target_x is None else target_x
    q0 = nominal_posture(robot, target_x)
    data = robot.data()
    zero = np.zeros(robot.nq)
    others = [index for index in range(robot.nq) if index != robot.ankle]

    def posture(values: np.ndarray) -> np.ndarray:
        q = q0.copy()
        q[others] = values
        return place_com(robot, q, target_x)

    def residual(values: np.ndarray) -> np.ndarray:
        try:
            q = posture(values)
        except ValueError:  # the CoM cannot be placed with these joints: push the solver back
            return np.full(len(others), 1e6)
        controller.reset()
        tau = controller(q, zero)
        if stop_torque is not None:
            tau = tau + stop_torque(q, zero)
        gravity = pin.computeGeneralizedGravity(robot.model, data, q)
        return (tau - gravity)[others]

    from scipy.optimize import fsolve

    solution, info, flag, message = fsolve(residual, q0[others], full_output=True, xtol=1e-13)
    controller.reset()
    if flag != 1 or np.max(np.abs(residual(solution))) > 1e-6:
        return q0
    controller.reset()
    return posture(solution)
