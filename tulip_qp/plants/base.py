"""What a plant is: one engine's physics of the robot and its foot, stepped by the run loop.

The run loop (:class:`tulip_qp.simulation.Simulator`) is the same for every
engine and contact mode: it reads the state a plant reports, asks the
controller for torques, clips them to the URDF effort, hands them to
:meth:`Plant.step` for one control period (zero-order hold), logs what the
plant measured and applies the fall criterion.

Frames and units: world frame x forward, z up, SI units. The ground is the
plane ``z = robot.sole_z``; at the nominal foot pose ``[x, z, pitch] = 0``
the foot frame coincides with the world frame, so in fixed-foot mode world =
foot frame as before. Wrenches ``[F_x, F_z, M_y]`` are the ground's action on
the foot, ``M_y`` about +y at the world origin. Contact forces are
``[f_x_heel, f_z_heel, f_x_toe, f_z_toe]`` (N, world axes) at the sole's
heel and toe edges.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numba import njit

from tulip_qp.capture import cop_from_wrench, cop_moment
from tulip_qp.model import Robot
from tulip_qp.push import GaussianPush


@dataclass
class StepReport:
    """What the plant measured at the start of a control step, with the torques it applied.

    Attributes
    ----------
    tau_applied : ndarray
        Joint torques applied over the step (N m): the command, except where the fixed-foot
        plant had to saturate the ankle to keep the CoP in the foot.
    wrench : ndarray
        Ground wrench ``[F_x, F_z, M_y]`` on the foot (N, N m; about the world origin).
    contact_forces : ndarray
        ``[f_x_heel, f_z_heel, f_x_toe, f_z_toe]`` (N). The fixed foot reports the static
        two-point split of ``wrench`` (normal forces from the CoP, tangential in proportion).
    ankle_saturated : bool
        The fixed-foot plant saturated the ankle torque (always False for a free foot).
    cop_excess : float
        Fixed foot: how far (m) the CoP of the ground wrench at the end of a substep, the torques
        held, lay beyond a sole edge (largest over the step's substeps; 0 inside; the sole's length
        where F_z <= 0 there). The plant limits
        the CoP at each substep's start; this is what the state did before its next limit.
    edge_force_min : ndarray or None
        Free foot: the least normal force (N) of heel and toe over the step's substeps (None: the
        step's start is all the plant reports, ``contact_forces``).
    """

    tau_applied: np.ndarray
    wrench: np.ndarray
    contact_forces: np.ndarray
    ankle_saturated: bool = False
    cop_excess: float = 0.0
    edge_force_min: np.ndarray | None = None


class Plant(Protocol):
    """One engine's robot: holds its state, steps it one control period at a time."""

    robot: Robot
    free_foot: bool  # True in foot-contact mode

    def reset(self, q: np.ndarray, v: np.ndarray, push: GaussianPush) -> None:
        """Start a run at joint state (q, v); a free foot starts flat at its static equilibrium."""

    def joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint positions (rad) and velocities (rad/s) now."""

    def foot_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Foot pose ``[x, z, pitch]`` (m, m, rad about +y) and its rates; zeros for a fixed foot."""

    def step(self, tau: np.ndarray, t: float) -> StepReport:
        """Advance from time t by one control period with joint torques ``tau`` (N m) held."""


def two_point_split(wrench: np.ndarray, heel_x: float, toe_x: float, sole_z: float) -> np.ndarray:
    """Heel and toe forces ``[f_x_h, f_z_h, f_x_t, f_z_t]`` that make ``wrench`` (flat foot at the origin).

    Normal forces from the CoP (``f_z_h + f_z_t = F_z``, moments about the CoP balance);
    the tangential force is shared in proportion to the normal forces (equal friction use).
    A CoP outside the foot gives a negative normal force: the flat-foot assumption fails there.
    """
    force_x, force_z, _ = wrench
    moment_at_sole = cop_moment(wrench, sole_z)  # = sum x_i f_z_i
    length = toe_x - heel_x
    toe_z = (moment_at_sole - heel_x * force_z) / length
    heel_z = force_z - toe_z
    share = heel_z / force_z if force_z != 0.0 else 0.5
    return np.array([share * force_x, heel_z, (1.0 - share) * force_x, toe_z])


@njit(cache=True)
def rk4_stage(q: np.ndarray, v: np.ndarray, rate: np.ndarray, acceleration: np.ndarray, c: float):
    """One RK4 stage's state and q-derivative: ``(q + c rate, v + c acceleration)``.

    ``rate`` and ``acceleration`` are the previous stage's derivatives of q and v. Compiled: the
    operations of the numpy expressions it replaces, in their order (the same bits)."""
    stage_q, stage_v = np.empty_like(q), np.empty_like(v)
    for i in range(len(q)):
        stage_q[i] = q[i] + c * rate[i]
        stage_v[i] = v[i] + c * acceleration[i]
    return stage_q, stage_v


@njit(cache=True)
def rk4_combine(q, v, k1q, k2q, k3q, k4q, k1v, k2v, k3v, k4v, h: float):
    """The RK4 update ``x + h/6 (k1 + 2 k2 + 2 k3 + k4)`` of q and v, in the numpy expression's order."""
    new_q, new_v = np.empty_like(q), np.empty_like(v)
    sixth = h / 6.0
    for i in range(len(q)):
        new_q[i] = q[i] + sixth * (((k1q[i] + 2.0 * k2q[i]) + 2.0 * k3q[i]) + k4q[i])
        new_v[i] = v[i] + sixth * (((k1v[i] + 2.0 * k2v[i]) + 2.0 * k3v[i]) + k4v[i])
    return new_q, new_v


def rk4_step(
    acceleration: Callable[[np.ndarray, np.ndarray, np.ndarray, float], np.ndarray],
    q: np.ndarray,
    v: np.ndarray,
    tau: np.ndarray,
    t: float,
    h: float,
    first: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """One classical Runge-Kutta step of length h of ``qdot = v, vdot = acceleration(q, v, tau, t)``.

    ``tau`` is held over the step (zero-order hold); q must be Euclidean (true of every planar chain
    here). ``first``: ``acceleration(q, v, tau, t)`` if the caller has it already. The stages'
    arithmetic is compiled (:func:`rk4_stage`, :func:`rk4_combine`): in numpy it cost twice the
    three ABA passes between them.
    """
    half = 0.5 * h
    k1v = acceleration(q, v, tau, t) if first is None else first
    q2, k2q = rk4_stage(q, v, v, k1v, half)
    k2v = acceleration(q2, k2q, tau, t + half)
    q3, k3q = rk4_stage(q, v, k2q, k2v, half)
    k3v = acceleration(q3, k3q, tau, t + half)
    q4, k4q = rk4_stage(q, v, k3q, k3v, h)
    k4v = acceleration(q4, k4q, tau, t + h)
    return rk4_combine(q, v, v, k2q, k3q, k4q, k1v, k2v, k3v, k4v, h)


def cop_limited(
    robot: Robot, cop_limit: str, tau: np.ndarray, wrench_of: Callable[[np.ndarray], np.ndarray]
) -> tuple[np.ndarray, np.ndarray, bool]:
    """Saturate the ankle torque so a flat fixed foot can transmit it; return (tau, wrench, saturated).

    ``wrench_of(tau)`` is the ground wrench [F_x, F_z, M_y] (N, N m, about the world origin) that the
    torques produce at the current state. ``"true-fz"``: keep heel_x <= x_CoP <= toe_x with
    x_CoP = (sole_z F_x - M_y) / F_z. The wrench is affine in the ankle torque tau_a, so the margins
    toe_x F_z - x_CoP F_z and x_CoP F_z - heel_x F_z are affine in it too and each gives one exact
    bound. ``"thesis-mg"``: clip tau_a to [m g heel_x, m g toe_x], the thesis's eq. (7-2).
    """
    if cop_limit == "thesis-mg":
        weight = robot.mass_above_ankle * robot.gravity
        limited = tau.copy()
        limited[robot.ankle] = float(np.clip(tau[robot.ankle], weight * robot.heel_x, weight * robot.toe_x))
        return limited, wrench_of(limited), bool(limited[robot.ankle] != tau[robot.ankle])
    wrench = wrench_of(tau)
    cop = cop_from_wrench(wrench, robot.sole_z)
    if wrench[1] > 0.0 and robot.heel_x <= cop <= robot.toe_x:
        return tau, wrench, False
    probe = tau.copy()
    probe[robot.ankle] += 1.0
    slope = wrench_of(probe) - wrench  # d wrench / d tau_a

    def margins(w: np.ndarray) -> np.ndarray:
        moment = cop_moment(w, robot.sole_z)  # = x_CoP F_z
        return np.array([robot.toe_x * w[1] - moment, moment - robot.heel_x * w[1]])

    ankle = tau[robot.ankle]
    low, high = -np.inf, np.inf
    for value, rate in zip(margins(wrench), margins(wrench + slope) - margins(wrench), strict=True):
        if abs(rate) < 1e-12:
            continue
        bound = ankle - value / rate
        if rate > 0:
            low = max(low, bound)
        else:
            high = min(high, bound)
    if low > high:  # no ankle torque keeps the CoP in the foot: leave it, the fall criterion decides
        return tau, wrench, True
    limited = tau.copy()
    limited[robot.ankle] = min(max(float(ankle), low), high)
    return limited, wrench + slope * (limited[robot.ankle] - ankle), True


#: A substep's end is checked (``fixed_foot_step``'s ``end_wrench``) where its start's CoP lies within this
#: distance (m) of a sole edge: within a substep the CoP moves by far less (``tests/test_simulation.py``
#: checks every end against this gate on hard pushes), and the check costs a wrench, a fifth of a step.
EDGE_GATE = 0.01


def fixed_foot_step(
    robot: Robot,
    config,
    t: float,
    limit: Callable[[float], tuple[np.ndarray, np.ndarray, bool]],
    advance: Callable[[np.ndarray, float, float], None],
    end_wrench: Callable[[np.ndarray, float], np.ndarray] | None = None,
    gate: float | None = None,
) -> StepReport:
    """One control step of a fixed-foot plant, the same in every engine.

    Each of ``config.substeps`` substeps saturates the ankle at its start (``limit(time)`` returns
    the CoP-limited torques, the wrench and whether it saturated, :func:`cop_limited`) and then
    advances the engine by h with those torques (``advance(tau, time, h)``). Reports the first
    substep's wrench and applied torques, whether any substep saturated and, with ``end_wrench(tau,
    time)`` (the wrench of the state after the substep), how far its CoP passed a sole edge, for the
    substeps that start with the CoP within ``gate`` (m; default :data:`EDGE_GATE`) of an edge.
    """
    gate = EDGE_GATE if gate is None else gate
    h = config.dt / config.substeps
    report = None
    for substep in range(config.substeps):
        time = t + substep * h
        applied, wrench, saturated = limit(time)
        if report is None:
            split = two_point_split(wrench, robot.heel_x, robot.toe_x, robot.sole_z)
            report = StepReport(applied, wrench, split, saturated)
        report.ankle_saturated |= saturated
        start_cop = cop_from_wrench(wrench, robot.sole_z) if wrench[1] > 0.0 else robot.toe_x
        near = min(robot.toe_x - start_cop, start_cop - robot.heel_x) <= gate
        advance(applied, time, h)
        if end_wrench is not None and near:
            after = end_wrench(applied, time + h)
            if after[1] > 0.0:
                cop = cop_from_wrench(after, robot.sole_z)
                excess = max(cop - robot.toe_x, robot.heel_x - cop, 0.0)
            else:  # the foot would lift: the CoP is nowhere on it, counted as the sole's length
                excess = robot.toe_x - robot.heel_x
            report.cop_excess = max(report.cop_excess, excess)
    return report
