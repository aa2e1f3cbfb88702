"""Push simulator: fixed flat foot, Pinocchio forward dynamics, fixed-step RK4.

One control step (period ``dt``, zero-order hold) is split into ``substeps``
RK4 steps of the joint state (q, v). At the start of each RK4 step:

- joint torques saturate at the URDF effort limits;
- the ground-reaction wrench [F_x, F_z, M_y] on the massless foot is computed
  from the dynamics (ABA for the accelerations, then RNEA's ankle joint
  wrench), not assumed to be m g;
- a flat foot can only transmit an ankle torque whose CoP lies between heel
  and toe: if the CoP leaves the foot the ankle torque is saturated to the
  limit with the *true* F_z (the thesis's eq. 7-2 with F_z = m g). The wrench
  is affine in the ankle torque, so the limit is exact;
- lift-off (F_z <= 0) and slipping (|F_x| > mu F_z) are flagged.

Mechanical stops: joints named in ``SimulationConfig.stop_joints`` (the
knee) get a stiff unilateral spring-damper beyond their range, so TULip can
stand with its knee straight against the 0 rad stop as the thesis does.

Outcome criterion, the same for every controller: the robot **fell** as soon
as a joint leaves its URDF range (a stop joint: by more than
``stop_tolerance``), the CoM projection
leaves the foot, or the foot would lift off (F_z <= 0, the fixed-foot model
no longer holds); it **recovered** if none of that happened and, 3 s after
the push ended (c + 3 sigma), the ICP is within 2 cm of the desired ICP.
Runs stop early on a fall.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from tulip_qp.capture import cop_from_wrench, icp, omega
from tulip_qp.controllers.base import MODES
from tulip_qp.dynamics import ground_wrench
from tulip_qp.model import Robot, load_robot
from tulip_qp.push import GaussianPush, PushApplicator

COP_LIMITS = ("true-fz", "thesis-mg")


@dataclass(frozen=True)
class SimulationConfig:
    """Simulator settings (SI units).

    Attributes
    ----------
    dt : float
        Control period (s), 1 kHz by default as on TULip.
    substeps : int
        RK4 steps per control step.
    friction : float
        Friction coefficient mu for the slip flag.
    settle_time : float
        Time after the push's end at which recovery is judged (s).
    icp_tolerance : float
        Recovered if |x_ICP - x_ICP_des| is below this then (m).
    stop_joints : tuple of str
        Joints whose range ends are mechanical stops, modelled as stiff
        unilateral spring-dampers (the TULip knee stands straight against
        its 0 rad stop). Other joints' ranges are failure limits.
    stop_stiffness, stop_damping : float
        Stop model (N m / rad, N m s / rad).
    stop_tolerance : float
        How far a stop joint may press into its stop before it counts as
        leaving its range (rad).
    cop_limit : str
        ``"true-fz"`` (default, correct physics): the ankle torque is limited
        so that the CoP computed from the true ground wrench stays in the foot.
        ``"thesis-mg"``: the thesis's eq. (7-2) with F_z = m g, i.e. the ankle
        torque is clipped to [m g x_heel, m g x_toe] whatever the true F_z;
        the true CoP may then leave the foot (logged). Only to explain the
        thesis's numbers.
    """

    dt: float = 1e-3
    substeps: int = 1
    friction: float = 0.7
    settle_time: float = 3.0
    icp_tolerance: float = 0.02
    stop_joints: tuple[str, ...] = ("knee_pitch",)
    stop_stiffness: float = 1e4
    stop_damping: float = 100.0
    stop_tolerance: float = 0.02
    cop_limit: str = "true-fz"

    def __post_init__(self) -> None:
        if self.cop_limit not in COP_LIMITS:
            raise ValueError(f"cop_limit must be one of {COP_LIMITS}, got '{self.cop_limit}'")
        if not (self.dt > 0 and math.isfinite(self.dt)):
            raise ValueError(f"dt must be > 0 s, got {self.dt}")
        if int(self.substeps) != self.substeps or self.substeps < 1:
            raise ValueError(f"substeps must be a positive integer, got {self.substeps}")


@dataclass
class Outcome:
    """Result of a run: ``recovered``, ``fell`` (a fall criterion was met, not just slow), a one-line reason."""

    recovered: bool
    reason: str
    time: float
    fell: bool = False


@dataclass
class RunLog:
    """Everything a run recorded, one row per control step (SI units, foot frame).

    Arrays: ``t``; ``q``, ``v`` (rad, rad/s); ``tau_command`` (controller
    output) and ``tau_applied`` (after effort and CoP saturation) (N m);
    ``wrench`` [F_x, F_z, M_y] ground reaction (N, N m); ``com`` [x, z] and
    ``com_velocity`` [x, z]; ``icp``, ``cop``, ``cop_desired`` (m);
    ``push_force`` (N); ``push_point`` [x, z] (m); ``mode`` (index into
    :data:`tulip_qp.controllers.base.MODES`); flags ``ankle_saturated``,
    ``torque_saturated``, ``lift_off``, ``slipping``, ``solver_failed``.
    ``meta`` holds model, controller, push, configuration and outcome.
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tau_command: np.ndarray
    tau_applied: np.ndarray
    wrench: np.ndarray
    com: np.ndarray
    com_velocity: np.ndarray
    icp: np.ndarray
    cop: np.ndarray
    cop_desired: np.ndarray
    push_force: np.ndarray
    push_point: np.ndarray
    mode: np.ndarray
    ankle_saturated: np.ndarray
    torque_saturated: np.ndarray
    lift_off: np.ndarray
    slipping: np.ndarray
    solver_failed: np.ndarray
    meta: dict = field(default_factory=dict)

    @property
    def outcome(self) -> Outcome:
        """The run's outcome."""
        return Outcome(**self.meta["outcome"])

    def summary(self) -> dict:
        """Counts and extremes for printing or JSON."""
        return {
            "model": self.meta["model"],
            "controller": self.meta["controller"],
            "impulse_Ns": self.meta["push"]["impulse"],
            "recovered": self.meta["outcome"]["recovered"],
            "reason": self.meta["outcome"]["reason"],
            "steps": int(len(self.t)),
            "ankle_saturated_steps": int(self.ankle_saturated.sum()),
            "torque_saturated_steps": int(self.torque_saturated.sum()),
            "lift_off_steps": int(self.lift_off.sum()),
            "slipping_steps": int(self.slipping.sum()),
            "solver_failed_steps": int(self.solver_failed.sum()),
            "max_icp_m": float(np.nanmax(self.icp)),
            "hip_range_rad": [
                float(self.q[:, self.meta["hip_index"]].min()),
                float(self.q[:, self.meta["hip_index"]].max()),
            ],
        }

    def save(self, path: str | Path) -> Path:
        """Write the log to an ``.npz`` file (metadata as JSON)."""
        path = Path(path)
        arrays = {name: value for name, value in self.__dict__.items() if name != "meta"}
        np.savez_compressed(path, meta=json.dumps(self.meta), **arrays)
        return path if path.suffix == ".npz" else path.with_suffix(path.suffix + ".npz")

    @classmethod
    def load(cls, path: str | Path) -> RunLog:
        """Read a log written by :meth:`save`; raises ``ValueError`` naming the file if it is not one."""
        try:
            with np.load(path, allow_pickle=False) as archive:
                fields = {name: archive[name] for name in archive.files if name != "meta"}
                meta = json.loads(str(archive["meta"]))
        except (OSError, KeyError, ValueError) as error:
            raise ValueError(f"{path}: not a tulip_qp run log ({error})") from error
        missing = set(cls.__dataclass_fields__) - set(fields) - {"meta"}
        if missing:
            raise ValueError(f"{path}: run log lacks {sorted(missing)}")
        return cls(meta=meta, **fields)


class Simulator:
    """Fixed-foot push simulator for one robot (see module docstring)."""

    def __init__(self, robot: Robot, config: SimulationConfig | None = None) -> None:
        self.robot = robot
        self.config = config or SimulationConfig()
        self.data = robot.data()
        self.stop_indices = [index for index, name in enumerate(robot.joint_names) if name in self.config.stop_joints]

    def stop_torque(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Torque of the mechanical stops (N m): k (limit - q) - d v beyond a limit, never pulling."""
        tau = np.zeros(self.robot.nq)
        config = self.config
        for index in self.stop_indices:
            for limit, side in ((self.robot.lower[index], 1.0), (self.robot.upper[index], -1.0)):
                depth = side * (limit - q[index])
                if depth > 0.0:
                    tau[index] += side * max(0.0, config.stop_stiffness * depth - side * config.stop_damping * v[index])
        return tau

    def _inputs(self, applicator: PushApplicator, q: np.ndarray, force_x: float):
        """Extra generalised torque, ABA external forces, RNEA external forces, ankle correction."""
        robot, data = self.robot, self.data
        pin.forwardKinematics(robot.model, data, q)
        if force_x == 0.0:
            return None, None, None, 0.0
        physical = applicator.external_forces(data, force_x)
        if applicator.push.model == "force":
            return None, physical, physical, 0.0
        printed = applicator.generalised_force(data, q, force_x)
        true = applicator.generalised_force_physical(data, q, force_x)
        pin.forwardKinematics(robot.model, data, q)
        return printed, None, physical, float(printed[robot.ankle] - true[robot.ankle])

    def _acceleration(self, applicator: PushApplicator, q, v, tau, t) -> np.ndarray:
        extra, fext, _, _ = self._inputs(applicator, q, applicator.push.force(t))
        total = tau + self.stop_torque(q, v) if self.stop_indices else tau
        total = total if extra is None else total + extra
        if fext is None:
            return pin.aba(self.robot.model, self.data, q, v, total)
        return pin.aba(self.robot.model, self.data, q, v, total, fext)

    def contact(self, applicator: PushApplicator, q, v, tau, t):
        """Saturate the ankle torque so the CoP stays in the foot; return (tau, wrench, saturated)."""
        robot, data, model = self.robot, self.data, self.robot.model

        def wrench_for(torques: np.ndarray) -> np.ndarray:
            extra, fext, fext_rnea, correction = self._inputs(applicator, q, applicator.push.force(t))
            total = torques + self.stop_torque(q, v) if self.stop_indices else torques
            total = total if extra is None else total + extra
            a = pin.aba(model, data, q, v, total) if fext is None else pin.aba(model, data, q, v, total, fext)
            return ground_wrench(robot, data, q, v, a, fext_rnea, correction)

        if self.config.cop_limit == "thesis-mg":
            weight = robot.mass * robot.gravity
            limited = tau.copy()
            limited[robot.ankle] = float(np.clip(tau[robot.ankle], weight * robot.heel_x, weight * robot.toe_x))
            return limited, wrench_for(limited), bool(limited[robot.ankle] != tau[robot.ankle])
        wrench = wrench_for(tau)
        cop = cop_from_wrench(wrench, robot.sole_z)
        if wrench[1] > 0.0 and robot.heel_x <= cop <= robot.toe_x:
            return tau, wrench, False
        # The wrench is affine in the ankle torque: find the ankle torque range that keeps the CoP in the foot.
        probe = tau.copy()
        probe[robot.ankle] += 1.0
        slope = wrench_for(probe) - wrench
        ankle = tau[robot.ankle]

        def margins(w: np.ndarray) -> np.ndarray:
            moment = robot.sole_z * w[0] - w[2]  # = x_CoP F_z
            return np.array([robot.toe_x * w[1] - moment, moment - robot.heel_x * w[1]])

        base, rate = margins(wrench), margins(slope + wrench) - margins(wrench)
        low, high = -np.inf, np.inf
        for value, derivative in zip(base, rate, strict=True):
            if abs(derivative) < 1e-12:
                continue
            bound = ankle - value / derivative
            if derivative > 0:
                low = max(low, bound)
            else:
                high = min(high, bound)
        if low > high:
            return tau, wrench, True
        limited = tau.copy()
        limited[robot.ankle] = float(np.clip(ankle, low, high))
        return limited, wrench + slope * (limited[robot.ankle] - ankle), True

    def run(
        self,
        controller,
        push: GaussianPush,
        q0: np.ndarray,
        v0: np.ndarray | None = None,
        duration: float | None = None,
    ) -> RunLog:
        """Simulate one push from (q0, v0) and return the log (see :class:`RunLog`).

        Raises ``ValueError`` if the initial state is not finite or has the
        wrong size; nothing raises inside the loop.
        """
        robot, config = self.robot, self.config
        q = np.array(q0, dtype=float)
        v = np.zeros(robot.nq) if v0 is None else np.array(v0, dtype=float)
        for name, value in (("q0", q), ("v0", v)):
            if value.shape != (robot.nq,):
                raise ValueError(f"{name} must have {robot.nq} entries, got shape {value.shape}")
            if not np.all(np.isfinite(value)):
                raise ValueError(f"{name} is not finite: {value}")
        applicator = PushApplicator(robot, push)
        controller.reset()
        end_time = push.end_time + config.settle_time if duration is None else duration
        steps = int(round(end_time / config.dt)) + 1
        log = _empty_log(steps, robot.nq)
        h = config.dt / config.substeps
        icp_desired = getattr(controller, "icp_desired", robot.foot_middle_x)
        data = self.data
        outcome = None
        k = 0
        for k in range(steps):
            t = k * config.dt
            try:
                command = np.asarray(controller(q, v), dtype=float)
                if command.shape != (robot.nq,) or not np.all(np.isfinite(command)):
                    raise ValueError("controller returned a non-finite torque")
            except Exception:  # noqa: BLE001 - a controller bug must not stop the run; it is logged
                command = np.zeros(robot.nq)
                log["solver_failed"][k] = True
            status = getattr(controller, "status", None)
            limited = np.clip(command, -robot.effort_limit, robot.effort_limit)
            log["torque_saturated"][k] = bool(np.any(limited != command))
            pin.centerOfMass(robot.model, data, q, v)
            com, com_velocity = np.array(data.com[0]), np.array(data.vcom[0])
            applied, wrench, saturated = self.contact(applicator, q, v, limited, t)
            log["t"][k] = t
            log["q"][k], log["v"][k] = q, v
            log["tau_command"][k], log["tau_applied"][k] = command, applied
            log["wrench"][k] = wrench
            log["com"][k] = com[[0, 2]]
            log["com_velocity"][k] = com_velocity[[0, 2]]
            log["icp"][k] = icp(com[0], com_velocity[0], omega(com[2] - robot.sole_z, robot.gravity))
            log["cop"][k] = cop_from_wrench(wrench, robot.sole_z)
            log["cop_desired"][k] = status.desired_cop if status is not None else math.nan
            log["mode"][k] = MODES.index(status.mode) if status is not None and status.mode in MODES else 0
            log["solver_failed"][k] |= bool(status.solver_failed) if status is not None else False
            log["push_force"][k] = push.force(t)
            log["push_point"][k] = applicator.point_world(data)[[0, 2]]
            log["ankle_saturated"][k] = saturated
            log["lift_off"][k] = wrench[1] <= 0.0
            log["slipping"][k] = abs(wrench[0]) > config.friction * max(wrench[1], 0.0)
            outcome = _fall(robot, q, com, wrench, t, self.stop_indices, config.stop_tolerance)
            if outcome is not None:
                break
            for substep in range(config.substeps):
                if substep > 0:
                    applied, _, again = self.contact(applicator, q, v, limited, t + substep * h)
                    log["ankle_saturated"][k] |= again
                q, v = self._rk4(applicator, q, v, applied, t + substep * h, h)
            if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
                outcome = Outcome(False, "state became non-finite", t, True)
                break
        count = k + 1
        if outcome is None:
            error = abs(log["icp"][count - 1] - icp_desired)
            recovered = bool(error <= config.icp_tolerance)
            reason = (
                f"ICP {error * 100:.1f} cm from desired at t = {log['t'][count - 1]:.2f} s"
                if recovered
                else f"ICP still {error * 100:.1f} cm from desired at t = {log['t'][count - 1]:.2f} s"
            )
            outcome = Outcome(recovered, reason, float(log["t"][count - 1]))
        trimmed = {name: value[:count] for name, value in log.items()}
        meta = {
            "model": str(robot.path),
            "model_name": robot.name,
            "controller": getattr(controller, "name", type(controller).__name__),
            "push": {**asdict(push), "impulse": push.impulse},
            "config": asdict(config),
            "outcome": asdict(outcome),
            "joint_names": robot.joint_names,
            "hip_index": robot.hip,
            "lower": robot.lower.tolist(),
            "upper": robot.upper.tolist(),
            "effort": robot.effort_limit.tolist(),
            "toe_x": robot.toe_x,
            "heel_x": robot.heel_x,
            "icp_desired": float(icp_desired),
        }
        return RunLog(meta=meta, **trimmed)

    def _rk4(self, applicator, q, v, tau, t, h):
        def f(qs, vs, ts):
            return vs, self._acceleration(applicator, qs, vs, tau, ts)

        k1q, k1v = f(q, v, t)
        k2q, k2v = f(q + 0.5 * h * k1q, v + 0.5 * h * k1v, t + 0.5 * h)
        k3q, k3v = f(q + 0.5 * h * k2q, v + 0.5 * h * k2v, t + 0.5 * h)
        k4q, k4v = f(q + h * k3q, v + h * k3v, t + h)
        return (
            q + h / 6.0 * (k1q + 2 * k2q + 2 * k3q + k4q),
            v + h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v),
        )


def _fall(
    robot: Robot, q: np.ndarray, com: np.ndarray, wrench: np.ndarray, t: float, stops: list, stop_tolerance: float
) -> Outcome | None:
    """The fall part of the outcome criterion (module docstring); None while standing."""
    for index, name in enumerate(robot.joint_names):
        tolerance = stop_tolerance if index in stops else 1e-9
        if q[index] < robot.lower[index] - tolerance or q[index] > robot.upper[index] + tolerance:
            return Outcome(False, f"joint {name} left its range ({q[index]:.3f} rad) at t = {t:.3f} s", t, True)
    if not robot.heel_x <= com[0] <= robot.toe_x:
        return Outcome(False, f"CoM left the foot (x_G = {com[0]:.3f} m) at t = {t:.3f} s", t, True)
    if wrench[1] <= 0.0:
        return Outcome(False, f"foot lift-off (F_z = {wrench[1]:.1f} N) at t = {t:.3f} s", t, True)
    return None


def _empty_log(steps: int, nq: int) -> dict:
    vector = (steps, nq)
    return {
        "t": np.zeros(steps),
        "q": np.zeros(vector),
        "v": np.zeros(vector),
        "tau_command": np.zeros(vector),
        "tau_applied": np.zeros(vector),
        "wrench": np.zeros((steps, 3)),
        "com": np.zeros((steps, 2)),
        "com_velocity": np.zeros((steps, 2)),
        "icp": np.zeros(steps),
        "cop": np.zeros(steps),
        "cop_desired": np.zeros(steps),
        "push_force": np.zeros(steps),
        "push_point": np.zeros((steps, 2)),
        "mode": np.zeros(steps, dtype=np.int8),
        "ankle_saturated": np.zeros(steps, dtype=bool),
        "torque_saturated": np.zeros(steps, dtype=bool),
        "lift_off": np.zeros(steps, dtype=bool),
        "slipping": np.zeros(steps, dtype=bool),
        "solver_failed": np.zeros(steps, dtype=bool),
    }


def simulate(
    model: str | Robot,
    controller,
    push: GaussianPush,
    config: SimulationConfig | None = None,
    q0: np.ndarray | None = None,
    duration: float | None = None,
) -> RunLog:
    """Run one push from the controller's equilibrium posture (:mod:`tulip_qp.posture`).

    ``duration`` (s) defaults to the push's end plus ``config.settle_time``.
    """
    from tulip_qp.posture import equilibrium_posture

    robot = model if isinstance(model, Robot) else load_robot(model)
    simulator = Simulator(robot, config)
    if q0 is None:
        q0 = equilibrium_posture(robot, controller, getattr(controller, "icp_desired", None), simulator.stop_torque)
    return simulator.run(controller, push, q0, duration=duration)
