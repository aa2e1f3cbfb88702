"""The result of one largest-push search, and what an open bracket means for it."""

from __future__ import annotations

import math
from dataclasses import dataclass, field


@dataclass
class SweepResult:
    """Largest recovered impulse of one job, with the runs it took.

    ``checks`` adds up, over every control step of every run of the search, what the simulator
    measured independently of the controller (:class:`tulip_qp.simulation.RunLog` flags): steps
    where it had to saturate the ankle to keep the RNEA CoP in the foot, steps where commanded
    torques exceeded the URDF effort, slipping and lift-off steps, steps where a QP solve failed
    and fell back, the smallest F_z, and the runs that ended with a joint out of its range; the
    same counts over the recovered runs only (``*_recovered``); with a free foot also the largest
    foot pitch and heel/toe lift in recovered runs, and the recovered runs in which an edge lifted
    more than :data:`~tulip_qp.sweep.checks.TIP_HEIGHT` (the foot tipped). ``start_from`` says where the search started;
    ``monotonic`` is False if a guard below the edge fell (:mod:`tulip_qp.search`): the outcome is not
    monotonic there, and the edge reported is the one below that fall. ``guards_from`` is
    ``"stored result"`` where the guards' outcomes came with the stored bracket instead of from runs.
    ``caveat`` says when the bracket is open: the search never fell (the limit is at least
    ``max_impulse_Ns``) or fell at every push (the limit is below ``first_fall_Ns``).
    ``limited_by`` names the constraints that bound the limit, from the controller's active sets in the
    first fallen and the last recovered run (:func:`tulip_qp.explain.active_constraints.limited_by`): a list of
    ``{constraint, t_start_s, t_end_s, active_s}``, empty if no push fell.
    """

    model: str
    controller: str
    push_frame: str | float
    push_model: str
    sigma_s: float
    direction: int
    max_impulse_Ns: float
    first_fall_Ns: float
    runs: int
    fall_reason: str
    thesis_Ns: float | None = None
    contact: str = "fixed"
    engine: str = "pinocchio"
    options: dict = field(default_factory=dict)
    checks: dict = field(default_factory=dict)
    disturbance: str = "gaussian"
    rod_distance_m: float | None = None
    actuator: str = "ideal"
    sensing: str = "ideal"
    start_from: str = ""
    monotonic: bool = True
    guards_from: str = "runs"
    caveat: str = ""
    limited_by: list = field(default_factory=list)


def caveat_of(low: float, high: float, maximum: float) -> str:
    """What an open bracket means for the limit (:class:`SweepResult`'s ``caveat``)."""
    if not math.isfinite(high):
        return f"no fall up to the largest impulse tried ({maximum:g} N s): the limit is at least that"
    if low <= 0.0:
        return f"fell at every push tried, down to {high:.3g} N s: the limit is below that"
    return ""
