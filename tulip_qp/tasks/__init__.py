"""QP tasks (soft objectives), one class per module; each adds weighted least-squares rows to a QpProblem."""

from tulip_qp.tasks.base import Task
from tulip_qp.tasks.linear_momentum import IcpMomentumTask
from tulip_qp.tasks.posture import PostureTask
from tulip_qp.tasks.regularization import RegularizationTask
from tulip_qp.tasks.trunk_orientation import TrunkOrientationTask

__all__ = ["IcpMomentumTask", "PostureTask", "RegularizationTask", "Task", "TrunkOrientationTask"]
