"""One grid step of the largest-push problem: the simulator's RK4 step and the limit rows at its start.

Physics: the fixed-foot model of :mod:`tulip_qp.plants.fixed_foot` built symbolically
(:mod:`tulip_qp.optimal.symbolic`): qdd = M^-1 (tau - h(q, qd) + J^T F(t)), F(t) = d I g(t), g the
unit-impulse Gaussian exp(-(t - c)^2 / (2 sigma^2)) / (sigma sqrt(2 pi)), advanced over the step h
with the torques held by one classical RK4 step, exactly as :func:`tulip_qp.plants.base.rk4_step`,
the push evaluated at t_k, t_k + h/2 and t_k + h. A stop joint (TULip's knee) rests on its stop,
which may only push (lambda >= 0). Two physics:

- ``physics="ideal"`` (the bound, every grid): a stop joint does not move, q, qd, qdd = 0, and its
  row of RNEA gives the stop's torque lambda; with ``hip="locked"`` the hip is held the same way
  by its actuator (a holding torque that follows the push within a step);
- ``physics="simulator"`` (the certification, on the simulator's grid): exactly what the simulator
  integrates. The stop is its spring, lambda = k depth - d qd with depth the penetration past the
  range end (:mod:`tulip_qp.stops`), the joint moving and held pressed (depth >= 0, at most the
  simulator's out-of-range tolerance; the stiffness makes RK4 unstable beyond h = 1.6 ms). A
  locked hip is held by its zero-order-hold torque like the other joints, within
  :data:`LOCK_BAND` of its initial angle.

Rows (>= 0) at the step start t_k, where the simulator checks them, with the ground wrench
[F_x, F_z, M_y] from RNEA at the realised accelerations (:func:`tulip_qp.dynamics.ground_wrench`):
the CoP in the foot with the true F_z, heel_x + m_cop <= (z_sole F_x - M_y) / F_z <= toe_x - m_cop,
as two rows linear in the wrench; F_z >= F_min; |F_x| <= (mu - m_mu) F_z; the CoM of the bodies
above the foot between heel and toe (the simulator's fall test); a locked hip's holding torque
within its effort; a stop's torque (>= its preload once the torques are free, set by the NLP's
bounds). Terminal rows: the posture held at rest within every limit (static torques, static CoP,
a stop still pressed) and the CoM, bounded by the NLP near the desired ICP.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from tulip_qp.model import Robot
from tulip_qp.optimal.backend import require_casadi
from tulip_qp.optimal.settings import BoundSettings
from tulip_qp.optimal.symbolic import SymbolicChain
from tulip_qp.posture import nominal_posture, place_com
from tulip_qp.push import GaussianPush, PushApplicator

ca = require_casadi()

PHYSICS = ("ideal", "simulator")
#: How far a locked hip may move in the simulator physics (rad): a held torque cannot follow the push.
LOCK_BAND = 1e-3
#: Share of the preload a spring stop must keep once the torques are free: its torque follows its
#: state, and the static torques press it by about the full preload by the onset.
SPRING_PRELOAD_SHARE = 0.5


@dataclass(frozen=True)
class Margins:
    """How far inside each limit the optimal trajectory stays (SI units), so that a replay holds it.

    ``cop`` and ``com`` (m) from the foot's edges, ``torque`` (N m) from the effort, ``joint`` (rad)
    from the range ends, ``friction`` (-) from mu, ``terminal_com`` (m): the final CoM's largest
    distance from the desired ICP, ``stop_preload`` (N m): how hard the static torques press a stop
    joint onto its stop, and the least torque the stop carries once the torques are free (a spring
    stop: :data:`SPRING_PRELOAD_SHARE` of it) and at the end.
    """

    cop: float = 1e-4
    com: float = 1e-4
    torque: float = 1e-3
    joint: float = 1e-4
    friction: float = 1e-4
    terminal_com: float = 0.019
    stop_preload: float = 1.0


class GridStep:
    """The step functions of one robot, push and physics on a grid of step h (module docstring).

    Attributes
    ----------
    q0 : ndarray
        The initial posture (rad): the sweep's (:func:`tulip_qp.posture.nominal_posture`); in the
        simulator physics a stop joint sunk by preload / k (1e-4 rad) into its spring, so that the
        stop holds the preload from the start (its torque has a kink at the range end), and the
        CoM placed again above the desired ICP.
    free, controls : list of int
        Joints that move (the state x = (q_free, qd_free)) and joints whose torque is a variable u.
    stops, stop_side : list
        Stop joints and the side of the range end they rest on (+1 lower, -1 upper).
    locked_hip, banded_hip : list of int
        The hip when locked, in the ideal physics (held rigidly) or the simulator's (in a band).
    static_full : ndarray
        The static torques g(q0) (N m), a stop joint's actuator pressing it by the preload.
    step_fn : casadi.Function
        (x_k, u_k, I, t_k) -> (x_k+1, path rows, stop load sum (lambda / effort)^2).
    post_fn : casadi.Function
        (x_k, u_k, I, t_k) -> (q, qd, tau, stop torques, ground wrench, CoM x, CoP x), every joint.
    terminal_fn : casadi.Function
        x_N -> (CoM x, terminal rows).
    path_kinds : list of str
        A name for each path row.
    """

    def __init__(self, robot: Robot, settings: BoundSettings, step: float, margins: Margins, physics: str) -> None:
        if physics not in PHYSICS:
            raise ValueError(f"physics must be one of {', '.join(PHYSICS)}, got '{physics}'")
        self.robot, self.settings, self.step, self.margins, self.physics = robot, settings, step, margins, physics
        self.q0 = nominal_posture(robot)
        self._partition()
        if physics == "simulator":  # at rest on the spring: pressed by the preload, the CoM placed again
            for side, index in zip(self.stop_side, self.stops, strict=True):
                self.q0[index] -= side * margins.stop_preload / settings.stop_stiffness
            self.q0 = place_com(robot, self.q0, robot.foot_middle_x)
        applicator = PushApplicator(robot, GaussianPush(0.0, frame=settings.push_frame))
        frame = robot.model.frames[applicator.frame_id]
        self.chain = SymbolicChain(robot, frame.parentJoint, frame.placement.act(applicator.point))
        pressed = np.array(pin.computeGeneralizedGravity(robot.model, robot.data(), self.q0))
        for side, index in zip(self.stop_side, self.stops, strict=True):
            pressed[index] -= side * margins.stop_preload
        self.static_full = pressed
        for index in self.controls:
            if abs(pressed[index]) > robot.effort_limit[index]:
                raise ValueError(
                    f"{robot.path}: standing in the initial posture needs {pressed[index]:.2f} N m at joint "
                    f"'{robot.joint_names[index]}', beyond its effort {robot.effort_limit[index]:g} N m"
                )
        self._build()

    def _partition(self) -> None:
        """Moving joints, joints on a stop, a locked hip, and which torques are decision variables."""
        robot, settings = self.robot, self.settings
        self.stops = [i for i, name in enumerate(robot.joint_names) if name in settings.stop_joints]
        self.stop_side = []
        for index in self.stops:
            at_lower = abs(self.q0[index] - robot.lower[index]) < 1e-9
            if not at_lower and abs(self.q0[index] - robot.upper[index]) > 1e-9:
                raise ValueError(
                    f"stop joint '{robot.joint_names[index]}' starts at {self.q0[index]:.4f} rad, not on a range end"
                )
            self.stop_side.append(1.0 if at_lower else -1.0)
        locked = [robot.hip] if settings.hip == "locked" else []
        self.locked_hip = locked if self.physics == "ideal" else []
        self.banded_hip = locked if self.physics == "simulator" else []
        fixed = set(self.locked_hip) | (set(self.stops) if self.physics == "ideal" else set())
        self.free = [i for i in range(robot.nq) if i not in fixed]
        self.controls = [i for i in range(robot.nq) if i not in self.locked_hip]
        self.nx = 2 * len(self.free)
        self.nu = len(self.controls)

    def _spring(self, q, v):
        """The simulator's stop torques while pressed, side (k depth - side d qd) (N m; zero for rigid stops)."""
        settings = self.settings
        torque = ca.SX.zeros(self.robot.nq)
        if self.physics == "simulator":
            for side, index in zip(self.stop_side, self.stops, strict=True):
                limit = self.robot.lower[index] if side > 0 else self.robot.upper[index]
                depth = side * (limit - q[index])
                torque[index] = side * (settings.stop_stiffness * depth - side * settings.stop_damping * v[index])
        return torque

    def _full(self, values, zeros: bool):
        """Full joint vector from the moving joints' values; the others at q_0 (or 0 for rates)."""
        full = ca.SX(self.q0 * 0.0 if zeros else self.q0)
        for position, index in enumerate(self.free):
            full[index] = values[position]
        return full

    def _build(self) -> None:
        """The step, post-processing and terminal functions (module docstring)."""
        robot, settings, chain, margins = self.robot, self.settings, self.chain, self.margins
        n, h = len(self.free), self.step
        x, u = ca.SX.sym("x", self.nx), ca.SX.sym("u", self.nu)
        impulse, t = ca.SX.sym("I"), ca.SX.sym("t")
        scale = 1.0 / (settings.sigma * math.sqrt(2.0 * math.pi))
        force = settings.direction * impulse * scale * ca.exp(-((t - settings.centre) ** 2) / (2 * settings.sigma**2))
        push = ca.Function("push", [impulse, t], [force])
        tau_free = ca.vertcat(*[u[self.controls.index(i)] for i in self.free])

        def acceleration(state, force_x):
            q, v = self._full(state[:n], False), self._full(state[n:], True)
            mass = chain.mass_matrix(q)[self.free, self.free]
            bias = chain.rnea(q, v, ca.DM.zeros(robot.nq), force_x)[0] - self._spring(q, v)
            return ca.solve(mass, tau_free - bias[self.free])

        accel = ca.Function("accel", [x, u, impulse, t], [acceleration(x, push(impulse, t))])

        def derivative(state, time_):
            return ca.vertcat(state[n:], accel(state, u, impulse, time_))

        k1 = derivative(x, t)
        k2 = derivative(x + 0.5 * h * k1, t + 0.5 * h)
        k3 = derivative(x + 0.5 * h * k2, t + 0.5 * h)
        k4 = derivative(x + h * k3, t + h)
        x_next = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)

        q, v = self._full(x[:n], False), self._full(x[n:], True)
        a = self._full(accel(x, u, impulse, t), True)
        tau_needed, wrench = chain.rnea(q, v, a, push(impulse, t))
        tau = ca.SX(tau_needed)
        for index in self.controls:
            tau[index] = u[self.controls.index(index)]
        stop = tau_needed - tau
        weight = robot.mass * robot.gravity
        path, kinds = self._limit_rows(wrench, chain.com(q)[0], tau, stop, weight, margins)
        self.path_kinds = kinds
        load = sum((stop[i] / robot.effort_limit[i]) ** 2 for i in self.stops) if self.stops else ca.SX(0.0)
        self.step_fn = ca.Function("step", [x, u, impulse, t], [x_next, ca.vertcat(*path), load])
        cop = (robot.sole_z * wrench[0] - wrench[2]) / wrench[1]
        self.post_fn = ca.Function("post", [x, u, impulse, t], [q, v, tau, stop, wrench, chain.com(q)[0], cop])
        zero = ca.DM.zeros(robot.nq)
        static_tau, static_wrench = chain.rnea(q, zero, zero, 0.0)
        static_stop = self._spring(q, zero)
        terminal = [chain.com(q)[0]]
        for index in range(robot.nq):
            effort = robot.effort_limit[index] - margins.torque
            side = self.stop_side[self.stops.index(index)] if index in self.stops else 0.0
            if side and self.physics == "ideal":  # the actuator presses less than gravity; the stop the rest
                terminal.append(side * static_tau[index] + effort - margins.stop_preload)
                continue
            actuator = static_tau[index] - static_stop[index]
            terminal += [effort - actuator, effort + actuator]
            if side:
                terminal.append(side * static_stop[index] - margins.stop_preload)
        terminal += self._wrench_rows(static_wrench, weight, margins)
        self.terminal_fn = ca.Function("terminal", [x], [ca.vertcat(*terminal)])

    def _wrench_rows(self, wrench, weight: float, margins: Margins) -> list:
        """CoP, F_min and friction rows (>= 0), scaled by the weight m g."""
        robot, settings = self.robot, self.settings
        moment = robot.sole_z * wrench[0] - wrench[2]  # x_CoP F_z
        return [
            ((robot.toe_x - margins.cop) * wrench[1] - moment) / weight,
            (moment - (robot.heel_x + margins.cop) * wrench[1]) / weight,
            (wrench[1] - settings.min_normal_force) / weight,
            ((settings.friction - margins.friction) * wrench[1] - wrench[0]) / weight,
            ((settings.friction - margins.friction) * wrench[1] + wrench[0]) / weight,
        ]

    def _limit_rows(self, wrench, com_x, tau, stop, weight: float, margins: Margins) -> tuple[list, list]:
        """Every path row (>= 0) at a step start and a name for each (for residuals)."""
        robot = self.robot
        rows = self._wrench_rows(wrench, weight, margins)
        kinds = ["cop_toe", "cop_heel", "normal_force", "friction_forward", "friction_backward"]
        rows += [com_x - robot.heel_x - margins.com, robot.toe_x - margins.com - com_x]
        kinds += ["com_heel", "com_toe"]
        for index in self.locked_hip:
            effort = robot.effort_limit[index] - margins.torque
            rows += [(effort - tau[index]) / effort, (effort + tau[index]) / effort]
            kinds += ["hip_torque_upper", "hip_torque_lower"]
        for side, index in zip(self.stop_side, self.stops, strict=True):  # >= the preload: the NLP's bounds
            rows.append(side * stop[index] / robot.effort_limit[index])
            kinds.append(f"stop_{robot.joint_names[index]}")
        return rows, kinds
