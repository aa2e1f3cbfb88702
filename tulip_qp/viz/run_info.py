"""What the playback says about a run: its robot, whether it fell, its label, and the scene's legend."""

from __future__ import annotations

from pathlib import Path

from tulip_qp.model import Robot, load_robot
from tulip_qp.simulation import RunLog
from tulip_qp.viz.colours import FALLEN_COLOUR, MARKER_COLOURS, MODE_COLOURS, controller_colour


def robot_for_log(log: RunLog, cache: dict | None = None) -> Robot:
    """The robot a log was simulated with: its URDF path, else the packaged model of the same file name."""
    source = str(log.meta["model"])
    if cache is not None and source in cache:
        return cache[source]
    path = Path(source)
    robot = load_robot(path if path.is_file() else path.stem)
    if cache is not None:
        cache[source] = robot
    return robot


def run_label(log: RunLog) -> list[tuple[str, str]]:
    """Label lines of a run: controller (in its colour), model and push, outcome."""
    meta = log.meta
    push = meta["push"]
    model = Path(str(meta["model"])).stem
    outcome = meta["outcome"]
    direction = "forward" if push.get("direction", 1) > 0 else "backward"
    if outcome["recovered"]:
        result = "recovered"
    elif fell(log):
        result = f"fell at {float(outcome['time']):.2f} s"
    else:
        result = "not recovered (ICP off)"
    return [
        (str(meta["controller"]), controller_colour(str(meta["controller"]))),
        (f"{model}, {float(push['impulse']):.2f} N s {direction}", ""),
        (result, "#2a8a2a" if outcome["recovered"] else FALLEN_COLOUR),
    ]


def legend_lines(sole_edges: bool = False, plan: bool = False) -> list[tuple[str, str]]:
    """Legend of the scene's markers and trunk colours (and of the sole edges if a run has a free foot, of
    the plan's ghost if a run has a plan)."""
    lines = [("\u25cf CoM (plumb line to ground)", MARKER_COLOURS["com"])]
    lines += [("\u25cf ICP", MARKER_COLOURS["icp"]), ("\u25cf CoP", MARKER_COLOURS["cop"])]
    lines += [("\u25cf desired CoP", MARKER_COLOURS["cop_desired"])]
    lines += [
        ("\u25cf support polygon", MARKER_COLOURS["support"]),
        ("\u25cf push (length ~ force)", MARKER_COLOURS["push"]),
        ("\u25cf ground force at the CoP (weight ~ 0.25 m)", MARKER_COLOURS["ground_force"]),
        ("\u2501 the hip's range: the trunk at its URDF limits", MARKER_COLOURS["hip_range"]),
    ]
    if plan:
        lines += [("\u25cb faint robot: the MPC's plan 0.2 s ahead", "#b8b8c8")]
    if sole_edges:
        lines += [("\u25cf heel / toe on the ground", MARKER_COLOURS["edge_carrying"])]
        lines += [("\u25cf heel / toe lifted", MARKER_COLOURS["edge_lifted"])]
    lines += [("\u25cb trunk in its URDF colour: ankle", "#999999")]
    lines += [(f"\u25cf trunk: {mode}", colour) for mode, colour in MODE_COLOURS.items() if colour is not None]
    lines += [("\u25cf trunk: fallen", FALLEN_COLOUR)]
    return lines


def fell(log: RunLog) -> bool:
    """True if the run ended at a fall rather than at its planned end.

    Uses ``meta["outcome"]["fell"]`` when the log has it; otherwise a run that
    was not recovered fell unless its outcome is the simulator's end-of-run
    ICP verdict ("ICP still ... from desired").
    """
    outcome = log.meta["outcome"]
    if "fell" in outcome:
        return bool(outcome["fell"])
    return not bool(outcome["recovered"]) and not str(outcome["reason"]).startswith("ICP")
