"""The nonlinear models IPM and IPFM (section 5-2): runs of a push, and the largest push each recovers.

Equations of motion of the nonlinear models (theta: rod angle from the vertical,
positive forward so that x_G = l sin(theta), z_G = l cos(theta); phi: absolute
flywheel angle; F: horizontal push at the CoM)::

    m l^2 theta'' = m g l sin(theta) - tau_a + tau_f + F l cos(theta)
    I_Gy phi''    = -tau_f

Linearised, the first is eq. 5-11b, xddot_G = omega_0^2 x_G - tau_a / (m z_Gc) +
tau_f / (m z_Gc): a positive tau_f accelerates the CoM forward (the reaction of
the flywheel on the rod). Both are integrated with fixed-step RK4 (1 ms). The
controls (tau_a and tau_f) are sampled at the start of each step and held for the
step (a 1 kHz controller, like :mod:`tulip_qp.simulation`); the push force is
evaluated inside the RK4 stages. The ICP used by the controllers is the
LIPM's, x_G + xdot_G / omega_0 with omega_0 = sqrt(g / l), as in the thesis.

Recovery criterion (:func:`simulate` and friends): a run *falls* as soon as
|theta| >= ``fall_angle`` (0.5 rad by default: the CoM is then 0.34 m ahead of
the ankle for l = 0.7 m, where gravity's moment is over twice the largest ankle
torque m g l_f, so no state there can be recovered); it *recovers* if at the end
of the horizon (push end + ``settle_time``, 3 s by default) the ICP lies within
1 mm of x_ICP_des, the CoM speed is below 1 cm/s and the flywheel is at rest. A
run that does neither (it sits on a foot edge) counts as not recovered.

The push is a horizontal Gaussian force at the CoM (:class:`tulip_qp.push.GaussianPush`,
thesis eq. 4-3, centre 0.1 s), from rest with the CoM above x_ICP_des, as in the
thesis's figures 5-4 and 5-10.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from tulip_qp.push import DEFAULT_CENTRE, DEFAULT_SIGMA, GaussianPush
from tulip_qp.simple_models.params import SimpleModelParams
from tulip_qp.validation import check_choice, check_number

STEP = 1e-3
FALL_ANGLE = 0.5
SETTLE_TIME = 3.0
SETTLED_ICP = 1e-3
SETTLED_SPEED = 1e-2
MODELS = ("ipm", "ipfm")

_IDLE, _ACCELERATE, _DECELERATE = 0, 1, 2


#: Arrays of a simulated simple-model trajectory (one per step).
TRAJECTORY_FIELDS = (
    "t",
    "com_x",
    "com_velocity_x",
    "icp",
    "cop",
    "flywheel_angle",
    "flywheel_velocity",
    "flywheel_torque",
    "ankle_torque",
    "push_force",
)


@dataclass
class SimpleTrajectory:
    """One simulated IPM/IPFM run, sampled at the start of every 1 ms step (arrays of length n).

    Attributes
    ----------
    t : ndarray
        Time (s).
    com_x, com_velocity_x : ndarray
        CoM position (m) and velocity (m/s) along x.
    icp, cop : ndarray
        LIPM ICP (m) and CoP tau_a / (m g) (m).
    flywheel_angle, flywheel_velocity : ndarray
        Absolute flywheel angle phi (rad) and rate (rad/s); zero for the IPM.
    flywheel_torque, ankle_torque, push_force : ndarray
        tau_f (N m), tau_a (N m) and the push force (N) held over each step.
    recovered : bool
        Outcome under the criterion of the module docstring.
    reason : str
        ``"recovered"``, ``"fell"`` or ``"not settled"``.
    model : str
        ``"ipm"`` or ``"ipfm"``.
    """

    t: np.ndarray
    com_x: np.ndarray
    com_velocity_x: np.ndarray
    icp: np.ndarray
    cop: np.ndarray
    flywheel_angle: np.ndarray
    flywheel_velocity: np.ndarray
    flywheel_torque: np.ndarray
    ankle_torque: np.ndarray
    push_force: np.ndarray
    recovered: bool
    reason: str
    model: str


@njit(cache=True)
def _flywheel_torque(state, icp, phi, heel_x, toe_x, icp_desired, theta_max, inertia, tau_max, step):
    """Bang-bang flywheel torque of section 5-2-2 (eq. 5-13) of one run; advances its switch by one step.

    Idle until the ICP leaves the foot; then full torque tau_max pushing the
    CoM back towards the foot (tau_f = -tau_max beyond the toe, +tau_max behind
    the heel) until the ICP is back at x_ICP_des (the thesis's "far enough inside
    the foot") or the one-way time allowed by the angle budget is used up;
    then reverse torque for as many steps as the torque was applied, then zero
    (idle again). The allowed one-way time is sqrt(I_Gy (theta_max - s phi) /
    tau_max) for a flywheel at rest at phi turning in direction s, rounded down
    to whole steps, so that the flywheel stops at |phi| <= theta_max (T_max of
    eq. 5-17 for the first bang-bang from phi = 0).

    ``state`` holds [phase, sign, allowed steps, steps counted] (phase: _IDLE, _ACCELERATE, _DECELERATE).
    Returns tau_f (N m).
    """
    if state[0] == _IDLE and (icp > toe_x or icp < heel_x):
        sign = -1.0 if icp > toe_x else 1.0
        budget = max(theta_max + sign * phi, 0.0)  # phi turns by -sign
        allowed = math.floor(math.sqrt(inertia * budget / tau_max) / step + 1e-9)
        if allowed >= 1:
            state[0], state[1], state[2], state[3] = _ACCELERATE, sign, allowed, 0.0
    if state[0] == _ACCELERATE:
        back = icp <= icp_desired if state[1] < 0 else icp >= icp_desired
        if state[3] >= state[2] or back:
            state[0] = _DECELERATE
    if state[0] == _DECELERATE and state[3] <= 0:
        state[0] = _IDLE
    if state[0] == _ACCELERATE:
        state[3] += 1.0
        return tau_max * state[1]
    if state[0] == _DECELERATE:
        state[3] -= 1.0
        return -tau_max * state[1]
    return 0.0


@njit(cache=True)
def _accelerations(theta, tau_a, tau_f, force, mass, gravity, length):
    """theta'' (rad/s^2) of the rod; see module docstring."""
    return (mass * gravity * length * math.sin(theta) - tau_a + tau_f + force * length * math.cos(theta)) / (
        mass * length**2
    )


@njit(cache=True)
def _run_batch(theta, dtheta, peak, push, params, flywheel, n_steps, step, fall_angle, record):
    """The batch's runs, stepped together until every one has fallen or settled (after the push).

    ``push`` is (centre, sigma, end time) of the unit Gaussian (s); ``params`` is (m, g, l, omega_0,
    K_p,ICP, x_ICP_des, l_r, l_f, I_Gy, theta_max, tau_max). Writes the trajectories into ``record``
    (fields x steps x runs, or 0 steps) and returns (fell, settled, max |phi|, last step).
    """
    mass, gravity, length, omega0, icp_gain, icp_desired, heel_x, toe_x, inertia, theta_max, tau_max = params
    centre, sigma, end_push = push
    size = theta.size
    phi, dphi = np.zeros(size), np.zeros(size)
    tau_a, tau_f = np.zeros(size), np.zeros(size)
    fell = np.zeros(size, dtype=np.bool_)
    settled = np.zeros(size, dtype=np.bool_)
    max_phi = np.zeros(size)
    switches = np.zeros((size, 4))
    recording = record.shape[1] > 0
    last = 0
    for k in range(n_steps + 1):
        t = k * step
        last = k
        done = True
        unit_force = math.exp(-((t - centre) ** 2) / (2.0 * sigma**2))
        for j in range(size):
            x, xd = length * math.sin(theta[j]), length * math.cos(theta[j]) * dtheta[j]
            icp = x + xd / omega0
            fell[j] = fell[j] or abs(theta[j]) >= fall_angle
            cop = icp - icp_gain * (icp_desired - icp)  # ICP law, eqs. 5-8 to 5-10
            tau_a[j] = mass * gravity * min(max(cop, heel_x), toe_x)
            idle = True
            if flywheel:
                tau_f[j] = _flywheel_torque(
                    switches[j], icp, phi[j], heel_x, toe_x, icp_desired, theta_max, inertia, tau_max, step
                )
                idle = switches[j, 0] == _IDLE
            settled[j] = (
                not fell[j]
                and abs(icp - icp_desired) < SETTLED_ICP
                and abs(xd) < SETTLED_SPEED
                and idle
                and abs(dphi[j]) < 1e-9
            )
            done = done and (fell[j] or settled[j])
            if recording:
                for field, value in enumerate(
                    (t, x, xd, icp, tau_a[j] / (mass * gravity), phi[j], dphi[j], tau_f[j], tau_a[j])
                ):
                    record[field, k, j] = value
                record[9, k, j] = peak[j] * unit_force
        if k == n_steps or (t > end_push and not recording and done):
            break
        forces = [math.exp(-((t + c * step - centre) ** 2) / (2.0 * sigma**2)) for c in (0.0, 0.5, 1.0)]
        for j in range(size):
            th, dth, ta, tf = theta[j], dtheta[j], tau_a[j], tau_f[j]
            k1v = _accelerations(th, ta, tf, peak[j] * forces[0], mass, gravity, length)
            k1x = dth
            k2x = dth + 0.5 * step * k1v
            k2v = _accelerations(th + 0.5 * step * k1x, ta, tf, peak[j] * forces[1], mass, gravity, length)
            k3x = dth + 0.5 * step * k2v
            k3v = _accelerations(th + 0.5 * step * k2x, ta, tf, peak[j] * forces[1], mass, gravity, length)
            k4x = dth + step * k3v
            k4v = _accelerations(th + step * k3x, ta, tf, peak[j] * forces[2], mass, gravity, length)
            theta[j] = th + step / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x)
            dtheta[j] = dth + step / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
            ddphi = -tf / inertia  # constant over the step: RK4 is exact here
            phi[j] = phi[j] + step * dphi[j] + 0.5 * step**2 * ddphi
            dphi[j] = dphi[j] + step * ddphi
            max_phi[j] = max(max_phi[j], abs(phi[j]))
            if fell[j]:  # frozen runs that fell: keep them from overflowing
                theta[j] = math.copysign(fall_angle, theta[j]) if theta[j] != 0.0 else 0.0
                dtheta[j] = 0.0
    return fell, settled, max_phi, last


def _check_positive(**values: tuple[float, str]) -> None:
    """Raise ``ValueError`` naming the first of ``name=(value, unit)`` that is not finite and > 0."""
    for name, (value, unit) in values.items():
        check_number("simple model", name, value, 0, strict_minimum=True, unit=unit)


def simulate_batch(
    params: SimpleModelParams,
    model: str,
    com_x0,
    com_velocity0=0.0,
    impulse=0.0,
    sigma: float = DEFAULT_SIGMA,
    centre: float = DEFAULT_CENTRE,
    settle_time: float = SETTLE_TIME,
    step: float = STEP,
    fall_angle: float = FALL_ANGLE,
    record: bool = False,
):
    """Simulate a batch of IPM or IPFM runs at once (vectorised RK4).

    Parameters
    ----------
    params : SimpleModelParams
    model : str
        ``"ipm"`` or ``"ipfm"``.
    com_x0, com_velocity0 : float or array_like
        Initial CoM position (m) and velocity (m/s) along x (broadcast together with ``impulse``).
    impulse : float or array_like
        Signed impulse (N s) of the horizontal Gaussian push at the CoM (0: no push).
    sigma, centre : float
        Gaussian width and centre (s).
    settle_time : float
        Horizon after the push end c + 3 sigma (s).
    step : float
        RK4 step (s).
    fall_angle : float
        |theta| (rad) at which a run has fallen.
    record : bool
        Keep the trajectories (n_steps x batch arrays) in the returned dict.

    Returns
    -------
    dict
        ``recovered``, ``fell`` (bool arrays), ``max_flywheel_angle`` (rad), and with
        ``record`` the keys of :class:`SimpleTrajectory` as (n_steps, batch) arrays.
    """
    check_choice("simple model", "model", model, MODELS)
    _check_positive(
        sigma=(sigma, "s"), settle_time=(settle_time, "s"), step=(step, "s"), fall_angle=(fall_angle, "rad")
    )
    check_number("simple model", "centre", centre, why="s")
    p = params
    x0, xd0, impulse = np.broadcast_arrays(
        *(np.atleast_1d(np.asarray(a, dtype=float)) for a in (com_x0, com_velocity0, impulse))
    )
    size = x0.size
    length = p.com_height
    theta = np.arcsin(np.clip(x0 / length, -1.0, 1.0)).astype(float)
    dtheta = xd0 / (length * np.cos(theta))
    peak = impulse / (sigma * math.sqrt(2.0 * math.pi))
    end_push = GaussianPush(peak=1.0, centre=centre, sigma=sigma).end_time if np.any(impulse != 0.0) else 0.0
    n_steps = int(round((end_push + settle_time) / step))
    record_steps = n_steps + 1 if record else 0
    trajectories = np.zeros((len(TRAJECTORY_FIELDS), record_steps, size))
    constants = (p.mass, p.gravity, length, p.omega, p.icp_gain, p.icp_desired, p.heel_x, p.toe_x)
    constants += (p.flywheel_inertia, p.theta_max, p.tau_max)
    fell, settled, max_phi, last = _run_batch(
        theta,
        dtheta,
        peak,
        (centre, sigma, end_push),
        constants,
        model == "ipfm",
        n_steps,
        step,
        fall_angle,
        trajectories,
    )
    result = {"recovered": settled & ~fell, "fell": fell, "max_flywheel_angle": max_phi}
    if record:
        result.update(dict(zip(TRAJECTORY_FIELDS, trajectories[:, : last + 1], strict=True)))
    return result


def simulate(
    params: SimpleModelParams,
    model: str = "ipm",
    com_x0: float | None = None,
    com_velocity0: float = 0.0,
    push: GaussianPush | None = None,
    settle_time: float = SETTLE_TIME,
    step: float = STEP,
) -> SimpleTrajectory:
    """One IPM/IPFM run from an initial CoM state and/or a push at the CoM.

    Parameters
    ----------
    params : SimpleModelParams
    model : str
        ``"ipm"`` (ankle strategy) or ``"ipfm"`` (hip-ankle strategy, bang-bang flywheel).
    com_x0 : float, optional
        Initial CoM position (m); default above the desired ICP.
    com_velocity0 : float
        Initial CoM velocity (m/s).
    push : GaussianPush, optional
        Horizontal push at the CoM (its ``frame`` and ``model`` fields are ignored: it acts at the point mass).
    settle_time, step : float
        Horizon after the push (s) and RK4 step (s).
    """
    com_x0 = params.icp_desired if com_x0 is None else com_x0
    impulse = push.direction * push.impulse if push is not None else 0.0
    sigma = push.sigma if push is not None else DEFAULT_SIGMA
    centre = push.centre if push is not None else DEFAULT_CENTRE
    out = simulate_batch(params, model, com_x0, com_velocity0, impulse, sigma, centre, settle_time, step, record=True)
    fell = bool(out["fell"][0])
    recovered = bool(out["recovered"][0])
    reason = "recovered" if recovered else ("fell" if fell else "not settled")
    fields = {key: out[key][:, 0] for key in TRAJECTORY_FIELDS}
    return SimpleTrajectory(**fields, recovered=recovered, reason=reason, model=model)


def largest_impulse(
    params: SimpleModelParams,
    model: str,
    sigma: float = DEFAULT_SIGMA,
    resolution: float = 0.01,
    scan_step: float = 0.25,
    upper: float = 40.0,
) -> float:
    """Largest forward push impulse (N s) at the CoM that the model recovers from, to ``resolution``.

    Two vectorised batches: a scan 0, scan_step, ... finds the first failure; then every point a
    bisection between the last success and it could visit (2^k - 1 points, k halvings to reach
    ``resolution``) runs in one batch, and the point below the first failure among them (a
    recovered impulse) is returned: a bisection's answer where the outcome is monotonic, the
    lowest edge where it is not. One batch costs about what one run costs (the time goes into
    numpy's per-step overhead), so this replaces k serial runs.
    """
    _check_positive(
        sigma=(sigma, "s"), resolution=(resolution, "N s"), scan_step=(scan_step, "N s"), upper=(upper, "N s")
    )
    scan = np.arange(scan_step, upper + scan_step, scan_step)
    recovered = simulate_batch(params, model, params.icp_desired, 0.0, scan, sigma)["recovered"]
    failed = np.flatnonzero(~recovered)
    if failed.size == 0:
        raise ValueError(f"{model}: every impulse up to {upper} N s was recovered")
    high = float(scan[failed[0]])
    low = float(scan[failed[0] - 1]) if failed[0] > 0 else 0.0
    halvings = max(0, math.ceil(math.log2((high - low) / resolution)))
    if halvings == 0:
        return low
    grid = low + (high - low) * np.arange(1, 2**halvings) / 2**halvings
    failed = np.flatnonzero(~simulate_batch(params, model, params.icp_desired, 0.0, grid, sigma)["recovered"])
    if failed.size == 0:
        return float(grid[-1])
    return float(grid[failed[0] - 1]) if failed[0] > 0 else low


def largest_impulse_ipm(params: SimpleModelParams, sigma: float = DEFAULT_SIGMA) -> float:
    """Largest forward push (N s) the IPM with ICP control recovers from (Table 5-5, ankle strategy)."""
    return largest_impulse(params, "ipm", sigma)


def largest_impulse_ipfm(params: SimpleModelParams, sigma: float = DEFAULT_SIGMA) -> float:
    """Largest forward push (N s) the IPFM with bang-bang flywheel recovers from (Table 5-5, hip-ankle)."""
    return largest_impulse(params, "ipfm", sigma)
