"""The closed loop linearised about standing: eigenvalues of one control step's map.

One control step maps the loop's state ``x_k`` to ``x_{k+1}``: the plant's state (its generalised
positions and velocities, the free foot's included), and what the controller carries from one
step to the next (the Kalman filter's estimate ``(q, v)`` and the QP's planned accelerations, its
input). About a state where the robot stands still, ``x* = F(x*)``, the loop is stable exactly when
every eigenvalue of the Jacobian ``A = dF/dx`` lies inside the unit circle (a discrete-time
system); an eigenvalue ``z`` is a mode of ``|ln z| / (2 pi dt)`` Hz that decays by ``|z|`` per
step. ``A`` is formed by central differences, one column per state, each a single step of the
simulator's own plant and controller from a perturbed copy of ``x*`` (the QP's active set does
not change under the 1e-7 perturbations, so the step is linear there).

Scope: MuJoCo's free foot, whose whole state is its ``qpos`` and ``qvel`` (Pinocchio's rigid
foot switches between contact modes, its compliant one keeps stiction anchors), with torque
sources and the true state (no actuator or sensing model: quantisation is not differentiable), and
no push observer. The foot's horizontal position is left out of ``x``: a level floor looks the
same everywhere, so it would only add an eigenvalue 1. This is how issue 21's first mechanism
shows as a number: the QP's hardware settings with a velocity filter fed the ankle's angle to a
rocking foot make the loop unstable (docs/experiment.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tulip_qp.posture import equilibrium_posture
from tulip_qp.push import GaussianPush
from tulip_qp.simulation import Simulator

#: Perturbation of each state for the central differences (rad, m, rad/s, rad/s^2).
STEP = 1e-7


@dataclass(frozen=True)
class LoopSpectrum:
    """The closed loop's eigenvalues about standing and its least stable mode.

    Attributes
    ----------
    eigenvalues : ndarray
        Of the one-step Jacobian (complex), largest modulus first.
    radius : float
        The largest modulus: below 1 stable, above 1 unstable.
    frequency : float
        Of the mode with the largest modulus (Hz; 0 for a real eigenvalue).
    residual : float
        ``max |F(x*) - x*|``: how still the state linearised about was.
    """

    eigenvalues: np.ndarray
    radius: float
    frequency: float
    residual: float


class ClosedLoop:
    """One control step of a simulator's plant and a QP controller as a map of the loop's state.

    Parameters
    ----------
    simulator
        A :class:`~tulip_qp.simulation.Simulator` with MuJoCo's free foot, torque sources and the true state.
    controller
        A QP controller (:class:`tulip_qp.controllers.qp.QpController`).
    """

    def __init__(self, simulator: Simulator, controller) -> None:
        config = simulator.config
        if config.contact != "foot" or config.engine != "mujoco":
            raise ValueError("closed loop: MuJoCo's free foot only (module docstring)")
        if config.actuator != "ideal" or config.sensing != "ideal":
            raise ValueError("closed loop: torque sources and the true state only")
        if getattr(controller, "observer", None) is not None:
            raise ValueError("closed loop: the push observer's memory is not in the state; use observe_push=False")
        self.simulator, self.controller = simulator, controller
        self._foot_x, self._warm = 0.0, None
        self._x_index = int(simulator.plant.foot_qpos[0])  # the foot's horizontal slide in qpos
        self._kept = np.delete(np.arange(simulator.plant.model.nq), self._x_index)
        self.plant = simulator.plant
        self.robot = simulator.robot

    def stand(self, duration: float = 1.5) -> np.ndarray:
        """Bring the loop to rest (a run of ``duration`` s after a negligible push, from the equilibrium)
        and return its state, the filter's estimate set to the true joint state it converges to."""
        controller, simulator = self.controller, self.simulator
        q0 = equilibrium_posture(self.robot, controller, controller.icp_desired, simulator.stop_torque)
        simulator.run(controller, GaussianPush.from_impulse(1e-6), q0, duration=duration)
        data = self.plant.data
        self._foot_x = float(data.qpos[self._x_index])
        self._warm = data.qacc_warmstart.copy()
        estimator = controller.velocity_estimator
        if estimator is not None:
            estimator.q, estimator.v = self.plant.joint_state()
        return self.state()

    def state(self) -> np.ndarray:
        """``x``: the plant's positions (the foot's x left out) and velocities, then the filter's
        (q, v), then the planned accelerations."""
        data = self.plant.data
        parts = [data.qpos[self._kept], data.qvel]
        estimator = self.controller.velocity_estimator
        if estimator is not None:
            parts += [estimator.q, estimator.v]
        parts.append(self.controller.planned_acceleration)
        return np.concatenate([np.asarray(p, dtype=float) for p in parts])

    def step(self, x: np.ndarray) -> np.ndarray:
        """``F(x)``: set the loop to ``x``, run one control step, return the new state."""
        self.set_state(x)
        plant, robot = self.plant, self.robot
        q, v = plant.joint_state()
        foot_q, foot_v = plant.foot_state()
        tau = self.controller(q, v, foot=(foot_q, foot_v))
        tau = np.minimum(np.maximum(tau, -robot.effort_limit), robot.effort_limit)
        plant.step(tau, 1.0)  # long after the push: the time only enters through it
        return self.state()

    def jacobian(self) -> np.ndarray:
        """``dF/dx`` at the present state by central differences, one column per state; the loop is
        left in that state."""
        x = self.state()
        columns = []
        for index in range(len(x)):
            forward, backward = x.copy(), x.copy()
            forward[index] += STEP
            backward[index] -= STEP
            columns.append((self.step(forward) - self.step(backward)) / (2.0 * STEP))
        self.set_state(x)
        return np.column_stack(columns)

    def spectrum(self) -> LoopSpectrum:
        """The eigenvalues of :meth:`jacobian` at the present state (module docstring)."""
        x = self.state()
        residual = float(np.abs(self.step(x.copy()) - x).max())
        self.set_state(x)
        eigenvalues = np.linalg.eigvals(self.jacobian())
        eigenvalues = eigenvalues[np.argsort(-np.abs(eigenvalues))]
        dt = self.simulator.config.dt
        frequency = abs(math.atan2(eigenvalues[0].imag, eigenvalues[0].real)) / (2.0 * math.pi * dt)
        return LoopSpectrum(eigenvalues, float(np.abs(eigenvalues[0])), frequency, residual)

    def set_state(self, x: np.ndarray) -> None:
        """Put the loop in state ``x`` (the layout of :meth:`state`)."""
        data, controller = self.plant.data, self.controller
        n, m = len(self._kept), len(data.qvel)
        data.qpos[self._x_index] = self._foot_x
        data.qpos[self._kept] = x[:n]
        data.qvel[:] = x[n : n + m]
        data.qacc_warmstart[:] = self._warm  # the same solver start for every evaluation
        offset, joints = n + m, self.robot.nq
        estimator = controller.velocity_estimator
        if estimator is not None:
            estimator.q = x[offset : offset + joints].copy()
            estimator.v = x[offset + joints : offset + 2 * joints].copy()
            offset += 2 * joints
        controller.planned_acceleration = x[offset : offset + joints].copy()
