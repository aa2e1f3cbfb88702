"""Several push runs side by side in one meshcat scene, played back as a meshcat animation.

Each :class:`~tulip_qp.simulation.RunLog` becomes one robot, drawn by
Pinocchio's ``MeshcatVisualizer`` from the URDF's own visuals. The robots
stand in a row along x, :func:`~tulip_qp.viz.camera.robot_spacing` apart (1.3
robot heights, more if a fall sweeps more), and an orthographic camera looks
at the row along +y (:mod:`tulip_qp.viz.camera`): the sagittal plane of every
robot at one scale. Every robot is placed with its free-foot model
(``robot.floating_model`` at ``robot.floating_configuration(q, foot_q)``), so
that in foot-contact logs the foot, and everything on it, moves, tips and
lifts as logged; fixed-foot logs (``foot_q`` zeros) stand exactly as on the
fixed model. Markers are drawn in world coordinates (the foot's x added back
to the logged foot-relative x of foot-contact logs), in a plane in front of
the robot so that its body does not hide them. Each robot has:

- the push as an arrow ending at the logged push point (x, z) while it acts,
  its length proportional to the force (one scale for all runs), the force
  in N beside it; the CoM with a plumb line to the ground; ICP, CoP and
  desired CoP as spheres on the ground (smallest in front);
- the traces of :mod:`tulip_qp.viz.traces`: the CoM path and the ICP / CoP
  of the last second below the ground;
- the foot's support polygon (heel to toe) as a green plate; for a free foot only
  over the edges on the ground, with a green (carrying) or red (lifted) marker at
  heel and toe (:mod:`tulip_qp.viz.sole_markers`);
- the controller's mode as the trunk colour (:data:`~tulip_qp.viz.colours.MODE_COLOURS`:
  URDF colour in the ankle mode, purple while lunging, ...);
- after a fall (the log ends there) the last posture is frozen, turned red and
  tipped rigidly over the toe or heel for ``fall_time`` s (:mod:`tulip_qp.viz.fall`);
  for a free foot the tipping continues from the logged floating state, about the
  edge the foot stands on.

The labels (controller, push, outcome, time), the legend and the playback
controls are the page's HTML (:mod:`tulip_qp.viz.meshcat_overlay`), described
by :attr:`SceneSummary.page`.

The frames are sampled offline (``fps``) at simulated times into a
``meshcat.animation.Animation`` and sent once with ``set_animation``; the
page plays it at the chosen speed. No ``display()`` call goes to the viewer
per control step. Nodes that only move are keyed by position alone, and
what stays still (a robot's rigid transform before its fall, a hidden trunk
overlay) is not keyed: three.js holds a track's value between its keys.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
from meshcat.animation import Animation
from pinocchio.visualize import MeshcatVisualizer

from tulip_qp.controllers.base import MODES
from tulip_qp.model import Robot
from tulip_qp.simulation import RunLog
from tulip_qp.validation import check_number
from tulip_qp.viz.camera import SagittalFrame, robot_spacing, sagittal_frame, set_sagittal_camera
from tulip_qp.viz.colours import FALLEN_COLOUR, MARKER_COLOURS, MODE_COLOURS, controller_colour, hex_to_int
from tulip_qp.viz.fall import Tipping, tipping_motion
from tulip_qp.viz.meshcat_shapes import (
    AlongX,
    AlongZ,
    foot_half_width,
    key_position,
    key_visible,
    sphere,
    translation,
    visual_bounds,
)
from tulip_qp.viz.run_info import fell, legend_lines, robot_for_log, run_label
from tulip_qp.viz.sole_markers import SoleMarkers, free_foot
from tulip_qp.viz.time_plots import PANELS, plot_series
from tulip_qp.viz.traces import TRACE_LEGEND, TraceRecorder

__all__ = ["PlaybackOptions", "SceneSummary", "build_scene", "fell", "robot_for_log"]

#: Scene path (under meshcat's root ``/meshcat``) of the robots.
RUNS = "runs"

#: Speeds offered by the page's speed control (the chosen ``PlaybackOptions.speed`` is added).
SPEEDS = (0.25, 0.5, 1.0, 2.0)

#: Depth (m per robot height) below the ground of a second of ICP/CoP history.
TRACE_DEPTH = 0.3

#: Width of the trace ribbons (m per robot height).
TRACE_WIDTH = 0.01

#: Sphere radii (m) of the markers: CoM, ICP, CoP, desired CoP.
RADII = {"com": 0.03, "icp": 0.024, "cop": 0.018, "cop_desired": 0.012}

#: Background gradient of the scene (top, bottom; RGB 0-1) and the shade the traces fade to.
BACKGROUND = ((0.97, 0.97, 0.99), (0.80, 0.84, 0.90))
FADE_TO = tuple(0.3 * top + 0.7 * bottom for top, bottom in zip(*BACKGROUND, strict=True))


#: Largest frame rate (a log holds one state per 1 ms control step), playback speed and durations (s) a
#: playback takes: beyond them the frames sampled offline would fill the memory.
MAX_FPS, MAX_SPEED, MAX_DURATION = 1000.0, 100.0, 60.0


#: Length (m) of the ground force's arrow at the robot's weight.
GROUND_FORCE_LENGTH = 0.25
#: Length (m) of the rods that draw the hip's range.
HIP_RANGE_LENGTH = 0.3
#: RGBA of a planning controller's ghost: its plan 0.2 s ahead.
GHOST_COLOUR = (0.55, 0.55, 0.65, 0.3)


@dataclass(frozen=True)
class PlaybackOptions:
    """How the runs are played back.

    Attributes
    ----------
    fps : float
        Animation frames per simulated second (frames are sampled from the 1 kHz logs).
    speed : float
        Playback speed the page starts with, simulated seconds per second (1 = real time).
    duration : float or None
        Simulated time shown (s); None: the longest run, plus ``fall_time`` if it fell.
    fall_time : float
        How long a fallen robot is shown tipping over after its log ends (s).
    spacing : float or None
        Distance between neighbouring robots along x (m); None: from the robots' heights and falls.
    loop : bool
        Whether the page's loop switch starts on.
    autoplay : bool
        Start playing as soon as the page has loaded (else it opens paused at t = 0).
    """

    fps: float = 50.0
    speed: float = 1.0
    duration: float | None = None
    fall_time: float = 2.0
    spacing: float | None = None
    loop: bool = True
    autoplay: bool = False

    def __post_init__(self) -> None:
        why = "the logs hold one state per ms"
        check_number("playback", "fps", self.fps, 0, MAX_FPS, strict_minimum=True, why=why)
        check_number("playback", "speed", self.speed, 0, MAX_SPEED, strict_minimum=True)
        if self.duration is not None:
            check_number("playback", "duration", self.duration, 0, MAX_DURATION, strict_minimum=True, unit="s")
        check_number("playback", "fall_time", self.fall_time, 0, MAX_DURATION, unit="s")
        if self.spacing is not None:
            check_number("playback", "spacing", self.spacing, 0, strict_minimum=True, unit="m")


@dataclass
class SceneSummary:
    """What :func:`build_scene` drew (for ``--json`` and tests); ``page`` describes the page's layer."""

    frames: int
    fps: float
    duration: float
    runs: list[dict] = field(default_factory=list)
    page: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        """JSON-ready form (without the page description)."""
        return {"frames": self.frames, "fps": self.fps, "duration_s": self.duration, "runs": self.runs}


@dataclass
class _Run:
    """Everything one robot of the scene needs while frames are recorded."""

    log: RunLog
    robot: Robot
    viz: MeshcatVisualizer
    path: str
    x: float
    marker_y: float
    trunk_visuals: list[str]
    overlay_states: list[str]
    tipping: Tipping | None
    end_time: float
    weight: float  # N: the robot's weight on its foot, for the ground force's arrow
    traces: TraceRecorder
    ghost: MeshcatVisualizer | None = None  # the plan's configuration ahead (planning controllers)
    sole: SoleMarkers | None = None
    visible_state: dict = field(default_factory=dict)
    push: dict = field(default_factory=dict)


def build_scene(
    vis: meshcat.Visualizer, logs: Sequence[RunLog], options: PlaybackOptions | None = None
) -> SceneSummary:
    """Draw ``logs`` side by side in ``vis`` and send their animation (module docstring).

    Parameters
    ----------
    vis
        A meshcat visualizer: connected to a server, or on a
        :class:`~tulip_qp.viz.meshcat_html.SceneRecorder` for an HTML file.
    logs
        One or more run logs (any controller).
    options
        Playback settings.

    Returns
    -------
    SceneSummary
        Frame count, duration, per-run layout and the page description.
    """
    if not logs:
        raise ValueError("no run logs to show")
    options = options or PlaybackOptions()
    cache: dict = {}
    robots = [robot_for_log(log, cache) for log in logs]
    geometries = {
        id(robot): pin.buildGeomFromUrdf(robot.floating_model, str(robot.path), pin.GeometryType.VISUAL)
        for robot in robots
    }
    tippings = [_tipping(robot, log, options.fall_time) for robot, log in zip(robots, logs, strict=True)]
    ends = [float(log.t[-1]) for log in logs]
    shown = [
        end + (options.fall_time if tipping is not None else 0.0) for end, tipping in zip(ends, tippings, strict=True)
    ]
    duration = options.duration if options.duration is not None else max(shown)
    frames = int(math.floor(duration * options.fps + 1e-9)) + 1
    times = np.arange(frames) / options.fps

    swept = [
        _swept_bounds(robot, geometries[id(robot)], log, tipping, end, times)
        for robot, log, tipping, end in zip(robots, logs, tippings, ends, strict=True)
    ]
    standing = [
        visual_bounds(robot.floating_model, geometries[id(robot)], _configuration(robot, log, 0))
        for robot, log in zip(robots, logs, strict=True)
    ]
    sole = min(robot.sole_z for robot in robots)
    height = max(float(bounds[2, 1]) for bounds in standing) - sole
    marker_offset = max(float(np.abs(bounds[1]).max()) for bounds in standing) + 0.05
    spacing = options.spacing or robot_spacing(height, [float(b[0, 1] - b[0, 0]) for b in swept])
    offsets = [index * spacing for index in range(len(logs))]
    depth = TRACE_DEPTH * height
    frame = sagittal_frame(
        lanes=[x + robot.foot_middle_x for x, robot in zip(offsets, robots, strict=True)],
        swept=[bounds + np.array([[x], [0.0], [0.0]]) for bounds, x in zip(swept, offsets, strict=True)],
        spacing=spacing,
        below=sole - depth,
        margin=0.05 * height,
    )

    vis[RUNS].delete()
    _set_view(vis, frame)
    peak = max((float(np.max(np.abs(log.push_force))) for log in logs), default=0.0)
    arrow_scale = 0.35 / peak if peak > 0.0 else 0.0  # m per N: the strongest push is drawn 0.35 m long

    runs = [
        _draw_run(vis, index, log, robot, geometries[id(robot)], x, marker_offset, tipping, frames, depth)
        for index, (log, robot, x, tipping) in enumerate(zip(logs, robots, offsets, tippings, strict=True))
    ]
    animation = Animation(default_framerate=options.fps)
    for index, time in enumerate(times):
        for run in runs:
            _record_frame(animation, vis, index, float(time), run, arrow_scale, 1.0 / options.fps)
    vis.set_animation(animation, play=options.autoplay, repetitions=10**6 if options.loop else 1)

    summary = SceneSummary(frames=frames, fps=options.fps, duration=duration)
    for run in runs:
        summary.runs.append(
            {
                "controller": run.log.meta["controller"],
                "model": Path(str(run.log.meta["model"])).stem,
                "impulse_Ns": float(run.log.meta["push"]["impulse"]),
                "recovered": bool(run.log.meta["outcome"]["recovered"]),
                "log_end_s": run.end_time,
                "fall_shown": run.tipping is not None,
                "x_offset_m": run.x,
                "path": run.path,
            }
        )
    summary.page = _page(options, frames, duration, frame, arrow_scale, height, runs, swept)
    return summary


def _tipping(robot: Robot, log: RunLog, fall_time: float) -> Tipping | None:
    """The rigid tipping shown after a fall, or None (no fall, or no time to show it)."""
    if not fell(log) or fall_time <= 0.0:
        return None
    foot_state = {"foot_q": log.foot_q[-1], "foot_v": log.foot_v[-1]} if free_foot(log) else {}
    return tipping_motion(robot, log.q[-1], log.v[-1], float(log.icp[-1]), duration=fall_time, **foot_state)


def _shown(log: RunLog, tipping: Tipping | None, end_time: float, time: float) -> tuple[int, np.ndarray, bool]:
    """Log step, rigid body transform and whether the log has ended, at simulated ``time``."""
    after = time > end_time + 1e-9
    step = int(min(round(time / log.meta["config"]["dt"]), len(log.t) - 1))
    body = tipping.transform(time - end_time) if (after and tipping is not None) else np.eye(4)
    return step, body, after


def _swept_bounds(
    robot: Robot,
    geom_model: pin.GeometryModel,
    log: RunLog,
    tipping: Tipping | None,
    end_time: float,
    times: np.ndarray,
) -> np.ndarray:
    """Bounds (rows x, y, z; min, max) of everything the robot's visuals cover over the playback's frames."""
    frames = []
    for time in times:
        step, body, _ = _shown(log, tipping, end_time, float(time))
        frames.append(visual_bounds(robot.floating_model, geom_model, _configuration(robot, log, step), body))
    stacked = np.stack(frames)
    return np.column_stack([stacked[:, :, 0].min(axis=0), stacked[:, :, 1].max(axis=0)])


def _set_view(vis: meshcat.Visualizer, frame: SagittalFrame) -> None:
    """Light background, no axes, and the sagittal camera on ``frame``."""
    vis["/Background"].set_property("top_color", list(BACKGROUND[0]))
    vis["/Background"].set_property("bottom_color", list(BACKGROUND[1]))
    vis["/Axes"].set_property("visible", False)
    set_sagittal_camera(vis, frame)


def _record_hip_range(
    frame_vis, viz: MeshcatVisualizer, robot: Robot, configuration: np.ndarray, body: np.ndarray
) -> None:
    """Key the hip's range: two rods from the hip along the trunk (hip to trunk CoM) at the hip's URDF limits.

    They are not under the robot's ``body`` node (whose bounding box frames the robot), so the fall's
    rigid motion ``body`` is applied to them here."""
    model, data = viz.model, viz.data
    joint = model.getJointId(robot.joint_names[robot.hip])
    index = model.joints[joint].idx_q
    lever = model.inertias[joint].lever
    direction = lever / max(float(np.linalg.norm(lever)), 1e-9)
    for side, limit in (("lower", robot.lower[robot.hip]), ("upper", robot.upper[robot.hip])):
        at_limit = configuration.copy()
        at_limit[index] = limit
        pin.forwardKinematics(model, data, at_limit)
        placement = data.oMi[joint]
        along = placement.rotation @ direction
        dx, dz = float(along[0]), float(along[2])
        norm = math.hypot(dx, dz) or 1.0
        dx, dz = dx / norm, dz / norm
        tip = placement.translation + HIP_RANGE_LENGTH * np.array([dx, 0.0, dz])
        rod = translation(float(tip[0]), float(placement.translation[1]), float(tip[2]))
        rod[:3, :3] = np.array([[dx, 0.0, -dz], [0.0, 1.0, 0.0], [dz, 0.0, dx]])
        frame_vis[f"hip_range/{side}"].set_transform(body @ rod)


def _configuration(robot: Robot, log: RunLog, step: int) -> np.ndarray:
    """Configuration of ``robot.floating_model`` at log step ``step``: [foot x, z, pitch, q...]."""
    return robot.floating_configuration(log.q[step], log.foot_q[step])


def _draw_run(
    vis: meshcat.Visualizer,
    index: int,
    log: RunLog,
    robot: Robot,
    geom_model: pin.GeometryModel,
    x: float,
    marker_offset: float,
    tipping: Tipping | None,
    frames: int,
    depth: float,
) -> _Run:
    """Static part of one robot: visuals, trunk overlays, support polygon, markers."""
    path = f"{RUNS}/run{index}"
    root = vis[path]
    root.set_transform(translation(x, 0.0, 0.0))
    model = robot.floating_model
    viz = MeshcatVisualizer(model, None, geom_model)
    viz.initViewer(viewer=root["body"])
    viz.loadViewerModel(rootNodeName="robot")
    viz.display(_configuration(robot, log, 0))
    ghost = None
    if np.isfinite(np.asarray(log.plan_q)).any():  # a planning controller: its plan 0.2 s ahead, faint
        ghost = MeshcatVisualizer(model, None, geom_model)
        ghost.initViewer(viewer=root["ghost"])
        # Pinocchio 4 tints the visual model by `visual_color` and deprecates the older `color`
        tint = "visual_color" if "visual_color" in inspect.signature(ghost.loadViewerModel).parameters else "color"
        ghost.loadViewerModel(rootNodeName="robot", **{tint: list(GHOST_COLOUR)})
        root["ghost"].set_property("visible", False)

    modes = sorted({MODES[int(m)] for m in np.unique(log.mode)} - {"ankle"} if len(log.mode) else set())
    overlay_states = [mode for mode in modes if MODE_COLOURS.get(mode)] + (["fallen"] if fell(log) else [])
    trunk_visuals = []
    trunk_joint = model.getJointId(robot.model.names[robot.trunk_joint])
    for obj in geom_model.geometryObjects:
        if obj.parentJoint != trunk_joint:
            continue
        shape = viz.loadPrimitive(obj)
        if shape is None:
            continue
        trunk_visuals.append(obj.name)
        for state in overlay_states:
            colour = FALLEN_COLOUR if state == "fallen" else MODE_COLOURS[state]
            node = root["body"]["overlay"][state][obj.name]
            node.set_object(shape, mg.MeshPhongMaterial(color=hex_to_int(colour)))
            node.set_property("visible", False)

    foot = foot_half_width(model, geom_model, marker_offset / 2.0)
    plate_low, plate_high = -marker_offset - 0.05, foot + 0.02
    support = root["ground"]["support"]
    support.set_object(
        mg.Box([robot.toe_x - robot.heel_x, plate_high - plate_low, 0.004]),
        mg.MeshLambertMaterial(color=hex_to_int(MARKER_COLOURS["support"]), opacity=0.55),
    )
    support.set_transform(translation(robot.foot_middle_x, 0.5 * (plate_low + plate_high), robot.sole_z + 0.002))
    markers = root["markers"]
    for name, radius in RADII.items():
        sphere(markers[name], radius, MARKER_COLOURS[name])
    markers["plumb"].set_object(AlongZ(1.0, 0.004), mg.MeshLambertMaterial(color=hex_to_int(MARKER_COLOURS["com"])))
    push_material = mg.MeshLambertMaterial(color=hex_to_int(MARKER_COLOURS["push"]))
    markers["push"]["shaft"].set_object(AlongX(1.0, 0.012), push_material)
    markers["push"]["head"].set_object(AlongX(0.07, radiusTop=0.0, radiusBottom=0.032), push_material)
    markers["push"].set_property("visible", False)
    range_material = mg.MeshLambertMaterial(color=hex_to_int(MARKER_COLOURS["hip_range"]))
    for side in ("lower", "upper"):
        root["hip_range"][side].set_object(AlongX(HIP_RANGE_LENGTH, 0.004), range_material)
    ground_material = mg.MeshLambertMaterial(color=hex_to_int(MARKER_COLOURS["ground_force"]))
    markers["ground_force"]["shaft"].set_object(AlongX(1.0, 0.008), ground_material)
    markers["ground_force"]["head"].set_object(AlongX(0.05, radiusTop=0.0, radiusBottom=0.022), ground_material)

    free = free_foot(log)
    sole = SoleMarkers(root, robot, log, -foot - 0.012, 0.5 * (plate_low + plate_high)) if free else None
    traces = TraceRecorder(frames, -marker_offset, robot.sole_z, depth, (x + robot.heel_x, x + robot.toe_x))
    return _Run(
        log=log,
        robot=robot,
        viz=viz,
        path=path,
        x=x,
        marker_y=-marker_offset,
        trunk_visuals=trunk_visuals,
        overlay_states=overlay_states,
        tipping=tipping,
        end_time=float(log.t[-1]),
        weight=float((robot.mass_above_ankle + robot.foot_mass) * robot.gravity),
        ghost=ghost,
        traces=traces,
        sole=sole,
    )


def _record_frame(
    animation: Animation,
    vis: meshcat.Visualizer,
    frame: int,
    time: float,
    run: _Run,
    arrow_scale: float,
    frame_time: float,
) -> None:
    """Key frame ``frame`` (simulated time ``time``) of one robot, and its traces."""
    log, robot = run.log, run.robot
    frame_vis = animation.at_frame(vis, frame)[run.path]
    step, body, after = _shown(log, run.tipping, run.end_time, time)
    tipping = run.tipping if after else None
    next_after = time + frame_time > run.end_time + 1e-9
    if frame == 0 or after or (next_after and run.tipping is not None):  # still before the fall: not keyed
        frame_vis["body"].set_transform(body)

    run.viz.viewer = frame_vis["body"]
    configuration = _configuration(robot, log, step)
    _record_hip_range(frame_vis, run.viz, robot, configuration, body)
    run.viz.display(configuration)
    if run.ghost is not None:
        planned = np.asarray(log.plan_q[step], dtype=float)
        shown = bool(np.all(np.isfinite(planned))) and not after
        key_visible(frame_vis, run.visible_state, "ghost", shown)
        if shown:
            run.ghost.viewer = frame_vis["ghost"]
            run.ghost.display(robot.floating_configuration(planned, log.foot_q[step]))
    mode = MODES[int(log.mode[step])] if 0 <= int(log.mode[step]) < len(MODES) else "ankle"
    state = "fallen" if (after and run.tipping is not None) else mode
    for name in run.trunk_visuals:
        placement = run.viz.visual_data.oMg[run.viz.visual_model.getGeometryId(name)].homogeneous
        key_visible(frame_vis, run.visible_state, f"body/robot/visuals/{name}", state not in run.overlay_states)
        for overlay in run.overlay_states:
            key = f"body/overlay/{overlay}/{name}"
            if overlay == state or frame == 0:  # a hidden overlay's placement is not needed
                frame_vis[key].set_transform(placement)
            key_visible(frame_vis, run.visible_state, key, overlay == state)

    if run.sole is not None:
        run.sole.record(frame_vis, run.visible_state, step, body, tipping)
    origin = float(log.foot_q[step][0]) if run.sole is not None else 0.0  # foot-contact x are from the foot's
    com_world = body @ np.array([log.com[step][0] + origin, 0.0, log.com[step][1], 1.0])
    y = run.marker_y
    key_position(frame_vis, "markers/com", com_world[0], y, com_world[2])
    key_position(frame_vis, "markers/plumb", com_world[0], y, robot.sole_z)
    frame_vis["markers/plumb"].set_property("scale", "vector3", [1.0, 1.0, max(com_world[2] - robot.sole_z, 1e-3)])
    lane = robot.sole_z + RADII["icp"]
    icp = float(log.icp[step]) + origin
    cop = float(log.cop[step]) + origin
    key_position(frame_vis, "markers/icp", icp, y + 0.03, lane)
    key_position(frame_vis, "markers/cop", cop, y, lane)
    cop_desired = float(log.cop_desired[step])
    has_desired = math.isfinite(cop_desired)
    key_position(frame_vis, "markers/cop_desired", cop_desired + origin if has_desired else 0.0, y - 0.03, lane)
    key_visible(frame_vis, run.visible_state, "markers/cop", not after)
    key_visible(frame_vis, run.visible_state, "markers/ground_force", not after)
    if not after:  # the ground's force on the foot, from the CoP along (F_x, F_z)
        force_x, force_z = float(log.wrench[step][0]), float(log.wrench[step][1])
        size = math.hypot(force_x, force_z)
        if size > 0.0:
            dx, dz = force_x / size, force_z / size
            length = GROUND_FORCE_LENGTH * size / run.weight
            arrow = translation(cop + dx * length, y, robot.sole_z + dz * length)
            arrow[:3, :3] = np.array([[dx, 0.0, -dz], [0.0, 1.0, 0.0], [dz, 0.0, dx]])
            frame_vis["markers/ground_force"].set_transform(arrow)
            frame_vis["markers/ground_force/shaft"].set_property("scale", "vector3", [max(length, 1e-3), 1.0, 1.0])
    key_visible(frame_vis, run.visible_state, "markers/cop_desired", has_desired and not after)
    run.traces.record(frame, (run.x + com_world[0], com_world[2]), None if after else (run.x + icp, run.x + cop))

    force = float(log.push_force[step]) if not after else 0.0
    peak = float(np.max(np.abs(log.push_force))) if len(log.push_force) else 0.0
    acting = peak > 0.0 and abs(force) >= 0.02 * peak
    key_visible(frame_vis, run.visible_state, "markers/push", acting)
    if acting:
        point = log.push_point[step]
        arrow = translation(float(point[0]) + origin, y, float(point[1]))
        if force < 0.0:
            arrow[:3, :3] = np.diag([-1.0, -1.0, 1.0])  # point the arrow along -x
        frame_vis["markers/push"].set_transform(arrow)
        frame_vis["markers/push/shaft"].set_property(
            "scale", "vector3", [max(abs(force) * arrow_scale, 1e-3), 1.0, 1.0]
        )
        run.push[frame] = (force, run.x + float(point[0]) + origin, float(point[1]))


def _page(
    options: PlaybackOptions,
    frames: int,
    duration: float,
    frame: SagittalFrame,
    arrow_scale: float,
    height: float,
    runs: list[_Run],
    swept: list[np.ndarray],
) -> dict:
    """What the page's layer needs (:mod:`tulip_qp.viz.meshcat_overlay`), JSON-ready."""
    legend = legend_lines(any(run.sole is not None for run in runs), any(run.ghost is not None for run in runs))
    legend += TRACE_LEGEND
    return {
        "fps": options.fps,
        "frames": frames,
        "duration": duration,
        "speed": options.speed,
        "speeds": sorted({*SPEEDS, options.speed}),
        "loop": options.loop,
        "autoplay": options.autoplay,
        "frame": frame.as_dict(),
        "arrow_scale": arrow_scale,
        "legend": [list(entry) for entry in legend],
        "trace": {
            "width": TRACE_WIDTH * height,
            "background": list(FADE_TO),
            "colours": {
                "com": MARKER_COLOURS["com"],
                "icp": MARKER_COLOURS["icp"],
                "cop": MARKER_COLOURS["cop"],
                "edge": "#606060",
            },
        },
        "plot_panels": list(PANELS),
        "runs": [_page_run(run, bounds, options.fps, frames) for run, bounds in zip(runs, swept, strict=True)],
    }


def _page_run(run: _Run, swept: np.ndarray, fps: float, frames: int) -> dict:
    """One robot's entry of the page description: label, lane, sweep, push force, traces and time plots."""
    first = min(run.push, default=0)
    last = max(run.push, default=-1)
    pushes = [run.push.get(frame) for frame in range(first, last + 1)]
    return {
        "path": run.path,
        "x": run.x + run.robot.foot_middle_x,
        "label": [list(line) for line in run_label(run.log)],
        "end": run.end_time,
        "sweep": [run.x + float(swept[0, 0]), run.x + float(swept[0, 1]), float(swept[2, 0]), float(swept[2, 1])],
        "push": {
            "first": first,
            "force": [None if p is None else round(p[0], 1) for p in pushes],
            "point": [None if p is None else [round(p[1], 4), round(p[2], 4)] for p in pushes],
        },
        "traces": run.traces.as_dict(),
        "colour": controller_colour(str(run.log.meta["controller"])),
        "plots": plot_series(run.log, fps, frames),
    }
