"""Why it fell, against the optimum: a controller's active constraints beside the optimal motion's.

``tulip-qp bound`` stores the optimal trajectory of the largest push any torque history survives
(:mod:`tulip_qp.optimal`). Its active constraints are read from it in the vocabulary of
:mod:`tulip_qp.explain.active_constraints`, at each grid interval, with tolerances that match the
optimiser's (IPOPT's solutions sit on their bounds to about 1e-6 of them):

- ``cop at toe`` / ``cop at heel``: the CoP within :data:`COP_TOLERANCE` of the sole's edge;
- ``normal force``: F_z within :data:`FORCE_TOLERANCE` of its minimum;
- ``friction``: |F_x| >= mu F_z (1 - :data:`RELATIVE_TOLERANCE`) (the optimum has one ground force,
  the QP's ``friction heel`` / ``friction toe`` count as ``friction`` here);
- ``<joint> torque max`` / ``min``: |tau| >= effort (1 - :data:`RELATIVE_TOLERANCE`);
- ``<joint> range upper`` / ``lower``: the joint within :data:`RANGE_TOLERANCE` of that end of its
  URDF range (the optimum may use all of it; the QP brakes before its margin);
- ``<joint> stop``: the mechanical stop pushing (TULip's knee).

:func:`explain` runs the controller at the bound's impulse (a push it cannot take: it falls) and
lines up both timelines; :func:`differences` says in one line each where they differ.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tulip_qp.explain.active_constraints import intervals
from tulip_qp.model import Robot, load_robot

COP_TOLERANCE = 5e-4  # m
FORCE_TOLERANCE = 0.5  # N
RELATIVE_TOLERANCE = 1e-3
RANGE_TOLERANCE = 1e-3  # rad
#: Differences in the first activation (s) and in the active time (s) worth a line.
TIME_DIFFERENCE = 0.01
#: Range margins (rad) worth a line: the optimum within NEAR_LIMIT of an end, the controller this much farther.
MARGIN_DIFFERENCE = 0.01
NEAR_LIMIT = 0.05


def optimum_activity(
    robot: Robot, trajectory, friction: float, min_normal_force: float, stop_joints: tuple[str, ...] = ()
) -> dict:
    """The optimal trajectory's active constraints as :func:`tulip_qp.explain.active_constraints.intervals`; a joint
    of ``stop_joints`` rests on its stop at its lower end, which is its ``stop``, not its range."""
    t = np.asarray(trajectory.t[:-1], dtype=float)
    flags: dict[str, np.ndarray] = {
        "cop at toe": trajectory.cop >= robot.toe_x - COP_TOLERANCE,
        "cop at heel": trajectory.cop <= robot.heel_x + COP_TOLERANCE,
        "normal force": trajectory.wrench[:, 1] <= min_normal_force + FORCE_TOLERANCE,
        "friction": np.abs(trajectory.wrench[:, 0]) >= friction * trajectory.wrench[:, 1] * (1 - RELATIVE_TOLERANCE),
    }
    q = np.asarray(trajectory.q[:-1])
    for joint, name in enumerate(robot.joint_names):
        effort = robot.effort_limit[joint] * (1 - RELATIVE_TOLERANCE)
        flags[f"{name} torque max"] = trajectory.tau[:, joint] >= effort
        flags[f"{name} torque min"] = trajectory.tau[:, joint] <= -effort
        flags[f"{name} range upper"] = q[:, joint] >= robot.upper[joint] - RANGE_TOLERANCE
        if name not in stop_joints:
            flags[f"{name} range lower"] = q[:, joint] <= robot.lower[joint] + RANGE_TOLERANCE
        if trajectory.stop is not None:
            flags[f"{name} stop"] = np.abs(trajectory.stop[:, joint]) > FORCE_TOLERANCE
    names = list(flags)
    masks = np.zeros(len(t), dtype=np.int64)
    for bit, name in enumerate(names):
        masks |= flags[name].astype(np.int64) << bit
    return intervals(t, masks, names)


def common_names(activity: dict) -> dict:
    """The controller's names in the optimum's: the heel's and toe's friction are one ``friction``."""
    merged: dict[str, list] = {}
    for name, spans in activity.items():
        key = "friction" if name.startswith("friction ") else name
        merged[key] = sorted(merged.get(key, []) + spans)
    return merged


def clipped(activity: dict, end: float) -> dict:
    """The intervals up to time ``end`` (s); constraints with none left dropped."""
    result = {}
    for name, spans in activity.items():
        kept = [[a, min(b, round(end, 4))] for a, b in spans if a < end]
        if kept:
            result[name] = kept
    return result


def range_margins(robot: Robot, q: np.ndarray) -> dict[str, float]:
    """Per joint and end, the closest the joint came to that end of its URDF range (rad)."""
    q = np.asarray(q)
    margins = {}
    for joint, name in enumerate(robot.joint_names):
        margins[f"{name} lower"] = float(np.min(q[:, joint]) - robot.lower[joint])
        margins[f"{name} upper"] = float(robot.upper[joint] - np.max(q[:, joint]))
    return margins


def differences(controller: str, optimum: dict, run: dict, optimum_margins: dict, run_margins: dict) -> list[str]:
    """One line per difference: a constraint only one of them used, one reached earlier or used longer,
    a range end the optimum came closer to."""
    lines = []
    for name in sorted(set(optimum) | set(run)):
        if name not in run:
            lines.append(f"the optimum uses {name} {_span(optimum[name])}; {controller} never does")
        elif name not in optimum:
            lines.append(f"{controller} uses {name} {_span(run[name])}; the optimum never does")
        else:
            early = run[name][0][0] - optimum[name][0][0]
            longer = _total(optimum[name]) - _total(run[name])
            if abs(early) >= TIME_DIFFERENCE:
                when = "earlier" if early > 0 else "later"
                lines.append(f"the optimum reaches {name} {abs(early) * 1e3:.0f} ms {when} than {controller}")
            if abs(longer) >= TIME_DIFFERENCE:
                which = "longer" if longer > 0 else "shorter"
                lines.append(f"the optimum holds {name} {abs(longer) * 1e3:.0f} ms {which} than {controller}")
    for end, margin in optimum_margins.items():
        if margin <= NEAR_LIMIT and run_margins[end] - margin >= MARGIN_DIFFERENCE:
            joint, side = end.split(" ")
            lines.append(
                f"the optimum comes within {max(margin, 0.0):.3f} rad of {joint}'s {side} limit; "
                f"{controller} keeps {run_margins[end]:.3f} rad"
            )
    return lines


def explain(model: str, controller: str, bound_dir: str | Path | None = None) -> dict:
    """The controller's run at the bound's impulse beside the optimum's (module docstring), as a dict:
    ``impulse_Ns``, ``hip``, ``optimum`` and ``controller_activity`` (intervals per constraint, the
    optimum's up to the controller's fall), the run's ``outcome``, the range ``margins_rad`` of both
    (the optimum's up to the fall) and the ``differences``.

    Raises ``BoundNotCachedError`` (naming the ``tulip-qp bound`` command) if the bound was never computed.
    """
    from tulip_qp.controllers import make_controller
    from tulip_qp.optimal.cache import hip_mode, load_bound, load_trajectory
    from tulip_qp.optimal.settings import BoundSettings
    from tulip_qp.posture import equilibrium_posture
    from tulip_qp.push import GaussianPush
    from tulip_qp.simulation import SimulationConfig, Simulator

    robot = load_robot(model)
    hip = hip_mode(controller)
    settings = BoundSettings(model=model, hip=hip)
    record, trajectory = load_bound(settings, bound_dir), load_trajectory(settings, bound_dir)
    impulse = float(trajectory.impulse)
    policy = make_controller(controller, robot)
    simulator = Simulator(robot, SimulationConfig(friction=settings.friction))
    q0 = equilibrium_posture(robot, policy, getattr(policy, "icp_desired", None), simulator.stop_torque)
    push = GaussianPush.from_impulse(impulse, sigma=settings.sigma, centre=settings.centre)
    log = simulator.run(policy, push, q0)
    # compared up to the controller's fall: what the optimum does afterwards, the controller never had
    end = float(log.t[-1]) + float(log.t[1] - log.t[0])
    activity = optimum_activity(robot, trajectory, settings.friction, settings.min_normal_force, settings.stop_joints)
    optimum = clipped(activity, end)
    run = common_names(intervals(log.t, log.active, log.meta["constraint_names"]))
    until = trajectory.t <= end
    margins = {"optimum": range_margins(robot, trajectory.q[until]), controller: range_margins(robot, log.q)}
    return {
        "model": model,
        "controller": controller,
        "hip": hip,
        "impulse_Ns": round(impulse, 4),
        "bound_Ns": record["bound_Ns"],
        "outcome": log.outcome.reason,
        "optimum": optimum,
        "controller_activity": run,
        "margins_rad": margins,
        "differences": differences(controller, optimum, run, margins["optimum"], margins[controller]),
    }


def plot_timelines(result: dict, path: str | Path) -> Path:
    """Both timelines as bars, one row per constraint (optimum above, controller below); PNG or PDF."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = sorted(set(result["optimum"]) | set(result["controller_activity"]))
    fig, ax = plt.subplots(figsize=(9, 0.45 * len(names) + 1.5))
    for row, name in enumerate(names):
        for spans, offset, colour in (
            (result["optimum"].get(name, []), 0.2, "tab:green"),
            (result["controller_activity"].get(name, []), -0.2, "tab:blue"),
        ):
            ax.broken_barh([(a, b - a) for a, b in spans], (row + offset - 0.15, 0.3), color=colour)
    ax.set_yticks(range(len(names)), names, fontsize=8)
    ax.set_xlabel("time [s]")
    ax.set_title(
        f"{result['model']}: {result['controller']} (blue) and the optimum (green) at {result['impulse_Ns']:.2f} N s; "
        f"{result['controller']}: {result['outcome']}",
        fontsize=8,
    )
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def _span(spans: list) -> str:
    return f"{spans[0][0]:.2f}-{spans[-1][1]:.2f} s"


def _total(spans: list) -> float:
    return sum(b - a for a, b in spans)
