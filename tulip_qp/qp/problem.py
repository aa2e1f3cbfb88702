"""One control step's QP, with a layout fixed when the controller is built (TSID's formulation).

Model (TSID / IHMC momentum-based control)
------------------------------------------
The controller models the foot as a body of its own (:mod:`tulip_qp.qp.state`): the equation of
motion ``M a + h = S^T tau + J_c^T f + tau_ext`` with the foot held still while it stands flat
(``a_foot = 0``) splits into

    foot rows (3):   M_fj a_j + h_f - tau_ext,f = B f                 (equality rows)
    joint rows (n):  tau = M_jj a_j + h_j - tau_ext,j - S_stop^T lambda

``B`` maps the ground's forces ``f = [f_x_heel, f_z_heel, f_x_toe, f_z_toe]`` (N, world axes) to the
ground wrench ``[F_x, F_z, M_y]`` about the foot's origin.

Decision variables ``x = [a_j, lambda, f / f_unit]`` (:class:`QpLayout`): joint accelerations
(rad/s^2), one stop torque ``lambda`` (N m) per joint that has a mechanical stop (bounded to 0 while
the joint is off its stop, so the size never changes), and the four contact forces in units of the
robot's weight ``f_unit = m g``. In newtons the force columns would be about 1e4 times smaller than
the others in the Hessian, and the solvers lost four digits on steps where a friction row is
active (torques off by up to 1e-3 N m between backends); in units of the weight every column has a
comparable scale. Torques are an affine map of ``x``, no variable.

The QP is ``min 1/2 x^T H x + g^T x`` s.t. ``l <= C x <= u`` (equality rows: ``l = u``) and
``x_min <= x <= x_max``. Costs are weighted least squares: a task fills its rows ``A x - b`` and each
row has a weight ``w``, so ``H = 2 A^T W A`` and ``g = -2 A^T W b`` over all tasks' rows stacked.

The Hessian of the tasks alone is singular in one direction, the heel/toe split of F_z, which only
the foot's moment row fixes. The equality rows are therefore also added as a cost with the small
weight ``equality_weight`` (an augmented Lagrangian term, zero on the feasible set, so the optimum
does not move): ``H`` becomes positive definite, active-set solvers need no proximal iterations,
and every backend returns the same point (to about 1e-9 N m) whatever its warm start.

Every block lives in one preallocated array: :class:`QpProblem` stacks the tasks' rows, the
constraints' rows and the variable bounds when it is built, and gives each task and constraint
*views* into them, so that a step writes in place and :meth:`QpProblem.assemble` costs four numpy
calls. A task or constraint built alone keeps its own arrays (each has a unit test of its own).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from tulip_qp.qp.state import CONTACT_FORCES, StepState


@dataclass(frozen=True)
class QpLayout:
    """Where each variable sits in ``x = [a, lambda, f / force_unit]``: ``nq`` joints, ``stops`` stop
    torques, 4 contact forces in units of ``force_unit`` (N; the controller uses the robot's weight)."""

    nq: int
    stops: int = 0
    force_unit: float = 1.0

    @property
    def nx(self) -> int:
        """Number of decision variables."""
        return self.nq + self.stops + CONTACT_FORCES

    @property
    def accelerations(self) -> slice:
        """Columns of ``a``."""
        return slice(0, self.nq)

    @property
    def forces(self) -> slice:
        """Columns of ``f = [f_x_heel, f_z_heel, f_x_toe, f_z_toe]``."""
        return slice(self.nq + self.stops, self.nx)

    def force(self, point: int, axis: int) -> int:
        """Column of the force at ``point`` (0 heel, 1 toe) along ``axis`` (0 x, 1 z)."""
        return self.nq + self.stops + 2 * point + axis


@njit(cache=True)
def weighted_least_squares(A: np.ndarray, b: np.ndarray, weights: np.ndarray, H: np.ndarray, g: np.ndarray) -> None:
    """``H = 2 A^T W A`` and ``g = -2 A^T W b`` in place (W = diag(weights)).

    Compiled (numba): on these few rows four numpy calls cost more than the arithmetic.
    """
    rows, columns = A.shape
    for i in range(columns):
        g[i] = 0.0
        for j in range(columns):
            H[i, j] = 0.0
    for row in range(rows):
        weight = 2.0 * weights[row]
        if weight == 0.0:
            continue
        for i in range(columns):
            left = weight * A[row, i]
            if left == 0.0:
                continue
            g[i] -= left * b[row]
            for j in range(i, columns):
                H[i, j] += left * A[row, j]
    for i in range(columns):  # exactly symmetric
        for j in range(i):
            H[i, j] = H[j, i]


def torque_columns(layout: QpLayout, stop_joints: tuple[int, ...], rows: np.ndarray) -> None:
    """Write the constant part of the torque map ``tau = [M_jj, -S_stop^T, 0] x + bias`` into ``rows``
    (nq x nx): a stop torque pushes its joint off the stop. The ``M_jj`` block changes every step."""
    for column, joint in enumerate(stop_joints):
        rows[joint, layout.nq + column] = -1.0


def _rebind(block) -> None:
    """Let a task or constraint refresh its cached views after its arrays moved into the stack."""
    bind = getattr(block, "bind", None)
    if bind is not None:
        bind()


def _stack(blocks, names: tuple[str, str, str], stacks: tuple[np.ndarray, np.ndarray, np.ndarray]) -> None:
    """Move each block's arrays ``names`` (``names[1]`` counts its rows) into consecutive rows of
    ``stacks``: the values are copied there and the block's attributes become views of those rows."""
    start = 0
    for block in blocks:
        rows = slice(start, start + len(getattr(block, names[1])))
        for name, stack in zip(names, stacks, strict=True):
            stack[rows] = getattr(block, name)
            setattr(block, name, stack[rows])
        _rebind(block)
        start = rows.stop


class _RowViews:
    """The equality and inequality rows of a problem with ``C``, ``lower``, ``upper`` and ``equality_rows``."""

    C: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    equality_rows: int

    @property
    def equalities(self) -> tuple[np.ndarray, np.ndarray]:
        """``(A_eq, b_eq)``: the equality rows (views)."""
        rows = self.equality_rows
        return self.C[:rows], self.lower[:rows]

    @property
    def inequalities(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(C, l, u)``: the other rows (views; a row may have ``l = u`` this step)."""
        rows = self.equality_rows
        return self.C[rows:], self.lower[rows:], self.upper[rows:]


class QpProblem(_RowViews):
    """The stacked QP of one controller: tasks' rows, constraints' rows and variable bounds (module docstring).

    Blocks whose class sets ``constant = True`` are computed once, when the problem is built. A
    block that caches views of its arrays defines ``bind()``, called again after the move.

    Parameters
    ----------
    layout
        The variables.
    tasks
        Objects with arrays ``A`` (rows x nx), ``b``, ``weights`` (one per row) and ``compute(state)``
        filling them in place.
    constraints
        Objects with ``C`` (rows x nx), ``lower``, ``upper`` and ``compute(state)``; those with
        ``equality = True`` come first (``equality_rows`` of them).
    bounds
        Objects with ``variables`` (indices in x) and ``compute(state)`` returning their bounds.
    equality_weight
        Weight of the equality rows added as a cost (per squared unit of the rows; module docstring).
    """

    def __init__(
        self, layout: QpLayout, tasks: list, constraints: list, bounds: list, equality_weight: float = 1e-6
    ) -> None:
        self.layout = layout
        nx = layout.nx
        self.tasks, self.bounds = list(tasks), list(bounds)
        self.constraints = [c for c in constraints if c.equality] + [c for c in constraints if not c.equality]
        self.equality_rows = sum(len(c.lower) for c in self.constraints if c.equality)
        task_rows = sum(len(task.b) for task in self.tasks)
        self.A = np.zeros((task_rows + self.equality_rows, nx))
        self.b = np.zeros(task_rows + self.equality_rows)
        self.weights = np.zeros(task_rows + self.equality_rows)
        self.weights[task_rows:] = equality_weight
        self._penalty = slice(task_rows, task_rows + self.equality_rows)
        _stack(self.tasks, ("A", "b", "weights"), (self.A, self.b, self.weights))
        constraint_rows = sum(len(c.lower) for c in self.constraints)
        self.C = np.zeros((constraint_rows, nx))
        # DAQP's order: the variable bounds first, then the rows, in one vector per side
        self.lower_all = np.full(nx + constraint_rows, -np.inf)
        self.upper_all = np.full(nx + constraint_rows, np.inf)
        self.x_lower, self.x_upper = self.lower_all[:nx], self.upper_all[:nx]
        self.lower, self.upper = self.lower_all[nx:], self.upper_all[nx:]
        _stack(self.constraints, ("C", "lower", "upper"), (self.C, self.lower, self.upper))
        # constant blocks are filled once; the step only visits the others
        self._varying = [c for c in self.constraints if not getattr(c, "constant", False)]
        for bound in self.bounds:
            if getattr(bound, "constant", False):
                self.x_lower[bound.variables], self.x_upper[bound.variables] = bound.compute(None)
        self._varying_bounds = [b for b in self.bounds if not getattr(b, "constant", False)]
        # each entry of lower_all / upper_all named by side (tulip_qp.explain.active_constraints), "" if unnamed
        self.labels = [("", "")] * (nx + constraint_rows)
        for bound in self.bounds:
            for variable, pair in zip(bound.variables.tolist(), getattr(bound, "labels", ()), strict=False):
                self.labels[variable] = pair
        start = nx
        for constraint in self.constraints:
            rows = len(constraint.lower)
            self.labels[start : start + rows] = getattr(constraint, "labels", [("", "")] * rows)
            start += rows
        self.H = np.zeros((nx, nx))
        self.g = np.zeros(nx)
        self._penalty_rows = self.A[self._penalty]
        self._penalty_targets = self.b[self._penalty]
        self._equality_rows = self.C[: self.equality_rows]
        self._equality_targets = self.lower[: self.equality_rows]

    def assemble(self, state: StepState) -> None:
        """Fill every block from ``state`` and form ``H`` and ``g``."""
        for task in self.tasks:
            task.compute(state)
        for constraint in self._varying:
            constraint.compute(state)
        self._penalty_rows[:] = self._equality_rows
        self._penalty_targets[:] = self._equality_targets
        for bound in self._varying_bounds:
            lower, upper = bound.compute(state)
            self.x_lower[bound.variables] = lower
            self.x_upper[bound.variables] = upper
        weighted_least_squares(self.A, self.b, self.weights, self.H, self.g)

    def relaxed(self, relaxable: np.ndarray, slack_weight: float) -> RelaxedProblem:
        """The problem with a slack ``s_i >= 0`` on the bounds of the ``relaxable`` variables.

        ``x_min - s <= x <= x_max + s`` with cost ``slack_weight * sum s^2``: what is left when the
        joint-range rows (whose braking capacity is an estimate) conflict with the physical rows.
        Built only after a failed solve, so it allocates.
        """
        return RelaxedProblem(self, np.asarray(relaxable, dtype=int), slack_weight)


class RelaxedProblem(_RowViews):
    """Plain arrays of a relaxed :class:`QpProblem` over ``[x, s]`` (see :meth:`QpProblem.relaxed`)."""

    def __init__(self, problem: QpProblem, relaxable: np.ndarray, slack_weight: float) -> None:
        nx, slacks = problem.layout.nx, len(relaxable)
        n = nx + slacks
        self.nx = nx
        self.H = np.zeros((n, n))
        self.H[:nx, :nx] = problem.H
        self.H[nx:, nx:] = 2.0 * slack_weight * np.eye(slacks)
        self.g = np.concatenate([problem.g, np.zeros(slacks)])
        selection = np.zeros((slacks, n))
        selection[np.arange(slacks), relaxable] = 1.0
        low_rows, up_rows = selection.copy(), selection.copy()
        low_rows[:, nx:] = np.eye(slacks)  # x_i + s_i >= x_min
        up_rows[:, nx:] = -np.eye(slacks)  # x_i - s_i <= x_max
        padded = np.hstack([problem.C, np.zeros((len(problem.lower), slacks))])
        rows = problem.equality_rows
        self.equality_rows = rows
        self.C = np.vstack([padded, low_rows, up_rows])
        self.lower = np.concatenate([problem.lower, problem.x_lower[relaxable], np.full(slacks, -np.inf)])
        self.upper = np.concatenate([problem.upper, np.full(slacks, np.inf), problem.x_upper[relaxable]])
        self.x_lower = np.concatenate([problem.x_lower, np.zeros(slacks)])
        self.x_upper = np.concatenate([problem.x_upper, np.full(slacks, np.inf)])
        self.x_lower[relaxable], self.x_upper[relaxable] = -np.inf, np.inf
        self.lower_all = np.concatenate([self.x_lower, self.lower])
        self.upper_all = np.concatenate([self.x_upper, self.upper])
