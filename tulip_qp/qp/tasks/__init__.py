"""QP tasks (soft objectives), one class per module; each fills and returns its weighted least-squares rows."""

from tulip_qp.qp.tasks.base import Task
from tulip_qp.qp.tasks.linear_momentum import IcpMomentumTask
from tulip_qp.qp.tasks.plan_tracking import PlanTrackingTask
from tulip_qp.qp.tasks.posture import PostureTask
from tulip_qp.qp.tasks.regularization import RegularizationTask
from tulip_qp.qp.tasks.trunk_orientation import TrunkOrientationTask

__all__ = ["IcpMomentumTask", "PlanTrackingTask", "PostureTask", "RegularizationTask", "Task", "TrunkOrientationTask"]
