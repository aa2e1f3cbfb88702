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

from tulip_qp.qp.problem import QpLayout
from tulip_qp.qp.state import FOOT, StepState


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
        self.push_steps = push_lead / dt  # the push's last change, times this, is its change ahead
        # the heel's normal force at its minimum puts the CoP at the toe, and the other way round
        self.labels = [("cop at toe", ""), ("cop at heel", "")]
        self.forget()

    def forget(self) -> None:
        """No previous solution: the next bounds are ``f_min``."""
        self._torque: np.ndarray | None = None
        self._external: np.ndarray | None = None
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
        self._external = None if external is None or self.push_steps == 0.0 else np.array(external, dtype=float)

    def held_normal_forces(self, state: StepState, push_change: np.ndarray | None = None) -> np.ndarray:
        """Heel and toe normal forces (N) of the remembered torques acting on ``state`` (module docstring),
        with the push's generalised force changed by ``push_change`` (floating coordinates; None: as observed)."""
        bias, foot_bias = state.bias, state.foot_bias
        if push_change is not None:
            bias, foot_bias = bias - push_change[FOOT:], foot_bias - push_change[:FOOT]
        acceleration = np.linalg.solve(state.mass_matrix, self._torque - bias)
        force_x, force_z, moment = state.foot_matrix @ acceleration + foot_bias
        heel_mx, heel_mz, toe_mx, toe_mz = state.contact_matrix[2].tolist()
        moment -= force_x * (self._share * heel_mx + (1.0 - self._share) * toe_mx)
        toe = (moment - heel_mz * force_z) / (toe_mz - heel_mz)
        return np.array([force_z - toe, toe])

    def compute(self, state: StepState) -> tuple[np.ndarray, np.ndarray]:
        """``f_min`` plus each edge's drop over the last step, in units of the layout's force."""
        if self._torque is None or not self.hold:
            self.drop[:] = 0.0
        else:
            held = self.held_normal_forces(state)
            if self._external is not None:
                ahead = self.held_normal_forces(state, self.push_steps * (state.external - self._external))
                np.minimum(held, ahead, out=held)
            np.maximum(self._normal - held, 0.0, out=self.drop)
            room = self.hold_cap * float(self._normal.sum())
            total = float(self.drop.sum())
            if total > room:
                self.drop *= max(room, 0.0) / total
        np.divide(self.minimum + self.drop, self.layout.force_unit, out=self.lower)
        return self.lower, self.upper
