"""Gain presets of the thesis's VMC controllers (Tables 7-2, 9-1, 9-2).

Robot numbers (foot edges, masses) are not here: they come from the URDF.
The desired ICP defaults to the middle of the foot and the start-lunging
threshold to the foot edge, both read from the URDF.
"""

from __future__ import annotations

from dataclasses import dataclass, replace


@dataclass(frozen=True)
class VmcGains:
    """Gains of the VMC balance controller (thesis chapter 6).

    Attributes
    ----------
    upper_body_stiffness : float
        K_pa of the hip lock, eq. (6-5) (N m / rad).
    upper_body_damping : float
        K_da of the hip lock, eq. (6-5) (N m s / rad).
    icp_gain : float
        K_p,ICP of the ICP law, eq. (6-4) (-).
    lunging_gain : float
        K_ph of the lunge, eq. (6-6) (N m / m).
    stop_inset : float
        How far inside the foot edge the ICP must be to stop lunging (m):
        Table 7-2 starts at 0.138 m (the toe) and stops at 0.100 m, 0.038 m inside.
    transition_time : float
        Duration of the linear transition from the lunge back to the hip lock
        (s). The thesis gives no value (chapter 6-2-3); 0.5 s is our choice.
    knee_stiffness, knee_damping : float
        Joint PD that holds the knee (N m / rad, N m s / rad), for robots with one.
    """

    upper_body_stiffness: float
    upper_body_damping: float
    icp_gain: float
    lunging_gain: float = 0.0
    stop_inset: float = 0.038
    transition_time: float = 0.5
    knee_stiffness: float = 2000.0
    knee_damping: float = 40.0

    def with_(self, **changes: float) -> VmcGains:
        """Copy with some gains changed."""
        return replace(self, **changes)


PRESETS: dict[str, VmcGains] = {
    "table-7-2": VmcGains(upper_body_stiffness=40.0, upper_body_damping=10.0, icp_gain=3.0, lunging_gain=150.0),
    "table-9-1": VmcGains(upper_body_stiffness=30.0, upper_body_damping=4.0, icp_gain=1.0),
    "table-9-2": VmcGains(upper_body_stiffness=30.0, upper_body_damping=4.0, icp_gain=1.0, lunging_gain=80.0),
}


def preset(name: str) -> VmcGains:
    """Gain preset by name; raises ``ValueError`` naming the known presets."""
    if name not in PRESETS:
        raise ValueError(f"unknown gain preset '{name}' (known: {', '.join(PRESETS)})")
    return PRESETS[name]
