"""One control step's QP: the state quantities it is built from and the stacked rows.

Decision variables (the reduced choice of this package)
-------------------------------------------------------
``x = [a, lambda]``: the joint accelerations ``a`` (rad/s^2, one per joint)
and, for each joint resting on a mechanical stop (the TULip knee on its 0 rad
stop), the stop's torque ``lambda >= 0`` (N m). Everything else is an affine
function of ``x`` through the fixed-foot dynamics, so it needs no variable
and no equality row:

- joint torques ``tau = M(q) a + h(q, v) - S^T lambda`` (the equation of
  motion of the fixed-base model, ``S`` selecting the stop joints);
- ground-reaction wrench on the massless foot ``w = [F_x, F_z, M_y] = A_w a + b_w``
  (about the foot-frame origin, ``M_y`` about +y). The foot is the fixed base,
  so the wrench is not a free variable of the physics: it is the wrench the
  ankle joint transmits, i.e. the rate of change of the robot's spatial
  momentum minus gravity, linear in ``a`` (Newton-Euler; Koolen et al. 2016,
  eq. (3): ``A(q) a + Adot v = W_grav + W_ground``). The stop torque is
  internal to the chain and does not appear in ``w``.

Why not ``[a, tau, w]`` with equality rows: the reduced set has 2-4
variables instead of 8-10, the equalities hold exactly (not to the solver's
tolerance), and the dense QP is a few microseconds.

``M, h, A_w, b_w`` come from ``nq + 1`` Pinocchio RNEA calls (:func:`step_state`):
RNEA with ``a = 0`` gives ``h`` and ``b_w`` (the ankle joint wrench, as in
:func:`tulip_qp.dynamics.ground_wrench`), RNEA with ``a = e_j`` gives column
``j`` of ``M`` and of ``A_w`` (the problem is affine in ``a``).

A QP is ``min 1/2 x^T H x + g^T x`` s.t. ``A_eq x = b_eq``, ``l <= C x <= u``.
Costs are added as weighted least squares ``w ||A x - b||^2``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from tulip_qp.dynamics import foot_weight_wrench
from tulip_qp.model import Robot


@dataclass
class StepState:
    """Quantities of the current state (foot frame, SI units), computed once per control step.

    Attributes
    ----------
    q, v : ndarray
        Joint positions (rad) and velocities (rad/s).
    mass_matrix, bias : ndarray
        ``M(q)`` (kg m^2) and ``h(q, v)`` (N m): ``tau = M a + h``.
    wrench_matrix, wrench_bias : ndarray
        ``A_w`` (3 x nq) and ``b_w`` (3): ground wrench ``[F_x, F_z, M_y] = A_w a + b_w``.
    com, com_velocity : ndarray
        CoM position (m) and velocity (m/s), 3-vectors.
    trunk_pitch, trunk_rate : float
        Trunk angle in the world and its rate (rad, rad/s, thesis sign: positive tilts back).
    trunk_row : ndarray
        ``d trunk_pitch / d q`` (planar chain: the pitch signs of the joints below the trunk).
    stops : list of int
        Joints resting on a mechanical stop this step (one ``lambda`` each).
    external_force_x : float
        Observed horizontal push (N); the CoM accelerates with F_x + external_force_x.
    """

    q: np.ndarray
    v: np.ndarray
    mass_matrix: np.ndarray
    bias: np.ndarray
    wrench_matrix: np.ndarray
    wrench_bias: np.ndarray
    com: np.ndarray
    com_velocity: np.ndarray
    trunk_pitch: float
    trunk_rate: float
    trunk_row: np.ndarray
    stops: list[int] = field(default_factory=list)
    external_force_x: float = 0.0
    _maps: dict = field(default_factory=dict, repr=False)

    @property
    def nq(self) -> int:
        """Number of joints."""
        return len(self.q)

    @property
    def nx(self) -> int:
        """Number of decision variables ``[a, lambda]``."""
        return len(self.q) + len(self.stops)

    def acceleration_map(self) -> np.ndarray:
        """``a = P x`` (nq x nx)."""
        return np.eye(self.nq, self.nx)

    def torque_map(self) -> tuple[np.ndarray, np.ndarray]:
        """``tau = T x + t`` (N m): ``T = [M, -S^T]``, ``t = h`` (built once per step; do not modify)."""
        if "torque" not in self._maps:
            T = np.zeros((self.nq, self.nx))
            T[:, : self.nq] = self.mass_matrix
            for column, joint in enumerate(self.stops):
                T[joint, self.nq + column] = -1.0
            self._maps["torque"] = (T, self.bias)
        return self._maps["torque"]

    def wrench_map(self) -> tuple[np.ndarray, np.ndarray]:
        """``w = W x + w0`` (N, N m): ``W = [A_w, 0]``, ``w0 = b_w`` (built once per step; do not modify)."""
        if "wrench" not in self._maps:
            W = np.zeros((3, self.nx))
            W[:, : self.nq] = self.wrench_matrix
            self._maps["wrench"] = (W, self.wrench_bias)
        return self._maps["wrench"]


def _ankle_wrench(robot: Robot, data: pin.Data, ankle_id: int) -> np.ndarray:
    """World ``[F_x, F_z, M_y]`` of the ankle joint wrench after an RNEA (see :func:`tulip_qp.dynamics.ground_wrench`).

    ``data.oMi`` must hold the forward kinematics of the same q (RNEA does not update it).
    """
    world = data.oMi[ankle_id].act(data.f[ankle_id])
    return np.array([world.linear[0], world.linear[2], world.angular[1]])


def step_state(
    robot: Robot,
    data: pin.Data,
    q: np.ndarray,
    v: np.ndarray,
    stops: list[int] | None = None,
    external: np.ndarray | None = None,
    external_force_x: float = 0.0,
) -> StepState:
    """Build the :class:`StepState` of (q, v) with Pinocchio (``nq + 1`` RNEA calls and one CoM pass).

    ``external`` (N m, one per joint) is an estimate of the generalised force of an unknown
    *horizontal* external force (a push, see :class:`tulip_qp.controllers.qp.ExternalForceObserver`):
    ``tau = M a + h - external``. A horizontal force leaves F_z = m (zddot_G + g) unchanged and
    moves the ankle moment with the ankle torque, so ``M_y`` shifts by the ankle's share;
    ``external_force_x`` (N), the push's own size, takes the share of F_x that the ground no
    longer has to provide: F_x = m xddot_G - F_push.
    """
    model = robot.model
    nq = robot.nq
    ankle_id = model.getJointId("ankle_pitch")
    # forward kinematics (data.oMi) and the CoM first: RNEA does not update data.oMi
    pin.centerOfMass(model, data, q, v)
    com, com_velocity = np.array(data.com[0]), np.array(data.vcom[0])
    rotation = np.array(data.oMi[robot.trunk_joint].rotation)
    zero = np.zeros(nq)
    bias = np.array(pin.rnea(model, data, q, v, zero))
    wrench_bias = _ankle_wrench(robot, data, ankle_id) + foot_weight_wrench(robot)
    mass_matrix = np.empty((nq, nq))
    wrench_matrix = np.empty((3, nq))
    unit = np.zeros(nq)
    for j in range(nq):
        unit[j] = 1.0
        mass_matrix[:, j] = np.array(pin.rnea(model, data, q, v, unit)) - bias
        wrench_matrix[:, j] = _ankle_wrench(robot, data, ankle_id) + foot_weight_wrench(robot) - wrench_bias
        unit[j] = 0.0
    if external is not None:
        bias = bias - external
        wrench_bias = wrench_bias.copy()
        wrench_bias[2] += robot.pitch_sign(robot.ankle) * external[robot.ankle]
        wrench_bias[0] -= external_force_x
    trunk_row = np.array([robot.pitch_sign(j) if j in _chain_below_trunk(robot) else 0.0 for j in range(nq)])
    # thesis sign: positive tilts back = rotation about -y; R[0, 2] = sin(pitch about +y)
    trunk_pitch = -float(np.arctan2(rotation[0, 2], rotation[2, 2]))
    return StepState(
        q=np.array(q, dtype=float),
        v=np.array(v, dtype=float),
        mass_matrix=0.5 * (mass_matrix + mass_matrix.T),
        bias=bias,
        wrench_matrix=wrench_matrix,
        wrench_bias=wrench_bias,
        com=com,
        com_velocity=com_velocity,
        trunk_pitch=trunk_pitch,
        trunk_rate=float(trunk_row @ v),
        trunk_row=trunk_row,
        stops=list(stops or []),
        external_force_x=float(external_force_x),
    )


def _chain_below_trunk(robot: Robot) -> list[int]:
    """Indices in q of the joints between the foot and the trunk (the hip included)."""
    model = robot.model
    joints = []
    joint = robot.trunk_joint
    while joint > 0:
        joints.append(model.joints[joint].idx_q)
        joint = model.parents[joint]
    return joints


class QpProblem:
    """Stack of weighted least-squares costs, equality rows and two-sided inequality rows on ``x``.

    Each task and constraint class adds its rows; :meth:`matrices` returns the
    dense QP ``(H, g, A_eq, b_eq, C, l, u)``.
    """

    def __init__(self, nx: int) -> None:
        self.nx = nx
        self.H = np.zeros((nx, nx))
        self.g = np.zeros(nx)
        self.eq_rows: list[tuple[np.ndarray, np.ndarray]] = []
        self.in_rows: list[tuple[np.ndarray, np.ndarray, np.ndarray, bool]] = []

    def add_cost(self, A: np.ndarray, b: np.ndarray, weight: float) -> None:
        """Add ``weight ||A x - b||^2`` (as ``1/2 x^T H x + g^T x`` with ``H += 2 w A^T A``)."""
        if A.ndim == 1:  # one row: outer product, cheaper than the matrix products
            self.H += (2.0 * weight) * np.outer(A, A)
            self.g -= (2.0 * weight * float(b[0] if np.ndim(b) else b)) * A
            return
        self.H += (2.0 * weight) * (A.T @ A)
        self.g -= (2.0 * weight) * (A.T @ b)

    def add_equality(self, A: np.ndarray, b: np.ndarray) -> None:
        """Add hard rows ``A x = b``."""
        self.eq_rows.append((np.atleast_2d(A), np.atleast_1d(b)))

    def add_inequality(self, C: np.ndarray, lower: np.ndarray, upper: np.ndarray, relaxable: bool = False) -> None:
        """Add hard rows ``lower <= C x <= upper``; ``relaxable`` rows get a slack in the relaxed problem."""
        C = np.atleast_2d(C)
        self.in_rows.append((C, np.atleast_1d(lower).astype(float), np.atleast_1d(upper).astype(float), relaxable))

    def matrices(self) -> tuple[np.ndarray, ...]:
        """``(H, g, A_eq, b_eq, C, l, u)``; empty blocks have zero rows."""
        nx = self.nx
        A_eq = np.vstack([A for A, _ in self.eq_rows]) if self.eq_rows else np.zeros((0, nx))
        b_eq = np.concatenate([b for _, b in self.eq_rows]) if self.eq_rows else np.zeros(0)
        C = np.vstack([C for C, *_ in self.in_rows]) if self.in_rows else np.zeros((0, nx))
        lower = np.concatenate([lo for _, lo, _, _ in self.in_rows]) if self.in_rows else np.zeros(0)
        upper = np.concatenate([up for _, _, up, _ in self.in_rows]) if self.in_rows else np.zeros(0)
        return self.H, self.g, A_eq, b_eq, C, lower, upper

    def relaxed(self, slack_weight: float) -> tuple[QpProblem, int]:
        """Copy with a slack ``s_i >= 0`` per relaxable row (``l - s <= C x <= u + s``), cost ``w sum s^2``.

        Returns the relaxed problem and the number of original variables.
        """
        relax_count = sum(C.shape[0] for C, *_, relaxable in self.in_rows if relaxable)
        nx = self.nx + relax_count
        problem = QpProblem(nx)
        problem.H[: self.nx, : self.nx] = self.H
        problem.g[: self.nx] = self.g
        for index in range(self.nx, nx):
            problem.H[index, index] = 2.0 * slack_weight
        for A, b in self.eq_rows:
            problem.add_equality(np.hstack([A, np.zeros((A.shape[0], relax_count))]), b)
        column = self.nx
        for C, lower, upper, relaxable in self.in_rows:
            rows = C.shape[0]
            extra = np.zeros((rows, relax_count))
            if relaxable:
                # l <= C x + s' with s' in [-s, s]: write as two rows C x + s >= l and C x - s <= u
                extra_low = extra.copy()
                extra_low[:, column - self.nx : column - self.nx + rows] = np.eye(rows)
                extra_up = -extra_low
                problem.add_inequality(np.hstack([C, extra_low]), lower, np.full(rows, np.inf))
                problem.add_inequality(np.hstack([C, extra_up]), np.full(rows, -np.inf), upper)
                column += rows
            else:
                problem.add_inequality(np.hstack([C, extra]), lower, upper)
        slack_rows = np.hstack([np.zeros((relax_count, self.nx)), np.eye(relax_count)])
        if relax_count:
            problem.add_inequality(slack_rows, np.zeros(relax_count), np.full(relax_count, np.inf))
        return problem, self.nx
