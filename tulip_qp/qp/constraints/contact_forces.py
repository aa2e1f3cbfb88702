"""Unilateral heel and toe contact: each sole edge can only push, ``f_z_heel, f_z_toe >= f_min + d`` (N).

With the ground's forces at the heel and toe as the QP's variables
(:mod:`tulip_qp.qp.problem`), the centre of pressure

    x_CoP = (x_heel f_z_heel + x_toe f_z_toe) / (f_z_heel + f_z_toe)

lies between heel and toe exactly when both normal forces are non-negative:
the thesis's CoP condition (eq. 3-3, 7-2) as a condition on forces, the
form TSID and IHMC's controller use for a flat foot. The minimum ``f_min``
keeps the CoP ``f_min (x_toe - x_heel) / F_z`` inside each edge (about 1 mm
for TULip's weight and 1 N) and leaves room for what the controller cannot
see: an unobserved part of the push changes the realised forces, and on a
compliant floor an edge that carries no force is about to lift.

Between control steps (issue 22)
--------------------------------
The QP's forces hold at the step's start. The torques are then held for the
whole step (a zero-order hold) while the state moves on, so an edge's force
drifts: on a spinning hip by up to 2 mm of CoP per 1 ms step. The drift of
the step just ended is known at the next one: the previous torques ``tau'``
(and stop torques ``lambda'``) acting on the new state give

    a = M_jj^-1 (tau' - bias + S^T lambda'),   B f = M_fj a + foot_bias

(:mod:`.dynamics`'s foot rows; ``f_x`` shared between the edges as the
previous solution shared it), and each edge's drop ``d_e = max(0, f_e' -
f_e)`` below the force the QP had asked for. The state changes little from
one step to the next, and so does the drift, so each edge's minimum is
raised by the last drop, at most ``hold_cap`` times ``F_z`` over both edges
together (the CoP keeps at least that share of the sole). With ``hold`` off
(or before a first solution, or after a failed one) the minimum is ``f_min``.

The push moves on during the step too, and the momentum observer sees it
late: a first-order observer of bandwidth ``K_O`` trails a ramp by ``1 / K_O``.
So the drop is also taken with the observed push carried on at its last rate
for ``push_lead = 1 / K_O + dt`` (the observer's lag and the hold),
``tau_ext + (push_lead / dt) (tau_ext - tau_ext')``, and the larger of the
two drops counts: a rising push unloads the heel before the observer shows it.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from tulip_qp.qp.problem import QpLayout
from tulip_qp.qp.state import FOOT, StepState


@njit(cache=True)
def held_forces_kernel(
    mass_matrix: np.ndarray,
    foot_matrix: np.ndarray,
    bias: np.ndarray,
    foot_bias: np.ndarray,
    moments: np.ndarray,
    torque: np.ndarray,
    share: float,
    change: np.ndarray,
    forces: np.ndarray,
) -> None:
    """Heel and toe normal forces (N) of ``torque`` acting on the state, as observed (``forces[0]``) and
    with the push's generalised force changed by ``change`` (floating coordinates, ``forces[1]``).

    ``M_jj a = tau - bias + change_j``, ``[F_x, F_z, M_y] = M_fj a + foot_bias - change_f``; the
    tangential force shared between the edges as ``share``. Compiled (numba): it runs at every
    control step, and the two cases are one solve with two right-hand sides.
    """
    joints = torque.shape[0]
    right = np.empty((joints, 2))
    for i in range(joints):
        right[i, 0] = torque[i] - bias[i]
        right[i, 1] = change[3 + i]
    solution = np.linalg.solve(mass_matrix, right)
    lever = share * moments[0] + (1.0 - share) * moments[2]
    for case in range(2):
        wrench = np.zeros(3)
        for row in range(3):
            value = foot_bias[row]
            for i in range(joints):
                value += foot_matrix[row, i] * solution[i, 0]
            if case == 1:
                value -= change[row]
                for i in range(joints):
                    value += foot_matrix[row, i] * solution[i, 1]
            wrench[row] = value
        toe = (wrench[2] - wrench[0] * lever - moments[1] * wrench[1]) / (moments[3] - moments[1])
        forces[case, 0] = wrench[1] - toe
        forces[case, 1] = toe


@njit(cache=True)
def drop_kernel(forces: np.ndarray, normal: np.ndarray, cap: float, drop: np.ndarray) -> None:
    """Each edge's drop ``max(0, f' - min(held, ahead))`` (N) below the force ``normal`` asked for last
    step, scaled down so that the two add up to at most ``cap`` times the F_z asked for."""
    total = 0.0
    for edge in range(2):
        drop[edge] = max(normal[edge] - min(forces[0, edge], forces[1, edge]), 0.0)
        total += drop[edge]
    room = cap * (normal[0] + normal[1])
    if total > room:
        scale = max(room, 0.0) / total
        drop[0] *= scale
        drop[1] *= scale


class ContactForceConstraint:
    """Bounds ``f_z >= minimum + drop`` (N) on the heel's and the toe's normal force (module docstring).

    Parameters
    ----------
    layout
        The QP's variables.
    minimum
        ``f_min`` (N).
    hold
        Raise each edge's minimum by its drop over the last step (module docstring).
    stop_joints
        Joint indices of the stop torques ``lambda`` in ``x``.
    hold_cap
        Largest share of ``F_z`` the two raised minima may add up to.
    push_lead
        ``1 / K_O + dt`` (s): how far ahead the observed push is carried at its last rate (module
        docstring); 0 without the observer.
    dt
        The control period (s), over which the remembered push changed.
    """

    name = "contact_forces"

    def __init__(
        self,
        layout: QpLayout,
        minimum: float,
        hold: bool = True,
        stop_joints: tuple[int, ...] = (),
        hold_cap: float = 0.25,
        push_lead: float = 0.0,
        dt: float = 0.001,
    ) -> None:
        self.layout = layout
        self.minimum = minimum
        self.hold = hold
        self.hold_cap = hold_cap
        self.stop_joints = list(stop_joints)
        self.constant = not hold
        self.variables = np.array([layout.force(0, 1), layout.force(1, 1)])
        self._x_columns = np.array([layout.force(0, 0), layout.force(1, 0)])
        self._stop_columns = np.arange(layout.nq, layout.nq + len(self.stop_joints))
        self.lower = np.full(2, minimum / layout.force_unit)
        self.upper = np.full(2, np.inf)
        self.drop = np.zeros(2)  # each edge's drop over the last step (N)
        self._forces = np.zeros((2, 2))  # held_forces_kernel's output
        self._change = np.zeros(layout.nq + FOOT)  # the push's change carried ahead (floating coordinates)
        self._external = np.zeros(layout.nq + FOOT)  # the observed push the last step was solved with
        self.push_steps = push_lead / dt  # the push's last change, times this, is its change ahead
        # the heel's normal force at its minimum puts the CoP at the toe, and the other way round
        self.labels = [("cop at toe", ""), ("cop at heel", "")]
        self.forget()

    def forget(self) -> None:
        """No previous solution: the next bounds are ``f_min``."""
        self._torque: np.ndarray | None = None
        self._has_external = False
        self._normal = np.zeros(2)
        self._share = 0.5
        self.drop[:] = 0.0

    def remember(self, x: np.ndarray, tau: np.ndarray, external: np.ndarray | None = None) -> None:
        """The step's solution ``x``, the torques ``tau`` (N m) sent, what the plant holds until the next
        step, and the observed push's generalised force ``external`` the step was solved with (None: none).

        Without ``hold`` nothing is kept: the bounds are constant and this runs at every control step."""
        if not self.hold:
            return
        unit = self.layout.force_unit
        tangential = x[self._x_columns]
        total = float(tangential[0] + tangential[1])
        self._share = float(tangential[0]) / total if abs(total) > 1e-12 else 0.5
        self._normal[:] = x[self.variables] * unit
        torque = np.array(tau, dtype=float)
        torque[self.stop_joints] += x[self._stop_columns]
        self._torque = torque
        self._has_external = external is not None and self.push_steps != 0.0
        if self._has_external:
            self._external[:] = external

    def held_normal_forces(self, state: StepState, push_change: np.ndarray | None = None) -> np.ndarray:
        """Heel and toe normal forces (N) of the remembered torques acting on ``state`` (module docstring),
        with the push's generalised force changed by ``push_change`` (floating coordinates; None: as observed)."""
        change = np.zeros_like(self._change) if push_change is None else np.asarray(push_change, dtype=float)
        self._held(state, change)
        return self._forces[0 if push_change is None else 1].copy()

    def _held(self, state: StepState, change: np.ndarray) -> None:
        held_forces_kernel(
            state.mass_matrix,
            state.foot_matrix,
            state.bias,
            state.foot_bias,
            state.contact_matrix[2],
            self._torque,
            self._share,
            change,
            self._forces,
        )

    def compute(self, state: StepState) -> tuple[np.ndarray, np.ndarray]:
        """``f_min`` plus each edge's drop over the last step, in units of the layout's force."""
        if self._torque is None or not self.hold:
            self.drop[:] = 0.0
        else:
            if not self._has_external:
                self._change[:] = 0.0
            else:
                np.subtract(state.external, self._external, out=self._change)
                self._change *= self.push_steps
            self._held(state, self._change)
            drop_kernel(self._forces, self._normal, self.hold_cap, self.drop)
        np.divide(self.minimum + self.drop, self.layout.force_unit, out=self.lower)
        return self.lower, self.upper
