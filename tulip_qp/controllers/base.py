"""What every balance controller shares: the call interface and its per-step status."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

#: Controller modes logged per step (integers in the log, names in plots).
MODES = ("ankle", "lunge", "transition", "fallback")

#: The free foot's ``(pose, rates)`` a simulator passes a controller (:class:`Controller`); None: a fixed foot.
FootState = tuple[np.ndarray, np.ndarray] | None


@dataclass
class ControllerStatus:
    """What a controller reports about its last step (nothing about the push).

    Attributes
    ----------
    mode : str
        One of :data:`MODES`.
    desired_cop : float
        Desired CoP along x (m, foot frame), NaN if the controller has none.
    icp : float
        The ICP the controller estimated (m).
    solver_failed : bool
        True when an optimisation failed and a fallback action was used.
    active : int
        Bit mask of the controller's ``constraint_names`` active this step (bit i: name i;
        :mod:`tulip_qp.explain.active_constraints`); 0 on a failed step.
    """

    mode: str = "ankle"
    desired_cop: float = math.nan
    icp: float = math.nan
    solver_failed: bool = False
    active: int = 0


class Controller(Protocol):
    """A balance controller: torques from the robot's state only (q, v), as on the robot.

    With a free foot (:class:`tulip_qp.simulation.SimulationConfig` ``contact="foot"``) the simulator
    also passes ``foot=(pose, rates)``, the foot's ``[x, z, pitch]`` (m, m, rad about +y) and their
    rates, as an IMU on the foot would measure them; a controller may ignore it. With
    series-elastic actuators (``actuator="sea"``) it passes ``torque``, the joint torques the
    actuators' springs measure now (N m), since the torque sent is then not the torque applied.
    """

    name: str
    status: ControllerStatus
    #: The names behind ``status.active``'s bits (:mod:`tulip_qp.explain.active_constraints`).
    constraint_names: tuple[str, ...]

    def reset(self) -> None:
        """Forget internal state (mode, clocks, warm starts) before a new run."""

    def __call__(
        self, q: np.ndarray, v: np.ndarray, foot: tuple | None = None, torque: np.ndarray | None = None
    ) -> np.ndarray:
        """Joint torques (N m) for joint positions q (rad) and velocities v (rad/s)."""
