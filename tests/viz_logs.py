"""Short run logs shared by the viz tests (simulated once per test session, a few seconds in all)."""

from __future__ import annotations

from functools import cache

from tulip_qp.controllers import make_controller
from tulip_qp.model import load_robot
from tulip_qp.push import GaussianPush
from tulip_qp.simulation import RunLog, SimulationConfig, simulate


@cache
def run(model: str, controller: str, impulse: float, duration: float = 1.0, contact: str = "fixed") -> RunLog:
    """One push run, cut at ``duration`` s (a fall ends it earlier); ``contact="foot"``: on a free foot."""
    robot = load_robot(model)
    config = SimulationConfig(contact=contact) if contact != "fixed" else None
    return simulate(
        robot, make_controller(controller, robot), GaussianPush.from_impulse(impulse), config, duration=duration
    )


def foot_run() -> RunLog:
    """The DIPM on a free foot pushed by 7 N s: the heel lifts and the foot tips over the toe within 1 s."""
    return run("dipm", "vmc-ankle", 7.0, contact="foot")


def four_runs() -> list[RunLog]:
    """Two recoveries and two falls of the DIPM and TULip (the falls: CoM over the toe, hip out of range)."""
    return [
        run("dipm", "vmc-ankle", 5.0),
        run("dipm", "vmc-ankle", 6.0),
        run("dipm", "vmc-hip-ankle", 6.0),
        run("tulip", "vmc-hip-ankle", 5.0),
    ]
