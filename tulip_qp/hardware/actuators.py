"""Joint actuators: ideal torque sources and TULip's series-elastic actuators (SEA).

Thesis section 2-2-2: TULip's ankle, knee and hip pitch joints are series-elastic. A motor
(gear ratios 1:325 ankle, 1:155 knee, 1:222 hip) pulls a tension spring whose elongation is
measured; "for large torques motor saturation occurs due to the high speed required for the
large spring elongations", and the torque bandwidth was measured as 10-15 Hz up to 5 N m and
about 5-10 Hz between 5 and 12 N m. Section 10-1-2 gives an ankle step rise time of about
0.1 s, "caused by motor velocity saturation".

Model, per joint, in joint-side units (Pratt & Williamson 1995, "Series elastic actuators";
Wyeth 2006, "Control issues for velocity sourced series elastic actuators"):

    tau_des = clip(command, -effort, effort)
    w_cmd   = clip(qdot + 2 pi f_tau (tau_des - tau_s) / k_s, -w_max, w_max)
    dw/dt   = clip((w_cmd - w) / T_m, -a_max, a_max)
    dtau_s/dt = k_s (w - qdot)

with spring torque tau_s (N m), motor output velocity w (rad/s). The velocity feed-forward
qdot makes the spring torque track the command while the joint moves. Small signals see a
first-order torque loop of bandwidth f_tau (Hz); large ones the slew-rate limit k_s w_max
(N m/s), which is why the bandwidth falls with the amplitude.

Locked-joint data identify only k_s w_max and k_s a_max, so k_s = 150 N m/rad is an
assumption, not a thesis figure (a ~8000 rpm motor through 1:325 would give w_max near
2.6 rad/s at the ankle), as is T_m = 2 ms. f_tau, w_max and a_max are fitted to the thesis's
bands: with a_max left generous (non-binding) the slew limit alone makes the bandwidth fall
as 1/amplitude, steeper than the thesis's bands, and 12 N m lands below 5 Hz; the
acceleration (motor torque) limit makes it fall earlier and more gently. The defaults are
``python examples/sea_fit.py``'s fit, rounded; the fitted slew rate k_s w_max is about
250 N m/s. Locked-joint 10-90 % rise times come out at 25-37 ms for 1-10 N m steps, shorter
than the ~0.1 s of section 10-1-2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tulip_qp.hardware.sensing import ENCODER_COUNTS  # the joint encoder also reads the spring deflection
from tulip_qp.validation import fields_checked

ACTUATORS = ("ideal", "sea")


@dataclass(frozen=True)
@fields_checked("SEA", 0, strict_minimum=True)
class SeaParameters:
    """Series-elastic actuator parameters, joint side, the same for every joint (SI units).

    Attributes
    ----------
    spring_stiffness : float
        k_s (N m/rad); assumed, the thesis gives none.
    torque_bandwidth : float
        f_tau (Hz), small-signal bandwidth of the torque loop; fitted.
    motor_speed_limit : float
        w_max (rad/s) at the joint; fitted.
    motor_time_constant : float
        T_m (s) of the motor's velocity loop; assumed.
    motor_acceleration_limit : float
        a_max (rad/s^2) at the joint (the motor's torque limit); fitted.
    """

    spring_stiffness: float = 150.0
    torque_bandwidth: float = 12.2
    motor_speed_limit: float = 1.67
    motor_time_constant: float = 0.002
    motor_acceleration_limit: float = 75.0


def _clip(x: np.ndarray, low: np.ndarray | float, high: np.ndarray | float) -> np.ndarray:
    # np.clip costs three times as much on a few joints, and the sub-step loop calls it twice
    return np.minimum(np.maximum(x, low), high)


def _effort_array(effort_limit: np.ndarray) -> np.ndarray:
    effort = np.array(effort_limit, dtype=float)
    if effort.ndim != 1 or not np.all(np.isfinite(effort)) or not np.all(effort > 0):
        raise ValueError(f"effort_limit must be a 1-D array of finite values > 0, got {effort_limit!r}")
    return effort


class IdealActuators:
    """Torque sources: the torque applied is the command, clipped to the effort limit."""

    def __init__(self, effort_limit: np.ndarray) -> None:
        self._effort = _effort_array(effort_limit)
        self._torque = np.zeros_like(self._effort)

    def reset(self, torque: np.ndarray) -> None:
        """Set the torque the actuators hold before the first step (N m)."""
        self._torque = np.clip(np.array(torque, dtype=float), -self._effort, self._effort)

    def step(self, command: np.ndarray, joint_velocity: np.ndarray, dt: float) -> np.ndarray:
        """Torque (N m) applied over [t, t + dt]: ``clip(command, -effort, effort)``."""
        self._torque = _clip(np.asarray(command, dtype=float), -self._effort, self._effort)
        return self._torque.copy()

    @property
    def torque(self) -> np.ndarray:
        """Torque at the end of the last step (N m)."""
        return self._torque.copy()


class SeriesElasticActuators:
    """Velocity-sourced series-elastic actuators (model in the module docstring).

    Parameters
    ----------
    effort_limit : ndarray
        URDF effort limit per joint (N m); the command is clipped to it.
    parameters : SeaParameters
        Shared by every joint.
    substeps : int
        Fixed integration steps per control period. Each sub-step advances the motor's velocity
        loop exactly for a held w_cmd (exponential Euler, so any T_m is stable), limits the
        change to a_max h, then the spring with the new w (semi-implicit Euler).
    """

    def __init__(
        self, effort_limit: np.ndarray, parameters: SeaParameters = SeaParameters(), substeps: int = 10
    ) -> None:
        if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
            raise ValueError(f"substeps must be an integer >= 1, got {substeps!r}")
        self._effort = _effort_array(effort_limit)
        self.parameters = parameters
        self.substeps = substeps
        self._tau = np.zeros_like(self._effort)
        self._w = np.zeros_like(self._effort)

    def reset(self, torque: np.ndarray) -> None:
        """Equilibrium with the joint at rest: spring torque ``torque`` (N m), motor still."""
        tau = np.array(torque, dtype=float)
        if tau.shape != self._effort.shape:
            raise ValueError(f"torque must have shape {self._effort.shape}, got {tau.shape}")
        self._tau = tau
        self._w = np.zeros_like(self._effort)

    def step(self, command: np.ndarray, joint_velocity: np.ndarray, dt: float) -> np.ndarray:
        """Advance one control period with the command and joint velocity held.

        Parameters
        ----------
        command : ndarray
            Torque command per joint (N m), clipped to the effort limit.
        joint_velocity : ndarray
            qdot per joint (rad/s).
        dt : float
            Control period (s).

        Returns
        -------
        ndarray
            Mean spring torque over [t, t + dt] (N m), which the plant holds over the period.
            Within a sub-step w is constant, so tau_s is linear and its mean is the average of
            the sub-step's end points.
        """
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be finite and > 0 s, got {dt!r}")
        p = self.parameters
        h = dt / self.substeps
        tau_des = _clip(np.asarray(command, dtype=float), -self._effort, self._effort)
        qdot = np.asarray(joint_velocity, dtype=float)
        gain = 2.0 * math.pi * p.torque_bandwidth / p.spring_stiffness
        blend = -math.expm1(-h / p.motor_time_constant)  # fraction of (w_cmd - w) closed in h
        dw_max = p.motor_acceleration_limit * h
        tau, w = self._tau, self._w
        total = np.zeros_like(tau)
        for _ in range(self.substeps):
            w_cmd = _clip(qdot + gain * (tau_des - tau), -p.motor_speed_limit, p.motor_speed_limit)
            w = w + _clip(blend * (w_cmd - w), -dw_max, dw_max)
            tau_next = tau + h * p.spring_stiffness * (w - qdot)
            total += tau + tau_next
            tau = tau_next
        self._tau, self._w = tau, w
        return total / (2 * self.substeps)

    @property
    def torque(self) -> np.ndarray:
        """Spring torque at the end of the last step (N m), unquantised."""
        return self._tau.copy()

    @property
    def torque_resolution(self) -> float:
        """Torque per count of the joint encoder that reads the spring deflection (N m)."""
        return self.parameters.spring_stiffness * 2.0 * math.pi / ENCODER_COUNTS


def make_actuators(
    kind: str, effort_limit: np.ndarray, parameters: SeaParameters | None = None
) -> IdealActuators | SeriesElasticActuators:
    """Actuators by name, one of :data:`ACTUATORS`; ``parameters`` apply to ``"sea"`` only."""
    if kind == "ideal":
        return IdealActuators(effort_limit)
    if kind == "sea":
        return SeriesElasticActuators(effort_limit, SeaParameters() if parameters is None else parameters)
    raise ValueError(f"actuator must be one of {ACTUATORS}, got {kind!r}")
