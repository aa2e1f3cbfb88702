"""Joint position and velocity limits as bounds on the acceleration (Del Prete 2018), braking as the motor can.

A. Del Prete, "Joint position and velocity bounds in discrete-time
acceleration/torque control of robot manipulators", IEEE RA-L 3(1), 2018.
With the control period ``dt`` and the acceleration ``a`` held over it, the
next state is ``q1 = q + dt v + dt^2 a / 2``, ``v1 = v + dt a``. Per joint,
``a`` must satisfy (upper side shown; the lower side is the mirror image):

1. position: ``q1 <= q_max``  =>  ``a <= 2 (q_max - q - dt v) / dt^2``;
2. velocity: ``v1 <= v_max``  =>  ``a <= (v_max - v) / dt``;
3. viability: the joint must still be able to stop before ``q_max`` with a
   deceleration ``a_dec`` (rad/s^2), ``v1^2 <= 2 a_dec (q_max - q1)`` for
   ``v1 > 0``. Substituting ``q1, v1`` gives a quadratic in ``a`` whose larger
   root is the bound (the paper's viability constraint, Sec. IV):

       a <= ( -(2 v + a_dec dt) + sqrt(a_dec^2 dt^2 - 4 a_dec dt v + 8 a_dec (q_max - q)) ) / (2 dt).

   Outside the viable set the root asks for more than ``a_dec`` (an
   imaginary root: no acceleration is viable); the bound is then ``-D``,
   brake with what the motor has (below), never more.

Braking capacity
----------------
The paper takes ``a_dec`` constant. The motor's real capacity depends on the
state: with the torque ``|tau_i| <= e_i`` (URDF effort, N m), the other joints
held (``a_j = 0``) and velocity products neglected, joint ``i`` decelerates
toward ``q_max`` by at most

    D = (e_i + g_i(q)) / M_ii            (rad/s^2; toward q_min: (e_i - g_i(q)) / M_ii)

from ``tau_i = M_ii a_i + g_i``: ``g_i`` is the torque that holds the robot
against gravity (N m), ``M_ii`` the joint-space inertia (kg m^2), constant
while the joints beyond ``i`` are held. Gravity changes on the way to the
limit: turning joint ``i`` by ``s`` changes ``g_i`` by at most ``L_i |s|``,
and ``|g_i| <= L_i`` everywhere, with the constant

    L_i = g sum_{k beyond i} m_k r_ik                                (N m/rad)

``m_k`` the mass of body ``k`` and ``r_ik`` the lengths of the joint offsets
on the path from joint ``i`` to body ``k`` plus its CoM lever: by the
triangle inequality it bounds the distance of that CoM from the axis of
``i`` in any configuration (computed once from Pinocchio's model). From the
next position ``q + dt max(v, 0)`` the way left is
``d = q_max - q - dt max(v, 0)``, and ``s`` radians further on the torque
left for braking is at least

    c(s) = max(c0 - L_i s, e_i - L_i),     c0 = e_i + g_i(q) - L_i dt max(v, 0).

The joint stops before ``q_max`` from the speed ``v1`` if its kinetic energy
per unit inertia fits into the braking work, ``v1^2 / 2 <= W``,
``W = integral_0^d max(c(s), 0) ds / M_ii``. In closed form, with
``c0' = max(c0, e_i - L_i)``, the floor ``f = max(e_i - L_i, 0)`` and
``s_f = (c0' - f) / L_i`` where ``c`` reaches it:

    W M_ii = c0' d - L_i d^2 / 2                    if d <= s_f,
             c0' s_f - L_i s_f^2 / 2 + f (d - s_f)  otherwise,

and ``W = 0`` if ``c0' <= 0``. Rule 3 is applied with the mean capacity over
the way, ``a_dec = min(a_cap, W / d)``, and the capacity where the joint is,
``D = min(a_cap, c0' / M_ii)`` (both ``D`` at ``d <= 0``); ``a_cap`` is the
constructor's ``deceleration``, the largest deceleration assumed. ``c``
decreases along the way, so the mean over what is left never exceeds the
capacity where the joint is: braking on the bound is deliverable, and at the
next step the capacity computed from the true ``g_i(q1)`` is at least what
this step's bound predicted for ``q1``. The ``dt^2 a / 2`` of the step's
travel that ``d`` leaves out (below 0.5 mrad for ``|a| <= 1000`` rad/s^2)
is inside the position margin.

Where gravity leaves no torque to brake (``c0' <= 0``: it pushes toward the
limit with more than the effort) ``a_dec = 0`` and ``D <= 0``: the row
promises no deceleration, it only asks the joint to brake with everything
it has (``a <= -D``, an acceleration toward the limit). The stop the joint
can no longer make is not hidden: the robot must not get there, and the
rows of the states before keep it away while a stop is still possible.

Rules 1 and 2 are floored the same way: no row asks for more deceleration
than ``D``. The step's model holds the acceleration constant, the plant holds
the torque, and ``M`` and ``g`` change within the step, so a joint braking on
its bound can end a fraction of a mrad past the inset line (0.2 mrad: dipm
with its hip at 40 N m, 6.5 N s). Rule 1 alone would then ask for hundreds of
rad/s^2, to be back within one step, which no motor has and the QP could meet
only through its relaxed problem (a fallback step). Floored, the joint brakes
with what it has, and the position margin keeps it inside the URDF range.

Left out of ``D``: the observed push (in the QP's bias, but transient; the
position margin absorbs it, as it absorbs what the controller does not see)
and velocity products (Coriolis and centrifugal torques of the other joints'
rates).

``q_max`` is the URDF limit minus ``position_margin``. The rows are
*relaxable*: the relaxed problem (:mod:`tulip_qp.controllers.qp`) puts a
slack on them when they conflict with the physical constraints (CoP,
torque). Joints on a mechanical stop (``stop_joints``) have no bound on the
stop's side but the velocity rule: the stop carries the load (:mod:`.knee_stop`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from tulip_qp.model import Robot
from tulip_qp.qp.state import StepState


def viability_upper_bound(
    q: float, v: float, q_max: float, a_dec: float, dt: float, brake: float | None = None
) -> float:
    """Rule 3 (rad/s^2): the largest acceleration after which the joint can still stop before ``q_max``
    braking at ``a_dec``, and never below ``-brake``, the deceleration the motor has now (default ``a_dec``)."""
    brake = a_dec if brake is None else brake
    discriminant = a_dec * a_dec * dt * dt - 4.0 * a_dec * dt * v + 8.0 * a_dec * (q_max - q)
    if discriminant < 0.0:
        return -brake
    return max((-(2.0 * v + a_dec * dt) + math.sqrt(discriminant)) / (2.0 * dt), -brake)


def braking_capacity(
    torque: float, lipschitz: float, effort: float, inertia: float, way: float, cap: float
) -> tuple[float, float]:
    """``(a_dec, D)`` (rad/s^2): the mean deceleration over the ``way`` to the limit and the one at its start.

    Parameters
    ----------
    torque
        ``c0`` (N m): torque left for braking at the start of the way (module docstring).
    lipschitz
        ``L_i`` (N m/rad), positive: bound on the gravity torque and on its change per radian.
    effort
        ``e_i`` (N m).
    inertia
        ``M_ii`` (kg m^2).
    way
        ``d`` (rad) from the next position to the limit.
    cap
        ``a_cap`` (rad/s^2), the largest deceleration assumed.
    """
    torque = max(torque, effort - lipschitz)
    brake = min(cap, torque / inertia)
    if torque <= 0.0 or way <= 0.0:
        return max(brake, 0.0), brake
    floor = max(effort - lipschitz, 0.0)
    reach = (torque - floor) / lipschitz
    if way <= reach:
        work = torque * way - 0.5 * lipschitz * way * way
    else:
        work = torque * reach - 0.5 * lipschitz * reach * reach + floor * (way - reach)
    return min(cap, work / (inertia * way)), brake


def side_bound(
    q: float, v: float, q_max: float, v_max: float, a_dec: float, dt: float, brake: float | None = None
) -> float:
    """Upper acceleration bound (rad/s^2) of rules 1-3; the lower is ``-side_bound(-q, -v, -q_min, ...)``."""
    brake = a_dec if brake is None else brake
    position, speed = 2.0 * (q_max - q - dt * v) / (dt * dt), (v_max - v) / dt
    return max(min(position, speed, viability_upper_bound(q, v, q_max, a_dec, dt, brake)), -brake)


def acceleration_bounds(
    q: float, v: float, q_min: float, q_max: float, v_max: float, a_dec: float, dt: float
) -> tuple[float, float]:
    """(lower, upper) acceleration bounds (rad/s^2) of rules 1-3 for one joint with a constant ``a_dec``."""
    return -side_bound(-q, -v, -q_min, v_max, a_dec, dt), side_bound(q, v, q_max, v_max, a_dec, dt)


def gravity_lipschitz(robot: Robot) -> np.ndarray:
    """``L_i`` per joint (N m/rad): ``g sum_k m_k r_ik`` over the bodies beyond joint ``i`` (module docstring).

    Bounds both ``|g_i(q)|`` and ``|d g_i / d q_i|`` in every configuration, the foot's pitch included.
    """
    model = robot.model
    lipschitz = np.zeros(robot.nq)
    for joint in range(1, model.njoints):
        total = 0.0
        for body in model.subtrees[joint]:
            distance = float(np.linalg.norm(model.inertias[body].lever))
            link = body
            while link != joint:  # the joint offsets from the body's joint back to joint i
                distance += float(np.linalg.norm(model.jointPlacements[link].translation))
                link = model.parents[link]
            total += model.inertias[body].mass * distance
        lipschitz[model.joints[joint].idx_q] = robot.gravity * total
    return lipschitz


@njit(cache=True)
def bounds_kernel(
    joints: np.ndarray,
    q: np.ndarray,
    v: np.ndarray,
    gravity: np.ndarray,
    inertia: np.ndarray,
    dt: float,
    lower: np.ndarray,
    upper: np.ndarray,
) -> None:
    """:func:`braking_capacity` and :func:`side_bound` of every joint, both sides, written out.

    Compiled (numba): it runs at every control step; ``tests/test_viability.py`` checks it agrees
    with the two functions. ``joints`` holds a row ``[q_min, q_max, v_max, effort, L, cap, effort -
    L]`` per joint, ``q_min = -inf`` for a joint with a mechanical stop (the velocity rule only).
    """
    for i in range(len(q)):
        q_min, v_max, effort, lipschitz, cap, least = (
            joints[i, 0],
            joints[i, 2],
            joints[i, 3],
            joints[i, 4],
            joints[i, 5],
            joints[i, 6],
        )
        for side in (1.0, -1.0):
            position, rate, weight, q_max = q[i], v[i], gravity[i], joints[i, 1]
            if side < 0.0:
                if q_min == -math.inf:
                    lower[i] = -(v_max + rate) / dt
                    break
                # the lower side as the upper of the mirror image
                position, rate, weight, q_max = -position, -rate, -weight, -q_min
            ahead = dt * rate if rate > 0.0 else 0.0
            way = q_max - position - ahead
            torque = max(effort + weight - lipschitz * ahead, least)
            brake = min(torque / inertia[i], cap)
            if torque <= 0.0 or way <= 0.0:
                a_dec = max(brake, 0.0)
            else:
                floor = max(least, 0.0)
                reach = (torque - floor) / lipschitz
                if way <= reach:
                    work = torque * way - 0.5 * lipschitz * way * way
                else:
                    work = torque * reach - 0.5 * lipschitz * reach * reach + floor * (way - reach)
                a_dec = min(work / (inertia[i] * way), cap)
            bound = min(2.0 * (q_max - position - dt * rate) / (dt * dt), (v_max - rate) / dt)
            discriminant = a_dec * (a_dec * dt * dt - 4.0 * dt * rate + 8.0 * (q_max - position))
            viable = -brake
            if discriminant >= 0.0:
                viable = max(viable, (math.sqrt(discriminant) - 2.0 * rate - a_dec * dt) / (2.0 * dt))
            bound = max(min(bound, viable), -brake)
            if side > 0.0:
                upper[i] = bound
            else:
                lower[i] = -bound


class JointLimitConstraint:
    """Position, velocity and viability bounds on each joint's acceleration (module docstring).

    Parameters
    ----------
    robot
        The robot (URDF ranges, velocity and effort limits, masses).
    dt
        Control period (s).
    deceleration
        ``a_cap`` (rad/s^2), the largest deceleration assumed, a scalar or one value per joint.
    position_margin
        Inset of the URDF range (rad).
    stop_joints
        Indices of joints whose lower limit is a mechanical stop (no lower bound but the velocity rule).
    """

    name = "joint_limits"

    def __init__(
        self,
        robot: Robot,
        dt: float = 1e-3,
        deceleration: float | np.ndarray = 40.0,
        position_margin: float = 0.02,
        stop_joints: tuple[int, ...] = (),
    ) -> None:
        self.robot = robot
        self.dt = dt
        self.deceleration = np.broadcast_to(np.asarray(deceleration, dtype=float), (robot.nq,)).copy()
        self.position_margin = position_margin
        self.stop_joints = tuple(stop_joints)
        # a joint with nothing heavy beyond it has L = 0; a tiny positive L keeps the closed form finite
        self.lipschitz = np.maximum(gravity_lipschitz(robot), 1e-9)
        # per joint, the constants of one step: [q_min, q_max, v_max, effort, L, cap, effort - L]
        self._joints = np.array(
            [
                (
                    -math.inf if i in self.stop_joints else float(robot.lower[i]) + position_margin,
                    float(robot.upper[i]) - position_margin,
                    float(robot.velocity_limit[i]),
                    float(robot.effort_limit[i]),
                    float(self.lipschitz[i]),
                    float(self.deceleration[i]),
                    float(robot.effort_limit[i] - self.lipschitz[i]),
                )
                for i in range(robot.nq)
            ]
        ).reshape(robot.nq, 7)
        self._inertia = np.zeros(robot.nq)
        self._base = robot.base_dofs  # the state's gravity torques are the floating model's: foot first
        self._lower, self._upper = np.zeros(robot.nq), np.zeros(robot.nq)
        self.variables = np.arange(robot.nq)  # the accelerations lead x
        self.labels = [(f"{name} range lower", f"{name} range upper") for name in robot.joint_names]

    def bounds(self, state: StepState) -> tuple[np.ndarray, np.ndarray]:
        """Per-joint (lower, upper) acceleration bounds (rad/s^2) from the state's q, v, ``M_jj`` and gravity.

        Returns this constraint's two arrays, overwritten at every call.
        """
        mass = state.mass_matrix
        for i in range(len(self._inertia)):
            self._inertia[i] = mass[i, i]
        bounds_kernel(
            self._joints,
            state.q,
            state.v,
            state.gravity_torque[self._base :],
            self._inertia,
            self.dt,
            self._lower,
            self._upper,
        )
        return self._lower, self._upper

    def compute(self, state: StepState) -> tuple[np.ndarray, np.ndarray]:
        """Bounds on every joint's acceleration; none for a joint resting on its stop (the stop's rows
        hold it, :mod:`.knee_stop`). Relaxable: the relaxed problem puts a slack on them."""
        lower, upper = self.bounds(state)
        for index, joint in enumerate(self.stop_joints):
            if state.on_stop[index]:
                lower[joint], upper[joint] = -math.inf, math.inf
        return lower, upper
