"""QP constraints (hard rows and variable bounds), one class per module; each fills and returns its rows."""

from tulip_qp.qp.constraints.base import Constraint, VariableBounds
from tulip_qp.qp.constraints.contact_forces import ContactForceConstraint
from tulip_qp.qp.constraints.dynamics import FootDynamics
from tulip_qp.qp.constraints.friction import FrictionConstraint
from tulip_qp.qp.constraints.joint_limits import JointLimitConstraint, acceleration_bounds, viability_upper_bound
from tulip_qp.qp.constraints.knee_stop import MechanicalStopConstraint
from tulip_qp.qp.constraints.normal_force import NormalForceConstraint
from tulip_qp.qp.constraints.torque_limits import TorqueLimitConstraint
from tulip_qp.qp.constraints.torque_rate import TorqueRateConstraint

__all__ = [
    "Constraint",
    "ContactForceConstraint",
    "FootDynamics",
    "FrictionConstraint",
    "JointLimitConstraint",
    "MechanicalStopConstraint",
    "NormalForceConstraint",
    "TorqueLimitConstraint",
    "TorqueRateConstraint",
    "VariableBounds",
    "acceleration_bounds",
    "viability_upper_bound",
]
