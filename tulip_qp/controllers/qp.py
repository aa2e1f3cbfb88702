"""QP balance controller: ``qp`` (hip-ankle, the hip strategy emerges) and ``qp-ankle`` (hip locked).

One QP per control step (thesis section 10-5-5: an online optimisation that
takes the CoP constraints and the current state into account), built from
Pinocchio quantities of the current (q, v) only; the push is unknown.

Decision variables ``x = [a, lambda, f]`` (joint accelerations; stop torque
of a joint on its mechanical stop; the ground's forces at heel and toe): the
foot is modelled with its URDF mass and held still while flat, its three
equations of motion are equality rows, the torques an affine map of ``x``
(:mod:`tulip_qp.qp_problem`, :mod:`tulip_qp.constraints.dynamics`).

Hard constraints (:mod:`tulip_qp.constraints`)
    heel and toe normal forces ``>= f_min`` (the CoP condition, two rows),
    ``F_z >= F_min``, ``|f_x| <= mu f_z`` per point, ``|tau| <= effort`` (URDF), Del
    Prete's position/velocity/viability bounds on ``a`` (relaxable), and the
    knee-stop rows for a joint on its stop.

Objective (:mod:`tulip_qp.tasks`), weights in (m/s^2)^-2 or (rad/s^2)^-2
    ``w_lin ||F_x/m - xddot_des||^2`` from the ICP/CMP law (LIPM, large gain:
    the CoP saturates at once and the rest of the needed force comes from the
    trunk's angular momentum: the lunge), ``w_z ||F_z/m - g - zddot_des||^2``,
    a trunk-orientation PD and a hip/knee posture PD at much lower weights,
    regularisation. No switch decides to lunge. The trunk and posture
    references are those of the nominal standing posture
    (:func:`tulip_qp.posture.nominal_posture`: hip straight, CoM above the
    desired ICP), so that at rest every task is met with ``a = 0`` and the
    torques are exact gravity compensation.

``qp-ankle`` adds a dominant-weight hip lock (posture PD on the hip, weight
``hip_lock_weight`` >> ``w_lin``), the QP twin of the VMC's ankle strategy.

Failure handling, inside the loop nothing raises: if the backend reports
anything but success (infeasible, iteration cap, NaN), the step is first
re-solved with the installed active-set backends (DAQP, quadprog; counted in
``solver.retries``, not a failure: ProxQP occasionally calls a feasible
problem primal infeasible). If that fails too, the problem really has no
solution and the relaxed problem (slack on the relaxable joint-limit rows,
heavily penalised) is solved; if that fails as well, the previous torques
(or, on the first step, gravity compensation) clipped to the effort limits
are returned. In both of the last two cases ``status.solver_failed`` is True
and ``status.mode`` is ``"fallback"``.

Mode reported in ``status.mode`` (a label; it changes nothing): ``"lunge"``
when the QP's CoP is within ``saturation_tolerance`` of an edge of the
allowed range (the CoP rows of :mod:`tulip_qp.constraints.cop`, margins included) *and*
the hip accelerates faster than ``lunge_acceleration``
(the hip is used because the ankle is saturated), ``"ankle"`` otherwise,
``"fallback"`` on a failed solve.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from tulip_qp.constraints import (
    ContactForceConstraint,
    FootDynamics,
    FrictionConstraint,
    JointLimitConstraint,
    MechanicalStopConstraint,
    NormalForceConstraint,
    TorqueLimitConstraint,
    TorqueRateConstraint,
)
from tulip_qp.controllers.base import ControllerStatus
from tulip_qp.controllers.qp_solver import QpSolver
from tulip_qp.estimator import JointVelocityEstimator
from tulip_qp.model import Robot
from tulip_qp.observer import MomentumObserver
from tulip_qp.posture import nominal_posture
from tulip_qp.qp_problem import QpProblem, StepState, step_state
from tulip_qp.tasks import IcpMomentumTask, PostureTask, RegularizationTask, TrunkOrientationTask


class QpController:
    """Momentum-based QP balance controller (module docstring).

    Parameters
    ----------
    robot
        The robot.
    hip_locked
        True for ``qp-ankle`` (dominant hip lock), False for ``qp``.
    solver
        QP backend name (:func:`tulip_qp.controllers.qp_solver.available_backends`).
    dt
        Control period (s), for the joint-limit bounds.
    icp_desired
        Desired ICP (m); default the middle of the foot.
    icp_gain
        Gain k of the desired CMP law (-).
    momentum_weight, vertical_weight, trunk_weight, posture_weight, hip_lock_weight
        Task weights.
    trunk_stiffness, trunk_damping, posture_stiffness, posture_damping, hip_lock_stiffness, hip_lock_damping
        PD gains of the trunk, posture and hip-lock tasks (1/s^2, 1/s).
    contact_force_minimum
        Least normal force at heel and at toe (N), :mod:`tulip_qp.constraints.contact_forces`.
    mu, friction_margin
        Friction coefficient and the fraction of it used.
    min_normal_force
        F_min (N).
    deceleration, position_margin
        Del Prete viability deceleration (rad/s^2) and range inset (rad).
    stop_joints
        Names of joints whose lower limit is a mechanical stop (default the knee).
    slack_weight
        Weight of the relaxed problem's slacks.
    observe_push
        Estimate unknown external torques from the state history (:mod:`tulip_qp.observer`) and
        include them in the dynamics, so the CoP, torque and joint-limit rows hold during a push.
    observer_bandwidth
        Bandwidth ``K_O`` of the momentum observer (rad/s).
    observer_tolerance
        Largest jump of the measured state off the trapezoidal rule (rad, m) before the observer
        restarts; quantised encoders need more than a count.
    torque_rate
        None, or ``(k_s, w_max, h)``: plan only torques series-elastic actuators can reach from the
        measured ``torque`` within ``h`` seconds (:mod:`tulip_qp.constraints.torque_rate`).
    acceleration_noise
        None: use the joint velocities given. A number (rad/s^2): estimate them from the joint
        angles and the accelerations this controller planned (:mod:`tulip_qp.estimator`), for
        encoder-differentiated velocities; it is the filter's process noise.
    """

    def __init__(
        self,
        robot: Robot,
        hip_locked: bool,
        solver: str = "proxqp",
        dt: float = 1e-3,
        icp_desired: float | None = None,
        icp_gain: float = 20.0,
        momentum_weight: float = 1.0,
        vertical_weight: float = 0.1,
        trunk_weight: float = 0.1,
        posture_weight: float = 1e-4,
        hip_lock_weight: float = 1e3,
        trunk_stiffness: float = 10.0,
        trunk_damping: float = 6.0,
        posture_stiffness: float = 10.0,
        posture_damping: float = 6.0,
        hip_lock_stiffness: float = 100.0,
        hip_lock_damping: float = 20.0,
        vertical_damping: float = 5.0,
        contact_force_minimum: float = 1.0,
        mu: float = 0.7,
        friction_margin: float = 0.95,
        min_normal_force: float = 10.0,
        deceleration: float = 12.0,
        position_margin: float = 0.02,
        stop_joints: tuple[str, ...] = ("knee_pitch",),
        slack_weight: float = 1e6,
        saturation_tolerance: float = 1e-3,
        lunge_acceleration: float = 1.0,
        observe_push: bool = True,
        observer_bandwidth: float = 500.0,
        observer_tolerance: float = 1e-4,
        acceleration_noise: float | None = None,
        torque_rate: tuple[float, float, float] | None = None,
    ) -> None:
        self.robot = robot
        self.hip_locked = hip_locked
        self.name = "qp-ankle" if hip_locked else "qp"
        self.dt = dt
        self.icp_desired = robot.foot_middle_x if icp_desired is None else float(icp_desired)
        self.slack_weight = slack_weight
        self.saturation_tolerance = saturation_tolerance
        self.lunge_acceleration = lunge_acceleration
        self.solver = QpSolver(solver)
        self.data = robot.data()
        self.observer = MomentumObserver(robot, dt, observer_bandwidth, observer_tolerance) if observe_push else None
        self.velocity_estimator = (
            None if acceleration_noise is None else JointVelocityEstimator(robot.nq, dt, acceleration_noise)
        )
        stops = tuple(i for i, name in enumerate(robot.joint_names) if name in stop_joints)

        self.dynamics = FootDynamics(robot)
        self.momentum = IcpMomentumTask(
            robot, self.icp_desired, icp_gain, momentum_weight, vertical_weight, vertical_damping
        )
        # references consistent with rest: the nominal standing posture (CoM above the desired ICP)
        nominal = nominal_posture(robot, self.icp_desired)
        trunk_reference = step_state(robot, self.dynamics.data, nominal, np.zeros(robot.nq)).trunk_pitch
        posture_joints = [i for i in range(robot.nq) if i != robot.ankle]
        reference = nominal[posture_joints]
        self.tasks = [
            self.momentum,
            TrunkOrientationTask(trunk_weight, trunk_stiffness, trunk_damping, trunk_reference),
            PostureTask(posture_joints, reference, posture_weight, posture_stiffness, posture_damping),
            RegularizationTask(robot),
        ]
        if hip_locked:
            self.tasks.append(
                PostureTask([robot.hip], np.zeros(1), hip_lock_weight, hip_lock_stiffness, hip_lock_damping)
            )
        self.contact_forces = ContactForceConstraint(contact_force_minimum)
        self.stop = MechanicalStopConstraint(robot, stops)
        self.constraints = [
            self.dynamics,
            self.contact_forces,
            NormalForceConstraint(min_normal_force),
            FrictionConstraint(mu, friction_margin),
            TorqueLimitConstraint(robot),
            JointLimitConstraint(robot, dt, deceleration, position_margin, stops),
            self.stop,
        ]
        self.torque_rate = None if torque_rate is None else TorqueRateConstraint(*torque_rate)
        if self.torque_rate is not None:
            self.constraints.append(self.torque_rate)
        self.reset()

    def reset(self) -> None:
        """Forget the previous torques and the solver's warm start."""
        self.status = ControllerStatus()
        self.previous_tau: np.ndarray | None = None
        self.previous_measured: np.ndarray | None = None
        self.planned_acceleration = np.zeros(self.robot.nq)
        if self.velocity_estimator is not None:
            self.velocity_estimator.reset()
        self.solver.reset()
        if self.observer is not None:
            self.observer.reset()
        self.last_solution: np.ndarray | None = None
        self.last_state: StepState | None = None

    def build(
        self,
        q: np.ndarray,
        v: np.ndarray,
        external: np.ndarray | None = None,
        external_force_x: float = 0.0,
        foot: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> tuple[QpProblem, StepState]:
        """The QP of state (q, v) and foot (exposed for tests and benchmarks); ``external``: observed push."""
        state = self.dynamics.state(q, v, self.stop.in_contact(q), external, external_force_x, foot)
        problem = QpProblem(state.nx)
        for task in self.tasks:
            task.add_to(problem, state)
        for constraint in self.constraints:
            constraint.add_to(problem, state)
        return problem, state

    def __call__(
        self,
        q: np.ndarray,
        v: np.ndarray,
        foot: tuple[np.ndarray, np.ndarray] | None = None,
        torque: np.ndarray | None = None,
    ) -> np.ndarray:
        """Joint torques (N m) from (q, v), the foot's ``(pose, rates)`` (None: fixed foot) and the
        measured joint ``torque`` (None: the actuators applied what was sent).

        The observer integrates the torques that acted over the last period: the mean of the last
        two measurements where they are measured, else the torques sent.

        Never raises on a solver failure (module docstring).
        """
        q = np.asarray(q, dtype=float)
        v = np.asarray(v, dtype=float)
        foot_q, foot_v = (np.zeros(3), np.zeros(3)) if foot is None else (np.asarray(foot[0]), np.asarray(foot[1]))
        failed = False
        x = None
        state = None
        if self.velocity_estimator is not None:
            v = self.velocity_estimator.update(q, v, self.planned_acceleration)
        if self.torque_rate is not None:
            self.torque_rate.set_measurement(torque, v)
        try:
            if self.observer is not None:
                stops = self.stop.in_contact(q)
                applied = None
                if torque is not None:
                    measured = np.asarray(torque, dtype=float)
                    previous = measured if self.previous_measured is None else self.previous_measured
                    applied, self.previous_measured = 0.5 * (previous + measured), measured
                configuration, velocity = np.concatenate([foot_q, q]), np.concatenate([foot_v, v])
                external = self.observer.update(configuration, velocity, stops, applied)
                force_x = self.observer.force_x
            else:
                external, force_x = None, 0.0
            problem, state = self.build(q, v, external, force_x, (foot_q, foot_v))
            x = self.solver.solve(*problem.matrices(), robust=True)
            if x is None:
                failed = True
                relaxed, nx = problem.relaxed(self.slack_weight)
                solution = self.solver.solve(*relaxed.matrices(), robust=True)
                x = None if solution is None else solution[:nx]
        except (ValueError, ArithmeticError, np.linalg.LinAlgError):
            failed, x = True, None
        if x is not None and state is not None:
            T, t = state.torque_map()
            # returned unclipped: the simulator clips at the effort and counts any excess beyond the
            # solver's tolerance, so a violated torque row shows
            tau = T @ x + t
            W, w0 = state.wrench_map()
            wrench = W @ x + w0
            cop = (self.robot.sole_z * wrench[0] - wrench[2]) / wrench[1] if wrench[1] > 0 else math.nan
            mode = "fallback" if failed else self._mode(wrench, x)
            self.last_solution, self.last_state = x, state
            self.planned_acceleration = x[: self.robot.nq]
        else:
            failed = True
            self.planned_acceleration = np.zeros(self.robot.nq)
            tau = self._fallback_torque(q)
            cop, mode = math.nan, "fallback"
        self.previous_tau = tau
        if self.observer is not None and self.observer.pending:
            self.observer.commit(tau)
        self.status = ControllerStatus(
            mode=mode, desired_cop=float(cop), icp=float(self.momentum.last_icp), solver_failed=failed
        )
        return tau

    def _mode(self, wrench: np.ndarray, x: np.ndarray) -> str:
        """``"lunge"`` if heel or toe is at its least force and the hip accelerates, else ``"ankle"``."""
        forces = x[-4:]
        floor = self.contact_forces.minimum + self.saturation_tolerance * wrench[1]
        saturated = forces[1] <= floor or forces[3] <= floor
        hip_used = abs(x[self.robot.hip]) > self.lunge_acceleration
        return "lunge" if saturated and hip_used else "ankle"

    def _fallback_torque(self, q: np.ndarray) -> np.ndarray:
        """Previous torques, or gravity compensation on the first step, within the effort limits."""
        limit = self.robot.effort_limit
        if self.previous_tau is not None:
            return np.clip(self.previous_tau, -limit, limit)
        if not np.all(np.isfinite(q)):
            return np.zeros(self.robot.nq)
        return np.clip(np.array(pin.computeGeneralizedGravity(self.robot.model, self.data, q)), -limit, limit)
