"""tulip_qp: push recovery of the humanoid TULip with the thesis's VMC and a QP controller.

Robots come from URDFs through Pinocchio (:mod:`tulip_qp.model`), pushes are
simulated with Pinocchio forward dynamics (:mod:`tulip_qp.simulation`), and
:mod:`tulip_qp.sweep` finds the largest push each controller survives.
"""

from tulip_qp.model import ModelError, Robot, load_robot
from tulip_qp.push import GaussianPush
from tulip_qp.simulation import RunLog, SimulationConfig, Simulator, simulate

__version__ = "0.1.0"
__all__ = ["GaussianPush", "ModelError", "Robot", "RunLog", "SimulationConfig", "Simulator", "load_robot", "simulate"]
