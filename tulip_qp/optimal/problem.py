"""The largest-push optimal-control problem: direct multiple shooting on the simulator's own integrator.

Transcription (Bock & Plitt 1984; Betts 2010, *Practical Methods for Optimal Control*, ch. 4):
the run [0, T] is cut into N intervals of length h (the grid step; h = 1 ms is the simulator's
control period). On each interval the actuator torques u_k are held (zero-order hold, as the
simulator holds a controller's command) and the state x = (q, qd) of the moving joints is
advanced by one RK4 step of the fixed-foot physics (:mod:`tulip_qp.optimal.transcription`).
Every node x_k is a decision variable (multiple shooting with a shooting node per step), joined
by the defect constraints x_{k+1} = RK4(x_k, u_k). The push's impulse I is a decision variable
too: the problem **maximises I** directly.

Constraints besides the step's rows (:mod:`tulip_qp.optimal.transcription`): |tau| <= effort -
m_tau, the joint ranges and |qd| <= URDF speed as variable bounds; no anticipation: u_k = g(q_0)
(the static torques; a stop joint's actuator presses it onto its stop with the preload) for every
t_k before the onset c - 3 sigma; start at rest in q_0, the sweep's posture (CoM above the desired
ICP, :mod:`tulip_qp.posture`); end at t_N at rest (qd = 0) in a posture held within every limit,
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

from tulip_qp.model import Robot
from tulip_qp.optimal.backend import require_casadi, require_ipopt
from tulip_qp.optimal.settings import BoundSettings
from tulip_qp.optimal.trajectory import Trajectory
from tulip_qp.optimal.transcription import LOCK_BAND, SPRING_PRELOAD_SHARE, GridStep, Margins

ca = require_casadi()

#: Largest impulse the optimiser may try (N s).
MAX_IMPULSE = 50.0
#: Weight of the proximity term (1/s; :class:`BoundProblem`, ``reference``).
PROXIMITY_WEIGHT = 10.0
#: Weight of the stop-load term (1/s): among equally large pushes, prefer the actuator to carry a
#: stop joint's load, so the simulator's stop spring is pressed as little as the optimiser's rigid stop.
STOP_LOAD_WEIGHT = 1e-2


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
    physics : str
        ``"ideal"`` or ``"simulator"`` (:mod:`tulip_qp.optimal.transcription`).
    reference : Trajectory, optional
        Torques to stay near: the objective becomes -I + w h sum_k |(u_k - u_ref,k) / effort|^2
        (w = :data:`PROXIMITY_WEIGHT`), so that the simulator-physics optimum follows the ideal
        one instead of exploiting the stop spring or the hip's band with violent motions.
    """

    def __init__(
        self,
        robot: Robot,
        settings: BoundSettings,
        step: float,
        horizon: float,
        margins: Margins | None = None,
        free_time: float | None = None,
        physics: str = "ideal",
        reference: Trajectory | None = None,
    ) -> None:
        if not (math.isfinite(step) and 0.0 < step <= 0.05):
            raise ValueError(f"grid step must lie in (0, 0.05] s, got {step}")
        if not (math.isfinite(horizon) and horizon > settings.end - settings.onset):
            duration = settings.end - settings.onset
            raise ValueError(f"horizon must be longer than the push ({duration:.3f} s), got {horizon}")
        require_ipopt()
        self.robot, self.settings, self.step, self.horizon = robot, settings, step, horizon
        self.margins = margins or Margins()
        self.physics, self.reference = physics, reference
        self.steps = int(round((settings.onset + horizon) / step))
        self.times = step * np.arange(self.steps + 1)
        self.free_time = settings.onset if free_time is None else free_time
        if not (math.isfinite(self.free_time) and 0.0 <= self.free_time < settings.end):
            raise ValueError(f"free_time must lie in [0, {settings.end:.3f}) s (before the push ends), got {free_time}")
        self.free_from = int(math.ceil(self.free_time / step - 1e-9))
        grid = GridStep(robot, settings, step, self.margins, physics)
        self.q0, self.static_full = grid.q0, grid.static_full
        self.free, self.controls, self.stops, self.stop_side = grid.free, grid.controls, grid.stops, grid.stop_side
        self.locked_hip, self.banded_hip = grid.locked_hip, grid.banded_hip
        self.nx, self.nu = 2 * len(self.free), len(self.controls)
        self.static = self.static_full[self.controls]
        self.step_fn, self.post_fn, self.terminal_fn = grid.step_fn, grid.post_fn, grid.terminal_fn
        self.path_kinds = grid.path_kinds
        self._nlp()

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
        if self.stops and self.physics == "ideal":
            objective = objective + STOP_LOAD_WEIGHT * self.step * ca.sum2(load[:, self.free_from :])
        if self.reference is not None:
            target = self.reference.resample(self.times).tau[:, self.controls].T
            scale = robot.effort_limit[self.controls][:, None]
            deviation = (U[:, self.free_from :] - target[:, self.free_from :]) / scale
            objective = objective + PROXIMITY_WEIGHT * self.step * ca.sumsqr(deviation)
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
        if self.physics == "simulator":  # pressed into the stop, at most the simulator's tolerance deep
            for side, index in zip(self.stop_side, self.stops, strict=True):
                column = self.free.index(index)
                limit = robot.lower[index] if side > 0 else robot.upper[index]
                deepest = limit - side * (self.settings.stop_tolerance - margins.joint)
                x_low[:, column], x_high[:, column] = min(limit, deepest), max(limit, deepest)
            for index in self.banded_hip:
                column = self.free.index(index)
                x_low[:, column] = max(x_low[0, column], self.q0[index] - LOCK_BAND)
                x_high[:, column] = min(x_high[0, column], self.q0[index] + LOCK_BAND)
        x_low[0] = x_high[0] = x_start
        x_low[-1, n:] = x_high[-1, n:] = 0.0
        effort = robot.effort_limit[self.controls] - margins.torque
        u_low, u_high = np.tile(-effort, (N, 1)), np.tile(effort, (N, 1))
        u_low[: self.free_from] = u_high[: self.free_from] = self.static
        self.lbx = np.concatenate([[0.0], x_low.ravel(), u_low.ravel()])
        self.ubx = np.concatenate([[MAX_IMPULSE], x_high.ravel(), u_high.ravel()])
        path_low = np.zeros((N, rows))
        stop_rows = [k for k, kind in enumerate(self.path_kinds) if kind.startswith("stop_")]
        # a stop only pushes; once the torques are free it keeps (a share of) the preload
        share = 1.0 if self.physics == "ideal" else SPRING_PRELOAD_SHARE
        for row, index in zip(stop_rows, self.stops, strict=True):
            path_low[self.free_from :, row] = share * margins.stop_preload / robot.effort_limit[index]
        terminal_count = self.terminal_fn.size1_out(0)
        desired = robot.foot_middle_x
        terminal_low = np.zeros(terminal_count)
        terminal_high = np.full(terminal_count, np.inf)
        terminal_low[0], terminal_high[0] = desired - margins.terminal_com, desired + margins.terminal_com
        self.lbg = np.concatenate([np.zeros(self.nx * N), path_low.ravel(), terminal_low])
        self.ubg = np.concatenate([np.zeros(self.nx * N), np.full(N * rows, np.inf), terminal_high])

    def rest_guess(self, impulse: float) -> Trajectory:
        """Standing still in q_0 with the static torques: the plainest initial guess."""
        return Trajectory(
            self.times,
            np.tile(self.q0, (self.steps + 1, 1)),
            np.zeros((self.steps + 1, self.robot.nq)),
            np.tile(self.static_full, (self.steps, 1)),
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

    def solve(self, guess: Trajectory, options: dict | None = None) -> Solution:
        """Maximise the impulse from ``guess``.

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
        start = time.perf_counter()
        result = self._solver(x0=self.pack(guess), lbx=self.lbx, ubx=self.ubx, lbg=self.lbg, ubg=self.ubg)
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
            "physics": self.physics,
            "variables": int(self.lbx.size),
            "constraints": int(self.lbg.size),
        }
