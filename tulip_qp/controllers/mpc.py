"""Receding-horizon balance control on top of the 1 kHz QP: ``mpc`` (hip free) and ``mpc-ankle`` (hip locked).

Why this design
---------------
A one-step QP cannot plan when to spin the trunk up and when to brake it before its range and its
effort run out (issue 12). The physical limit's optimal trajectories (``tulip-qp bound``) swing the
hip by about 1 rad and end at rest with the CoM over the toe, so a reduced model linearised about
upright (the LIPFM of thesis chapter 5) misjudges exactly the torques and CoP that decide the
limit. The plan therefore uses the **full planar model** with the joint accelerations as its inputs
(:mod:`tulip_qp.mpc.planner`): the dynamics of the plan are then an exact double integrator, all
the nonlinearity sits in the constraint rows (torque, CoP, friction, F_z from the RNEA), and those
are linearised with Pinocchio's analytic RNEA derivatives, no CasADi needed. One real-time
iteration (RTI) of SQP per plan gives a dense condensed QP of ``N n`` variables, which DAQP, the
1 kHz QP's own solver, solves exactly and deterministically in a few milliseconds.

Timing (deterministic, no wall clock in the loop)
-------------------------------------------------
A plan is computed every ``period = h`` (the plan's grid step, default 20 ms) from the state the
QP estimated at that step, and is **used one period later**: the plan computed at ``t`` starts at
``t + h`` from the state predicted there (the measured state carried on with the acceleration the
QP is tracking over ``[t, t + h]``), as a plan computed on the robot would be. A push does not wait
for the period's end: the step the momentum observer's horizontal push first reaches
``detection_force``, a plan is computed at once and used ``detection_latency`` (10 ms: the longest
such plan measured, ``benchmarks/bench_mpc.py``, took 7.8 ms) later, from
the state predicted there; the periods go on from that plan's start (re-armed when the observed
push has faded below half the threshold). A plan whose QP has
no solution is a failed plan, counted in :attr:`MpcController.plan_failures`; the QP then tracks
the last plan on (after its horizon: its final rest posture), or, before any plan, runs on its own
ICP task. Nothing raises inside the loop; ``status.solver_failed`` is the 1 kHz QP's, as for ``qp``.

The push
--------
Causal: the plan sees the push only through the state and the momentum observer of the QP
(``controller.observer.estimate``), assumed to decay over the horizon (``PlanSettings.push_decay``).

The foot
--------
The plan starts from the QP's estimate of the whole state, the foot's included: the foot is held
still over the plan where it will be at the plan's start (its pose carried on at its present rates),
so that the joints' angles to the ground, the gravity torques, the heel's and toe's normal forces
and the terminal ICP are those of a foot that rolls (:meth:`tulip_qp.mpc.node_rows.NodeRows.set_foot`).

The 1 kHz layer
---------------
:class:`tulip_qp.controllers.qp.QpController` with one more task, :class:`PlanTrackingTask`
(plan's acceleration plus a PD on its error), weighted above the ICP task, so the QP's hard
per-step rows (CoP, friction, torque, joint range and viability) stay in charge. ``mpc-ankle`` is
``qp-ankle`` (the dominant hip lock) with a plan of the ankle alone, the hip held.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from tulip_qp.controllers.base import ControllerStatus, FootState
from tulip_qp.controllers.qp import QpController
from tulip_qp.model import Robot
from tulip_qp.mpc.planner import BalancePlanner, Plan, PlanSettings
from tulip_qp.posture import nominal_posture
from tulip_qp.qp.hardware_settings import DeclaredHardware
from tulip_qp.qp.settings import QpSettings
from tulip_qp.qp.tasks import PlanTrackingTask
from tulip_qp.validation import check_fields, check_integer

#: How far ahead (s) ``MpcController.preview`` takes the plan's joint configuration.
PREVIEW_TIME = 0.2


@dataclass(frozen=True)
class MpcSettings:
    """The plan's settings and the 1 kHz tracking of it.

    Attributes
    ----------
    plan : PlanSettings
        Grid (its step is the re-planning period), weights and margins of the plan.
    tracking_weight : float
        Weight of the plan-tracking rows (per (rad/s^2)^2); the ICP task's is 1 per (m/s^2)^2.
    tracking_stiffness, tracking_damping : float
        K_p (1/s^2) and K_d (1/s) on the plan's error.
    cold_iterations, warm_iterations : int
        SQP iterations of a plan without a warm start (the first one of a run) and of later plans.
    acceleration_blend : float
        ``T_b`` (s): at a plan switch the reference's acceleration moves linearly from the one
        tracked until then to the new plan's over ``T_b`` (:meth:`MpcController.reference`); 0 for a step.
    detection_force : float
        The momentum observer's horizontal push (N) at which a push counts as detected: a plan is
        computed at once (module docstring); 0 turns it off.
    detection_latency : float
        The time (s) a plan at a detection is given to compute: it starts that long after the
        detection, from the state predicted there (a whole number of control periods).
    leg_angle : bool
        Track, and start each plan from, the ankle as the leg's angle to the ground (the foot's
        measured pitch and pitch rate taken out, :mod:`tulip_qp.qp.tasks.plan_tracking`) instead of
        its angle to the foot. Off by default: it keeps `mpc` standing on a light foot on a stiff
        floor with torque sources, and fails with the experiment's actuators and sensing
        (docs/mpc.md, "The ankle as the leg's angle to the ground").
    """

    plan: PlanSettings = field(default_factory=PlanSettings)
    tracking_weight: float = 10.0
    tracking_stiffness: float = 100.0
    tracking_damping: float = 20.0
    cold_iterations: int = 3
    warm_iterations: int = 1
    acceleration_blend: float = 0.005
    detection_force: float = 10.0
    detection_latency: float = 0.01
    leg_angle: bool = False

    def __post_init__(self) -> None:
        check_fields("MPC setting", self, 0, skip=("plan", "cold_iterations", "warm_iterations", "leg_angle"))
        if not isinstance(self.leg_angle, bool):
            raise ValueError(f"MPC setting leg_angle must be True or False, got {self.leg_angle!r}")
        for name in ("cold_iterations", "warm_iterations"):
            check_integer("MPC setting", name, getattr(self, name), 1)
        if not isinstance(self.plan, PlanSettings):
            raise ValueError(f"MPC setting plan must be a PlanSettings, got {self.plan!r}")


class MpcController:
    """Plan every ``settings.plan.step`` seconds, track the plan with the QP (module docstring).

    Parameters
    ----------
    robot
        The robot.
    hip_locked
        True for ``mpc-ankle``, False for ``mpc``.
    gains
        The 1 kHz QP's settings (:class:`QpSettings`).
    settings
        :class:`MpcSettings`.
    solver
        The 1 kHz QP's backend.
    dt
        Control period (s); the plan's step must be a whole number of them.
    strict
        Let exceptions of the QP's solver propagate (debugging).
    record
        Keep every plan with its start step in :attr:`plans` (plots, benchmarks).
    hardware
        The declared actuators and sensing, from which the 1 kHz QP derives its settings
        (:class:`tulip_qp.controllers.qp.QpController`).
    """

    def __init__(
        self,
        robot: Robot,
        hip_locked: bool,
        gains: QpSettings | None = None,
        settings: MpcSettings | None = None,
        solver: str = "daqp",
        dt: float = 1e-3,
        strict: bool = False,
        record: bool = False,
        hardware: DeclaredHardware | None = None,
    ) -> None:
        self.settings = settings = MpcSettings() if settings is None else settings
        self.robot = robot
        self.name = "mpc-ankle" if hip_locked else "mpc"
        self.dt = dt
        self.period_steps = round(settings.plan.step / dt)
        if self.period_steps < 1 or abs(self.period_steps * dt - settings.plan.step) > 1e-9:
            raise ValueError(f"the plan's step {settings.plan.step} s must be a whole number of control periods {dt} s")
        self.detection_steps = round(settings.detection_latency / dt)
        if abs(self.detection_steps * dt - settings.detection_latency) > 1e-9 or not (
            1 <= self.detection_steps <= self.period_steps
        ):
            raise ValueError(
                f"the detection latency {settings.detection_latency} s must be a whole number of control periods"
                f" {dt} s between one and the plan's step {settings.plan.step} s"
            )
        gains = QpSettings() if gains is None else gains
        stops = [robot.joint_names.index(name) for name in gains.stop_joints if name in robot.joint_names]
        torque_joints = [j for j in range(robot.nq) if j not in stops]
        planned = [robot.ankle] if hip_locked else torque_joints
        self.tracking = None

        def tracking_task(layout) -> list:
            self.tracking = PlanTrackingTask(
                layout,
                planned,
                settings.tracking_weight,
                settings.tracking_stiffness,
                settings.tracking_damping,
                robot.ankle if settings.leg_angle else None,
                robot.pitch_sign(robot.ankle),
            )
            return [self.tracking]

        self.qp = QpController(
            robot, hip_locked, gains, solver, dt, strict, extra_tasks=tracking_task, hardware=hardware
        )
        self.constraint_names = self.qp.constraint_names  # the 1 kHz QP's rows carry the status
        self.icp_desired = self.qp.icp_desired
        nominal = nominal_posture(robot, self.icp_desired)
        # the plan never counts on more friction than the QP may use (a floor's mu given in the gains)
        plan = replace(settings.plan, friction=min(settings.plan.friction, gains.mu * gains.friction_margin))
        self.planner = BalancePlanner(robot, planned, torque_joints, nominal, plan)
        self.record = record
        self.reset()

    @property
    def observer(self):
        """The QP's momentum observer (the plan's only knowledge of the push)."""
        return self.qp.observer

    def reset(self) -> None:
        """Forget plans, counters and the QP's state."""
        self.qp.reset()
        self.planner.reset()
        self.tracking.clear()
        self.status = ControllerStatus()
        self.step = 0
        self.plan: Plan | None = None
        self.plan_start = 0
        self.blend: np.ndarray | None = None
        self.last_acceleration: np.ndarray | None = None
        self.pending: tuple[Plan, int] | None = None
        self.plan_failures = 0
        self.plan_count = 0
        self.detected_at: list[int] = []  # the steps at which a push was detected
        self.push_detected = False
        self.next_plan = 0  # the step of the next periodic plan
        self.plans: list[tuple[int, Plan]] = []
        self.preview: np.ndarray | None = None

    def __call__(
        self, q: np.ndarray, v: np.ndarray, foot: FootState = None, torque: np.ndarray | None = None
    ) -> np.ndarray:
        """Joint torques (N m), as :meth:`QpController.__call__`; plans on every period's step."""
        step = self.step
        if self.pending is not None and self.pending[1] <= step:
            if self.last_acceleration is not None:
                new_plan, new_start = self.pending
                self.blend = self.last_acceleration - new_plan.reference((step - new_start) * self.dt)[2]
            self.plan, self.plan_start = self.pending
            self.pending = None
        if self.plan is None:
            self.tracking.clear()
        else:
            reference = self.reference(step)
            self.last_acceleration = reference[2]
            self.tracking.set_reference(*reference, foot_pitch=self.plan.foot_pitch)
        tau = self.qp(q, v, foot, torque)
        self.status = self.qp.status
        observer, threshold = self.qp.observer, self.settings.detection_force
        detected = observer is not None and threshold > 0.0 and abs(observer.force_x) >= threshold
        if detected and not self.push_detected:  # a push's onset: plan now, not at the period's end
            self.detected_at.append(step)
            self._replan(step, self.detection_steps)
            self.next_plan = step + self.detection_steps  # the periods go on from this plan's start
        elif step >= self.next_plan:
            self._replan(step, self.period_steps)
            self.next_plan = step + self.period_steps
        # re-armed once the observed push has faded below half the threshold
        self.push_detected = detected or (self.push_detected and abs(observer.force_x) >= 0.5 * threshold)
        self.step = step + 1
        # where the plan has the joints PREVIEW_TIME from now (the playback's ghost of the plan)
        self.preview = (
            None if self.plan is None else self.plan.reference((step - self.plan_start) * self.dt + PREVIEW_TIME)[0]
        )
        return tau

    def reference(self, step: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(q_r, v_r, a_r)`` of the current plan at ``step``, with the switch blended in.

        Each plan's accelerations are piecewise constant and a new plan starts from a new state, so
        at a switch the feedforward acceleration steps by ``Delta = a_old - a_new`` (tens of rad/s^2
        at a push), and with it the joint torques in one control period. A torque step is what
        the 1 kHz QP's model is worst at: it holds a joint on its mechanical stop as rigid
        (:mod:`tulip_qp.qp.constraints.knee_stop`), while the stop is a stiff spring-damper that must
        move to change its torque, so the wrench of a torque step differs from the QP's (the CoP
        by 2 mm on TULip at 5.5 N s, beyond the 1 mm the least edge force leaves, and the
        plant clipped the ankle). The reference therefore adds the decaying difference
        ``Delta (1 - s / T_b)`` for ``s < T_b`` after the switch, integrated into ``v_r`` and ``q_r``
        so the reference stays a motion (``v_r += Delta (s - s^2 / (2 T_b))``,
        ``q_r += Delta (s^2 / 2 - s^3 / (6 T_b))``, held at their ``s = T_b`` values afterwards,
        which the PD then removes).
        """
        elapsed = (step - self.plan_start) * self.dt
        q, v, a = self.plan.reference(elapsed)
        blend_time = self.settings.acceleration_blend
        if self.blend is None or blend_time <= 0.0:
            return q, v, a
        s = min(elapsed, blend_time)
        delta = self.blend
        q = q + delta * (0.5 * s * s - s**3 / (6.0 * blend_time))
        v = v + delta * (s - 0.5 * s * s / blend_time)
        if elapsed < blend_time:
            a = a + delta * (1.0 - elapsed / blend_time)
        return q, v, a

    def _replan(self, step: int, lead_steps: int) -> None:
        """Plan from this step's estimated state, to start ``lead_steps`` control periods later (module docstring)."""
        state, h = self.qp.state, lead_steps * self.dt
        q, v = state.q.copy(), state.v.copy()
        if self.plan is None:
            acceleration = self.qp.planned_acceleration
        else:
            acceleration = self.reference(step)[2]
        q += h * v + 0.5 * h * h * acceleration
        v += h * acceleration
        # the foot where it will be at the plan's start, at its present rates (the plan holds it still)
        foot = state.foot_q + h * state.foot_v
        if self.settings.leg_angle:  # the ankle at the leg's rate to the ground, not to a rocking foot
            v[self.robot.ankle] -= self.robot.pitch_sign(self.robot.ankle) * state.foot_v[2]
        observer = self.qp.observer
        external = np.zeros(self.robot.floating_model.nv) if observer is None else observer.estimate
        settings = self.settings
        iterations = settings.cold_iterations if self.planner.guess is None else settings.warm_iterations
        self.plan_count += 1
        plan = None
        if np.all(np.isfinite(q)) and np.all(np.isfinite(v)) and np.all(np.isfinite(foot)):
            plan = self.planner.solve(q, v, external, iterations, foot, h)
        if plan is None:
            self.plan_failures += 1
            return
        start = step + lead_steps
        self.pending = (plan, start)
        if self.record:
            self.plans.append((start, plan))
