"""What the controllers see instead of the true state: TULip's imperfect sensing.

The simulator calls ``measure(t, q, v)`` once per control step and hands the result, not the true
state, to the controller. ``ideal`` passes the state through; ``thesis`` models TULip's sensors:

Encoders (thesis section 2-3). The joint-side encoders are Scancon 2RMHF with N = 7500 counts per
revolution, so every joint angle is read in steps of c = 2 pi / N::

    q_quantised = round(q / c) * c

Velocity. It is not measured but obtained by differentiating the encoder angles, filtered; the thesis
names no filter, so a first-order low-pass of cutoff f_c (50 Hz by default, our choice) on the
backward difference, discretised exactly (step response 1 - exp(-2 pi f_c t))::

    d_k = (q_quantised_k - q_quantised_{k-1}) / dt
    y_k = y_{k-1} + alpha (d_k - y_{k-1}),   alpha = 1 - exp(-2 pi f_c dt)

CoM-estimate drift (thesis section 10-2, Fig. 10-1). At rest the real robot's CoM estimate drifts by
about 0.5 cm in position and 0.015 m/s in velocity, slowly, over a 60 s record. Both controllers compute
the CoM from the joint readings with Pinocchio, so the drift enters as a slowly varying bias b(t) of the
ankle angle (the chain's root: it tilts the whole estimated robot about the ankle, dx_G ~ h b with h the
CoM height above the ankle joint) and a bias b_v(t) of the ankle rate::

    b(t)   = (com_offset / h) s1(t)
    b_v(t) = (com_velocity_drift / h) s2(t)
    s(t)   = sum_i sin(2 pi f_i t + phi_i) / M

with ``drift_components`` frequencies f_i uniform in ``drift_band``, phases phi_i uniform in
[0, 2 pi), drawn from ``numpy.random.default_rng(seed)``, and M = max |sum_i ...| over a 60 s grid of
1 ms, so that the peak of |s| over the record is exactly 1 (beyond 60 s it may exceed 1 slightly).
s1 and s2 are independent: a velocity-estimate bias (of the IMU or of the estimator's filter) is not
the derivative of the position bias, and Fig. 10-1 gives both amplitudes, while the derivative of a
0.5 cm drift in 0.02-0.5 Hz stays below 0.015 m/s (Bernstein's bound 2 pi 0.5 Hz 0.005 m ~ 0.016 m/s;
0.006-0.011 m/s for seeds 0-5).

The readings are then ``q_hat = q_quantised + b(t) e_ankle`` and ``v_hat = y + b_v(t) e_ankle``. The
SEA spring torque is read from the spring deflection by the same encoders, so :meth:`ThesisSensing.torque`
quantises a torque to multiples of the caller's resolution (N m per count). Non-finite input is passed
through unchanged (the simulator detects it) and leaves the filter state as it was.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from tulip_qp.model import Robot

SENSINGS = ("ideal", "thesis")
ENCODER_COUNTS = 7500  # counts/rev of the joint-side encoders, Scancon 2RMHF (thesis section 2-3)
DRIFT_RECORD = 60.0  # s, the length of Fig. 10-1's record, over which the drift peaks at its amplitude
DRIFT_GRID = 1e-3  # s, grid on which the drift is normalised


def _is_int(value: object) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, bool)


def _is_finite(value: object) -> bool:
    return (
        isinstance(value, (int, float, np.integer, np.floating))
        and not isinstance(value, bool)
        and math.isfinite(value)
    )


@dataclass(frozen=True)
class SensingParameters:
    """Parameters of :class:`ThesisSensing` (SI units; defaults from thesis sections 2-3 and 10-2).

    Attributes
    ----------
    encoder_counts : int
        Joint encoder counts per revolution (Scancon 2RMHF: 7500).
    velocity_cutoff : float
        Cutoff (Hz) of the first-order low-pass on the differentiated encoder angle (our choice).
    com_offset : float
        Peak CoM-estimate drift in position over a 60 s record (m); 0 disables it.
    com_velocity_drift : float
        Peak CoM-estimate drift in velocity (m/s); 0 disables it.
    drift_band : tuple of float
        (low, high) frequencies (Hz) of the drift's sinusoids, 0 < low <= high.
    drift_components : int
        Number of sinusoids in each drift signal.
    seed : int
        Seed of the drift's frequencies and phases.
    """

    encoder_counts: int = ENCODER_COUNTS
    velocity_cutoff: float = 50.0
    com_offset: float = 0.005
    com_velocity_drift: float = 0.015
    drift_band: tuple[float, float] = (0.02, 0.5)
    drift_components: int = 8
    seed: int = 0

    def __post_init__(self) -> None:
        band = tuple(self.drift_band) if isinstance(self.drift_band, (tuple, list, np.ndarray)) else ()
        band_ok = len(band) == 2 and all(map(_is_finite, band)) and 0 < band[0] <= band[1]
        for name, ok, requirement in (
            ("encoder_counts", _is_int(self.encoder_counts) and self.encoder_counts > 0, "a positive integer"),
            ("velocity_cutoff", _is_finite(self.velocity_cutoff) and self.velocity_cutoff > 0, "finite and > 0"),
            ("com_offset", _is_finite(self.com_offset) and self.com_offset >= 0, "finite and >= 0"),
            (
                "com_velocity_drift",
                _is_finite(self.com_velocity_drift) and self.com_velocity_drift >= 0,
                "finite and >= 0",
            ),
            ("drift_band", band_ok, "two finite frequencies (Hz) ordered 0 < low <= high"),
            ("drift_components", _is_int(self.drift_components) and self.drift_components > 0, "a positive integer"),
            ("seed", _is_int(self.seed) and self.seed >= 0, "an integer >= 0"),
        ):
            if not ok:
                raise ValueError(f"SensingParameters.{name} must be {requirement}, got {getattr(self, name)!r}")
        object.__setattr__(self, "drift_band", (float(band[0]), float(band[1])))


class IdealSensing:
    """Perfect sensing: the controller sees the true state."""

    def reset(self, q: np.ndarray, v: np.ndarray) -> None:
        """Nothing to restart."""

    def measure(self, t: float, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Copies of ``q`` (rad) and ``v`` (rad/s)."""
        return np.array(q, dtype=float), np.array(v, dtype=float)

    def torque(self, torque: np.ndarray, resolution: float) -> np.ndarray:
        """A copy of ``torque`` (N m), unchanged."""
        return np.array(torque, dtype=float)


class ThesisSensing:
    """TULip's sensing: quantised encoders, filtered differentiation, CoM-estimate drift (module docstring).

    Parameters
    ----------
    robot : Robot
        The robot whose joints are read; the drift biases its ankle.
    dt : float
        Time between two :meth:`measure` calls (s).
    parameters : SensingParameters
        Encoder, filter and drift parameters.
    com_height : float, optional
        CoM height above the ankle joint (m) that turns the CoM drift into an ankle bias; default:
        computed with Pinocchio at q = 0.
    """

    def __init__(
        self,
        robot: Robot,
        dt: float,
        parameters: SensingParameters = SensingParameters(),
        com_height: float | None = None,
    ) -> None:
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be finite and > 0, got {dt!r}")
        if com_height is None:
            data = robot.data()
            q0 = np.zeros(robot.nq)
            com = pin.centerOfMass(robot.model, data, q0)  # also runs forward kinematics
            com_height = float(com[2] - data.oMi[robot.model.getJointId(robot.joint_names[robot.ankle])].translation[2])
        if not (math.isfinite(com_height) and com_height > 0):
            raise ValueError(f"com_height must be finite and > 0, got {com_height!r}")
        self.robot, self.dt, self.parameters, self.com_height = robot, float(dt), parameters, float(com_height)
        self.count = 2.0 * math.pi / parameters.encoder_counts
        self.alpha = 1.0 - math.exp(-2.0 * math.pi * parameters.velocity_cutoff * self.dt)
        self._previous: np.ndarray | None = None
        self._velocity: np.ndarray | None = None
        # The drift's frequencies and phases (rows: position, velocity), drawn once from the seed, and each
        # signal's scale: its amplitude in ankle terms over its peak on the 60 s grid.
        rng = np.random.default_rng(parameters.seed)
        shape = (2, parameters.drift_components)
        self._omega = 2.0 * math.pi * rng.uniform(*parameters.drift_band, shape)
        self._phase = rng.uniform(0.0, 2.0 * math.pi, shape)
        grid = np.arange(round(DRIFT_RECORD / DRIFT_GRID) + 1) * DRIFT_GRID
        peak = np.abs(np.sin(grid[:, None, None] * self._omega + self._phase).sum(axis=2)).max(axis=0)
        self._scale = np.array([parameters.com_offset, parameters.com_velocity_drift]) / self.com_height / peak

    def _quantise(self, q: np.ndarray) -> np.ndarray:
        """Joint angles (rad) as the encoders read them: the nearest multiple of 2 pi / counts."""
        return np.round(np.asarray(q, dtype=float) / self.count) * self.count

    def drift(self, t: float) -> tuple[float, float]:
        """(ankle-angle bias (rad), ankle-rate bias (rad/s)) at time ``t`` (s) from the drift clock's start."""
        bias, rate_bias = self._scale * np.sin(self._omega * t + self._phase).sum(axis=1)
        return float(bias), float(rate_bias)

    def reset(self, q: np.ndarray, v: np.ndarray) -> None:
        """Restart the filter from the quantised ``q`` and the rate ``v`` (rad, rad/s).

        The drift is a fixed function of ``t`` drawn once from ``parameters.seed``, so every run from a
        reset sees the same noise.
        """
        self._previous = self._quantise(q)
        self._velocity = np.array(v, dtype=float)

    def measure(self, t: float, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(q_hat (rad), v_hat (rad/s)) read at time ``t`` (s); the first call without :meth:`reset` resets."""
        q, v = np.array(q, dtype=float), np.array(v, dtype=float)
        if not (np.isfinite(q).all() and np.isfinite(v).all()):
            return q, v
        if self._previous is None:
            self.reset(q, v)
        quantised = self._quantise(q)
        self._velocity = self._velocity + self.alpha * ((quantised - self._previous) / self.dt - self._velocity)
        self._previous = quantised
        bias, rate_bias = self.drift(t)
        q_hat, v_hat = quantised.copy(), self._velocity.copy()
        q_hat[self.robot.ankle] += bias
        v_hat[self.robot.ankle] += rate_bias
        return q_hat, v_hat

    def torque(self, torque: np.ndarray, resolution: float) -> np.ndarray:
        """``torque`` (N m) read through the spring-deflection encoder: the nearest multiple of ``resolution``."""
        if not (math.isfinite(resolution) and resolution > 0):
            raise ValueError(f"resolution must be finite and > 0, got {resolution!r}")
        return np.round(np.asarray(torque, dtype=float) / resolution) * resolution


def make_sensing(
    kind: str, robot: Robot, dt: float, parameters: SensingParameters | None = None
) -> IdealSensing | ThesisSensing:
    """The sensing named ``kind`` (one of :data:`SENSINGS`) for ``robot`` read every ``dt`` seconds."""
    if kind == "ideal":
        return IdealSensing()
    if kind == "thesis":
        return ThesisSensing(robot, dt, SensingParameters() if parameters is None else parameters)
    raise ValueError(f"sensing must be one of {SENSINGS}, got {kind!r}")
