"""The QP's settings derived from the hardware it is declared to run on (issue 21): no hand-picked switch.

A user declares what the robot has (:class:`DeclaredHardware`: series-elastic actuators and their
parameters, the thesis's quantised encoders) and the QP derives from it, when it is built
(:func:`derive_settings`, called by :class:`tulip_qp.controllers.qp.QpController`):

- **ICP gain, from the torque loop's bandwidth.** The ICP law ``x_CMP = x_ICP + k (x_ICP -
  x_ICP_des)`` closes the ICP error as ``e' = -k omega_0 e`` (:mod:`tulip_qp.qp.tasks.linear_momentum`):
  a loop at ``k omega_0`` rad/s, cascaded on the actuators' torque loop of bandwidth ``2 pi f_tau``.
  A cascade's outer loop is kept :data:`CASCADE_SEPARATION` times slower than its inner one, so
  ``k <= 2 pi f_tau / (2 omega_0)``, with ``omega_0 = sqrt(g / z_G)`` of the standing posture:
  9.8 on TULip with the fitted 12.2 Hz, where the default gain of 20 closes the ICP loop at 12.5 Hz,
  as fast as the torque loop under it. With torque sources the gain is left as set.
- **Torque-rate rows, from the spring and the motor.** The QP's torques must be reachable by the
  springs within :data:`TORQUE_RATE_HORIZON`, about the torque loop's time constant
  (``1 / (2 pi 12.2 Hz) = 13 ms``), at the motor's speed limit ``w_max`` and the spring's ``k_s``
  (:mod:`tulip_qp.qp.constraints.torque_rate`).
- **Velocities from the encoders' angles, not their differences.** With quantised encoders the QP
  estimates joint velocities with the Kalman filter of :mod:`tulip_qp.qp.estimator` (process noise
  :data:`PROCESS_NOISE`), and runs **no momentum observer**: the observer reads the push from the
  rate of the measured momentum ``M v``, and quantised velocities make that rate noise
  (docs/experiment.md measures it: every bandwidth tried, 20 to 500 rad/s, lost against none).

What the declaration changes is the setting's *ceiling or choice*, never more: a user's own lower
ICP gain or own torque-rate rows stand. :func:`derive_settings` returns the reasons beside the
settings, which ``tulip-qp info --actuator sea --sensing thesis`` prints.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import pinocchio as pin

from tulip_qp.hardware.actuators import ACTUATORS, SeaParameters
from tulip_qp.hardware.sensing import SENSINGS
from tulip_qp.model import Robot
from tulip_qp.qp.settings import QpSettings
from tulip_qp.validation import check_choice

#: How many times slower the outer loop (the ICP's) is kept than the inner one (the actuators'
#: torque loop): the usual rule for cascaded loops.
CASCADE_SEPARATION = 2.0
#: ``h`` (s) of the torque-rate rows: about the time constant of the declared torque loop.
TORQUE_RATE_HORIZON = 0.01
#: Process noise (rad/s^2) of the Kalman velocity filter on quantised encoders: what the QP's
#: planned accelerations do not know (pushes, actuator lag): a 10 Hz filter (docs/experiment.md:
#: 3 tipped the foot, 10 and 100 chattered).
PROCESS_NOISE = 1.0


@dataclass(frozen=True)
class DeclaredHardware:
    """What the QP is told the robot has (:class:`tulip_qp.simulation.SimulationConfig`'s names).

    Attributes
    ----------
    actuator : str
        ``"ideal"`` (torque sources) or ``"sea"`` (series-elastic actuators of parameters ``sea``).
    sensing : str
        ``"ideal"`` (the true state) or ``"thesis"`` (quantised encoders, :mod:`tulip_qp.hardware.sensing`).
    sea : SeaParameters or None
        The actuators' parameters (None: the fit to the thesis's bandwidths).
    """

    actuator: str = "ideal"
    sensing: str = "ideal"
    sea: SeaParameters | None = None

    def __post_init__(self) -> None:
        check_choice("declared hardware", "actuator", self.actuator, ACTUATORS)
        check_choice("declared hardware", "sensing", self.sensing, SENSINGS)
        if self.sea is not None and not isinstance(self.sea, SeaParameters):
            raise ValueError(f"declared hardware sea must be a SeaParameters, got {self.sea!r}")

    @classmethod
    def of(cls, config) -> DeclaredHardware:
        """The hardware a :class:`tulip_qp.simulation.SimulationConfig` simulates."""
        return cls(config.actuator, config.sensing, config.sea)


@dataclass(frozen=True)
class Derivation:
    """One derived setting: its name, value and why."""

    name: str
    value: object
    reason: str


def standing_omega(robot: Robot) -> float:
    """``omega_0 = sqrt(g / z_G)`` (1/s) of the standing posture (:func:`tulip_qp.posture.nominal_posture`)."""
    from tulip_qp.posture import nominal_posture

    height = float(pin.centerOfMass(robot.model, robot.data(), nominal_posture(robot))[2]) - robot.sole_z
    return math.sqrt(robot.gravity / height)


def derive_settings(
    robot: Robot, settings: QpSettings, hardware: DeclaredHardware
) -> tuple[QpSettings, list[Derivation]]:
    """``settings`` with what ``hardware`` implies (module docstring), and the reasons."""
    changes, reasons = {}, []
    if hardware.actuator == "sea":
        sea = hardware.sea or SeaParameters()
        omega = standing_omega(robot)
        ceiling = 2.0 * math.pi * sea.torque_bandwidth / (CASCADE_SEPARATION * omega)
        if settings.icp_gain > ceiling:
            changes["icp_gain"] = ceiling
            reasons.append(
                Derivation(
                    "icp_gain",
                    ceiling,
                    f"the ICP loop (k omega_0, omega_0 = {omega:.3f}/s) {CASCADE_SEPARATION:g} times slower than "
                    f"the {sea.torque_bandwidth:g} Hz torque loop",
                )
            )
        if settings.torque_rate is None:
            rows = (float(sea.spring_stiffness), float(sea.motor_speed_limit), TORQUE_RATE_HORIZON)
            changes["torque_rate"] = rows
            reasons.append(
                Derivation(
                    "torque_rate",
                    rows,
                    f"torques the springs ({rows[0]:g} N m/rad) reach at the motor's {rows[1]:g} rad/s "
                    f"within {TORQUE_RATE_HORIZON * 1000:g} ms",
                )
            )
    if hardware.sensing == "thesis":
        if settings.acceleration_noise is None:
            changes["acceleration_noise"] = PROCESS_NOISE
            reasons.append(
                Derivation(
                    "acceleration_noise", PROCESS_NOISE, "joint velocities by the Kalman filter of the encoders' angles"
                )
            )
        if settings.observe_push:
            changes["observe_push"] = False
            reasons.append(
                Derivation("observe_push", False, "no momentum observer: the rate of a quantised momentum is noise")
            )
    return settings.with_(**changes), reasons


def derived_options(robot: Robot, hardware: DeclaredHardware, settings: QpSettings | None = None) -> dict:
    """The settings ``hardware`` changes, by name (``make_controller`` options, e.g. for a study that
    varies one of them)."""
    _, reasons = derive_settings(robot, QpSettings() if settings is None else settings, hardware)
    return {reason.name: reason.value for reason in reasons}
