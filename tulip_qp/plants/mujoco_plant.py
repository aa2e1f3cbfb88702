"""MuJoCo as a second, independent physics engine: the fixed-foot and the free-foot plant.

The MJCF comes from the Robot's Pinocchio numbers (:mod:`tulip_qp.plants.mjcf`),
so both engines simulate the same rigid bodies; what differs is the engine:
MuJoCo's recursive dynamics, its RK4 and, for the free foot, its soft contact.

Each control step (period ``dt``, torques held) is ``substeps`` MuJoCo RK4
steps of ``dt / substeps``. At the start of every MuJoCo step the plant sets

- ``qfrc_applied`` of the joints: the torques plus the mechanical stops
  (:mod:`tulip_qp.plants.stops`) of the step's start state;
- ``xfrc_applied`` of the push body: the push force F = [F_d(t), 0, 0] (N, world)
  at the push point p, moved to the body CoM c as MuJoCo wants it, i.e. the
  force F and the torque (p - c) x F.

MuJoCo holds both over its step, where Pinocchio's RK4 re-evaluates them in
every stage: the engines agree to roundoff without push and stops, to O(h)
of the forcing's change within a step with them. A stop held over a step is
an explicit damper, stable only for h d < 2 I (d the stop damping, I the
joint's effective inertia 1 / (M^-1)_jj): TULip's knee stop (d = 100 N m s/rad,
I = 0.04 kg m^2 with the foot fixed) needs h < 0.8 ms, i.e. ``substeps >= 2``
at 1 kHz, or the knee bounces off its stop.

Fixed foot (:class:`MujocoFixedFoot`): the foot is the world. The ground
wrench on the foot is the interaction wrench that the world passes to the
ankle body (MuJoCo's ``cfrc_int``, [torque, force] about the subtree CoM c_s,
world axes; moved to the world origin, M_o = M_c + c_s x F) plus the foot's
weight; the ankle torque is saturated so the CoP stays in the foot exactly as
:class:`tulip_qp.plants.fixed_foot.PinocchioFixedFoot` does (:func:`tulip_qp.plants.base.cop_limited`).

Free foot (:class:`MujocoFootContact`): the foot is a body on the floor
under MuJoCo's soft contact (``config.mujoco_solref``, ``mujoco_solimp``,
Coulomb ``config.friction``); ``reset`` puts it at its static equilibrium.
Only push model ``"force"`` is supported: the thesis's printed generalised
force has no point of application.
"""

from __future__ import annotations

from functools import partial

import numpy as np
from numba import njit

from tulip_qp.dynamics import cross
from tulip_qp.model import Robot
from tulip_qp.plants.base import StepReport, cop_limited, fixed_foot_step
from tulip_qp.plants.mjcf import FOOT_BODY, FOOT_JOINTS, body_name, mjcf_from_robot
from tulip_qp.plants.stops import MechanicalStops
from tulip_qp.push import GaussianPush, PushApplicator

try:
    import mujoco
except ImportError:  # only engine "mujoco" needs it; the plants say how to install it
    mujoco = None

DEFAULT_SOLREF = (0.02, 1.0)
DEFAULT_SOLIMP = (0.9, 0.95, 0.001, 0.5, 2.0)
MISSING = "engine 'mujoco' needs the mujoco package: install the mujoco extra: pip install -e '.[mujoco]'"


@njit(cache=True)
def contact_sums(
    local: np.ndarray,
    frames: np.ndarray,
    positions: np.ndarray,
    geoms: np.ndarray,
    sole: int,
    rotation: np.ndarray,
    origin: np.ndarray,
    middle_x: float,
    wrench: np.ndarray,
    forces: np.ndarray,
) -> None:
    """Add up the contacts' forces (``local``: ``mj_contactForce``'s, per contact) into the wrench
    about the world origin and the heel's and toe's forces (:meth:`MujocoFootContact.contact_wrench`).

    Compiled (numba): on four contacts the numpy version cost 80 us a control step.
    """
    for k in range(len(local)):
        sign = 1.0 if geoms[k, 1] == sole else -1.0
        force = np.zeros(3)
        torque_y = 0.0
        for i in range(3):  # frame^T f: the frame's rows are the contact's axes in the world
            for j in range(3):
                force[i] += sign * frames[k, 3 * j + i] * local[k, j]
            torque_y += sign * frames[k, 3 * i + 1] * local[k, 3 + i]
        wrench[0] += force[0]
        wrench[1] += force[2]
        wrench[2] += positions[k, 2] * force[0] - positions[k, 0] * force[2] + torque_y
        along = 0.0  # x of the contact in the foot frame: rotation^T (p - origin), its first entry
        for i in range(3):
            along += rotation[3 * i] * (positions[k, i] - origin[i])
        slot = 0 if along < middle_x else 2
        forces[slot] += force[0]
        forces[slot + 1] += force[2]


class _MujocoPlant:
    """What both MuJoCo plants share: the model, the joint indices, the inputs of a step."""

    free_foot: bool

    def __init__(self, robot: Robot, config) -> None:
        if mujoco is None:
            raise ImportError(MISSING)
        self.robot = robot
        self.config = config
        xml = mjcf_from_robot(
            robot,
            self.free_foot,
            friction=config.friction,
            solref=tuple(getattr(config, "mujoco_solref", DEFAULT_SOLREF)),
            solimp=tuple(getattr(config, "mujoco_solimp", DEFAULT_SOLIMP)),
            timestep=config.dt / config.substeps,
            integrator="RK4",
        )
        #: MuJoCo model and data, public for inspection (tests, viewers); the plant owns the state in ``data``.
        self.model = mujoco.MjModel.from_xml_string(xml)
        self.data = mujoco.MjData(self.model)
        joints = [self.model.joint(name) for name in robot.joint_names]
        self.qpos_index = np.array([int(joint.qposadr[0]) for joint in joints])
        self.dof_index = np.array([int(joint.dofadr[0]) for joint in joints])
        self.stops = MechanicalStops(robot, config.stop_joints, config.stop_stiffness, config.stop_damping)
        self.applicator: PushApplicator | None = None
        self._push_body = 0
        self._push_point = np.zeros(3)

    def reset(self, q: np.ndarray, v: np.ndarray, push: GaussianPush) -> None:
        """Joint state (q, v) (rad, rad/s), everything else at MuJoCo's reset values, ``push`` to come."""
        if push.model != "force":
            raise ValueError(f"engine mujoco supports only push model 'force', got '{push.model}'")
        self.applicator = PushApplicator(self.robot, push)
        frame = self.robot.model.frames[self.applicator.frame_id]
        self._push_body = self._body(frame.parentJoint)
        # the push point in its parent joint's frame, which is the MuJoCo body frame
        self._push_point = np.asarray(frame.placement.act(self.applicator.point), dtype=float)
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[self.qpos_index] = q
        self.data.qvel[self.dof_index] = v
        mujoco.mj_forward(self.model, self.data)

    def joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint positions (rad) and velocities (rad/s) in ``robot.joint_names`` order (copies)."""
        return self.data.qpos[self.qpos_index].copy(), self.data.qvel[self.dof_index].copy()

    def load(self, tau: np.ndarray, t: float) -> None:
        """Set MuJoCo's inputs for the current state at time t: torques plus stops, the push (module docstring).

        Runs MuJoCo's kinematics of the current ``qpos`` while a push acts (the push point moves with
        it), no dynamics.
        """
        model, data = self.model, self.data
        q, v = data.qpos[self.qpos_index], data.qvel[self.dof_index]
        data.qfrc_applied[:] = 0.0
        data.qfrc_applied[self.dof_index] = np.asarray(tau, dtype=float) + self.stops.torque(q, v)
        body = self._push_body
        force_x = self.applicator.push.force(t)
        data.xfrc_applied[:] = 0.0
        if force_x == 0.0:  # nothing to place: MuJoCo's step runs its own kinematics
            return
        mujoco.mj_kinematics(model, data)
        force = np.array([force_x, 0.0, 0.0])
        point = data.xpos[body] + data.xmat[body].reshape(3, 3) @ self._push_point
        data.xfrc_applied[body, :3] = force
        data.xfrc_applied[body, 3:] = cross(point - data.xipos[body], force)

    def _body(self, joint_id: int) -> int:
        """MuJoCo body id of Pinocchio joint ``joint_id``'s body (joint 0: the foot, or the world)."""
        if joint_id == 0:
            return self.model.body(FOOT_BODY).id if self.free_foot else 0
        return self.model.body(body_name(self.robot.model, joint_id)).id


class MujocoFixedFoot(_MujocoPlant):
    """Fixed flat foot in MuJoCo with the CoP-limited ankle (module docstring); ``config``: SimulationConfig."""

    free_foot = False

    def __init__(self, robot: Robot, config) -> None:
        super().__init__(robot, config)
        self._ankle_body = self._body(robot.model.getJointId("ankle_pitch"))

    def foot_state(self) -> tuple[np.ndarray, np.ndarray]:
        """The foot does not move: zeros."""
        return np.zeros(3), np.zeros(3)

    def wrench(self, tau: np.ndarray, t: float) -> np.ndarray:
        """Ground wrench [F_x, F_z, M_y] (N, N m, about the world origin) on the foot now, torques ``tau`` at t.

        No CoP limit here: the wrench that ``tau`` (plus stops and push) would produce. Leaves MuJoCo's
        data forwarded with these inputs.
        """
        model, data = self.model, self.data
        self.load(tau, t)
        mujoco.mj_forward(model, data)
        mujoco.mj_rnePostConstraint(model, data)
        body = self._ankle_body
        torque, force = data.cfrc_int[body, :3], data.cfrc_int[body, 3:]
        moment = torque + cross(data.subtree_com[model.body_rootid[body]], force)
        return np.array([force[0], force[2], moment[1]]) + self.robot.foot_weight_wrench

    def step(self, tau: np.ndarray, t: float) -> StepReport:
        """``substeps`` MuJoCo steps, each with the CoP limit of its start state; reports the first."""
        robot, config = self.robot, self.config

        def advance(applied: np.ndarray, time: float, h: float) -> None:
            self.load(applied, time)  # the probe of cop_limited may have been the last load
            mujoco.mj_step(self.model, self.data)

        def limit(time: float) -> tuple[np.ndarray, np.ndarray, bool]:
            return cop_limited(robot, config.cop_limit, tau, partial(self.wrench, t=time))

        return fixed_foot_step(robot, config, t, limit, advance, self.wrench)


#: An edge's least force over a step's substeps is read where its force at the step's start is below
#: this (N): a substep changes an edge's force by far less (``tests/test_mujoco_engine.py`` checks every
#: substep on hard pushes), and each read costs a pass over MuJoCo's contacts.
EDGE_FORCE_GATE = 20.0


class MujocoFootContact(_MujocoPlant):
    """Free foot on the floor under MuJoCo's soft contact (module docstring); ``config``: SimulationConfig."""

    free_foot = True

    def __init__(self, robot: Robot, config) -> None:
        super().__init__(robot, config)
        joints = [self.model.joint(name) for name in FOOT_JOINTS]
        self.foot_qpos = np.array([int(joint.qposadr[0]) for joint in joints])
        self.foot_dof = np.array([int(joint.dofadr[0]) for joint in joints])
        self._foot = self.model.body(FOOT_BODY).id
        self._sole = self.model.geom("sole").id

    def reset(self, q: np.ndarray, v: np.ndarray, push: GaussianPush) -> None:
        """Joint state (q, v); the foot at x = 0 and at the static equilibrium of the robot at rest.

        Unknowns: foot height z (m) and pitch (rad). At zero velocity, with joint torques equal to the
        joint rows of ``qfrc_bias`` (gravity compensation), the foot's z and pitch accelerations must
        vanish; the floor's soft contact then carries the robot's weight and moment. Where no such
        pose exists (the CoM beyond an edge), the foot starts flat at the height that carries the weight.
        """
        super().reset(q, v, push)
        model, data = self.model, self.data
        data.qvel[:] = 0.0

        def residual(unknowns: np.ndarray) -> np.ndarray:
            data.qpos[self.foot_qpos] = [0.0, unknowns[0], unknowns[1]]
            data.qfrc_applied[:] = 0.0
            mujoco.mj_forward(model, data)
            data.qfrc_applied[self.dof_index] = data.qfrc_bias[self.dof_index]
            mujoco.mj_forward(model, data)
            return data.qacc[self.foot_dof[1:]].copy()

        # start inside the floor: at zero penetration MuJoCo's contact has no force and no gradient
        from scipy.optimize import root  # here: scipy.optimize costs 0.9 s to import

        solution = root(residual, np.array([-1e-4, 0.0]), method="hybr", tol=1e-14)
        pose = solution.x
        if not solution.success:
            # no equilibrium (the CoM is not over the sole: the robot will tip): the foot starts flat,
            # sunk in as far as carries the weight
            height = root(lambda z: residual(np.array([z[0], 0.0]))[:1], np.array([-1e-4]), tol=1e-14)
            pose = np.array([height.x[0], 0.0])
        data.qpos[self.foot_qpos] = [0.0, pose[0], pose[1]]
        data.qvel[self.dof_index] = v
        data.qfrc_applied[:] = 0.0
        mujoco.mj_forward(model, data)

    def foot_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Foot ``[x, z, pitch]`` (m, m, rad about +y) and rates (copies)."""
        return self.data.qpos[self.foot_qpos].copy(), self.data.qvel[self.foot_dof].copy()

    def contact_wrench(self) -> tuple[np.ndarray, np.ndarray]:
        """The floor's action on the foot in MuJoCo's current (forwarded) data.

        Returns the wrench [F_x, F_z, M_y] (N, N m, about the world origin) of all foot-floor contacts
        and ``[f_x_heel, f_z_heel, f_x_toe, f_z_toe]`` (N, world): a contact is the heel's if it lies
        behind the middle of the sole in the foot frame, else the toe's. ``mj_contactForce`` gives the
        force of geom1 on geom2 in the contact frame (rows of ``contact.frame``: normal from geom1 to
        geom2, then the tangents), so it is rotated to world by frame^T and negated if the sole is geom1.
        """
        model, data = self.model, self.data
        count = data.ncon
        wrench, forces = np.zeros(3), np.zeros(4)
        if count == 0:
            return wrench, forces
        # MuJoCo's force of each contact, then the sums in one kernel over the contact list's arrays
        local = np.zeros((count, 6))
        for index in range(count):
            mujoco.mj_contactForce(model, data, index, local[index])
        contacts = data.contact
        rotation, origin = data.xmat[self._foot], data.xpos[self._foot]
        contact_sums(
            local,
            contacts.frame[:count],
            contacts.pos[:count],
            contacts.geom[:count],
            self._sole,
            rotation,
            origin,
            self.robot.foot_middle_x,
            wrench,
            forces,
        )
        return wrench, forces

    def step(self, tau: np.ndarray, t: float) -> StepReport:
        """``substeps`` MuJoCo steps with ``tau`` (N m) held; reports the contact at the step start and
        each edge's least normal force over the substeps' ends, where the start is within
        :data:`EDGE_FORCE_GATE` of unloading an edge (after ``mj_step`` with RK4, MuJoCo's contact
        forces are those of the substep's end state: ``tests/test_mujoco_engine.py``)."""
        h = self.config.dt / self.config.substeps
        self.load(tau, t)
        mujoco.mj_forward(self.model, self.data)
        wrench, forces = self.contact_wrench()
        lowest = forces[1::2].copy()
        near = lowest.min() < EDGE_FORCE_GATE
        for substep in range(self.config.substeps):
            self.load(tau, t + substep * h)  # the state moved: the stops and the push point with it
            mujoco.mj_step(self.model, self.data)
            if near and substep < self.config.substeps - 1:  # the last end is the next step's start
                np.minimum(lowest, self.contact_wrench()[1][1::2], out=lowest)
        return StepReport(np.array(tau, dtype=float), wrench, forces, False, edge_force_min=lowest)
