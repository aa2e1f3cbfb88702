"""The receding-horizon plan: a condensed QP over joint accelerations, one SQP iteration per plan (RTI).

Model and transcription
-----------------------
The plan moves the planned joints (the ankle and the hip; the ankle only with the hip locked) on a
grid of ``N`` intervals of ``h_k`` seconds, node times ``t_k``, with piecewise-constant
accelerations ``a_k``, the other joints held still. Their motion is a double integrator, exact:

    q_{k+1} = q_k + h_k v_k + h_k^2 / 2 a_k,    v_{k+1} = v_k + h_k a_k,

so every node's state is affine in ``u = [a_0 .. a_{N-1}]``, ``q_k = q_0 + t_k v_0 + C_k u`` and
``v_k = v_0 + D_k u`` (condensing, ``C_kj = h_j (t_k - t_j - h_j / 2)``, ``D_kj = h_j`` for ``j < k``).

The grid is fine first (``fine_intervals`` of ``fine_step``, 20 x 10 ms), coarse after (30 ms): a
CoP or torque the plan gives away at time ``t`` (the rows at both ends of an interval of constant
acceleration cannot follow a saturated torque whose acceleration drifts; the loss grows with
``h``) moves the terminal ICP by that loss times ``exp(omega (T - t))`` (the ICP diverges from the
CoP at ``omega``, about 4 /s), so the early intervals decide what the plan can capture and the
fine part spans about ``1 / omega``. Measured (tests/test_mpc.py's pushed state, the ankle at rest
above the foot): the uniform 20 ms grid captured ICPs up to 0 (dipm) / 1 mm (tulip) beyond the
ankle's reach, this grid 1.5 / 2.5 mm, with as many variables. Longer horizons capture less, not
more: every margin of the plan (the CoP inset of the least edge force, the range and ICP
insets) is a CoP loss the ICP amplifies by ``exp(omega T)``; from the bound's own state after the push
(``results/bounds``, 0.16 s) with the QP's margins the terminal ICP's slack was 21 mm on a uniform
0.8 s grid and 244 mm on a uniform 1.5 s one (the first plan of a long uniform horizon from rest
is often infeasible outright: its rows are linearised about a rollout that falls for 1.5 s). The
robot's dynamics enter through the constraint rows of :mod:`tulip_qp.mpc.node_rows` (torque, CoP,
friction, F_z as functions of ``(q_k, v_k, a_k)`` and the push), linearised at the previous plan
shifted by one period (:meth:`BalancePlanner.shift`), the real-time iteration of Diehl, Bock &
Schloeder (2005): one QP per plan, the previous solution as its linearisation point.

Constraints (hard): the node rows at both ends of every interval, ``(q_k, v_k, a_k)`` and
``(q_k+1, v_k+1, a_k)`` (with the acceleration held over an interval while gravity's torque grows,
the rows at its start alone let the plan ask for more than the effort during it: a plan at the
ankle's effort that the robot then could not follow), the joint ranges (URDF, less a margin) and
speed limits on ``q_k, v_k`` (``k = 1 .. N``). Terminal capturability: the joints above the ankle
at rest (``v_N = 0``: the trunk's rate zero) and the ICP of the final state inside the range over
which the ankle can hold the CoM (:mod:`tulip_qp.mpc.terminal`). The trunk's rest at ``T`` is
what narrows the plan's capture of push states most: without it (no substitute, not capturable as
such) the slack from the bound's 0.16 s state falls from 30 to 9 mm and from its 0.3 s state to 0;
the bound's hip comes to rest only at 1.7 s, braking with its effort while it holds the bent trunk.

The terminal rows are an exact penalty (Fletcher's l1, with a small quadratic part for DAQP):
``row - sigma <= upper``, ``row + sigma >= lower`` with ``sigma >= 0`` at the cost
``p sigma + w sigma^2``. With ``p`` above the rows' multipliers the plan meets them whenever it can;
where it cannot (a push beyond what the plan's model can capture in its horizon) the plan is the
one that comes closest, instead of no plan at all. :attr:`BalancePlanner.last_slack` says how far.

Cost: ``sum_k w_q |q_k - q_nom|^2 + w_v |v_k|^2`` over ``k = 1 .. N`` and ``w_a |a_k|^2``, the
nominal standing posture ``q_nom``, each node's and interval's term weighted by ``h_k / h`` (a time
integral on any grid). Its Hessian is constant (the grid is), only its gradient moves.

The push: the observer's current generalised force, assumed to decay as ``exp(-t / T_push)`` over
the horizon (``T_push`` a setting; the plan never reads the push profile).

Solver: DAQP (dense dual active set; Arnstroem, Bemporad & Axehill 2022), as the 1 kHz QP: exact,
deterministic, a core dependency, and fast on these dense problems of ``N n`` variables (about 80)
and ``N (n + 7)`` rows.
"""

from __future__ import annotations

from dataclasses import dataclass

import daqp
import numpy as np
from numba import njit

from tulip_qp.model import Robot
from tulip_qp.mpc.node_rows import NodeRows
from tulip_qp.mpc.terminal import TerminalIcp
from tulip_qp.validation import check_fields

#: Terminal slacks in the decision vector: the ICP's (m) and the trunk's rate's (rad/s).
SLACKS = 2


@njit(cache=True)
def node_sensitivities(point_C, point_D, Gq, Gv, Ga, accelerations, A):
    """The node rows' block of the condensed QP in place: ``A[p m + r, j n + c] = C_pj Gq[p, r, c] + D_pj
    Gv[p, r, c]`` (+ ``Ga[p, r, c]`` where ``j`` is point p's interval), since dq_p = C_p du, dv_p = D_p du.

    Compiled (numba): as two einsums and a reshape this took a sixth of a plan.
    """
    points, rows, planned = Gq.shape
    intervals = point_C.shape[1]
    for p in range(points):
        for r in range(rows):
            row = p * rows + r
            for j in range(intervals):
                c_pj, d_pj = point_C[p, j], point_D[p, j]
                for c in range(planned):
                    A[row, j * planned + c] = c_pj * Gq[p, r, c] + d_pj * Gv[p, r, c]
            for c in range(planned):
                A[row, accelerations[p] * planned + c] += Ga[p, r, c]


@dataclass(frozen=True)
class PlanSettings:
    """Grid, weights and margins of the plan (SI units; weights per squared residual).

    Attributes
    ----------
    step : float
        The re-planning period ``h`` (s), and the intervals' length where ``coarse_step`` is None.
    intervals : int
        ``N``, the number of intervals.
    fine_step, fine_intervals, coarse_step : float, int, float | None
        The first ``fine_intervals`` intervals are ``fine_step`` long, the others ``coarse_step``
        (``step`` if None): the horizon is ``N_f h_f + (N - N_f) h_c`` (:meth:`steps`, module docstring).
    posture_weight, velocity_weight, acceleration_weight : float
        ``w_q`` (per rad^2), ``w_v`` (per (rad/s)^2), ``w_a`` (per (rad/s^2)^2).
    push_decay : float
        ``T_push`` (s) of the observed push's assumed decay.
    position_margin : float
        Inset of the URDF joint range (rad).
    velocity_fraction : float
        Fraction of the URDF speed limit the plan may use (-).
    icp_margin : float
        Inset of the terminal ICP's range (m, :mod:`tulip_qp.mpc.terminal`).
    acceleration_limit : float
        Box on every ``a_k`` (rad/s^2), far from binding, so the QP is bounded.
    slack_penalty, slack_weight : float
        Linear (per m) and quadratic (per m^2) cost of the terminal slack (module docstring).
    rest_scale : float
        Metres of ICP a terminal rate of 1 rad/s costs as much as (m s / rad).
    min_edge_force, min_normal_force : float
        Least normal force at heel and toe, and least F_z (N).
    friction : float
        Friction coefficient the plan may use (-).
    """

    step: float = 0.02
    intervals: int = 40
    fine_step: float = 0.01
    fine_intervals: int = 20
    coarse_step: float | None = 0.03
    posture_weight: float = 1.0
    velocity_weight: float = 0.1
    acceleration_weight: float = 1e-4
    push_decay: float = 0.02
    position_margin: float = 0.03
    velocity_fraction: float = 0.9
    icp_margin: float = 0.005
    acceleration_limit: float = 500.0
    slack_penalty: float = 1e4
    slack_weight: float = 1e4
    rest_scale: float = 0.1
    min_edge_force: float = 2.0
    min_normal_force: float = 20.0
    friction: float = 0.6

    def __post_init__(self) -> None:
        check_fields("plan setting", self, 0, integers=("intervals", "fine_intervals"), optional=("coarse_step",))
        for name in ("step", "fine_step", "coarse_step", "friction", "intervals"):
            if getattr(self, name) == 0:
                raise ValueError(f"plan setting {name} must be > 0, got 0")
        if self.fine_intervals > self.intervals or self.velocity_fraction > 1.0:
            raise ValueError(
                f"plan settings need fine_intervals <= intervals and velocity_fraction <= 1, got "
                f"{self.fine_intervals}, {self.intervals} and {self.velocity_fraction}"
            )

    def steps(self) -> np.ndarray:
        """Interval lengths ``h_0 .. h_N-1`` (s)."""
        fine = min(self.fine_intervals, self.intervals)
        coarse = self.step if self.coarse_step is None else self.coarse_step
        return np.concatenate([np.full(fine, self.fine_step), np.full(self.intervals - fine, coarse)])


@dataclass
class Plan:
    """One plan: joint trajectories on the grid, from the state it starts from.

    ``q`` and ``v`` (N + 1, nq) at the nodes, ``a`` (N, nq) over the intervals, ``times`` (N + 1,)
    the nodes' times from the plan's start (s). ``multipliers`` are DAQP's of the plan's last QP (the
    acceleration bounds, then the rows: node rows, ranges, speeds, terminal), ``lambda > 0`` on an
    upper bound and ``< 0`` on a lower one.
    """

    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    times: np.ndarray
    multipliers: np.ndarray | None = None
    foot_pitch: float = 0.0  # the foot's pitch (rad about +y) the plan holds, from which it measures the ankle

    def reference(self, elapsed: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(q, v, a)`` of the plan ``elapsed`` seconds after its start; at rest at its end after the horizon."""
        intervals = len(self.a)
        k = int(np.searchsorted(self.times, elapsed + 1e-12, side="right")) - 1
        if k >= intervals:
            return self.q[-1], self.v[-1], np.zeros_like(self.q[-1])
        tau = elapsed - self.times[k]
        a = self.a[k]
        return self.q[k] + tau * self.v[k] + 0.5 * tau * tau * a, self.v[k] + tau * a, a


class BalancePlanner:
    """The condensed RTI plan of the module docstring.

    Parameters
    ----------
    robot
        The robot.
    planned
        Indices in q of the joints the plan moves.
    torque_joints
        Joints with a torque row (no mechanical stop).
    nominal
        ``q_nom`` (rad, all joints).
    settings
        :class:`PlanSettings`.
    """

    def __init__(
        self,
        robot: Robot,
        planned: list[int],
        torque_joints: list[int],
        nominal: np.ndarray,
        settings: PlanSettings,
    ) -> None:
        self.robot, self.settings = robot, settings
        self.planned = list(planned)
        self.nominal = np.asarray(nominal, dtype=float)
        s = settings
        n, N = len(self.planned), s.intervals
        self.n, self.N = n, N
        h = s.steps()
        self.h = h
        self.times = np.concatenate([[0.0], np.cumsum(h)])
        self.node = NodeRows(
            robot, self.planned, torque_joints, s.min_edge_force, s.min_normal_force, s.friction, 2 * N
        )
        m = self.node.rows
        # condensing coefficients: q_k = q_0 + t_k v_0 + sum_j C[k, j] a_j, v_k = v_0 + sum_j D[k, j] a_j,
        # C_kj = h_j (t_k - t_j - h_j / 2) and D_kj = h_j for j < k
        k, j = np.meshgrid(np.arange(N + 1), np.arange(N), indexing="ij")
        t_k, t_j, h_j = self.times[k], self.times[j], h[j]
        self.C = np.where(j < k, h_j * (t_k - t_j - 0.5 * h_j), 0.0)
        self.D = np.where(j < k, h_j, 0.0)
        eye = np.eye(n)
        Cq, Dv = np.kron(self.C, eye), np.kron(self.D, eye)  # ((N + 1) n, N n)
        self._Cq, self._Dv = Cq, Dv
        later = slice(n, None)  # nodes 1 .. N
        # x = [du (N n), sigma_icp (m), sigma_rest (rad/s)]: the terminal slacks (module docstring)
        self.nx = nx = N * n + SLACKS
        self.H = np.zeros((nx, nx))
        # each node's and interval's residual weighted by its interval's share of a step h, so the cost
        # is the same time integral on any grid (the uniform grid's weights are unchanged)
        self._node_weight = np.repeat(h / s.step, n)
        self._interval_weight = np.repeat(h / s.step, n)
        W = self._node_weight[:, None]
        self.H[: N * n, : N * n] = 2.0 * (
            s.posture_weight * Cq[later].T @ (W * Cq[later])
            + s.velocity_weight * Dv[later].T @ (W * Dv[later])
            + s.acceleration_weight * np.diag(self._interval_weight)
        )
        self.H[N * n :, N * n :] = 2.0 * s.slack_weight * np.diag([1.0, s.rest_scale**2])
        self.gradient = np.zeros(nx)
        self.gradient[N * n :] = s.slack_penalty * np.array([1.0, s.rest_scale])
        # rows: node rows (both ends of each interval), ranges of q_1..q_N, speeds of v_1..v_N-1,
        # the terminal ICP and v_N = 0 of the planned joints above the ankle, each from above and below
        resting = [column for column, joint in enumerate(self.planned) if joint != robot.ankle]
        self.terminal = TerminalIcp(robot, self.planned, self.nominal, s.icp_margin)
        terminal_rows = 2 * (1 + len(resting))
        start = 2 * N * m
        self.A = np.zeros((start + N * n + (N - 1) * n + terminal_rows, nx))
        self.lower = np.zeros(nx + len(self.A))
        self.upper = np.zeros(nx + len(self.A))
        self._range_rows = slice(start, start + N * n)
        self._speed_rows = slice(start + N * n, start + N * n + (N - 1) * n)
        self._above = slice(self._speed_rows.stop, self._speed_rows.stop + terminal_rows // 2)
        self._below = slice(self._above.stop, len(self.A))
        self._resting = resting
        self.A[self._range_rows, : N * n] = Cq[later]
        self.A[self._speed_rows, : N * n] = Dv[n:-n]
        for rows, sign in ((self._above, -1.0), (self._below, 1.0)):
            block = self.A[rows]
            block[1:, : N * n] = Dv[-n:][resting]
            block[0, N * n] = sign  # row - sigma <= upper, row + sigma >= lower
            block[1:, N * n + 1] = sign
        robot_lower, robot_upper = robot.lower[self.planned], robot.upper[self.planned]
        self._q_low = np.tile(robot_lower + s.position_margin, N)
        self._q_high = np.tile(robot_upper - s.position_margin, N)
        self._v_max = np.tile(s.velocity_fraction * robot.velocity_limit[self.planned], N - 1)
        self.lower[N * n : nx], self.upper[N * n : nx] = 0.0, np.inf
        self.sense = np.zeros(len(self.lower), dtype=np.int32)
        # the points of the node rows: state index and acceleration index of each
        self._point_state = np.concatenate([np.arange(N), np.arange(1, N + 1)])
        self._point_acceleration = np.concatenate([np.arange(N), np.arange(N)])
        self._point_C = self.C[self._point_state]
        self._point_D = self.D[self._point_state]
        # the push is held over each interval, as its acceleration is; the plan starts one step after
        # the push was observed (:meth:`solve`'s lead)
        self._decay = np.exp(-(self.times[self._point_acceleration] + s.step) / s.push_decay)
        self.guess: np.ndarray | None = None  # accelerations (N, n) of the linearisation point
        self.last_status = 0
        self.last_slack = (0.0, 0.0)

    def reset(self) -> None:
        """Forget the warm start."""
        self.guess = None

    def rollout(self, q0: np.ndarray, v0: np.ndarray, accelerations: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Node positions and velocities (N + 1, nq) of the planned joints' accelerations (N, n)."""
        q = np.tile(q0, (self.N + 1, 1))
        v = np.tile(v0, (self.N + 1, 1))
        q[:, self.planned] += self.times[:, None] * v0[self.planned] + self.C @ accelerations
        v[:, self.planned] += self.D @ accelerations
        return q, v

    def solve(
        self,
        q0: np.ndarray,
        v0: np.ndarray,
        external: np.ndarray,
        iterations: int = 1,
        foot: np.ndarray | None = None,
        lead: float | None = None,
    ) -> Plan | None:
        """A plan from joint state ``(q0, v0)`` (rad, rad/s) under the push ``external`` (free-foot
        coordinates), with up to ``iterations`` SQP iterations (the last whose QP was solved); None if
        the first QP has no solution.

        ``foot``: the foot's ``[x, z, pitch]`` (m, m, rad), held still over the plan (None: flat at
        the origin, the fixed foot); the node rows and the terminal ICP are those of the foot there.
        ``lead``: the time (s) from the push's observation to the plan's start (None: one period
        ``step``), over which the push has already decayed.
        The held joints keep ``q0`` with zero rate. The linearisation point is the previous plan
        shifted by one interval (:meth:`shift`), or rest."""
        self.node.set_foot(np.zeros(3) if foot is None else foot)
        lead = self.settings.step if lead is None else lead
        self._decay = np.exp(-(self.times[self._point_acceleration] + lead) / self.settings.push_decay)
        q0 = np.array(q0, dtype=float)
        v0 = np.array(v0, dtype=float)
        held = np.setdiff1d(np.arange(len(q0)), self.planned)
        v0[held] = 0.0
        guess = np.zeros((self.N, self.n)) if self.guess is None else self.guess
        plan = None
        for _ in range(iterations):
            step = self._iterate(q0, v0, external, guess)
            if step is None:  # the last iteration's plan stands
                break
            plan, guess = step, step.a[:, self.planned]
        self.guess = self.shift(guess)
        if plan is not None:
            plan.foot_pitch = float(self.node.foot[2])
        return plan

    def shift(self, accelerations: np.ndarray) -> np.ndarray:
        """The accelerations (N, n) of a plan starting one period ``step`` later: each interval takes the
        acceleration this plan holds at its midpoint, zero (rest) past this plan's horizon."""
        midpoints = self.times[:-1] + 0.5 * self.h + self.settings.step
        index = np.searchsorted(self.times, midpoints, side="right") - 1
        shifted = np.zeros_like(accelerations)
        inside = index < self.N
        shifted[inside] = accelerations[index[inside]]
        return shifted

    def _iterate(self, q0: np.ndarray, v0: np.ndarray, external: np.ndarray, guess: np.ndarray) -> Plan | None:
        s, n, N = self.settings, self.n, self.N
        m = self.node.rows
        q_bar, v_bar = self.rollout(q0, v0, guess)
        a_full = np.zeros((N, len(q0)))
        a_full[:, self.planned] = guess
        A, lower, upper = self.A, self.lower, self.upper
        rows_lower, rows_upper = lower[self.nx :], upper[self.nx :]
        node_lower, node_upper = self.node.bounds()
        # both ends of each interval: (q_k, v_k, a_k) and (q_k+1, v_k+1, a_k)
        states, accelerations = self._point_state, self._point_acceleration
        g, Gq, Gv, Ga = self.node.evaluate(
            q_bar[states], v_bar[states], a_full[accelerations], self._decay[:, None] * external
        )
        # d row = Gq dq + Gv dv + Ga da with dq = C_k du, dv = D_k du
        node_sensitivities(self._point_C, self._point_D, Gq, Gv, Ga, accelerations, A)
        rows = 2 * N * m
        rows_lower[:rows] = (node_lower - g).ravel()
        rows_upper[:rows] = (node_upper - g).ravel()
        planned_bar = q_bar[1:, self.planned].ravel()
        rows_lower[self._range_rows] = self._q_low - planned_bar
        rows_upper[self._range_rows] = self._q_high - planned_bar
        speed_bar = v_bar[1:-1, self.planned].ravel()
        rows_lower[self._speed_rows] = -self._v_max - speed_bar
        rows_upper[self._speed_rows] = self._v_max - speed_bar
        icp, icp_dq, icp_dv = self.terminal.evaluate(q_bar[-1], v_bar[-1], float(self.node.foot[2]))
        icp_row = icp_dq @ self._Cq[-n:] + icp_dv @ self._Dv[-n:]
        rest = -v_bar[-1, self.planned][self._resting]
        above, below = self._above, self._below
        A[above.start, : N * n] = A[below.start, : N * n] = icp_row
        rows_lower[above], rows_upper[below] = -np.inf, np.inf
        rows_upper[above.start], rows_lower[below.start] = self.terminal.upper - icp, self.terminal.lower - icp
        rows_upper[above.start + 1 : above.stop] = rows_lower[below.start + 1 : below.stop] = rest
        u_bar = guess.ravel()
        lower[: N * n] = -s.acceleration_limit - u_bar
        upper[: N * n] = s.acceleration_limit - u_bar
        # gradient of the cost at the linearisation point
        later = slice(n, None)
        posture_error = (q_bar[1:, self.planned] - self.nominal[self.planned]).ravel()
        gradient = self.gradient
        W = self._node_weight
        gradient[: N * n] = 2.0 * (
            s.posture_weight * self._Cq[later].T @ (W * posture_error)
            + s.velocity_weight * self._Dv[later].T @ (W * v_bar[1:, self.planned].ravel())
            + s.acceleration_weight * self._interval_weight * u_bar
        )
        self.sense[:] = 0
        x, _, status, info = daqp.solve(self.H, gradient, A, upper, lower, self.sense)
        self.last_status = int(status)
        if status < 1 or not np.all(np.isfinite(x)):
            return None
        self.last_slack = (float(x[N * n]), float(x[N * n + 1]))
        accelerations = guess + x[: N * n].reshape(N, n)
        q, v = self.rollout(q0, v0, accelerations)
        a = np.zeros((N, len(q0)))
        a[:, self.planned] = accelerations
        return Plan(q=q, v=v, a=a, times=self.times, multipliers=info["lam"])
