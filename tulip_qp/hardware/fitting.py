"""Tools that fit the hardware models to the thesis's measurements (used by examples/ and tests).

The models themselves are in :mod:`tulip_qp.hardware.actuators` and :mod:`tulip_qp.hardware.rod`;
these functions measure a model as the thesis measured the robot, so that its parameters can be
fitted to the thesis's figures:

- :func:`describing_function_magnitude`, :func:`bandwidth`, :func:`step_response` and
  :func:`rise_time`: the series-elastic actuator's locked-joint torque bandwidth and step rise time
  (thesis section 2-2-2, 10-1-2; ``python examples/sea_fit.py`` fits :class:`SeaParameters` with them);
- :func:`fit_cable_length`: the disturbance rod's cable length from Table 8-1's impulses
  (``python examples/fit_rod_cable.py``).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import numpy as np

from tulip_qp.hardware.actuators import SeaParameters, SeriesElasticActuators
from tulip_qp.thesis import TABLE_8_1

HALF_POWER = 1.0 / math.sqrt(2.0)  # -3 dB


def describing_function_magnitude(
    parameters: SeaParameters, amplitude: float, frequency: float, effort: float = 24.0, dt: float = 1e-4
) -> float:
    """Describing-function gain of the locked-joint torque loop (Gelb & Vander Velde 1968).

    Simulates tau_des = amplitude sin(2 pi frequency t) with the joint locked (qdot = 0) at a
    step of at most ``dt`` that fits a whole number of times into a period, discards the
    transient (whole periods covering ten loop time constants 1/(2 pi f_tau), ten T_m, the
    slew time amplitude / (k_s w_max) and the spin-up time w_max / a_max) and projects one
    period of tau_s on the input's frequency.

    Parameters
    ----------
    parameters : SeaParameters
    amplitude : float
        Input amplitude (N m).
    frequency : float
        Input frequency (Hz).
    effort : float
        Effort limit (N m); 24 N m as in the URDF.
    dt : float
        Largest integration step (s).

    Returns
    -------
    float
        |fundamental of tau_s| / amplitude.
    """
    if not (amplitude > 0 and frequency > 0 and effort > 0 and dt > 0):
        raise ValueError(
            f"amplitude, frequency, effort and dt must be > 0, got {amplitude!r}, {frequency!r}, {effort!r}, {dt!r}"
        )
    p = parameters
    per_period = math.ceil(1.0 / (frequency * dt))
    h = 1.0 / (frequency * per_period)
    settle = (
        10.0 / (2.0 * math.pi * p.torque_bandwidth)
        + 10.0 * p.motor_time_constant
        + amplitude / (p.spring_stiffness * p.motor_speed_limit)
        + p.motor_speed_limit / p.motor_acceleration_limit
    )
    transient = per_period * max(1, math.ceil(settle * frequency))
    measured = per_period
    phase = 2.0 * math.pi * np.arange(transient + measured) / per_period
    commands = amplitude * np.sin(phase)
    actuator = SeriesElasticActuators(np.array([effort]), p, substeps=1)
    locked = np.zeros(1)
    torque = np.empty(transient + measured)
    for k, command in enumerate(commands):
        torque[k] = actuator.step(command, locked, h)[0]
    # each output is the mean over [t_k, t_k + h]: project on the period's mid-points
    basis = np.exp(-1j * (phase[transient:] + math.pi / per_period))
    return float(abs(2.0 / measured * np.dot(torque[transient:], basis)) / amplitude)


def bandwidth(parameters: SeaParameters, amplitude: float, effort: float = 24.0, dt: float = 1e-4) -> float:
    """-3 dB frequency (Hz) of :func:`describing_function_magnitude` at ``amplitude`` (N m).

    Brackets the crossing geometrically around the estimate min(f_tau, 0.29 k_s w_max /
    amplitude) (a slewing loop's output is a triangle wave, fundamental 8/pi^2 of its peak),
    then solves with Brent's method to 1e-6 Hz. ``effort`` and ``dt`` as for
    :func:`describing_function_magnitude`.
    """
    p = parameters

    @functools.cache  # brentq evaluates the bracket's ends again
    def excess(frequency: float) -> float:
        return describing_function_magnitude(p, amplitude, frequency, effort, dt) - HALF_POWER

    guess = min(
        p.torque_bandwidth, 2.0 * math.sqrt(2.0) / math.pi**2 * p.spring_stiffness * p.motor_speed_limit / amplitude
    )
    low, high = guess / 1.25, guess * 1.25
    for _ in range(40):
        if excess(low) >= 0:
            break
        low, high = low / 1.5, low
    else:
        raise RuntimeError(f"no frequency with gain above -3 dB found for amplitude {amplitude} N m")
    for _ in range(40):
        if excess(high) <= 0:
            break
        low, high = high, high * 1.5
    else:
        raise RuntimeError(f"no frequency with gain below -3 dB found for amplitude {amplitude} N m")
    from scipy.optimize import brentq  # here: scipy.optimize costs 0.9 s to import

    return float(brentq(excess, low, high, xtol=1e-6, rtol=1e-10))


def step_response(
    parameters: SeaParameters, amplitude: float, duration: float = 0.3, dt: float = 1e-3
) -> tuple[np.ndarray, np.ndarray]:
    """Locked-joint spring torque after a command step from 0 to ``amplitude`` at t = 0.

    Runs the actuator as the simulator does: control period ``dt``, 10 sub-steps, effort
    24 N m as in the URDF.

    Parameters
    ----------
    parameters : SeaParameters
    amplitude : float
        Step size (N m).
    duration, dt : float
        Length of the response and control period (s).

    Returns
    -------
    t, torque : ndarray
        Times (s) from 0 and the spring torque at each (N m).
    """
    steps = int(round(duration / dt))
    actuator = SeriesElasticActuators(np.array([24.0]), parameters)
    locked, command = np.zeros(1), np.array([amplitude])
    torque = np.zeros(steps + 1)
    for k in range(steps):
        actuator.step(command, locked, dt)
        torque[k + 1] = actuator.torque[0]
    return dt * np.arange(steps + 1), torque


def rise_time(t: np.ndarray, torque: np.ndarray, amplitude: float) -> float:
    """10-90 % rise time (s) of ``torque`` (N m) at times ``t`` (s) towards ``amplitude`` (N m).

    The first crossings of each level are interpolated linearly; ValueError if 90 % is never
    reached.
    """
    y = np.asarray(torque, dtype=float) / amplitude
    t = np.asarray(t, dtype=float)

    def crossing(level: float) -> float:
        above = np.flatnonzero(y >= level)
        if above.size == 0:
            raise ValueError(f"the response never reaches {100 * level:.0f} % of {amplitude} N m")
        k = above[0]
        if k == 0:
            return float(t[0])
        return float(t[k - 1] + (level - y[k - 1]) / (y[k] - y[k - 1]) * (t[k] - t[k - 1]))

    return crossing(0.9) - crossing(0.1)


def fit_cable_length(
    impulse_of: Callable[[float, float], float],
    table: dict[float, float] = TABLE_8_1,
    bounds: tuple[float, float] = (0.7, 3.0),
) -> float:
    """Cable length l (m) minimising sum over the table of (impulse_of(l, d_2) - I_table)^2.

    ``impulse_of(length, distance)`` gives an impulse in N s (the theory, eq 8-6,
    or a simulation); ``table`` maps d_2 (m) to impulses (N s), Table 8-1 by default.
    Bounded scalar minimisation (scipy ``minimize_scalar``) over ``bounds`` (m).
    """

    def cost(length: float) -> float:
        return sum((impulse_of(length, distance) - impulse) ** 2 for distance, impulse in table.items())

    from scipy.optimize import minimize_scalar  # here: scipy.optimize costs 0.9 s to import

    result = minimize_scalar(cost, bounds=bounds, method="bounded", options={"xatol": 1e-10})
    return float(result.x)
