"""Every setting of the QP balance controller in one dataclass, so that no class default can disagree.

The tasks and constraints of :mod:`tulip_qp.qp.tasks` and :mod:`tulip_qp.qp.constraints` take their
numbers as arguments without defaults; :class:`tulip_qp.controllers.qp.QpController` builds them
from a :class:`QpSettings`. Units are SI; weights are per squared residual of the task's unit.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

from tulip_qp.validation import check_fields, check_number, check_numbers


@dataclass(frozen=True)
class QpSettings:
    """Weights, gains, margins and options of ``qp`` and ``qp-ankle``.

    Attributes
    ----------
    icp_desired : float or None
        Desired ICP x (m, foot frame); None: the middle of the foot.
    icp_gain : float
        Gain k of the desired-CMP law ``x_CMP = x_ICP + k (x_ICP - x_ICP_des)`` (-).
    momentum_weight, vertical_weight : float
        Weights of the horizontal and vertical linear-momentum rows (per (m/s^2)^2).
    vertical_damping : float
        Damping of the CoM height (1/s).
    trunk_weight, trunk_stiffness, trunk_damping : float
        Trunk-orientation task: weight (per (rad/s^2)^2), K_p (1/s^2), K_d (1/s).
    trunk_yield : float
        Share of ``trunk_weight`` left with the ICP at a sole edge, in (0, 1]; 1 (default): constant
        (:class:`tulip_qp.qp.tasks.TrunkOrientationTask`).
    posture_weight, posture_stiffness, posture_damping : float
        Posture task of the joints above the ankle.
    hip_lock_weight, hip_lock_stiffness, hip_lock_damping : float
        The dominant hip lock of ``qp-ankle``.
    acceleration_weight, torque_weight, stop_weight, force_split_weight : float
        Regularisation: accelerations, torques / effort, stop torques / effort, heel-toe split of F_x.
    min_edge_force : float
        Least normal force at heel and at toe (N): the CoP condition.
    min_normal_force : float
        Least total F_z (N).
    hold_margin : bool
        Raise each edge's least force by its drop over the last step, under the held torques and
        under the observed push carried on at its last rate, so that the CoP stays in the sole
        between steps (:mod:`tulip_qp.qp.constraints.contact_forces`); on by default.
    mu, friction_margin : float
        Friction coefficient and the fraction of it the QP uses.
    deceleration : float
        Largest joint deceleration the joint-range (viability) rows assume (rad/s^2).
    position_margin : float
        Inset of the URDF joint range (rad).
    stop_joints : tuple of str
        Joints whose lower limit is a mechanical stop (the TULip knee).
    stop_band, stop_torque_minimum, stop_rate_gain : float
        A stop joint rests on its stop within ``stop_band`` (rad) of it, pressed with at least
        ``stop_torque_minimum`` (N m), its motion stopped as ``a = -stop_rate_gain v`` (1/s; the
        plant's stop has its own ``SimulationConfig.stop_damping``, in N m s/rad).
    slack_weight : float
        Weight of the relaxed problem's slacks on the joint-range rows.
    saturation_tolerance, lunge_acceleration : float
        Mode label: a contact force within this fraction of F_z of its minimum, and a hip faster
        than this (rad/s^2), is a lunge.
    observe_push : bool
        Estimate the push with the momentum observer and put it in the dynamics.
    observer_bandwidth : float
        K_O of the observer (rad/s).
    observer_tolerance : float
        Largest jump off the trapezoidal rule before the observer restarts (rad, m).
    acceleration_noise : float or None
        None: use the joint velocities given; a number (rad/s^2): estimate them with the Kalman
        filter of :mod:`tulip_qp.qp.estimator` with this process noise.
    torque_rate : tuple or None
        ``(k_s, w_max, h)``: plan only torques series-elastic actuators reach within h.
    """

    icp_desired: float | None = None
    icp_gain: float = 20.0
    momentum_weight: float = 1.0
    vertical_weight: float = 0.1
    vertical_damping: float = 5.0
    trunk_weight: float = 0.1
    trunk_yield: float = 1.0
    trunk_stiffness: float = 10.0
    trunk_damping: float = 6.0
    posture_weight: float = 1e-4
    posture_stiffness: float = 10.0
    posture_damping: float = 6.0
    hip_lock_weight: float = 1e3
    hip_lock_stiffness: float = 100.0
    hip_lock_damping: float = 20.0
    acceleration_weight: float = 1e-4
    torque_weight: float = 1e-4
    stop_weight: float = 1e-1
    force_split_weight: float = 1e-3
    min_edge_force: float = 1.0
    min_normal_force: float = 10.0
    hold_margin: bool = True
    mu: float = 0.7
    friction_margin: float = 0.95
    deceleration: float = 12.0
    position_margin: float = 0.02
    stop_joints: tuple[str, ...] = ("knee_pitch",)
    stop_band: float = 0.01
    stop_torque_minimum: float = 2.0
    stop_rate_gain: float = 20.0
    slack_weight: float = 1e6
    saturation_tolerance: float = 1e-3
    lunge_acceleration: float = 1.0
    observe_push: bool = True
    observer_bandwidth: float = 500.0
    observer_tolerance: float = 1e-4
    acceleration_noise: float | None = None
    torque_rate: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        flags = {"observe_push", "hold_margin", "stop_joints", "icp_desired", "acceleration_noise", "torque_rate"}
        check_fields("QP setting", self, 0, skip=flags)
        if self.icp_desired is not None:
            check_number("QP setting", "icp_desired", self.icp_desired)
        if self.acceleration_noise is not None:
            check_number("QP setting", "acceleration_noise", self.acceleration_noise, 0, strict_minimum=True)
        if self.torque_rate is not None and len(self.torque_rate) != 3:
            raise ValueError(f"QP setting torque_rate must be (k_s, w_max, h), got {self.torque_rate!r}")
        check_numbers("QP setting", ("trunk_yield", "friction_margin"), self, 0, maximum=1, strict_minimum=True)

    def with_(self, **changes) -> QpSettings:
        """A copy with some settings changed (unknown names raise ValueError naming them)."""
        known = {item.name for item in fields(self)}
        unknown = sorted(set(changes) - known)
        if unknown:
            raise ValueError(f"unknown QP option(s) {', '.join(unknown)} (known: {', '.join(sorted(known))})")
        return replace(self, **changes)
