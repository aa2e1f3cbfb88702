"""The plan's constraint rows at one node, and their Jacobians, from Pinocchio's RNEA derivatives.

With joint accelerations as the plan's inputs, the dynamics of the plan are a double integrator
(exact); every nonlinearity of the robot sits in what the accelerations cost: the generalised force
of the free-foot model (:attr:`tulip_qp.model.Robot.floating_model`, the foot held still where the
QP's estimate puts it at the plan's start, :meth:`NodeRows.set_foot`; at the origin on the fixed
foot) that realises ``(q, v, a)`` under the observed push ``tau_ext``,

    F(q, v, a) = RNEA(q, v, a) - tau_ext = [F_x, F_z, M_y, tau_1 .. tau_n]

(the foot rows are the ground wrench about the foot's origin, as the QP's foot rows
``M_fj a + h_f - tau_ext,f = B f``; the joint rows the joint torques). With both sole edges at the
sole height ``z_s`` (the flat foot; :meth:`NodeRows.set_foot` for a pitched one), the normal forces
at heel and toe follow from the wrench:

    f_z,heel = (M_y - z_s F_x + x_toe F_z) / (x_toe - x_heel)
    f_z,toe  = F_z - f_z,heel

The rows of one node, in this order, with their bounds (:meth:`NodeRows.bounds`):

    tau_j            in [-effort_j, effort_j]   for each joint without a mechanical stop
    f_z,heel, f_z,toe  >= f_min                 (the CoP inside the foot: thesis eq. 7-2 with the true F_z)
    F_x - mu' F_z    <= 0,  -F_x - mu' F_z <= 0 (friction; heel and toe share F_x as their F_z)
    F_z              >= F_min

A joint resting on a mechanical stop (the TULip knee) is held still by the plan: its torque is
whatever the chain needs less the stop's share, so it has no torque row. The Jacobians with
respect to the planned joints' ``(q, v, a)`` come from ``pinocchio.computeRNEADerivatives``
(Carpentier & Mansard 2018; Pinocchio fills the whole mass matrix ``dF/da``), analytic, one pass per node.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from tulip_qp.model import Robot
from tulip_qp.qp.state import FOOT

#: Ground-wrench rows of the generalised force: F_x, F_z, M_y.
FX, FZ, MY = 0, 1, 2


class NodeRows:
    """Values and Jacobians of one node's constraint rows (module docstring).

    Parameters
    ----------
    robot
        The robot.
    planned
        Indices in q of the joints the plan moves; the others are held at their position.
    torque_joints
        Indices in q of the joints with a torque row (those without a mechanical stop).
    min_edge_force, min_normal_force
        ``f_min`` at heel and toe and ``F_min`` for F_z (N).
    friction
        ``mu'``, the friction coefficient the plan may use (-).
    nodes
        Most nodes one :meth:`evaluate` call takes (its buffers are allocated here).
    """

    def __init__(
        self,
        robot: Robot,
        planned: list[int],
        torque_joints: list[int],
        min_edge_force: float,
        min_normal_force: float,
        friction: float,
        nodes: int,
    ) -> None:
        self.model = robot.floating_model
        self.data = self.model.createData()
        model = self.model
        heel, toe = (model.frames[model.getFrameId(name)].placement.translation for name in ("heel", "toe"))
        if abs(heel[2] - toe[2]) > 1e-9:
            raise ValueError("the plan's CoP rows need heel and toe at the same height")
        self._edges = (float(heel[0]), float(toe[0]), float(heel[2]))  # heel x, toe x, sole z (foot frame)
        self.planned = [FOOT + j for j in planned]
        torques = [FOOT + j for j in torque_joints]
        wrench_map = np.zeros((5 + len(torques), model.nv))  # rows of the node from F
        for row, column in enumerate(torques):
            wrench_map[row, column] = 1.0
        n = len(torques)
        self._heel_row = n  # the heel's and toe's normal-force rows, set by set_foot
        wrench_map[n + 2, [FX, FZ]] = 1.0, -friction
        wrench_map[n + 3, [FX, FZ]] = -1.0, -friction
        wrench_map[n + 4, FZ] = 1.0
        self.wrench_map = wrench_map
        self.rows = len(wrench_map)
        effort = robot.effort_limit[torque_joints]
        inf = np.inf
        self.lower = np.concatenate([-effort, [min_edge_force, min_edge_force, -inf, -inf, min_normal_force]])
        self.upper = np.concatenate([effort, [inf, inf, 0.0, 0.0, inf]])
        self._values = (np.zeros(model.nv), np.zeros(model.nv), np.zeros(model.nv))
        self._configuration = np.zeros((nodes, model.nv))
        self._velocity = np.zeros((nodes, model.nv))
        self._acceleration = np.zeros((nodes, model.nv))
        self._force = np.zeros((nodes, model.nv))
        self._derivatives = np.zeros((3, nodes, model.nv, model.nv))  # dtau/dq, dtau/dv, dtau/da per node
        self.set_foot(np.zeros(FOOT))

    def set_foot(self, foot: np.ndarray) -> None:
        """Hold the foot still at ``foot = [x, z, pitch]`` (m, m, rad about +y) in the rows that follow.

        The edges move with the foot's pitch: at world offsets ``r = R_y(pitch) p`` from the foot's
        origin, with ``F_x`` taken at their mean height ``r_z`` (they differ by ``L sin(pitch)``,
        under a millimetre on a foot that rocks), the heel's normal force is
        ``(M_y - r_z F_x + r_x,toe F_z) / (r_x,toe - r_x,heel)``; the toe's is ``F_z`` less it.
        """
        self.foot = np.array(foot, dtype=float)
        heel_x, toe_x, sole_z = self._edges
        c, s = math.cos(self.foot[2]), math.sin(self.foot[2])
        heel_world_x, toe_world_x = c * heel_x + s * sole_z, c * toe_x + s * sole_z
        mean_height = -0.5 * s * (heel_x + toe_x) + c * sole_z
        heel_row = np.array([-mean_height, toe_world_x, 1.0]) / (toe_world_x - heel_world_x)
        self.wrench_map[self._heel_row, :FOOT] = heel_row
        self.wrench_map[self._heel_row + 1, :FOOT] = np.array([0.0, 1.0, 0.0]) - heel_row
        self._configuration[:, :FOOT] = self.foot
        self._values[0][:FOOT] = self.foot

    def evaluate(
        self, q: np.ndarray, v: np.ndarray, a: np.ndarray, external: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Row values ``g`` (K, rows) and Jacobians ``dg/dq, dg/dv, dg/da`` (K, rows, planned) at K nodes.

        ``q, v, a`` (K, nq) are joint states (rad, rad/s, rad/s^2), ``external`` (K, nv) the push's
        generalised force on the free-foot model's coordinates (N, N m).
        """
        nodes = len(q)
        self._configuration[:nodes, FOOT:], self._velocity[:nodes, FOOT:], self._acceleration[:nodes, FOOT:] = q, v, a
        model, data, planned = self.model, self.data, self.planned
        force, derivatives = self._force[:nodes], self._derivatives[:, :nodes]
        for k in range(nodes):
            derivatives[:, k] = pin.computeRNEADerivatives(
                model, data, self._configuration[k], self._velocity[k], self._acceleration[k]
            )
            force[k] = data.tau
        # the planned columns once for all nodes: per node, three fancy-indexed copies cost more than RNEA
        dq, dv, da = derivatives[..., planned]
        rows = self.wrench_map
        return (force - external) @ rows.T, rows @ dq, rows @ dv, rows @ da

    def values(self, q: np.ndarray, v: np.ndarray, a: np.ndarray, external: np.ndarray) -> np.ndarray:
        """Row values only (one RNEA pass), for checks."""
        configuration, velocity, acceleration = self._values
        configuration[FOOT:], velocity[FOOT:], acceleration[FOOT:] = q, v, a  # the foot: set_foot's
        return self.wrench_map @ (pin.rnea(self.model, self.data, configuration, velocity, acceleration) - external)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lower, upper)`` of the rows."""
        return self.lower, self.upper
