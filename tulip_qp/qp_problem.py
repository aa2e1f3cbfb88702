"""One control step's QP: the state quantities it is built from and the stacked rows.

Model (TSID / IHMC momentum-based control)
------------------------------------------
The controller models the foot as a body of its own: Pinocchio's
``robot.floating_model``, the foot free in the sagittal plane (coordinates
``[x, z, pitch]``) with its URDF mass and inertia, the joints above it. The
ground acts on it at the heel and toe points with forces
``f = [f_x_heel, f_z_heel, f_x_toe, f_z_toe]`` (N, world axes). The foot's
acceleration is held at zero while it stands flat, ``a_foot = 0``, so the
equation of motion ``M a + h = S^T tau + J_c^T f + tau_ext`` splits into

    foot rows (3):   M_fj a_j + h_f - tau_ext,f = B f                 (equality rows)
    joint rows (n):  tau = M_jj a_j + h_j - tau_ext,j - S_stop^T lambda

``B`` maps the contact forces to the foot's generalised force: total force
and moment about the foot's origin, ``[sum f_x, sum f_z, sum(r_z f_x - r_x f_z)]``
with ``r`` the point's offset from that origin (world axes). ``B f`` is the
ground wrench ``[F_x, F_z, M_y]`` about the foot's origin, linear in ``f``;
the CoP condition becomes ``f_z_heel, f_z_toe >= 0`` (:mod:`tulip_qp.constraints.contact_forces`).

Decision variables ``x = [a_j, lambda, f]``: joint accelerations (rad/s^2),
for each joint on a mechanical stop (the TULip knee) the stop's torque
``lambda >= 0`` (N m), and the four contact forces. Torques are an affine
map of ``x`` (no variable, no row), the foot rows are 3 equality rows
(:mod:`tulip_qp.constraints.dynamics`). On the fixed foot the controller sees
the foot at rest at ``[0, 0, 0]`` and the same model holds: the ground then
carries the foot's weight too.

``M`` and ``h`` come from Pinocchio's CRBA and nonlinear effects on the
free-foot model; ``tau_ext`` is the push observer's estimate of the
generalised force of an unknown push (:mod:`tulip_qp.observer`).

A QP is ``min 1/2 x^T H x + g^T x`` s.t. ``A_eq x = b_eq``, ``l <= C x <= u``.
Costs are added as weighted least squares ``w ||A x - b||^2``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from tulip_qp.dynamics import com_above_foot
from tulip_qp.model import Robot

FOOT = 3  # foot coordinates [x, z, pitch] ahead of the joints in the free-foot model
CONTACT_FORCES = 4  # [f_x_heel, f_z_heel, f_x_toe, f_z_toe]


@dataclass
class StepState:
    """Quantities of the current state (world axes, SI units), computed once per control step.

    Attributes
    ----------
    q, v : ndarray
        Joint positions (rad) and velocities (rad/s).
    foot_q, foot_v : ndarray
        Foot ``[x, z, pitch]`` and rates (zeros on the fixed foot).
    mass_matrix, bias : ndarray
        Joint block ``M_jj`` (kg m^2) and ``h_j - tau_ext,j`` (N m): ``tau = M_jj a_j + bias - S^T lambda``.
    foot_matrix, foot_bias : ndarray
        ``M_fj`` (3 x nq) and ``h_f - tau_ext,f`` (3): the foot rows ``M_fj a_j + foot_bias = B f``.
    contact_matrix : ndarray
        ``B`` (3 x 4): the ground wrench ``[F_x, F_z, M_y]`` about the foot's origin is ``B f``.
    com, com_velocity : ndarray
        CoM [x, z] of the bodies above the foot, x relative to the foot's origin (m), and its
        world velocity (m/s).
    trunk_pitch, trunk_rate : float
        Trunk angle in the world and its rate (rad, rad/s, thesis sign: positive tilts back).
    trunk_row : ndarray
        ``d trunk_pitch / d q`` over the joints (planar chain: pitch signs of the joints below the trunk).
    stops : list of int
        Joints resting on a mechanical stop this step (one ``lambda`` each).
    external_force_x : float
        Observed horizontal push (N); the CoM accelerates with F_x + external_force_x.
    """

    q: np.ndarray
    v: np.ndarray
    foot_q: np.ndarray
    foot_v: np.ndarray
    mass_matrix: np.ndarray
    bias: np.ndarray
    foot_matrix: np.ndarray
    foot_bias: np.ndarray
    contact_matrix: np.ndarray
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
        """Number of decision variables ``[a, lambda, f]``."""
        return len(self.q) + len(self.stops) + CONTACT_FORCES

    @property
    def force_columns(self) -> slice:
        """Columns of ``f`` in ``x``."""
        return slice(self.nx - CONTACT_FORCES, self.nx)

    def torque_map(self) -> tuple[np.ndarray, np.ndarray]:
        """``tau = T x + t`` (N m): ``T = [M_jj, -S^T, 0]``, ``t = bias`` (built once per step; do not modify)."""
        if "torque" not in self._maps:
            T = np.zeros((self.nq, self.nx))
            T[:, : self.nq] = self.mass_matrix
            for column, joint in enumerate(self.stops):
                T[joint, self.nq + column] = -1.0
            self._maps["torque"] = (T, self.bias)
        return self._maps["torque"]

    def wrench_map(self) -> tuple[np.ndarray, np.ndarray]:
        """Ground wrench about the foot's origin ``w = W x + w0`` (N, N m): ``W = [0, 0, B]``, ``w0 = 0``."""
        if "wrench" not in self._maps:
            W = np.zeros((3, self.nx))
            W[:, self.force_columns] = self.contact_matrix
            self._maps["wrench"] = (W, np.zeros(3))
        return self._maps["wrench"]


def step_state(
    robot: Robot,
    data: pin.Data,
    q: np.ndarray,
    v: np.ndarray,
    stops: list[int] | None = None,
    external: np.ndarray | None = None,
    external_force_x: float = 0.0,
    foot: tuple[np.ndarray, np.ndarray] | None = None,
) -> StepState:
    """Build the :class:`StepState` of (q, v) and the foot's state with Pinocchio (CRBA, NLE, one CoM pass).

    ``data`` belongs to ``robot.floating_model``. ``external`` (one value per coordinate of that
    model, foot first) estimates the generalised force of an unknown push
    (:class:`tulip_qp.observer.MomentumObserver`); ``external_force_x`` (N) is the push's size,
    the share of F_x the ground no longer has to provide. ``foot`` is ``(foot_q, foot_v)``;
    None: the foot at rest at the origin (fixed foot).
    """
    model = robot.floating_model
    nq = robot.nq
    foot_q, foot_v = (np.zeros(FOOT), np.zeros(FOOT)) if foot is None else (np.asarray(foot[0]), np.asarray(foot[1]))
    configuration = np.concatenate([foot_q, q])
    velocity = np.concatenate([foot_v, v])
    com, com_velocity = com_above_foot(robot, model, data, configuration, velocity)  # also forward kinematics
    mass_matrix = pin.crba(model, data, configuration)
    mass_matrix = np.triu(mass_matrix) + np.triu(mass_matrix, 1).T
    bias = np.array(pin.nonLinearEffects(model, data, configuration, velocity))
    if external is not None:
        bias = bias - external
    origin = data.oMi[1].translation
    contact_matrix = np.zeros((3, CONTACT_FORCES))
    for column, name in ((0, "heel"), (2, "toe")):
        offset = pin.updateFramePlacement(model, data, model.getFrameId(name)).translation - origin
        contact_matrix[:, column] = 1.0, 0.0, offset[2]
        contact_matrix[:, column + 1] = 0.0, 1.0, -offset[0]
    rotation = np.array(data.oMi[robot.trunk_joint + 1].rotation)
    trunk_row = np.array([robot.pitch_sign(j) if j in _chain_below_trunk(robot) else 0.0 for j in range(nq)])
    # thesis sign: positive tilts back = rotation about -y; R[0, 2] = sin(pitch about +y); the foot's
    # pitch (about +y) is in the world rotation already, and in the rate with the opposite sign
    trunk_pitch = -float(np.arctan2(rotation[0, 2], rotation[2, 2]))
    com = np.array([com[0] - foot_q[0], com[1]])
    return StepState(
        q=np.array(q, dtype=float),
        v=np.array(v, dtype=float),
        foot_q=foot_q,
        foot_v=foot_v,
        mass_matrix=mass_matrix[FOOT:, FOOT:],
        bias=bias[FOOT:],
        foot_matrix=mass_matrix[:FOOT, FOOT:],
        foot_bias=bias[:FOOT],
        contact_matrix=contact_matrix,
        com=com,
        com_velocity=com_velocity,
        trunk_pitch=trunk_pitch,
        trunk_rate=float(trunk_row @ v) - float(foot_v[2]),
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
