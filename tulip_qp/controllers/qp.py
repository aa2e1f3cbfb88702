"""QP balance controller: ``qp`` (hip-ankle, the hip strategy emerges) and ``qp-ankle`` (hip locked).

One QP per control step (thesis section 10-5-5: an online optimisation that
takes the CoP constraints and the current state into account), built from
Pinocchio quantities of the current (q, v) only; the push is unknown.

Decision variables ``x = [a, lambda, f]`` (joint accelerations; stop torque
of each joint with a mechanical stop; the ground's forces at heel and toe): the
foot is modelled with its URDF mass and held still while flat, its three
equations of motion are equality rows, the torques an affine map of ``x``
(:mod:`tulip_qp.qp.problem`, :mod:`tulip_qp.qp.constraints.dynamics`). The layout is
fixed when the controller is built; each step runs one Pinocchio pass
(:class:`tulip_qp.qp.state.StepState`), fills every block in place and solves.

Hard constraints (:mod:`tulip_qp.qp.constraints`)
    heel and toe normal forces ``>= f_min`` (the CoP condition),
    ``F_z >= F_min``, ``|f_x| <= mu f_z`` per point, ``|tau| <= effort`` (URDF), Del
    Prete's position/velocity/viability bounds on ``a`` (relaxable), and the
    knee-stop rows for a joint on its stop.

Objective (:mod:`tulip_qp.qp.tasks`), weights in (m/s^2)^-2 or (rad/s^2)^-2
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
Every number is a field of :class:`tulip_qp.qp.settings.QpSettings`.

These tasks are :func:`default_tasks`; as in pink or TSID, a caller may compose the QP from its
own (``QpController(..., tasks=builder)``, ``builder(controller)`` returning the task list, e.g.
:func:`default_tasks` less one), the hard constraints staying those of :func:`default_constraints`.

Failure handling, inside the loop nothing raises: if the backend reports
anything but success, the step is re-solved with the other exact backends
(counted in ``solver.retries``, not a failure). With series-elastic actuators
(``QpSettings.torque_rate``) the step is then solved without the band of torques
the springs can reach soon: that band predicts the actuators, it does not limit
the command, and where it leaves no torque that keeps the CoP, friction and
range rows the command that keeps them is the one to send (counted in
``torque_band_released``, not a failure). If that fails too, the problem
really has no solution and the relaxed problem (slack on the joint-range
bounds, heavily penalised) is solved; if that fails as well, or the state
given is not finite, the previous torques (or, on the first step, gravity
compensation) clipped to the effort limits are returned. In those cases
``status.solver_failed`` is True and ``status.mode`` is ``"fallback"``. The
torques returned are the QP's, unclipped: the simulator counts any command
beyond the effort.

Mode reported in ``status.mode`` (a label; it changes nothing): ``"lunge"``
when heel or toe is at its least force (within ``saturation_tolerance`` F_z)
*and* the hip accelerates faster than ``lunge_acceleration``, ``"ankle"``
otherwise, ``"fallback"`` on a failed solve.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from tulip_qp.capture import cop_from_wrench
from tulip_qp.controllers.base import ControllerStatus, FootState
from tulip_qp.explain.active_constraints import active_mask, label_bits, names_of
from tulip_qp.model import Robot
from tulip_qp.posture import nominal_posture
from tulip_qp.qp.constraints import (
    ContactForceConstraint,
    FootDynamics,
    FrictionConstraint,
    JointLimitConstraint,
    MechanicalStopConstraint,
    NormalForceConstraint,
    TorqueLimitConstraint,
    TorqueRateConstraint,
)
from tulip_qp.qp.estimator import JointVelocityEstimator
from tulip_qp.qp.hardware_settings import DeclaredHardware, Derivation, derive_settings
from tulip_qp.qp.observer import MomentumObserver
from tulip_qp.qp.problem import QpLayout, QpProblem
from tulip_qp.qp.settings import QpSettings
from tulip_qp.qp.solver import QpSolution, QpSolver
from tulip_qp.qp.state import StepState
from tulip_qp.qp.tasks import IcpMomentumTask, PostureTask, RegularizationTask, TrunkOrientationTask

#: What a caller gives ``QpController(tasks=...)``: a function of the controller (its ``robot``,
#: ``layout``, ``gains``, ``state``, ``stop_joints``, ``icp_desired`` and ``hip_locked`` are set) returning
#: the QP's tasks (:class:`tulip_qp.qp.tasks.Task`), e.g. :func:`default_tasks` or a selection of them.
TaskBuilder = Callable[["QpController"], list]


def default_tasks(controller: QpController) -> list:
    """The tasks of ``qp`` and ``qp-ankle`` (module docstring): the ICP/momentum task, the trunk
    orientation and posture PDs about the nominal standing posture, the regularisation and, hip
    locked, the dominant hip lock; every weight and gain from ``controller.gains``.

    The references are those of rest: the nominal posture, CoM above the desired ICP (this fills
    ``controller.state`` with it, to read the trunk's pitch there)."""
    robot, layout, gains, stops = controller.robot, controller.layout, controller.gains, controller.stop_joints
    icp_desired = controller.icp_desired
    momentum = IcpMomentumTask(
        robot,
        layout,
        icp_desired,
        gains.icp_gain,
        gains.momentum_weight,
        gains.vertical_weight,
        gains.vertical_damping,
    )
    nominal = nominal_posture(robot, icp_desired)
    controller.state.update(nominal, np.zeros(robot.nq))
    posture_joints = [i for i in range(robot.nq) if i != robot.ankle]
    tasks = [
        momentum,
        TrunkOrientationTask(
            layout,
            controller.state.trunk_row,
            gains.trunk_weight,
            gains.trunk_stiffness,
            gains.trunk_damping,
            controller.state.trunk_pitch,
            gains.trunk_yield,
            (icp_desired, robot.heel_x, robot.toe_x),
            lambda: momentum.last_icp,
        ),
        PostureTask(
            layout,
            posture_joints,
            nominal[posture_joints],
            gains.posture_weight,
            gains.posture_stiffness,
            gains.posture_damping,
            stops,
        ),
        RegularizationTask(
            robot,
            layout,
            stops,
            gains.acceleration_weight,
            gains.torque_weight,
            gains.stop_weight,
            gains.force_split_weight,
        ),
    ]
    return [*tasks, hip_lock_task(controller)] if controller.hip_locked else tasks


def hip_lock_task(controller: QpController) -> PostureTask:
    """``qp-ankle``'s dominant hip lock: a posture task holding the hip at 0 (eq. 6-5)."""
    gains = controller.gains
    return PostureTask(
        controller.layout,
        [controller.robot.hip],
        np.zeros(1),
        gains.hip_lock_weight,
        gains.hip_lock_stiffness,
        gains.hip_lock_damping,
        controller.stop_joints,
    )


def default_constraints(
    robot: Robot, layout: QpLayout, gains: QpSettings, stops: tuple[int, ...], reach: TorqueRateConstraint | None
) -> list:
    """The hard constraints filled from the step's state (module docstring): the foot's equations of
    motion, the knee-stop rows, the least normal force, friction and the torque limits (``reach``:
    the series-elastic actuators' torque-rate limit, or None). The contact-force and joint-limit
    bounds are the controller's, which feeds them between steps."""
    return [
        FootDynamics(layout),
        MechanicalStopConstraint(
            layout, stops, gains.stop_torque_minimum, gains.stop_rate_gain, tuple(robot.joint_names)
        ),
        NormalForceConstraint(layout, gains.min_normal_force),
        FrictionConstraint(layout, gains.mu, gains.friction_margin),
        TorqueLimitConstraint(robot, layout, stops, reach=reach),
    ]


class QpController:
    """Momentum-based QP balance controller (module docstring).

    Parameters
    ----------
    robot
        The robot.
    hip_locked
        True for ``qp-ankle`` (dominant hip lock), False for ``qp``.
    gains
        Every weight, gain and option (:class:`QpSettings`); default ``QpSettings()``.
    solver
        QP backend name (:func:`tulip_qp.qp.solver.available_backends`).
    dt
        Control period (s), for the joint-limit bounds and the observer.
    strict
        Let exceptions inside the solver propagate (for debugging) instead of falling back.
    extra_tasks
        A function of the QP layout returning further tasks (:class:`tulip_qp.qp.tasks.Task`) after the
        QP's own, e.g. the plan tracking of
        :class:`tulip_qp.controllers.mpc.MpcController`; None: none.
    tasks
        The QP's own tasks, composed by the caller (:data:`TaskBuilder`); None: :func:`default_tasks`.
        The first :class:`IcpMomentumTask` among them, if any, gives ``status.icp`` (else NaN).
    hardware
        The actuators and sensing the QP is declared to run on (:class:`DeclaredHardware`); the
        settings they imply are derived from it (:mod:`tulip_qp.qp.hardware_settings`) and their
        reasons kept in :attr:`derivations`. None: the settings as given.
    """

    def __init__(
        self,
        robot: Robot,
        hip_locked: bool,
        gains: QpSettings | None = None,
        solver: str = "daqp",
        dt: float = 1e-3,
        strict: bool = False,
        extra_tasks: Callable[[QpLayout], list] | None = None,
        tasks: TaskBuilder | None = None,
        hardware: DeclaredHardware | None = None,
    ) -> None:
        gains = QpSettings() if gains is None else gains
        self.derivations: list[Derivation] = []
        if hardware is not None:
            gains, self.derivations = derive_settings(robot, gains, hardware)
        self.robot = robot
        self.gains = gains
        self.hip_locked = hip_locked
        self.name = "qp-ankle" if hip_locked else "qp"
        self.dt = dt
        self.icp_desired = robot.foot_middle_x if gains.icp_desired is None else float(gains.icp_desired)
        self.solver = QpSolver(solver, strict=strict)
        self.data = robot.data()
        stops = tuple(i for i, name in enumerate(robot.joint_names) if name in gains.stop_joints)
        self.stop_joints = stops
        self.layout = layout = QpLayout(robot.nq, len(stops), robot.mass_above_ankle * robot.gravity)
        self.state = StepState(robot, stops, gains.stop_band)
        self.observer = (
            MomentumObserver(robot, dt, gains.observer_bandwidth, gains.observer_tolerance)
            if gains.observe_push
            else None
        )
        self._ankle_sign = robot.pitch_sign(robot.ankle)  # the leg's angle is q_ankle - sign * foot pitch
        self.velocity_estimator = (
            None if gains.acceleration_noise is None else JointVelocityEstimator(robot.nq, dt, gains.acceleration_noise)
        )
        all_tasks = list((default_tasks if tasks is None else tasks)(self))
        self.momentum = next((task for task in all_tasks if isinstance(task, IcpMomentumTask)), None)
        if extra_tasks is not None:
            all_tasks.extend(extra_tasks(layout))
        # the observer trails a rising push by 1 / K_O, and the torques are held for dt
        push_lead = 1.0 / gains.observer_bandwidth + dt if gains.observe_push else 0.0
        self.contact_forces = ContactForceConstraint(
            layout, gains.min_edge_force, gains.hold_margin, stops, push_lead=push_lead, dt=dt
        )
        self.joint_limits = JointLimitConstraint(robot, dt, gains.deceleration, gains.position_margin, stops)
        self.torque_rate = None if gains.torque_rate is None else TorqueRateConstraint(*gains.torque_rate)
        constraints = default_constraints(robot, layout, gains, stops, self.torque_rate)
        self.problem = QpProblem(layout, all_tasks, constraints, [self.contact_forces, self.joint_limits])
        self.constraint_names = names_of(self.problem.labels)
        self._label_bits = label_bits(self.problem.labels, self.constraint_names)
        self._force_columns = layout.forces
        self.reset()

    def reset(self) -> None:
        """Forget the previous torques, the estimators and the solver's warm start."""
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
        self.contact_forces.forget()
        self.torque_band_released = 0  # steps solved once the torque-rate band was set aside

    def __call__(
        self, q: np.ndarray, v: np.ndarray, foot: FootState = None, torque: np.ndarray | None = None
    ) -> np.ndarray:
        """Joint torques (N m) from (q, v), the foot's ``(pose, rates)`` (None: fixed foot) and the
        measured joint ``torque`` (None: the actuators applied what was sent).

        The observer integrates the torques that acted over the last period: the mean of the last
        two measurements where they are measured, else the torques sent.

        Never raises on a solver failure or a non-finite state (module docstring).
        """
        foot_q, foot_v = (None, None) if foot is None else foot
        solution = self._solve(q, v, foot_q, foot_v, torque)
        failed = solution.status == "relaxed" or not solution.ok
        if solution.ok:
            x = solution.x
            self.last_solution = x
            tau = self._torque(x)
            self.planned_acceleration = x[: self.robot.nq]
            unit = self.layout.force_unit
            heel_x, heel_z, toe_x, toe_z = (force * unit for force in x[self._force_columns].tolist())
            moments = self.state.contact_matrix[2].tolist()  # M_y of each unit force
            wrench = (
                heel_x + toe_x,
                heel_z + toe_z,
                moments[0] * heel_x + moments[1] * heel_z + moments[2] * toe_x + moments[3] * toe_z,
            )
            cop = cop_from_wrench(wrench, self.robot.sole_z)
            mode = "fallback" if failed else self._mode(heel_z, toe_z, x)
        else:
            self.planned_acceleration = np.zeros(self.robot.nq)
            tau = self._fallback_torque(q)
            cop, mode = math.nan, "fallback"
        self.previous_tau = tau
        if failed:
            self.contact_forces.forget()
        else:
            self.contact_forces.remember(solution.x, tau, self.state.external if self.observer is not None else None)
        if self.observer is not None and self.observer.pending:
            self.observer.commit(tau)
        active = 0 if failed or solution.active is None else active_mask(solution.active, *self._label_bits)
        self.status = ControllerStatus(
            mode=mode, desired_cop=float(cop), icp=self._icp(), solver_failed=failed, active=active
        )
        return tau

    def _icp(self) -> float:
        """The ICP the momentum task used this step (m); NaN without one."""
        return math.nan if self.momentum is None else float(self.momentum.last_icp)

    def _solve(self, q, v, foot_q, foot_v, torque) -> QpSolution:
        """Estimate, build and solve this step's QP; the relaxed problem if it has no solution.

        A state that is not finite is not solved (a failed step)."""
        if self.velocity_estimator is not None and foot_q is None:
            v = self.velocity_estimator.update(q, v, self.planned_acceleration)
        elif self.velocity_estimator is not None:  # on a free foot, the leg's angle (tulip_qp.qp.estimator)
            pitch, rate = float(foot_q[2]), float(foot_v[2])
            ankle, sign = self.robot.ankle, self._ankle_sign
            v = self.velocity_estimator.update_on_foot(q, v, self.planned_acceleration, ankle, sign, pitch, rate)
        state = self.state
        state.update(q, v, foot_q, foot_v)
        if not math.isfinite(float(state.configuration.sum() + state.velocity.sum())):
            return QpSolution(None, "failed", self.solver.backend)
        if self.torque_rate is not None:
            self.torque_rate.set_measurement(torque, state.v)
        if self.observer is not None:
            applied = None
            if torque is not None:
                measured = np.asarray(torque, dtype=float)
                previous = measured if self.previous_measured is None else self.previous_measured
                applied, self.previous_measured = 0.5 * (previous + measured), measured
            external = self.observer.update(state, applied)
            state.set_external(external, self.observer.force_x)
        self.problem.assemble(state)
        solution = self.solver.solve(self.problem)
        if not solution.ok and self.torque_rate is not None and self.torque_rate.torque is not None:
            # what the springs can reach soon is a prediction, not a limit of the command: where no
            # reachable torque keeps the CoP, friction and range rows, ask for what keeps them
            self.torque_rate.set_measurement(None, state.v)
            self.problem.assemble(state)
            solution = self.solver.solve(self.problem)
            self.torque_band_released += int(solution.ok)
        if not solution.ok:
            relaxed = self.problem.relaxed(self.joint_limits.variables, self.gains.slack_weight)
            rescue = self.solver.solve(relaxed)
            if rescue.ok:
                solution = QpSolution(rescue.x[: self.layout.nx], "relaxed", rescue.backend)
        return solution

    def _torque(self, x: np.ndarray) -> np.ndarray:
        """``tau = M_jj a + bias - S_stop^T lambda`` (N m)."""
        state, layout = self.state, self.layout
        tau = state.mass_matrix @ x[: layout.nq] + state.bias
        for column, joint in enumerate(self.stop_joints):
            tau[joint] -= x[layout.nq + column]
        return tau

    def _mode(self, heel_z: float, toe_z: float, x: np.ndarray) -> str:
        """``"lunge"`` if heel or toe is at its least force (N) and the hip accelerates, else ``"ankle"``."""
        floor = self.gains.min_edge_force + self.gains.saturation_tolerance * (heel_z + toe_z)
        saturated = heel_z <= floor or toe_z <= floor
        hip_used = abs(x[self.robot.hip]) > self.gains.lunge_acceleration
        return "lunge" if saturated and hip_used else "ankle"

    def _fallback_torque(self, q: np.ndarray) -> np.ndarray:
        """Previous torques, or gravity compensation on the first step, within the effort limits."""
        limit = self.robot.effort_limit
        if self.previous_tau is not None:
            return np.clip(self.previous_tau, -limit, limit)
        if not np.all(np.isfinite(q)):
            return np.zeros(self.robot.nq)
        return np.clip(np.array(pin.computeGeneralizedGravity(self.robot.model, self.data, q)), -limit, limit)
