"""What a push-recovery bound is computed for: the robot, the hip mode and the push (no CasADi needed).

A bound answers: what is the largest Gaussian push (thesis eq. 4-3) at ``push_frame`` that some
torque history within the robot's limits recovers from? These settings name the push and the
limits the simulator enforces; they key the disk cache of computed bounds (:mod:`tulip_qp.optimal.cache`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from tulip_qp.push import DEFAULT_CENTRE, DEFAULT_SIGMA
from tulip_qp.simulation import SimulationConfig
from tulip_qp.validation import check_choice, check_number, check_numbers

HIP_MODES = ("free", "locked")
_DEFAULTS = SimulationConfig()


@dataclass(frozen=True)
class BoundSettings:
    """The push and the limits of one bound (SI units).

    Attributes
    ----------
    model : str
        ``dipm``, ``tulip`` or a URDF path.
    hip : str
        ``"free"`` (every joint may move: the hip-ankle strategy) or ``"locked"`` (the hip held at
        its initial angle by a torque within its effort: the ankle strategy).
    push_frame : str
        Frame the push acts at (``push``: the URDF's push point), or ``trunk_com``.
    sigma, centre : float
        Width sigma and peak time c of the Gaussian push (s).
    direction : int
        +1 forward (towards the toe), -1 backward.
    friction : float
        Coulomb coefficient mu of |F_x| <= mu F_z (the simulator's slip flag).
    min_normal_force : float
        F_min of F_z >= F_min (N); the simulator calls F_z <= 0 a lift-off.
    icp_tolerance : float
        The simulator's recovery test: the ICP within this distance of the desired ICP (m).
    stop_joints : tuple of str
        Joints resting on a mechanical stop (TULip's knee): held on it, the stop pushing only.
    """

    model: str = "dipm"
    hip: str = "free"
    push_frame: str = "push"
    sigma: float = DEFAULT_SIGMA
    centre: float = DEFAULT_CENTRE
    direction: int = 1
    friction: float = _DEFAULTS.friction
    min_normal_force: float = 1.0
    icp_tolerance: float = _DEFAULTS.icp_tolerance
    stop_joints: tuple[str, ...] = _DEFAULTS.stop_joints

    def __post_init__(self) -> None:
        check_choice("bound", "hip", self.hip, HIP_MODES)
        check_choice("bound", "direction", self.direction, (1, -1))
        check_numbers("bound", ("sigma", "friction", "icp_tolerance"), self, 0, strict_minimum=True)
        check_number("bound", "min_normal_force", self.min_normal_force, 0, unit="N")
        check_number("bound", "centre", self.centre)
        if not self.centre - 3.0 * self.sigma > 0.0:
            raise ValueError(
                f"the push must start after t = 0: centre {self.centre} s - 3 sigma ({3 * self.sigma:.4f} s) <= 0"
            )

    @property
    def onset(self) -> float:
        """The push's onset c - 3 sigma (s): the torques are free from here on (no anticipation)."""
        return self.centre - 3.0 * self.sigma

    @property
    def end(self) -> float:
        """The push's end c + 3 sigma (s)."""
        return self.centre + 3.0 * self.sigma

    def push_key(self) -> dict:
        """The push and limit settings that change a bound (the cache key without the URDF)."""
        key = asdict(self)
        key.pop("model")
        key.pop("hip")
        key["stop_joints"] = list(self.stop_joints)
        return key
