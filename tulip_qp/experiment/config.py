"""The experiment-grade simulation: which effects of the real robot are on, the controllers' settings, one search.

Each effect is a switch of :class:`Effects` (the package docstring says what each models);
:func:`job` is one largest-push search of the experiment with the experiment's gains (Tables 9-1
and 9-2), the QP's and the MPC's derived from the hardware simulated (:mod:`tulip_qp.qp.hardware_settings`).
"""

from __future__ import annotations

from dataclasses import dataclass

from tulip_qp.qp.hardware_settings import DeclaredHardware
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


def controller_options(controller: str, config: SimulationConfig, derived: bool = True) -> tuple:
    """Constructor options: the experiment's VMC gains; for the QP and the MPC the hardware ``config``
    simulates, declared to them, from which they derive their settings
    (:mod:`tulip_qp.qp.hardware_settings`); ``derived`` False: the default settings."""
    if controller in EXPERIMENT_GAINS:
        return (("gains", EXPERIMENT_GAINS[controller]),)
    return (("hardware", DeclaredHardware.of(config)),) if derived else ()


def job(
    model: str, controller: str, effects: Effects, engine: str = "pinocchio", seed: int = 0, derived: bool = True
) -> SweepJob:
    """One largest-push search of the experiment (``derived``: the QP's settings derived from the
    simulated hardware, else its defaults)."""
    config = effects.config(engine, seed)
    return SweepJob(
        model=model,
        controller=controller,
        controller_options=controller_options(controller, config, derived),
        step=0.16,
        maximum=10.0,
        tolerance=0.01,
        config=config,
        disturbance="rod" if effects.rod else "gaussian",
    )
