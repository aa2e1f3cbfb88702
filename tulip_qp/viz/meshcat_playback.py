"""Several push runs side by side in one meshcat scene, played back as a meshcat animation.

Each :class:`~tulip_qp.simulation.RunLog` becomes one robot, drawn by
Pinocchio's ``MeshcatVisualizer`` from the URDF's own visuals and offset
sideways (along y) from the others. Every robot is placed with its free-foot
model (``robot.floating_model`` at ``robot.floating_configuration(q, foot_q)``),
so that in foot-contact logs the foot, and everything on it, moves, tips and
lifts as logged; fixed-foot logs (``foot_q`` zeros) stand exactly as on the
fixed model. Markers are drawn in world coordinates (the foot's x added back
to the logged foot-relative x of foot-contact logs). Each robot has:

- a label above it: controller, model, impulse and outcome;
- in a plane beside the robot (on the camera's side, so that the body does
  not hide them): the push as an arrow ending at the logged push point (x, z)
  while it acts, its length proportional to the force (one scale for all
  runs); the CoM with a plumb line to the ground; ICP, CoP and desired CoP as
  spheres on the ground;
- the foot's support polygon (heel to toe) as a green plate; for a free foot only
  over the edges on the ground, with a green (carrying) or red (lifted) marker at
  heel and toe (:mod:`tulip_qp.viz.sole_markers`);
- the controller's mode as the trunk colour (:data:`~tulip_qp.viz.colours.MODE_COLOURS`:
  URDF colour in the ankle mode, purple while lunging, ...);
- after a fall (the log ends there) the last posture is frozen, turned red and
  tipped rigidly over the toe or heel for ``fall_time`` s (:mod:`tulip_qp.viz.fall`);
  for a free foot the tipping continues from the logged floating state, about the
  edge the foot stands on.

The frames are sampled offline (``fps``, real time by default) into a
``meshcat.animation.Animation`` and sent once with ``set_animation``: the
viewer's Animations panel then has play / pause and a time slider. No
``display()`` call goes to the viewer per control step.
"""

from __future__ import annotations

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
from tulip_qp.viz.colours import FALLEN_COLOUR, MARKER_COLOURS, MODE_COLOURS, hex_to_int
from tulip_qp.viz.fall import Tipping, tipping_motion
from tulip_qp.viz.labels import label_png
from tulip_qp.viz.meshcat_shapes import (
    AlongX,
    AlongZ,
    facing_camera,
    foot_half_width,
    key_visible,
    sphere,
    textured_plane,
    translation,
    visual_extent,
)
from tulip_qp.viz.run_info import fell, legend_lines, robot_for_log, run_label
from tulip_qp.viz.sole_markers import SoleMarkers, free_foot

#: Scene paths (under meshcat's root ``/meshcat``).
RUNS = "runs"
LEGEND = "legend"

#: Camera direction: degrees from the side view (-y) towards the front (+x).
VIEW_AZIMUTH_DEG = 55.0


@dataclass(frozen=True)
class PlaybackOptions:
    """How the runs are played back.

    Attributes
    ----------
    fps : float
        Animation frames per second (frames are sampled from the 1 kHz logs).
    speed : float
        Simulated seconds per second of playback (1 = real time).
    duration : float or None
        Simulated time shown (s); None: the longest run, plus ``fall_time`` if it fell.
    fall_time : float
        How long a fallen robot is shown tipping over after its log ends (s).
    spacing : float or None
        Distance between neighbouring robots along y (m); None: from the robots' widths.
    loop : bool
        Loop the animation (else it plays once).
    """

    fps: float = 50.0
    speed: float = 1.0
    duration: float | None = None
    fall_time: float = 2.0
    spacing: float | None = None
    loop: bool = True

    def __post_init__(self) -> None:
        for name in ("fps", "speed"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} must be > 0, got {value}")
        if self.duration is not None and not (math.isfinite(self.duration) and self.duration > 0.0):
            raise ValueError(f"duration must be > 0 s, got {self.duration}")
        if not (math.isfinite(self.fall_time) and self.fall_time >= 0.0):
            raise ValueError(f"fall_time must be >= 0 s, got {self.fall_time}")


@dataclass
class SceneSummary:
    """What :func:`build_scene` drew (for ``--json`` and tests)."""

    frames: int
    fps: float
    duration: float
    runs: list[dict] = field(default_factory=list)

    def as_dict(self) -> dict:
        """JSON-ready form."""
        return {"frames": self.frames, "fps": self.fps, "duration_s": self.duration, "runs": self.runs}


@dataclass
class _Run:
    """Everything one robot of the scene needs while frames are recorded."""

    log: RunLog
    robot: Robot
    viz: MeshcatVisualizer
    path: str
    y: float
    marker_y: float
    trunk_visuals: list[str]
    overlay_states: list[str]
    tipping: Tipping | None
    end_time: float
    sole: SoleMarkers | None = None
    visible_state: dict = field(default_factory=dict)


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
        Frame count, duration and per-run layout.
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
    extents = [
        visual_extent(robot, robot.floating_model, geometries[id(robot)], _configuration(robot, log, 0))
        for robot, log in zip(robots, logs, strict=True)
    ]
    top = max(extent[0] for extent in extents)
    half_width = max(extent[1] for extent in extents)
    marker_offset = half_width + 0.05
    spacing = options.spacing if options.spacing is not None else 2.0 * marker_offset + 0.45

    vis[RUNS].delete()
    _set_view(vis, logs, robots, spacing, top)
    peak = max((float(np.max(np.abs(log.push_force))) for log in logs), default=0.0)
    arrow_scale = 0.35 / peak if peak > 0.0 else 0.0  # m per N: the strongest push is drawn 0.35 m long

    runs = []
    for index, (log, robot) in enumerate(zip(logs, robots, strict=True)):
        y = (index - (len(logs) - 1) / 2.0) * spacing  # the first run nearest the camera, on the left
        geom_model = geometries[id(robot)]
        runs.append(_draw_run(vis, index, log, robot, geom_model, y, marker_offset, top, options))

    log_ends = [run.end_time + (options.fall_time if run.tipping is not None else 0.0) for run in runs]
    duration = options.duration if options.duration is not None else max(log_ends)
    frames = int(math.floor(duration / options.speed * options.fps + 1e-9)) + 1
    animation = Animation(default_framerate=options.fps)
    for frame in range(frames):
        time = frame / options.fps * options.speed
        for run in runs:
            _record_frame(animation, vis, frame, time, run, arrow_scale)
    repetitions = 10**6 if options.loop else 1
    vis.set_animation(animation, play=True, repetitions=repetitions)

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
                "y_offset_m": run.y,
                "path": run.path,
            }
        )
    return summary


def _set_view(
    vis: meshcat.Visualizer, logs: Sequence[RunLog], robots: Sequence[Robot], spacing: float, top: float
) -> None:
    """Light background, and a camera in front of and beside the row of robots, seeing all of them."""
    vis["/Background"].set_property("top_color", [0.97, 0.97, 0.99])
    vis["/Background"].set_property("bottom_color", [0.80, 0.84, 0.90])
    width = spacing * max(len(logs) - 1, 0) + 1.0
    target = np.array([np.mean([robot.foot_middle_x for robot in robots]), 0.0, 0.55 * top])
    distance = max(0.6 * width, 1.9 * top) + 0.5
    azimuth, elevation = math.radians(VIEW_AZIMUTH_DEG), math.radians(12.0)
    offset = distance * np.array(
        [math.sin(azimuth) * math.cos(elevation), -math.cos(azimuth) * math.cos(elevation), math.sin(elevation)]
    )
    vis["/Cameras/default"].set_transform(translation(*target))
    # The camera's own position is in three.js's y-up frame: (x, z, -y).
    vis["/Cameras/default/rotated/<object>"].set_property("position", [offset[0], offset[2], -offset[1]])
    png, aspect = label_png(legend_lines(any(free_foot(log) for log in logs)), font_size=30)
    height = 0.8
    legend = vis[LEGEND]
    textured_plane(legend, png, aspect * height, height)
    side = spacing * (len(logs) - 1) / 2.0 + spacing * 1.4
    legend.set_transform(facing_camera(target[0] + 0.15, side, 0.5 * top, azimuth))
    vis["/Axes"].set_property("visible", False)


def _configuration(robot: Robot, log: RunLog, step: int) -> np.ndarray:
    """Configuration of ``robot.floating_model`` at log step ``step``: [foot x, z, pitch, q...]."""
    return robot.floating_configuration(log.q[step], log.foot_q[step])


def _draw_run(
    vis: meshcat.Visualizer,
    index: int,
    log: RunLog,
    robot: Robot,
    geom_model: pin.GeometryModel,
    y: float,
    marker_offset: float,
    top: float,
    options: PlaybackOptions,
) -> _Run:
    """Static part of one robot: visuals, trunk overlays, support polygon, markers, label."""
    path = f"{RUNS}/run{index}"
    root = vis[path]
    root.set_transform(translation(0.0, y, 0.0))
    model = robot.floating_model
    viz = MeshcatVisualizer(model, None, geom_model)
    viz.initViewer(viewer=root["body"])
    viz.loadViewerModel(rootNodeName="robot")
    viz.display(_configuration(robot, log, 0))

    fallen = fell(log)
    modes = sorted({MODES[int(m)] for m in np.unique(log.mode)} - {"ankle"} if len(log.mode) else set())
    overlay_states = [mode for mode in modes if MODE_COLOURS.get(mode)] + (["fallen"] if fallen else [])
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
    sphere(markers["com"], 0.022, MARKER_COLOURS["com"])
    markers["plumb"].set_object(AlongZ(1.0, 0.003), mg.MeshLambertMaterial(color=hex_to_int(MARKER_COLOURS["com"])))
    sphere(markers["icp"], 0.016, MARKER_COLOURS["icp"])
    sphere(markers["cop"], 0.014, MARKER_COLOURS["cop"])
    sphere(markers["cop_desired"], 0.010, MARKER_COLOURS["cop_desired"])
    push_material = mg.MeshLambertMaterial(color=hex_to_int(MARKER_COLOURS["push"]))
    markers["push"]["shaft"].set_object(AlongX(1.0, 0.012), push_material)
    markers["push"]["head"].set_object(AlongX(0.07, radiusTop=0.0, radiusBottom=0.032), push_material)
    markers["push"].set_property("visible", False)

    png, aspect = label_png(run_label(log))
    height = 0.22
    label = root["label"]
    textured_plane(label, png, aspect * height, height)
    label.set_transform(facing_camera(robot.foot_middle_x, 0.0, top + 0.15, math.radians(VIEW_AZIMUTH_DEG)))

    end_time = float(log.t[-1])
    free = free_foot(log)
    sole = SoleMarkers(root, robot, log, -foot - 0.012, 0.5 * (plate_low + plate_high)) if free else None
    tipping = None
    if fallen and options.fall_time > 0.0:
        foot_state = {"foot_q": log.foot_q[-1], "foot_v": log.foot_v[-1]} if free else {}
        tipping = tipping_motion(
            robot, log.q[-1], log.v[-1], float(log.icp[-1]), duration=options.fall_time, **foot_state
        )
    return _Run(
        log=log,
        robot=robot,
        viz=viz,
        path=path,
        y=y,
        marker_y=-marker_offset,
        trunk_visuals=trunk_visuals,
        overlay_states=overlay_states,
        tipping=tipping,
        end_time=end_time,
        sole=sole,
    )


def _record_frame(
    animation: Animation, vis: meshcat.Visualizer, frame: int, time: float, run: _Run, arrow_scale: float
) -> None:
    """Key frame ``frame`` (simulated time ``time``) of one robot."""
    log, robot = run.log, run.robot
    frame_vis = animation.at_frame(vis, frame)[run.path]
    after = time > run.end_time + 1e-9
    step = int(min(round(time / log.meta["config"]["dt"]), len(log.t) - 1))
    tipping = run.tipping if after else None
    body = np.eye(4) if tipping is None else tipping.transform(time - run.end_time)
    frame_vis["body"].set_transform(body)

    run.viz.viewer = frame_vis["body"]
    run.viz.display(_configuration(robot, log, step))
    mode = MODES[int(log.mode[step])] if 0 <= int(log.mode[step]) < len(MODES) else "ankle"
    state = "fallen" if (after and run.tipping is not None) else mode
    for name in run.trunk_visuals:
        placement = run.viz.visual_data.oMg[run.viz.visual_model.getGeometryId(name)].homogeneous
        key_visible(frame_vis, run.visible_state, f"body/robot/visuals/{name}", state not in run.overlay_states)
        for overlay in run.overlay_states:
            key = f"body/overlay/{overlay}/{name}"
            frame_vis[key].set_transform(placement)
            key_visible(frame_vis, run.visible_state, key, overlay == state)

    if run.sole is not None:
        run.sole.record(frame_vis, run.visible_state, step, body, tipping)
    origin = float(log.foot_q[step][0]) if run.sole is not None else 0.0  # foot-contact x are from the foot's
    com = np.array([log.com[step][0] + origin, 0.0, log.com[step][1], 1.0])
    com_world = body @ com
    y = run.marker_y
    frame_vis["markers/com"].set_transform(translation(com_world[0], y, com_world[2]))
    plumb = translation(com_world[0], y, robot.sole_z)
    frame_vis["markers/plumb"].set_transform(plumb)
    frame_vis["markers/plumb"].set_property("scale", "vector3", [1.0, 1.0, max(com_world[2] - robot.sole_z, 1e-3)])
    lane = robot.sole_z + 0.016
    frame_vis["markers/icp"].set_transform(translation(float(log.icp[step]) + origin, y - 0.03, lane))
    frame_vis["markers/cop"].set_transform(translation(float(log.cop[step]) + origin, y, lane))
    cop_desired = float(log.cop_desired[step])
    has_desired = math.isfinite(cop_desired)
    desired_x = cop_desired + origin if has_desired else 0.0
    frame_vis["markers/cop_desired"].set_transform(translation(desired_x, y + 0.03, lane))
    key_visible(frame_vis, run.visible_state, "markers/cop", not after)
    key_visible(frame_vis, run.visible_state, "markers/cop_desired", has_desired and not after)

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
