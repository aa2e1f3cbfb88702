"""The largest-push optimal-control problem: direct multiple shooting on the simulator's own integrator.

Transcription (Bock & Plitt 1984; Betts 2010, *Practical Methods for Optimal Control*, ch. 4):
the run [0, T] is cut into N intervals of length h (the grid step; h = 1 ms is the simulator's
control period). On each interval the actuator torques u_k are held (zero-order hold, as the
simulator holds a controller's command) and the state x = (q, qd) of the moving joints is
advanced by one classical RK4 step, exactly as :func:`tulip_qp.plants.base.rk4_step` does, the push
force evaluated at t_k, t_k + h/2 and t_k + h. Every node x_k is a decision variable (multiple
shooting with a shooting node per step), joined by the defect constraints x_{k+1} = RK4(x_k, u_k).
The push's impulse I is a decision variable too: the problem **maximises I** directly.

Physics: the fixed-foot model of :mod:`tulip_qp.plants.fixed_foot` built symbolically
(:mod:`tulip_qp.optimal.symbolic`): qdd = M^-1 (tau - h(q, qd) + J^T F(t)), F(t) = d I g(t), g the
unit-impulse Gaussian exp(-(t - c)^2 / (2 sigma^2)) / (sigma sqrt(2 pi)). A stop joint (TULip's
knee) rests on its stop: q, qd, qdd = 0 there, and its row of RNEA gives the stop's torque, which
may only push (lambda >= 0). With ``hip="locked"`` the hip is held the same way by its actuator.

Constraints at every step start t_k (where the simulator checks them), with the ground wrench
[F_x, F_z, M_y] from RNEA at the realised accelerations (:func:`tulip_qp.dynamics.ground_wrench`):

- CoP in the foot with the true F_z: heel_x + m_cop <= (z_sole F_x - M_y) / F_z <= toe_x - m_cop,
  written as two rows linear in the wrench; F_z >= F_min; |F_x| <= mu F_z;
- CoM of the bodies above the foot between heel and toe (the simulator's fall test);
- |tau| <= effort - m_tau (a locked hip's holding torque too); joint ranges; |qd| <= URDF speed;
- no anticipation: u_k = g(q_0) (the static torques) for every t_k before the onset c - 3 sigma;
- start at rest in the posture q_0 (the sweep's: CoM above the desired ICP, :mod:`tulip_qp.posture`);
  end at t_N at rest (qd = 0) in a posture held within every limit (static torques, static CoP),
  with the CoM within ``terminal_com`` of the desired ICP: the simulator's recovery test, since at
  rest the ICP is the CoM.

The NLP is solved by IPOPT (Waechter & Biegler 2006) with CasADi's exact Hessian; the per-step
function is mapped over the grid so derivatives are generated once.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from tulip_qp.model import Robot
from tulip_qp.optimal.backend import require_casadi, require_ipopt
from tulip_qp.optimal.settings import BoundSettings
from tulip_qp.optimal.symbolic import SymbolicChain
from tulip_qp.optimal.trajectory import Trajectory
from tulip_qp.posture import nominal_posture
from tulip_qp.push import GaussianPush, PushApplicator

ca = require_casadi()

#: Largest impulse the optimiser may try (N s).
MAX_IMPULSE = 50.0
#: Weight of the stop-load term (1/s): among equally large pushes, prefer the actuator to carry a
#: stop joint's load, so the simulator's stop spring is pressed as little as the optimiser's rigid stop.
STOP_LOAD_WEIGHT = 1e-2


@dataclass(frozen=True)
class Margins:
    """How far inside each limit the optimal trajectory stays (SI units), so that a replay holds it.

    ``cop`` and ``com`` (m) from the foot's edges, ``torque`` (N m) from the effort, ``joint`` (rad)
    from the range ends, ``terminal_com`` (m): the final CoM's distance from the desired ICP,
    ``stop_preload`` (N m): the least torque a stop carries once the torques are free.
    """

    cop: float = 1e-4
    com: float = 1e-4
    torque: float = 1e-3
    joint: float = 1e-4
    terminal_com: float = 0.019
    stop_preload: float = 1.0


@dataclass
class Solution:
    """One IPOPT solve: the trajectory and how well it satisfies the problem.

    ``residuals``: the largest defect |x_{k+1} - RK4(x_k, u_k)| (rad, rad/s), the largest violation
    of a path or terminal row (in the row's units: N, N m, m) and of a variable bound.
    """

    trajectory: Trajectory
    status: str
    success: bool
    iterations: int
    wall_s: float
    residuals: dict = field(default_factory=dict)


class BoundProblem:
    """The NLP of one bound on one grid (module docstring).

    Parameters
    ----------
    robot : Robot
        The robot (fixed foot).
    settings : BoundSettings
        Push, hip mode and limits.
    step : float
        Grid step h (s): the RK4 step and the torque hold.
    horizon : float
        Time from the onset to the end of the run T (s).
    margins : Margins
        Back-offs from the limits.
    free_time : float, optional
        Time from which the torques are free (s); default the onset c - 3 sigma. Other values
        measure the bound's sensitivity to that instant.
    """

    def __init__(
        self,
        robot: Robot,
        settings: BoundSettings,
        step: float,
        horizon: float,
        margins: Margins | None = None,
        free_time: float | None = None,
    ) -> None:
        if not (math.isfinite(step) and 0.0 < step <= 0.05):
            raise ValueError(f"grid step must lie in (0, 0.05] s, got {step}")
        if not (math.isfinite(horizon) and horizon > settings.end - settings.onset):
            duration = settings.end - settings.onset
            raise ValueError(f"horizon must be longer than the push ({duration:.3f} s), got {horizon}")
        require_ipopt()
        self.robot, self.settings, self.step, self.horizon = robot, settings, step, horizon
        self.margins = margins or Margins()
        self.q0 = nominal_posture(robot)
        self.steps = int(round((settings.onset + horizon) / step))
        self.times = step * np.arange(self.steps + 1)
        self.free_time = settings.onset if free_time is None else free_time
        if not (math.isfinite(self.free_time) and 0.0 <= self.free_time < settings.end):
            raise ValueError(f"free_time must lie in [0, {settings.end:.3f}) s (before the push ends), got {free_time}")
        self.free_from = int(math.ceil(self.free_time / step - 1e-9))
        self._partition()
        applicator = PushApplicator(robot, GaussianPush(0.0, frame=settings.push_frame))
        frame = robot.model.frames[applicator.frame_id]
        self.chain = SymbolicChain(robot, frame.parentJoint, frame.placement.act(applicator.point))
        gravity = pin.computeGeneralizedGravity(robot.model, robot.data(), self.q0)
        self.static = np.array(gravity)[self.controls]
        for index, torque in zip(self.controls, self.static, strict=True):
            if abs(torque) > robot.effort_limit[index]:
                raise ValueError(
                    f"{robot.path}: standing in the initial posture needs {torque:.2f} N m at joint "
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
        self.locked_hip = [robot.hip] if settings.hip == "locked" else []
        fixed = set(self.stops) | set(self.locked_hip)
        self.free = [i for i in range(robot.nq) if i not in fixed]
        self.controls = [i for i in range(robot.nq) if i not in self.locked_hip]
        self.nx = 2 * len(self.free)
        self.nu = len(self.controls)

    def _full(self, values, zeros: bool):
        """Full joint vector from the moving joints' values; the others at q_0 (or 0 for rates)."""
        full = ca.SX(self.q0 * 0.0 if zeros else self.q0)
        for position, index in enumerate(self.free):
            full[index] = values[position]
        return full

    def _build(self) -> None:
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
            bias = chain.rnea(q, v, ca.DM.zeros(robot.nq), force_x)[0][self.free]
            return ca.solve(mass, tau_free - bias)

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
        weight = robot.mass_above_ankle * robot.gravity
        path, kinds = self._limit_rows(wrench, chain.com(q)[0], tau, stop, weight, margins)
        self.path_kinds = kinds
        load = sum((stop[i] / robot.effort_limit[i]) ** 2 for i in self.stops) if self.stops else ca.SX(0.0)
        self.step_fn = ca.Function("step", [x, u, impulse, t], [x_next, ca.vertcat(*path), load])
        cop = (robot.sole_z * wrench[0] - wrench[2]) / wrench[1]
        self.post_fn = ca.Function("post", [x, u, impulse, t], [q, v, tau, stop, wrench, chain.com(q)[0], cop])
        static_tau, static_wrench = chain.rnea(q, ca.DM.zeros(robot.nq), ca.DM.zeros(robot.nq), 0.0)
        terminal = [chain.com(q)[0]]
        for index in range(robot.nq):
            effort = robot.effort_limit[index] - margins.torque
            if index in self.stops:  # the actuator may press less than gravity; the stop carries the rest
                side = self.stop_side[self.stops.index(index)]
                terminal.append(side * static_tau[index] + effort - margins.stop_preload)
            else:
                terminal += [effort - static_tau[index], effort + static_tau[index]]
        terminal += self._wrench_rows(static_wrench, weight, margins)
        self.terminal_fn = ca.Function("terminal", [x], [ca.vertcat(*terminal)])
        self._nlp()

    def _wrench_rows(self, wrench, weight: float, margins: Margins) -> list:
        """CoP, F_min and friction rows (>= 0), scaled by the weight m g."""
        robot, settings = self.robot, self.settings
        moment = robot.sole_z * wrench[0] - wrench[2]  # x_CoP F_z
        return [
            ((robot.toe_x - margins.cop) * wrench[1] - moment) / weight,
            (moment - (robot.heel_x + margins.cop) * wrench[1]) / weight,
            (wrench[1] - settings.min_normal_force) / weight,
            (settings.friction * wrench[1] - wrench[0]) / weight,
            (settings.friction * wrench[1] + wrench[0]) / weight,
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
        for side, index in zip(self.stop_side, self.stops, strict=True):
            rows.append((side * stop[index] - margins.stop_preload) / robot.effort_limit[index])
            kinds.append(f"stop_{robot.joint_names[index]}")
        return rows, kinds

    def _nlp(self) -> None:
        robot, margins, N = self.robot, self.margins, self.steps
        X = ca.MX.sym("X", self.nx, N + 1)
        U = ca.MX.sym("U", self.nu, N)
        impulse = ca.MX.sym("I")
        times = ca.DM(self.times[:-1]).T
        mapped = self.step_fn.map(N, "serial")
        x_next, path, load = mapped(X[:, :-1], U, ca.repmat(impulse, 1, N), times)
        self._post = self.post_fn.map(N + 1, "serial")
        self._solver, self._solver_key = None, None
        constraints = ca.vertcat(ca.vec(X[:, 1:] - x_next), ca.vec(path), self.terminal_fn(X[:, -1]))
        variables = ca.vertcat(impulse, ca.vec(X), ca.vec(U))
        self._constraint_fn = ca.Function("g", [variables], [constraints])
        objective = -impulse
        if self.stops:
            objective = objective + STOP_LOAD_WEIGHT * self.step * ca.sum2(load[:, self.free_from :])
        nlp = {"x": variables, "f": objective, "g": constraints}
        self._nlp_dict = nlp
        n, rows = len(self.free), len(self.path_kinds)
        # variable bounds: I, X column-major, U column-major
        lower_q = robot.lower[self.free] + margins.joint
        upper_q = robot.upper[self.free] - margins.joint
        speed = robot.velocity_limit[self.free]
        x_low = np.tile(np.concatenate([lower_q, -speed]), (N + 1, 1))
        x_high = np.tile(np.concatenate([upper_q, speed]), (N + 1, 1))
        x_start = np.concatenate([self.q0[self.free], np.zeros(n)])
        x_low[0] = x_high[0] = x_start
        x_low[-1, n:] = x_high[-1, n:] = 0.0
        effort = robot.effort_limit[self.controls] - margins.torque
        u_low, u_high = np.tile(-effort, (N, 1)), np.tile(effort, (N, 1))
        u_low[: self.free_from] = u_high[: self.free_from] = self.static
        self.lbx = np.concatenate([[0.0], x_low.ravel(), u_low.ravel()])
        self.ubx = np.concatenate([[MAX_IMPULSE], x_high.ravel(), u_high.ravel()])
        path_low = np.zeros((N, rows))
        stop_rows = [k for k, kind in enumerate(self.path_kinds) if kind.startswith("stop_")]
        path_low[: self.free_from, stop_rows] = -np.inf  # the fixed static torques are given, not chosen
        terminal_count = self.terminal_fn.size1_out(0)
        desired = robot.foot_middle_x
        terminal_low = np.zeros(terminal_count)
        terminal_high = np.full(terminal_count, np.inf)
        terminal_low[0], terminal_high[0] = desired - margins.terminal_com, desired + margins.terminal_com
        self.lbg = np.concatenate([np.zeros(self.nx * N), path_low.ravel(), terminal_low])
        self.ubg = np.concatenate([np.zeros(self.nx * N), np.full(N * rows, np.inf), terminal_high])

    def rest_guess(self, impulse: float) -> Trajectory:
        """Standing still in q_0 with the static torques: the plainest initial guess."""
        nq = self.robot.nq
        gravity = np.array(pin.computeGeneralizedGravity(self.robot.model, self.robot.data(), self.q0))
        return Trajectory(
            self.times,
            np.tile(self.q0, (self.steps + 1, 1)),
            np.zeros((self.steps + 1, nq)),
            np.tile(gravity, (self.steps, 1)),
            impulse,
        )

    def pack(self, guess: Trajectory) -> np.ndarray:
        """NLP variables of a trajectory resampled on this grid, clipped into the variable bounds."""
        guess = guess.resample(self.times)
        states = np.hstack([guess.q[:, self.free], guess.v[:, self.free]])
        packed = np.concatenate([[guess.impulse], states.ravel(), guess.tau[:, self.controls].ravel()])
        return np.clip(packed, self.lbx, self.ubx)

    def unpack(self, values: np.ndarray) -> Trajectory:
        """The trajectory of a vector of NLP variables, with its wrench, stop torques, CoM and CoP."""
        N, nx, nu = self.steps, self.nx, self.nu
        impulse = float(values[0])
        X = values[1 : 1 + nx * (N + 1)].reshape(N + 1, nx).T
        U = values[1 + nx * (N + 1) :].reshape(N, nu).T
        U_last = np.hstack([U, U[:, -1:]])
        q, v, tau, stop, wrench, com, cop = (
            np.array(item).T for item in self._post(X, U_last, ca.repmat(impulse, 1, N + 1), self.times)
        )
        return Trajectory(
            self.times,
            q,
            v,
            tau[:-1],
            impulse,
            stop=stop[:-1],
            wrench=wrench[:-1],
            com=com.ravel(),
            cop=cop[:-1].ravel(),
        )

    def residuals(self, values: np.ndarray) -> dict:
        """Largest defect and largest violations of the rows and bounds at ``values`` (module docstring)."""
        g = np.array(self._constraint_fn(values)).ravel()
        defects = self.nx * self.steps
        over = np.maximum(self.lbg - g, g - self.ubg)[defects:]
        return {
            "defect_max": float(np.abs(g[:defects]).max()),
            "row_violation_max": float(max(0.0, over.max())),
            "bound_violation_max": float(max(0.0, np.max(np.maximum(self.lbx - values, values - self.ubx)))),
        }

    def solve(self, guess: Trajectory, impulse: float | None = None, options: dict | None = None) -> Solution:
        """Maximise the impulse from ``guess`` (or, with ``impulse`` given, find a feasible history for it).

        ``options`` go to IPOPT (e.g. ``{"max_iter": 200}``). A solve that fails does not raise: its
        status says so (``success`` False).
        """
        settings = {"max_iter": 1500, "tol": 1e-8, "constr_viol_tol": 1e-9, "print_level": 0, "sb": "yes"}
        settings.update(options or {})
        key = tuple(sorted(settings.items()))
        if self._solver is None or self._solver_key != key:
            # not expanded to SX: on 3000 steps expanding costs more than it saves, and GBs of memory
            self._solver = ca.nlpsol("bound", "ipopt", self._nlp_dict, {"ipopt": settings, "print_time": False})
            self._solver_key = key
        lbx, ubx = self.lbx.copy(), self.ubx.copy()
        if impulse is not None:
            lbx[0] = ubx[0] = impulse
        start = time.perf_counter()
        result = self._solver(x0=np.clip(self.pack(guess), lbx, ubx), lbx=lbx, ubx=ubx, lbg=self.lbg, ubg=self.ubg)
        wall = time.perf_counter() - start
        stats = self._solver.stats()
        values = np.array(result["x"]).ravel()
        return Solution(
            self.unpack(values),
            str(stats["return_status"]),
            bool(stats["success"]),
            int(stats.get("iter_count", -1)),
            wall,
            self.residuals(values),
        )

    def describe(self) -> dict:
        """The grid and the problem's size."""
        return {
            "step_s": self.step,
            "steps": self.steps,
            "horizon_s": self.horizon,
            "end_s": float(self.times[-1]),
            "free_from_s": float(self.times[self.free_from]),
            "variables": int(self.lbx.size),
            "constraints": int(self.lbg.size),
        }
