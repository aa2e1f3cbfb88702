"""The job of a largest-push search: model, controller and push settings, checked where they enter."""

from __future__ import annotations

import numbers
from collections.abc import Callable
from dataclasses import dataclass, field

from tulip_qp.controllers import CONTROLLERS, make_controller
from tulip_qp.hardware.rod import RodParameters, theoretical_impulse
from tulip_qp.model import load_robot
from tulip_qp.push import DEFAULT_SIGMA, MAX_IMPULSE, MAX_SIGMA, PUSH_MODELS, GaussianPush, PushApplicator
from tulip_qp.simulation import SimulationConfig
from tulip_qp.validation import check_choice, check_number

DISTURBANCES = ("gaussian", "rod")
#: The rod is released at most this fraction of its cable length before the impact position.
ROD_REACH = 0.9


@dataclass(frozen=True)
class SweepJob:
    """One largest-push search: model, controller and push settings.

    ``push_frame`` is the push point (:mod:`tulip_qp.push`): a frame of the URDF (default its ``push``
    frame), ``"trunk_com"``, or a height above the hip in m on the trunk. ``controller_options``
    go to :func:`tulip_qp.controllers.make_controller` (e.g. ``gains``, ``solver``).
    ``disturbance`` ``"gaussian"`` (eq. 4-3, of width ``sigma``) or ``"rod"`` (the thesis's
    disturbance rod, :mod:`tulip_qp.hardware.rod`, of parameters ``rod``): the rod's search runs over its
    theoretical impulse (eq. 8-6, which sets the release distance d_2); what it reports is the
    impulse it delivered, the integral of its contact force, as the thesis's load cell measured.
    The search (:mod:`tulip_qp.search`): ``step`` (N s) is the width of the start bracket when it
    starts from the estimate, ``maximum`` the largest impulse it tries, ``tolerance`` the width of
    the final bracket.
    """

    model: str
    controller: str
    push_frame: str | float = "push"
    push_model: str = "force"
    sigma: float = DEFAULT_SIGMA
    direction: int = 1
    controller_options: tuple = ()
    step: float = 0.16
    maximum: float = 20.0
    tolerance: float = 0.01
    config: SimulationConfig = field(default_factory=SimulationConfig)
    disturbance: str = "gaussian"
    rod: RodParameters = field(default_factory=RodParameters)

    def __post_init__(self) -> None:
        """Check every setting here, where it enters: a bad one would otherwise surface in a worker
        process or, for ``step`` and ``maximum``, make the search endless."""
        for name, known in (
            ("controller", CONTROLLERS),
            ("push_model", PUSH_MODELS),
            ("disturbance", DISTURBANCES),
            ("direction", (1, -1)),
        ):
            check_choice("sweep", name, getattr(self, name), known)
        # a frame name or a height; whether the robot has that frame, or a trunk at that height, is
        # checked where the robot is loaded
        if isinstance(self.push_frame, bool) or not isinstance(self.push_frame, str | numbers.Real):
            raise ValueError(f"push_frame must be a frame name or a height in m, got {self.push_frame!r}")
        if isinstance(self.push_frame, numbers.Real):
            check_number("sweep", "push height", self.push_frame, why="m above the hip")
        # ``maximum`` is named as the command line's --max-impulse, as in the rod's message below
        check_number(
            "sweep", "sigma", self.sigma, 0, MAX_SIGMA, strict_minimum=True, unit="s", why="a push, not a lean"
        )
        check_number("sweep", "step", self.step, 0, strict_minimum=True, unit="N s")
        check_number("sweep", "max impulse", self.maximum, 0, MAX_IMPULSE, strict_minimum=True, unit="N s")
        check_number("sweep", "tolerance", self.tolerance, 0, strict_minimum=True, unit="N s")
        if self.step < self.tolerance:
            raise ValueError(
                f"step {self.step} N s is below the tolerance {self.tolerance} N s: the start bracket must be wider"
            )
        if self.maximum < self.step:
            raise ValueError(f"max impulse {self.maximum} N s is below the step {self.step} N s: nothing to search")
        if not isinstance(self.config, SimulationConfig):
            raise ValueError(f"config must be a SimulationConfig, got {type(self.config).__name__}")
        if self.disturbance == "rod":
            reach = theoretical_impulse(ROD_REACH * self.rod.cable_length, self.rod)
            if not self.maximum <= reach:
                raise ValueError(
                    f"max impulse {self.maximum} N s is beyond what the rod's {self.rod.cable_length} m cables "
                    f"reach (d_2 <= {ROD_REACH} l: {reach:.2f} N s)"
                )


def check_settings(models, controllers, push_frame, options: Callable[[str], dict]) -> None:
    """Load each of ``models``, find its ``push_frame`` and build each of ``controllers`` with
    ``options(controller)``: a bad model, push frame or controller option fails here, with a clear
    message, not in a worker process once the searches have started."""
    for model in models:
        robot = load_robot(model)
        PushApplicator(robot, GaussianPush(0.0, frame=push_frame))
        for controller in controllers:
            make_controller(controller, robot, **options(controller))
