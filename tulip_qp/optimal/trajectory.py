"""A state and torque history on a time grid: an optimiser's solution, a guess, or a simulated run."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class Trajectory:
    """Joint states at grid nodes and zero-order-hold torques between them (SI units, foot frame).

    Attributes
    ----------
    t : ndarray (N + 1,)
        Node times (s), t_0 = 0 the start of the run.
    q, v : ndarray (N + 1, nq)
        Joint positions (rad) and velocities (rad/s) at the nodes, every joint.
    tau : ndarray (N, nq)
        Actuator torques (N m) held over [t_k, t_k+1).
    impulse : float
        Impulse of the push (N s).
    stop : ndarray (N, nq)
        Torque of the mechanical stops at t_k (N m): what holds a stop joint on its stop.
    wrench : ndarray (N, 3)
        Ground wrench [F_x, F_z, M_y] on the foot at t_k (N, N m about the origin).
    com : ndarray (N + 1,)
        CoM x of the bodies above the foot (m).
    cop : ndarray (N,)
        CoP x of the ground wrench at t_k (m).
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    impulse: float
    stop: np.ndarray = field(default=None)
    wrench: np.ndarray = field(default=None)
    com: np.ndarray = field(default=None)
    cop: np.ndarray = field(default=None)

    @property
    def steps(self) -> int:
        """Number of grid intervals N."""
        return len(self.t) - 1

    def resample(self, times: np.ndarray) -> Trajectory:
        """The same history on nodes ``times`` (s): states linearly interpolated, torques held (ZOH)."""
        times = np.asarray(times, dtype=float)
        q = np.column_stack([np.interp(times, self.t, column) for column in self.q.T])
        v = np.column_stack([np.interp(times, self.t, column) for column in self.v.T])
        index = np.clip(np.searchsorted(self.t, times[:-1], side="right") - 1, 0, self.steps - 1)
        return Trajectory(times, q, v, self.tau[index], self.impulse)

    def summary(self) -> dict:
        """Extremes of the history for reports (rad, N m, N, m)."""
        out = {
            "q_min_rad": self.q.min(axis=0).tolist(),
            "q_max_rad": self.q.max(axis=0).tolist(),
            "tau_abs_max_Nm": np.abs(self.tau).max(axis=0).tolist(),
        }
        if self.wrench is not None:
            out.update(
                min_normal_force_N=float(self.wrench[:, 1].min()),
                cop_range_m=[float(self.cop.min()), float(self.cop.max())],
                friction_use_max=float(np.max(np.abs(self.wrench[:, 0]) / self.wrench[:, 1])),
            )
        if self.com is not None:
            out["com_range_m"] = [float(self.com.min()), float(self.com.max())]
        return out
