"""The push simulator: one run loop over a plant of the chosen engine and contact mode.

Plants (:mod:`tulip_qp.plants`), chosen by :class:`SimulationConfig`:

- ``contact="fixed"`` (default): the foot is welded to the ground; a flat foot
  can only transmit an ankle torque whose CoP lies between heel and toe, so
  the plant saturates the ankle torque there (:mod:`tulip_qp.plants.fixed_foot`);
- ``contact="foot"``: the foot is a body of its own on compliant ground with
  unilateral Coulomb contact at heel and toe (:mod:`tulip_qp.plants.foot_contact`,
  :mod:`tulip_qp.plants.contact`); it tips, slides or lifts when asked for more than
  it can transmit;
- ``engine="pinocchio"`` (default, RK4 on Pinocchio's ABA) or ``"mujoco"``
  (MuJoCo's own dynamics and soft contact, MJCF generated from the URDF's
  numbers, :mod:`tulip_qp.plants.mujoco_plant`).

Each control step (period ``dt``, zero-order hold) the loop reads the plant's
state, passes it through the sensing model (``sensing``: the true state, or
TULip's encoders, filtered velocities and CoM drift, :mod:`tulip_qp.hardware.sensing`),
asks the controller for torques (controllers see the joint state, and the
foot's state where they use it; with series-elastic actuators also the
measured spring torques), clips them at the URDF effort, passes them through
the actuators (``actuator``: torque sources, or series-elastic actuators,
:mod:`tulip_qp.hardware.actuators`), lets a stateful disturbance (the rod,
:mod:`tulip_qp.hardware.rod`) see the push point's motion, steps the plant, and logs
the true state and what the plant measured. Mechanical stops
(:mod:`tulip_qp.plants.stops`) are part of the robot in every engine.

Outcome criterion, the same for every controller: the robot **fell** as soon
as a joint leaves its URDF range (a stop joint: by more than
``stop_tolerance``), and, on the fixed foot, when the CoM projection leaves
the foot or the foot would lift off (F_z <= 0, the fixed-foot model no longer
holds); on a free foot when the foot pitches by more than
``foot_pitch_limit`` or the hip drops below ``hip_height_fraction`` of its
initial height. It **recovered** if none of that happened and, 3 s after the
push ended (c + 3 sigma), the ICP is within 2 cm of the desired ICP (in the
foot frame). Runs stop early on a fall.

A *decisive* run (``Simulator.run(..., decisive=True)``, what the largest-push
searches use) also stops as soon as recovery is certain: after the push has
ended, the robot has stood **settled** for ``settled_hold`` (0.2 s): the ICP
within ``settled_icp`` (1 cm, half the final tolerance) of its target, every
joint speed (and a free foot's pitch rate) at most ``settled_speed``
(0.1 rad/s), a free foot's velocity at most 1 cm/s, and no constraint of the
plant active (no CoP saturation, slip or lift-off, no failed solve). Why
that is final: the robot is then at rest near the standing state the
controller regulates to, its ICP 4-5 cm inside the toe, with the ankle's
whole CoP range in reserve; the ICP's divergence from there is
omega * 1 cm ~ 4 cm/s, which the ankle alone stops (the linear ankle strategy
captures any ICP inside the foot, thesis eq. 5-7), and 0.2 s of it rules out
a closed loop that drifts away. ``tests/test_simulation.py`` runs early-stopped
runs of every contact mode and engine to full length and finds the same
verdict.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
import pinocchio as pin

from tulip_qp.capture import cop_from_wrench, icp, omega
from tulip_qp.controllers.base import MODES
from tulip_qp.dynamics import com_above_foot, cross
from tulip_qp.hardware.actuators import ACTUATORS, SeaParameters, make_actuators
from tulip_qp.hardware.sensing import SENSINGS, SensingParameters, make_sensing
from tulip_qp.model import Robot, load_robot
from tulip_qp.plants.contact import ContactParameters
from tulip_qp.plants.stops import MechanicalStops
from tulip_qp.push import GaussianPush, PushApplicator
from tulip_qp.run_log import Outcome, RunLog, empty_log
from tulip_qp.validation import check_choice, check_integer, check_number, check_numbers

COP_LIMITS = ("true-fz", "thesis-mg")
TORQUE_TOLERANCE = 1e-6  # N m: a command this far beyond the URDF effort counts as a violation
#: Most physics steps per control step: a microsecond step at 1 kHz; more would run for hours.
MAX_SUBSTEPS = 1000
#: Largest friction coefficient a floor may have (rubber on concrete: about 1).
MAX_FRICTION = 10.0
CONTACTS = ("fixed", "foot")
CONTACT_MODELS = ("rigid", "compliant")
ENGINES = ("pinocchio", "mujoco")


@dataclass(frozen=True)
class SimulationConfig:
    """Simulator settings (SI units).

    Attributes
    ----------
    dt : float
        Control period (s), 1 kHz by default as on TULip.
    substeps : int or None
        Physics steps per control step; None: 1 for Pinocchio's fixed foot (RK4 at 1 ms), else 4
        (0.25 ms: the free foot's contact, and MuJoCo, which holds the knee stop's torque over a
        step and needs steps under 0.8 ms for it).
    contact : str
        ``"fixed"`` (the foot welded to the ground) or ``"foot"`` (a free foot on the ground).
    contact_model : str
        Pinocchio free foot: ``"rigid"`` (time-stepping impulses, :mod:`tulip_qp.plants.rigid_contact`)
        or ``"compliant"`` (spring-dampers, :mod:`tulip_qp.plants.contact`).
    engine : str
        ``"pinocchio"`` or ``"mujoco"`` (``pip install -e '.[mujoco]'``).
    friction : float
        Friction coefficient mu: the slip flag on the fixed foot, the Coulomb cone of a free foot.
    contact_stiffness, contact_damping : float
        Pinocchio compliant free-foot contact, per heel/toe point, normal and tangential (N/m, N s/m),
        see :mod:`tulip_qp.plants.contact`.
    mujoco_solref, mujoco_solimp : tuple
        MuJoCo's contact softness for the free foot (its defaults).
    foot_pitch_limit : float
        A free foot pitched by more than this has tipped over: a fall (rad).
    hip_height_fraction : float
        A hip lower than this fraction of its initial height is a fall (-).
    settle_time : float
        Time after the push's end at which recovery is judged (s).
    icp_tolerance : float
        Recovered if |x_ICP - x_ICP_des| is below this then (m).
    settled_icp, settled_speed, settled_hold : float
        A decisive run's early recovery (module docstring): ICP error (m), joint speeds (rad/s),
        held for this long (s).
    stop_joints : tuple of str
        Joints whose range ends are mechanical stops (:mod:`tulip_qp.plants.stops`; the TULip knee
        stands straight against its 0 rad stop). Other joints' ranges are failure limits.
    stop_stiffness, stop_damping : float
        Stop model (N m / rad, N m s / rad).
    stop_tolerance : float
        How far a stop joint may press into its stop before it counts as leaving its range (rad).
    actuator : str
        ``"ideal"`` (the torque sent is the torque applied) or ``"sea"`` (TULip's series-elastic
        actuators, fitted to the thesis's bandwidths, :mod:`tulip_qp.hardware.actuators`).
    sensing : str
        ``"ideal"`` (controllers read the true joint state) or ``"thesis"`` (7500-count encoders,
        filtered differentiation, the CoM-estimate drift of Fig. 10-1, :mod:`tulip_qp.hardware.sensing`).
    sensing_seed : int
        Seed of the sensing noise: the same seed, the same run.
    sea : SeaParameters or None
        The series-elastic actuators' parameters (None: :class:`tulip_qp.hardware.actuators.SeaParameters`,
        the fit to the thesis's bandwidths); a spring stiffness a user measured, or a spread study's.
    cop_limit : str
        Fixed foot only. ``"true-fz"`` (default, correct physics): the ankle torque is limited
        so that the CoP computed from the true ground wrench stays in the foot.
        ``"thesis-mg"``: the thesis's eq. (7-2) with F_z = m g, i.e. the ankle
        torque is clipped to [m g x_heel, m g x_toe] whatever the true F_z;
        the true CoP may then leave the foot (logged). Only to explain the
        thesis's numbers.
    """

    dt: float = 1e-3
    substeps: int | None = None
    contact: str = "fixed"
    contact_model: str = "rigid"
    engine: str = "pinocchio"
    friction: float = 0.7
    contact_stiffness: float = 2e5
    contact_damping: float = 300.0
    mujoco_solref: tuple[float, float] = (0.02, 1.0)
    mujoco_solimp: tuple[float, float, float, float, float] = (0.9, 0.95, 0.001, 0.5, 2.0)
    foot_pitch_limit: float = 0.2
    hip_height_fraction: float = 0.5
    settle_time: float = 3.0
    icp_tolerance: float = 0.02
    settled_icp: float = 0.01
    settled_speed: float = 0.1
    settled_hold: float = 0.2
    stop_joints: tuple[str, ...] = ("knee_pitch",)
    stop_stiffness: float = 1e4
    stop_damping: float = 100.0
    stop_tolerance: float = 0.02
    cop_limit: str = "true-fz"
    actuator: str = "ideal"
    sensing: str = "ideal"
    sensing_seed: int = 0
    sea: SeaParameters | None = None

    def __post_init__(self) -> None:
        for name, known in (
            ("cop_limit", COP_LIMITS),
            ("contact", CONTACTS),
            ("contact_model", CONTACT_MODELS),
            ("engine", ENGINES),
            ("actuator", ACTUATORS),
            ("sensing", SENSINGS),
        ):
            check_choice("simulation", name, getattr(self, name), known)
        check_number("simulation", "dt", self.dt, 0, strict_minimum=True, unit="s")
        if self.substeps is None:
            fine = self.contact == "foot" or self.engine == "mujoco"
            object.__setattr__(self, "substeps", 4 if fine else 1)
        step = f"a {self.dt / MAX_SUBSTEPS * 1e6:.1f} us step at the most"
        check_integer("simulation", "substeps", self.substeps, 1, MAX_SUBSTEPS, why=step)
        check_number(
            "simulation",
            "friction",
            self.friction,
            0,
            MAX_FRICTION,
            strict_minimum=True,
            why="rubber on concrete: about 1",
        )
        judged = ("foot_pitch_limit", "settle_time", "icp_tolerance", "settled_icp", "settled_speed", "settled_hold")
        check_numbers("simulation", judged, self, 0, strict_minimum=True)
        check_numbers("simulation", ("stop_stiffness", "stop_damping", "stop_tolerance"), self, 0)
        if self.sea is not None and not isinstance(self.sea, SeaParameters):
            raise ValueError(f"simulation sea must be a SeaParameters or None, got {self.sea!r}")
        for name in ("mujoco_solref", "mujoco_solimp"):
            if not np.all(np.isfinite(getattr(self, name))):
                raise ValueError(f"simulation {name} must be finite numbers, got {getattr(self, name)}")
        check_integer("simulation", "sensing_seed", self.sensing_seed, 0)
        fraction = self.hip_height_fraction
        check_number("simulation", "hip_height_fraction", fraction, 0, 1, strict_minimum=True, strict_maximum=True)
        self.contact_parameters  # noqa: B018 - validates the contact constants here, where they enter

    @property
    def contact_parameters(self) -> ContactParameters:
        """The Pinocchio free-foot contact constants (:mod:`tulip_qp.plants.contact`)."""
        return ContactParameters(
            self.contact_stiffness, self.contact_damping, self.contact_stiffness, self.contact_damping, self.friction
        )


def make_plant(robot: Robot, config: SimulationConfig):
    """The plant of ``config.engine`` and ``config.contact`` for ``robot`` (:mod:`tulip_qp.plants`)."""
    if config.engine == "mujoco":
        from tulip_qp.plants.mujoco_plant import MujocoFixedFoot, MujocoFootContact

        return MujocoFootContact(robot, config) if config.contact == "foot" else MujocoFixedFoot(robot, config)
    if config.contact == "foot":
        from tulip_qp.plants.foot_contact import PinocchioFootContact

        return PinocchioFootContact(robot, config)
    from tulip_qp.plants.fixed_foot import PinocchioFixedFoot

    return PinocchioFixedFoot(robot, config)


class Simulator:
    """The push simulator for one robot: run loop over the configured plant (module docstring)."""

    def __init__(self, robot: Robot, config: SimulationConfig | None = None) -> None:
        self.robot = robot
        self.config = config or SimulationConfig()
        self.plant = make_plant(robot, self.config)
        self.stops = MechanicalStops(
            robot, self.config.stop_joints, self.config.stop_stiffness, self.config.stop_damping
        )
        self.stop_indices = self.stops.indices
        # every logged quantity comes from the free-foot model (the fixed foot: foot coordinates 0)
        self.model = robot.floating_model
        self.data = self.model.createData()
        self.ankle_joint = self.model.getJointId("ankle_pitch")
        self.hip_joint = self.model.getJointId("hip_pitch")
        self.sole_frames = [self.model.getFrameId("heel"), self.model.getFrameId("toe")]
        self.actuators = make_actuators(self.config.actuator, robot.effort_limit, self.config.sea)
        self.sensing = make_sensing(
            self.config.sensing, robot, self.config.dt, SensingParameters(seed=self.config.sensing_seed)
        )

    def stop_torque(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Torque of the mechanical stops at joint state (q, v) (N m, :mod:`tulip_qp.plants.stops`)."""
        return self.stops.torque(q, v)

    def run(
        self,
        controller,
        push: GaussianPush,
        q0: np.ndarray,
        v0: np.ndarray | None = None,
        duration: float | None = None,
        decisive: bool = False,
    ) -> RunLog:
        """Simulate one push from joint state (q0, v0) and return the log (see :class:`RunLog`).

        ``duration`` (s) defaults to the push's end plus ``settle_time``; ``decisive`` stops the run
        as recovered once the robot has settled (module docstring), else it runs to the end.

        Raises ``ValueError`` if the initial state is not finite or has the
        wrong size; nothing raises inside the loop.
        """
        robot, config, plant, actuators = self.robot, self.config, self.plant, self.actuators
        q, v = self._initial_state(q0, v0)
        applicator = PushApplicator(robot, push)
        self._reset(controller, push, applicator, q, v)
        end_time = push.end_time + config.settle_time if duration is None else duration
        steps = int(round(end_time / config.dt)) + 1
        log = empty_log(steps, robot.nq)
        icp_desired = getattr(controller, "icp_desired", robot.foot_middle_x)
        hip_height0 = None
        outcome = None
        settled_since = math.inf  # since when the robot has stood settled (decisive runs)
        k = 0
        for k in range(steps):
            t = k * config.dt
            q, v = plant.joint_state()
            foot_q, foot_v = plant.foot_state()
            command = self._command(controller, t, q, v, foot_q, foot_v, log, k)
            limited = np.minimum(np.maximum(command, -robot.effort_limit), robot.effort_limit)
            # beyond the effort by more than a QP solver's tolerance (1e-6 N m)
            log["torque_saturated"][k] = bool(np.any(np.abs(command - limited) > TORQUE_TOLERANCE))
            kinematics = self._kinematics(foot_q, foot_v, q, v, applicator)
            hip, push_point = kinematics[2], kinematics[3]
            hip_height0 = hip[1] if hip_height0 is None else hip_height0
            if hasattr(push, "update"):
                push.update(t, float(push_point[0]), self._push_point_velocity(applicator), config.dt)
            report = plant.step(actuators.step(limited, v, config.dt), t)
            self._record(log, k, t, (q, v, foot_q, foot_v), command, report, kinematics, controller, push)
            outcome = self._fall(q, log["com"][k], report.wrench, foot_q, hip[1], hip_height0, t)
            if outcome is not None:
                break
            if decisive and t >= push.end_time:
                settled_since, outcome = self._settling(log, k, t, icp_desired, settled_since)
                if outcome is not None:
                    break
            q_next, v_next = plant.joint_state()
            if not math.isfinite(float(q_next.sum() + v_next.sum())):
                outcome = Outcome(False, "state became non-finite", t, True)
                break
        count = k + 1
        if outcome is None:
            outcome = self._outcome_at_end(log, count, icp_desired)
        trimmed = {name: value[:count] for name, value in log.items()}
        return RunLog(meta=self._meta(controller, push, outcome, icp_desired), **trimmed)

    def _initial_state(self, q0: np.ndarray, v0: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """``(q0, v0)`` as float arrays (v0 None: at rest); ``ValueError`` if of the wrong size or not finite."""
        nq = self.robot.nq
        q = np.array(q0, dtype=float)
        v = np.zeros(nq) if v0 is None else np.array(v0, dtype=float)
        for name, value in (("q0", q), ("v0", v)):
            if value.shape != (nq,):
                raise ValueError(f"{name} must have {nq} entries, got shape {value.shape}")
            if not np.all(np.isfinite(value)):
                raise ValueError(f"{name} is not finite: {value}")
        return q, v

    def _reset(self, controller, push: GaussianPush, applicator: PushApplicator, q: np.ndarray, v: np.ndarray) -> None:
        """Put the plant, the controller, the actuators, the sensing and a rod at the start of a run at (q, v)."""
        robot, plant = self.robot, self.plant
        plant.reset(q, v, push)
        controller.reset()
        # the actuators start holding the robot still: the joints' static torques less the stops' share
        static = pin.computeGeneralizedGravity(robot.model, robot.model.createData(), q) - self.stop_torque(q, 0 * v)
        self.actuators.reset(np.clip(static, -robot.effort_limit, robot.effort_limit))
        self.sensing.reset(q, v)
        if hasattr(push, "reset"):  # the disturbance rod: its impact position is the push point at rest
            foot_q, foot_v = plant.foot_state()
            push.reset(float(self._kinematics(foot_q, foot_v, q, v, applicator)[3][0]))

    def _command(self, controller, t: float, q, v, foot_q, foot_v, log: dict, k: int) -> np.ndarray:
        """The controller's torques at step ``k`` from what the sensing shows it; zeros, and the step
        logged as a failed solve, if it raises or returns a wrong or non-finite torque."""
        sensing, actuators = self.sensing, self.actuators
        q_seen, v_seen = sensing.measure(t, q, v)
        options = {"foot": (foot_q, foot_v)} if self.plant.free_foot else {}
        # a series-elastic actuator measures its spring torque; the controller then needs it (an
        # ideal actuator applies what was sent, which the controller knows)
        if self.config.actuator != "ideal":
            options["torque"] = sensing.torque(actuators.torque, actuators.torque_resolution)
        try:
            raw = controller(q_seen, v_seen, **options)
            command = np.asarray(raw, dtype=float)
            if command.shape != (self.robot.nq,) or not math.isfinite(float(command.sum())):
                raise ValueError("controller returned a non-finite torque")
        except Exception:  # noqa: BLE001 - a controller bug must not stop the run; it is logged
            command = np.zeros(self.robot.nq)
            log["solver_failed"][k] = True
        return command

    def _record(self, log: dict, k: int, t: float, state, command, report, kinematics, controller, push) -> None:
        """Step ``k`` into ``log``: the joint and foot ``state`` (q, v, foot q, foot v), the torques, the
        plant's ``report``, the :meth:`_kinematics`, the controller's status and the push."""
        robot = self.robot
        q, v, foot_q, foot_v = state
        com, com_velocity, _, push_point, sole_height = kinematics
        status = getattr(controller, "status", None)
        wrench = report.wrench
        origin = foot_q[0]  # logged positions are relative to the foot, as the thesis's
        log["t"][k] = t
        log["q"][k], log["v"][k] = q, v
        log["foot_q"][k], log["foot_v"][k] = foot_q, foot_v
        log["tau_command"][k], log["tau_applied"][k] = command, report.tau_applied
        log["wrench"][k] = wrench
        log["contact_forces"][k] = report.contact_forces
        log["sole_height"][k] = sole_height
        log["com"][k] = com[0] - origin, com[1]
        log["com_velocity"][k] = com_velocity
        log["icp"][k] = icp(com[0], com_velocity[0], omega(com[1] - robot.sole_z, robot.gravity)) - origin
        log["cop"][k] = cop_from_wrench(wrench, robot.sole_z) - origin
        log["cop_desired"][k] = status.desired_cop if status is not None else math.nan
        log["mode"][k] = MODES.index(status.mode) if status is not None and status.mode in MODES else 0
        log["solver_failed"][k] |= bool(status.solver_failed) if status is not None else False
        log["active"][k] = getattr(status, "active", 0)
        preview = getattr(controller, "preview", None)
        if preview is not None:
            log["plan_q"][k] = preview
        log["push_force"][k] = push.force(t)
        log["push_point"][k] = push_point[0] - origin, push_point[1]
        log["ankle_saturated"][k] = report.ankle_saturated
        log["cop_excess"][k] = report.cop_excess
        log["edge_force_min"][k] = (
            report.contact_forces[1::2] if report.edge_force_min is None else report.edge_force_min
        )
        log["lift_off"][k] = wrench[1] <= 0.0
        log["slipping"][k] = _slipping(wrench, self.config.friction)

    def _settling(
        self, log: dict, k: int, t: float, icp_desired: float, settled_since: float
    ) -> tuple[float, Outcome | None]:
        """A decisive run after the push: since when it has stood settled, and its outcome once it has
        stood so for ``settled_hold`` (None before)."""
        if not self._settled(log, k, icp_desired):
            return math.inf, None
        if t - min(settled_since, t) >= self.config.settled_hold - 1e-9:
            error = abs(log["icp"][k] - icp_desired)
            reason = f"settled: ICP {error * 100:.1f} cm from desired, at rest since t = {settled_since:.2f} s"
            return settled_since, Outcome(True, f"{reason} (decided at t = {t:.2f} s)", t)
        return min(settled_since, t), None

    def _outcome_at_end(self, log: dict, count: int, icp_desired: float) -> Outcome:
        """The outcome of a run that neither fell nor settled: recovered if its last ICP is within tolerance."""
        error = abs(log["icp"][count - 1] - icp_desired)
        recovered = bool(error <= self.config.icp_tolerance)
        reason = (
            f"ICP {error * 100:.1f} cm from desired at t = {log['t'][count - 1]:.2f} s"
            if recovered
            else f"ICP still {error * 100:.1f} cm from desired at t = {log['t'][count - 1]:.2f} s"
        )
        return Outcome(recovered, reason, float(log["t"][count - 1]))

    def _meta(self, controller, push: GaussianPush, outcome: Outcome, icp_desired: float) -> dict:
        """The run log's ``meta``: the robot, the controller, the push, the settings and the outcome."""
        robot = self.robot
        return {
            "model": str(robot.path),
            "model_name": robot.name,
            "controller": getattr(controller, "name", type(controller).__name__),
            "push": push.describe() if hasattr(push, "describe") else {**asdict(push), "impulse": push.impulse},
            "config": asdict(self.config),
            "outcome": asdict(outcome),
            "joint_names": robot.joint_names,
            "hip_index": robot.hip,
            "lower": robot.lower.tolist(),
            "upper": robot.upper.tolist(),
            "effort": robot.effort_limit.tolist(),
            "toe_x": robot.toe_x,
            "heel_x": robot.heel_x,
            "icp_desired": float(icp_desired),
            "constraint_names": list(getattr(controller, "constraint_names", ())),
        }

    def _kinematics(self, foot_q, foot_v, q, v, applicator: PushApplicator):
        """World CoM [x, z] and velocity of the bodies above the foot, hip [x, z], push point, sole heights."""
        model, data = self.model, self.data
        com, com_velocity = com_above_foot(
            self.robot, model, data, np.concatenate([foot_q, q]), np.concatenate([foot_v, v])
        )
        hip = data.oMi[self.hip_joint].translation
        joint, placement = applicator.floating_parent
        push_point = (data.oMi[joint] * placement).act(applicator.point)
        sole_height = np.array(
            [pin.updateFramePlacement(model, data, f).translation[2] - self.robot.sole_z for f in self.sole_frames]
        )
        return com, com_velocity, np.array((hip[0], hip[2])), np.array((push_point[0], push_point[2])), sole_height

    def _push_point_velocity(self, applicator: PushApplicator) -> float:
        """World x-velocity of the push point (m/s), from the kinematics of the last :meth:`_kinematics`."""
        joint, placement = applicator.floating_parent
        lever = placement.act(applicator.point)  # the point in its parent joint's frame
        motion = self.data.v[joint]
        velocity = self.data.oMi[joint].rotation @ (motion.linear + cross(motion.angular, lever))
        return float(velocity[0])

    def _settled(self, log: dict, k: int, icp_desired: float) -> bool:
        """Step ``k`` of ``log`` is settled: at rest near standing, no constraint active (module docstring)."""
        config = self.config
        speed = config.settled_speed
        if abs(log["icp"][k] - icp_desired) > config.settled_icp or np.abs(log["v"][k]).max() > speed:
            return False
        if log["ankle_saturated"][k] or log["slipping"][k] or log["lift_off"][k] or log["solver_failed"][k]:
            return False
        foot_v = log["foot_v"][k]
        return not self.plant.free_foot or (abs(foot_v[2]) <= speed and np.abs(foot_v[:2]).max() <= 0.01)

    def _fall(self, q, com, wrench, foot_q, hip_z, hip_z0, t) -> Outcome | None:
        """The fall part of the outcome criterion (module docstring); None while standing."""
        robot, config = self.robot, self.config
        for index, name in enumerate(robot.joint_names):
            tolerance = config.stop_tolerance if index in self.stop_indices else 1e-9
            if q[index] < robot.lower[index] - tolerance or q[index] > robot.upper[index] + tolerance:
                return Outcome(False, f"joint {name} left its range ({q[index]:.3f} rad) at t = {t:.3f} s", t, True)
        if self.plant.free_foot:
            if abs(foot_q[2]) > config.foot_pitch_limit:
                return Outcome(False, f"foot tipped over (pitch {foot_q[2]:.3f} rad) at t = {t:.3f} s", t, True)
            if hip_z - robot.sole_z < config.hip_height_fraction * (hip_z0 - robot.sole_z):
                return Outcome(False, f"hip dropped to z = {hip_z:.3f} m at t = {t:.3f} s", t, True)
            return None
        if not robot.heel_x <= com[0] <= robot.toe_x:
            return Outcome(False, f"CoM left the foot (x_G = {com[0]:.3f} m) at t = {t:.3f} s", t, True)
        if wrench[1] <= 0.0:
            return Outcome(False, f"foot lift-off (F_z = {wrench[1]:.1f} N) at t = {t:.3f} s", t, True)
        return None


def _slipping(wrench: np.ndarray, mu: float) -> bool:
    """The ground's force leaves the friction cone, ``|F_x| >= mu F_z``: the foot slides (or would, if fixed).

    On a free foot the sum is what matters: one edge at its own cone limit while the other sticks
    does not make a flat rigid foot slide.
    """
    return bool(abs(wrench[0]) >= mu * max(wrench[1], 0.0) * (1.0 - 1e-9))


def simulate(
    model: str | Robot,
    controller,
    push: GaussianPush,
    config: SimulationConfig | None = None,
    q0: np.ndarray | None = None,
    duration: float | None = None,
    decisive: bool = False,
) -> RunLog:
    """Run one push from the controller's equilibrium posture (:mod:`tulip_qp.posture`).

    ``duration`` (s) defaults to the push's end plus ``config.settle_time``; ``decisive`` stops a
    recovered run once it has settled (:meth:`Simulator.run`), else it runs full length.
    """
    from tulip_qp.posture import equilibrium_posture

    robot = model if isinstance(model, Robot) else load_robot(model)
    simulator = Simulator(robot, config)
    if q0 is None:
        q0 = equilibrium_posture(robot, controller, getattr(controller, "icp_desired", None), simulator.stop_torque)
    return simulator.run(controller, push, q0, duration=duration, decisive=decisive)
