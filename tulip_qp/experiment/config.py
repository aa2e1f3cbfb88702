"""The experiment-grade simulation: which effects of the real robot are on, the controllers' settings, one search.

Each effect is a switch of :class:`Effects` (the package docstring says what each models);
:func:`job` is one largest-push search of the experiment with the experiment's gains (Tables 9-1
and 9-2) or the QP's hardware settings (:data:`QP_HARDWARE`).
"""

from __future__ import annotations

from dataclasses import dataclass

from tulip_qp.hardware.actuators import SeaParameters
from tulip_qp.simulation import SimulationConfig
from tulip_qp.sweep import SweepJob

EFFECTS = ("foot", "sea", "sensing", "rod")
#: The experiment's gain presets (Tables 9-1 and 9-2).
EXPERIMENT_GAINS = {"vmc-ankle": "table-9-1", "vmc-hip-ankle": "table-9-2"}


@dataclass(frozen=True)
class Effects:
    """Which effects of the real robot a simulation has (:mod:`tulip_qp.experiment`)."""

    foot: bool = False
    sea: bool = False
    sensing: bool = False
    rod: bool = False

    @classmethod
    def all(cls) -> Effects:
        return cls(True, True, True, True)

    @property
    def names(self) -> list[str]:
        return [name for name in EFFECTS if getattr(self, name)]

    @property
    def label(self) -> str:
        names = self.names
        return "all effects" if len(names) == len(EFFECTS) else " + ".join(names) if names else "ideal"

    def config(self, engine: str = "pinocchio", seed: int = 0) -> SimulationConfig:
        """The simulator's settings with these effects."""
        return SimulationConfig(
            contact="foot" if self.foot else "fixed",
            actuator="sea" if self.sea else "ideal",
            sensing="thesis" if self.sensing else "ideal",
            sensing_seed=seed,
            engine=engine,
        )


#: QP settings for measured states and lagging actuators (README, experiment section): a lower ICP
#: gain (20 amplifies the encoders' velocity noise into CoP chatter between heel and toe),
#: velocities from the Kalman filter of :mod:`tulip_qp.qp.estimator` instead of differentiated
#: encoders, and no push observer (on noisy velocities and lagging torques its estimate destabilises
#: the loop). Table 4 of the experiment measures what each costs.
QP_HARDWARE: dict = {"icp_gain": 10.0, "acceleration_noise": 1.0, "observe_push": False}

#: ``h`` (s) of the torque-rate rows (:mod:`tulip_qp.qp.constraints.torque_rate`): the QP's torques
#: must be reachable by the series-elastic actuators within 10 ms, about the time constant of the
#: declared torque loop (1 / (2 pi 12.2 Hz) = 13 ms).
TORQUE_RATE_HORIZON = 0.01


def torque_rate_rows(sea: SeaParameters) -> tuple[float, float, float]:
    """The QP's torque-rate rows ``(k_s, w_max, h)`` from the declared actuator: its spring stiffness
    (N m/rad), its motor's speed limit at the joint (rad/s) and :data:`TORQUE_RATE_HORIZON`."""
    return (float(sea.spring_stiffness), float(sea.motor_speed_limit), TORQUE_RATE_HORIZON)


def controller_options(controller: str, hardware: bool = True, sea: SeaParameters | None = None) -> tuple:
    """Constructor options: the experiment's VMC gains; the QP's settings for measured states, with the
    torque-rate rows of the declared series-elastic actuators ``sea`` (None: torque sources, none)."""
    if controller in EXPERIMENT_GAINS:
        return (("gains", EXPERIMENT_GAINS[controller]),)
    if not hardware:
        return ()
    options = dict(QP_HARDWARE)
    if sea is not None:
        options["torque_rate"] = torque_rate_rows(sea)
    return tuple(sorted(options.items()))


def job(
    model: str, controller: str, effects: Effects, engine: str = "pinocchio", seed: int = 0, hardware: bool = True
) -> SweepJob:
    """One largest-push search of the experiment (``hardware``: the QP with :data:`QP_HARDWARE`)."""
    config = effects.config(engine, seed)
    sea = (config.sea or SeaParameters()) if effects.sea else None
    return SweepJob(
        model=model,
        controller=controller,
        controller_options=controller_options(controller, hardware, sea),
        step=0.16,
        maximum=10.0,
        tolerance=0.01,
        config=config,
        disturbance="rod" if effects.rod else "gaussian",
    )
