"""The thesis's disturbance rod (chapter 8) as a push the simulator can apply.

A rod of mass m_r hangs on two cables of length l in a parallelogram, so it stays
horizontal and moves like a point mass on a pendulum of length l. Released at rest
a horizontal distance d_2 behind the impact position (cables vertical there), it
hits the robot's ``push`` frame (l_d = 0.365 m above the hip) through a load cell.
Theory (thesis eqs 8-1..8-6, the rod assumed to stop dead at the hit):

    V_r = m_r g h_r                          (8-1)
    h_r = l - sqrt(l^2 - d_2^2)              (8-2)
    (1/2) m_r xdot_r^2 = m_r g h_r           (8-3)
    xdot_r = sqrt(2 g h_r)                   (8-4)
    I_d = int F dt = m_r xdot_r              (8-5, 8-6)

:class:`DisturbanceRod` simulates the swing and the hit instead: the large-angle
pendulum (cable constraint, gravity) with the horizontal contact force -F on the
rod, F = max(0, k delta + c deltadot) for penetration delta = x_front - x_point > 0
(a spring-damper for the load cell and its padding; it never pulls). Positions are
world x (m, forward), velocities m/s, forces N, along ``direction``: the rod comes
from behind and pushes forward (+x) for ``direction = +1``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from tulip_qp.model import GRAVITY
from tulip_qp.validation import check_number, check_numbers

G = GRAVITY  # m/s^2
ROD_MASS = 2.9  # kg, thesis chapter 8
MAX_SUBSTEP = 1e-4  # s: RK4 step of the swing inside one control step


#: m: the length whose hits on the simulated TULip (vmc-hip-ankle, every experiment effect on) deliver
#: Table 8-1's impulses, from ``python examples/fit_rod_cable.py`` (1.7189 m). Eq. 8-6 alone fitted to
#: the table would give 1.415 m: the rod does not stop dead on the robot, it delivers more than m_r xdot_r.
DEFAULT_CABLE_LENGTH = 1.719


@dataclass(frozen=True)
class RodParameters:
    """The rod, its cables and its contact law (SI units).

    Contact defaults, chosen against a free 5 kg mass M (the robot's effective mass
    at the push point; mu = m_r M / (m_r + M) = 1.84 kg in series with the rod):
    k = 2900 N/m and c = 29 N s/m (damping ratio c / (2 sqrt(k mu)) = 0.20) make
    the contact last 0.070 s (thesis Fig. 9-1) with a coefficient of restitution
    of 0.57, about m_r / M = 0.58: the rod then stops dead at the hit, as eq 8-6
    assumes. Against an immovable target: 0.090 s, restitution 0.63.

    Attributes
    ----------
    mass : float
        Rod mass m_r (kg).
    cable_length : float
        Cable length l (m); default: eq 8-6 fitted to Table 8-1 (:func:`tulip_qp.hardware.fitting.fit_cable_length`).
    contact_stiffness : float
        k (N/m) of the load cell and its padding.
    contact_damping : float
        c (N s/m), >= 0.
    contact_time : float
        Time (s) at which the free swing brings the rod's front to the impact position.
    """

    mass: float = ROD_MASS
    cable_length: float = DEFAULT_CABLE_LENGTH
    contact_stiffness: float = 2900.0
    contact_damping: float = 29.0
    contact_time: float = 0.1

    def __post_init__(self) -> None:
        check_numbers("rod", ("mass", "cable_length", "contact_stiffness"), self, 0, strict_minimum=True)
        check_number("rod", "contact_damping", self.contact_damping, 0)
        check_number("rod", "contact_time", self.contact_time, 0, strict_minimum=True)


def release_height(distance: float, parameters: RodParameters) -> float:
    """Eq 8-2: drop h_r = l - sqrt(l^2 - d_2^2) (m) of the rod released d_2 (m) before the impact position."""
    length = parameters.cable_length
    if not (math.isfinite(distance) and 0.0 < distance < length):
        raise ValueError(f"rod release distance must be in (0, cable_length = {length} m), got {distance}")
    return length - math.sqrt(length**2 - distance**2)


def impact_velocity(distance: float, parameters: RodParameters) -> float:
    """Eq 8-4: xdot_r = sqrt(2 g h_r) (m/s), the rod's speed with the cables vertical."""
    return math.sqrt(2.0 * G * release_height(distance, parameters))


def theoretical_impulse(distance: float, parameters: RodParameters) -> float:
    """Eq 8-6: I_d = m_r xdot_r (N s), the rod stopping dead at the hit."""
    return parameters.mass * impact_velocity(distance, parameters)


def distance_for_impulse(impulse: float, parameters: RodParameters) -> float:
    """Inverse of eq 8-6: d_2 = sqrt(2 l h_r - h_r^2) with h_r = I_d^2 / (2 g m_r^2) (m).

    Raises ``ValueError`` unless 0 < I_d < m_r sqrt(2 g l) (a drop below the cable length).
    """
    height = impulse**2 / (2.0 * G * parameters.mass**2) if math.isfinite(impulse) else math.nan
    if not (impulse > 0.0 and height < parameters.cable_length):
        limit = parameters.mass * math.sqrt(2.0 * G * parameters.cable_length)
        raise ValueError(f"rod impulse must be in (0, {limit:.4f} N s) for the cable length, got {impulse}")
    return math.sqrt(2.0 * parameters.cable_length * height - height**2)


@dataclass
class DisturbanceRod:
    """The swinging rod as a horizontal push at ``frame`` (the interface of :class:`tulip_qp.push.GaussianPush`).

    Call :meth:`reset` with the push point's world x at rest (the impact position),
    then :meth:`update` once per control step; :meth:`force` returns the force held
    over that step. The swing is the pendulum angle theta from the vertical (the
    rod's front at x_pivot + l sin theta along ``direction``):

        theta_ddot = -(g / l) sin theta - F cos theta / (m_r l)

    integrated with RK4 steps of at most ``MAX_SUBSTEP``. There is one hit: once
    the force has returned to zero (or at :attr:`end_time`) the rod no longer
    touches the robot (in the experiment it is caught on its way back).

    Attributes
    ----------
    distance : float
        Release distance d_2 (m), in (0, cable_length).
    parameters : RodParameters
        Rod, cables and contact law.
    frame : str
        Frame hit by the rod (``"push"``, l_d = 0.365 m above the hip).
    model : str
        Always ``"force"``: a horizontal force at the frame origin.
    direction : int
        +1: the rod comes from behind and pushes forward (+x); -1 the reverse.
    """

    distance: float
    parameters: RodParameters = RodParameters()
    frame: str = "push"
    model: str = "force"
    direction: int = 1

    def __post_init__(self) -> None:
        height = release_height(self.distance, self.parameters)
        if self.model != "force":
            raise ValueError(f"DisturbanceRod.model must be 'force', got '{self.model}'")
        if self.direction not in (1, -1):
            raise ValueError(f"DisturbanceRod.direction must be +1 or -1, got {self.direction}")
        # exact free swing through the bottom at time 0: sin(theta / 2) = k sn(w0 t | k^2),
        # theta_dot = 2 k w0 cn(w0 t | k^2), with w0 = sqrt(g / l) and k^2 = sin^2(theta_0 / 2) = h_r / (2 l)
        length = self.parameters.cable_length
        modulus = height / (2.0 * length)
        rate0 = math.sqrt(G / length)
        from scipy.special import ellipj, ellipk  # here: a slow import few runs need

        quarter = float(ellipk(modulus)) / rate0
        if self.parameters.contact_time >= quarter:
            raise ValueError(
                f"RodParameters.contact_time must be below the swing's quarter period {quarter:.4f} s, "
                f"got {self.parameters.contact_time}"
            )
        sn, cn, _, _ = ellipj(rate0 * self.parameters.contact_time, modulus)
        self._initial = (-2.0 * math.asin(math.sqrt(modulus) * float(sn)), 2.0 * math.sqrt(modulus) * rate0 * float(cn))
        self._angle, self._rate = self._initial
        self._pivot: float | None = None
        self._time = 0.0
        self._held = 0.0
        self._impulse = 0.0
        self._touched = False
        self._caught = False

    def reset(self, point_x: float) -> None:
        """Start the swing: impact position ``point_x`` (world x of the push point at rest, m), t = 0.

        The rod's state at t = 0 is the exact free swing's ``contact_time`` before
        the bottom, so the hit begins at about ``contact_time`` if the robot stands still.
        """
        self._pivot = self.direction * point_x
        self._angle, self._rate = self._initial
        self._time = 0.0
        self._held = 0.0
        self._impulse = 0.0
        self._touched = False
        self._caught = False

    def update(self, t: float, point_x: float, point_velocity: float, dt: float) -> float:
        """Advance one control step [t, t + dt] and return the signed force held over it (N).

        ``point_x`` (m) and ``point_velocity`` (m/s) are the push point's world x and
        x-velocity at t. The penetration is predicted at the middle of the step,
        delta + deltadot dt / 2, which removes the half-step lag of holding the force
        (held from delta alone, a 1 ms step would add about 1.4 % to an elastic impulse).
        """
        if self._pivot is None:
            raise RuntimeError("DisturbanceRod.reset(point_x) must be called before update")
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"control step dt must be finite and > 0 s, got {dt}")
        if abs(t - self._time) > 1e-6:
            raise ValueError(f"rod updated at t = {t} s but its clock is at {self._time} s")
        p = self.parameters
        length = p.cable_length
        delta = self._pivot + length * math.sin(self._angle) - self.direction * point_x
        rate = length * math.cos(self._angle) * self._rate - self.direction * point_velocity
        predicted = delta + 0.5 * dt * rate
        force = 0.0
        if not self._caught and predicted > 0.0 and t + dt <= self.end_time + 1e-9:
            force = max(0.0, p.contact_stiffness * predicted + p.contact_damping * rate)
        if force > 0.0:
            self._touched = True
        elif self._touched:
            self._caught = True
        self._swing(force, dt)
        self._time = t + dt
        self._held = self.direction * force
        self._impulse += force * dt
        return self._held

    def _swing(self, force: float, dt: float) -> None:
        """RK4 of the pendulum over dt under the rod's horizontal load -force (N, along ``direction``)."""
        p = self.parameters
        stiffness = G / p.cable_length
        load = force / (p.mass * p.cable_length)

        def acceleration(angle: float) -> float:
            return -stiffness * math.sin(angle) - load * math.cos(angle)

        steps = math.ceil(dt / MAX_SUBSTEP - 1e-9)
        h = dt / steps
        angle, rate = self._angle, self._rate
        for _ in range(steps):
            a1 = acceleration(angle)
            a2 = acceleration(angle + 0.5 * h * rate)
            a3 = acceleration(angle + 0.5 * h * (rate + 0.5 * h * a1))
            a4 = acceleration(angle + h * (rate + 0.5 * h * a2))
            angle += h * (rate + h * (a1 + a2 + a3) / 6.0)
            rate += h * (a1 + 2.0 * a2 + 2.0 * a3 + a4) / 6.0
        self._angle, self._rate = angle, rate

    def force(self, t: float) -> float:
        """Signed horizontal force (N) held over the current control step, any t in it; 0 before the first update."""
        return self._held

    @property
    def impulse(self) -> float:
        """Sum of F dt so far (N s): what the load cell's integral measures."""
        return self._impulse

    @property
    def end_time(self) -> float:
        """contact_time + 2.5 pi sqrt(m_r / k) (s): the contact is over by then.

        pi sqrt(m_r / k) is the contact's half-period against an immovable target,
        the longest for any target mass; 2.5 of them is a generous bound.
        """
        p = self.parameters
        return p.contact_time + 2.5 * math.pi * math.sqrt(p.mass / p.contact_stiffness)

    @property
    def velocity(self) -> float:
        """The rod's current horizontal velocity (m/s, world x)."""
        return self.direction * self.parameters.cable_length * math.cos(self._angle) * self._rate

    def describe(self) -> dict:
        """JSON-able summary: distance, parameters, theoretical impulse and measured impulse so far."""
        return {
            "distance": self.distance,
            "parameters": asdict(self.parameters),
            "direction": self.direction,
            "frame": self.frame,
            "theoretical_impulse": theoretical_impulse(self.distance, self.parameters),
            "impulse": self._impulse,
            "end_time": self.end_time,
        }
