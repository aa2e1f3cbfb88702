"""Several push runs side by side in one meshcat scene, played back as a meshcat animation.

Each :class:`~tulip_qp.simulation.RunLog` becomes one robot, drawn by
Pinocchio's ``MeshcatVisualizer`` from the URDF's own visuals and offset
sideways (along y) from the others, with:

- a label above it: controller, model, impulse and outcome;
- in a plane beside the robot (on the camera's side, so that the body does
  not hide them): the push as an arrow ending at the logged push point (x, z)
  while it acts, its length proportional to the force (one scale for all
  runs); the CoM with a plumb line to the ground; ICP, CoP and desired CoP as
  spheres on the ground;
- the foot's support polygon (heel to toe) as a green plate;
- the controller's mode as the trunk colour (:data:`~tulip_qp.viz.colours.MODE_COLOURS`:
  URDF colour in the ankle mode, purple while lunging, ...);
- after a fall (the log ends there) the last posture is frozen, turned red and
  tipped rigidly over the toe or heel for ``fall_time`` s (:mod:`tulip_qp.viz.fall`).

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
from tulip_qp.model import Robot, load_robot
from tulip_qp.simulation import RunLog
from tulip_qp.viz.colours import (
    FALLEN_COLOUR,
    MARKER_COLOURS,
    MODE_COLOURS,
    controller_colour,
    hex_to_int,
)
from tulip_qp.viz.fall import Tipping, tipping_motion
from tulip_qp.viz.labels import label_png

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


def legend_lines() -> list[tuple[str, str]]:
    """Legend of the scene's markers and trunk colours."""
    lines = [("\u25cf CoM (plumb line to ground)", MARKER_COLOURS["com"])]
    lines += [("\u25cf ICP", MARKER_COLOURS["icp"]), ("\u25cf CoP", MARKER_COLOURS["cop"])]
    lines += [("\u25cf desired CoP", MARKER_COLOURS["cop_desired"])]
    lines += [
        ("\u25cf support polygon", MARKER_COLOURS["support"]),
        ("\u25cf push (length ~ force)", MARKER_COLOURS["push"]),
    ]
    lines += [(f"\u25cf trunk: {mode}", colour) for mode, colour in MODE_COLOURS.items() if colour is not None]
    lines += [("\u25cf trunk: fallen", FALLEN_COLOUR)]
    return lines


def _translation(x: float, y: float, z: float) -> np.ndarray:
    matrix = np.eye(4)
    matrix[:3, 3] = (x, y, z)
    return matrix


class _AlongZ(mg.Cylinder):
    """A cylinder along +z from z = 0 to z = height (meshcat's own runs along y, centred).

    meshcat writes an object's matrix row by row but three.js reads it column
    by column, so the intrinsic transform is returned transposed.
    """

    def intrinsic_transform(self) -> np.ndarray:
        return np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, self.height / 2], [0, 0, 0, 1]], dtype=float).T


class _AlongX(mg.Cylinder):
    """A cylinder (or cone, wide end first) along +x ending at x = 0, so a node's origin is the arrow tip."""

    def intrinsic_transform(self) -> np.ndarray:
        return np.array([[0, 1, 0, -self.height / 2], [-1, 0, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]], dtype=float).T


def _visual_extent(robot: Robot, geom_model: pin.GeometryModel, q: np.ndarray) -> tuple[float, float]:
    """Highest z and largest |y| of the robot's box / cylinder / sphere visuals at q (m)."""
    data, geom_data = robot.data(), geom_model.createData()
    pin.forwardKinematics(robot.model, data, q)
    pin.updateGeometryPlacements(robot.model, data, geom_model, geom_data)
    top, half_width = robot.sole_z, 0.0
    for index, obj in enumerate(geom_model.geometryObjects):
        shape = obj.geometry
        if hasattr(shape, "halfSide"):
            half = np.array(shape.halfSide)
        elif hasattr(shape, "halfLength") and hasattr(shape, "radius"):
            half = np.array([shape.radius, shape.radius, shape.halfLength])
        elif hasattr(shape, "radius"):
            half = np.full(3, shape.radius)
        else:
            half = np.zeros(3)
        placement = geom_data.oMg[index]
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
        world = corners @ placement.rotation.T + placement.translation
        top = max(top, float(world[:, 2].max()))
        half_width = max(half_width, float(np.abs(world[:, 1]).max()))
    return top, half_width


def _foot_half_width(robot: Robot, geom_model: pin.GeometryModel, fallback: float) -> float:
    """Half width (y) of the foot's visual box, the support polygon's width (m)."""
    for obj in geom_model.geometryObjects:
        if obj.parentJoint == 0 and hasattr(obj.geometry, "halfSide"):
            return float(obj.geometry.halfSide[1])
    return fallback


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
    visible_state: dict = field(default_factory=dict)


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
        id(robot): pin.buildGeomFromUrdf(robot.model, str(robot.path), pin.GeometryType.VISUAL) for robot in robots
    }
    extents = [_visual_extent(robot, geometries[id(robot)], log.q[0]) for robot, log in zip(robots, logs, strict=True)]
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
    vis["/Cameras/default"].set_transform(_translation(*target))
    # The camera's own position is in three.js's y-up frame: (x, z, -y).
    vis["/Cameras/default/rotated/<object>"].set_property("position", [offset[0], offset[2], -offset[1]])
    png, aspect = label_png(legend_lines(), font_size=30)
    height = 0.8
    legend = vis[LEGEND]
    _textured_plane(legend, png, aspect * height, height)
    side = spacing * (len(logs) - 1) / 2.0 + spacing * 1.4
    legend.set_transform(_facing_camera(target[0] + 0.15, side, 0.5 * top, azimuth))
    vis["/Axes"].set_property("visible", False)


def _facing_camera(x: float, y: float, z: float, azimuth: float) -> np.ndarray:
    """Transform of a label plane (drawn in the x-z plane) turned about z to face the camera."""
    c, s = math.cos(azimuth), math.sin(azimuth)
    matrix = _translation(x, y, z)
    matrix[:3, :3] = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return matrix


def _textured_plane(node: meshcat.Visualizer, png: bytes, width: float, height: float) -> None:
    texture = mg.ImageTexture(image=mg.PngImage(png))
    material = mg.MeshBasicMaterial(map=texture, transparent=False)
    node.set_object(mg.Box([width, 0.002, height]), material)  # opaque: the back face must not show through


def _sphere(node: meshcat.Visualizer, radius: float, colour: str) -> None:
    node.set_object(mg.Sphere(radius), mg.MeshLambertMaterial(color=hex_to_int(colour)))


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
    root.set_transform(_translation(0.0, y, 0.0))
    viz = MeshcatVisualizer(robot.model, None, geom_model)
    viz.initViewer(viewer=root["body"])
    viz.loadViewerModel(rootNodeName="robot")
    viz.display(log.q[0])

    fallen = fell(log)
    modes = sorted({MODES[int(m)] for m in np.unique(log.mode)} - {"ankle"} if len(log.mode) else set())
    overlay_states = [mode for mode in modes if MODE_COLOURS.get(mode)] + (["fallen"] if fallen else [])
    trunk_visuals = []
    for obj in geom_model.geometryObjects:
        if obj.parentJoint != robot.trunk_joint:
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

    foot = _foot_half_width(robot, geom_model, marker_offset / 2.0)
    plate_low, plate_high = -marker_offset - 0.05, foot + 0.02
    support = root["ground"]["support"]
    support.set_object(
        mg.Box([robot.toe_x - robot.heel_x, plate_high - plate_low, 0.004]),
        mg.MeshLambertMaterial(color=hex_to_int(MARKER_COLOURS["support"]), opacity=0.55),
    )
    support.set_transform(_translation(robot.foot_middle_x, 0.5 * (plate_low + plate_high), robot.sole_z + 0.002))
    markers = root["markers"]
    _sphere(markers["com"], 0.022, MARKER_COLOURS["com"])
    markers["plumb"].set_object(_AlongZ(1.0, 0.003), mg.MeshLambertMaterial(color=hex_to_int(MARKER_COLOURS["com"])))
    _sphere(markers["icp"], 0.016, MARKER_COLOURS["icp"])
    _sphere(markers["cop"], 0.014, MARKER_COLOURS["cop"])
    _sphere(markers["cop_desired"], 0.010, MARKER_COLOURS["cop_desired"])
    push_material = mg.MeshLambertMaterial(color=hex_to_int(MARKER_COLOURS["push"]))
    markers["push"]["shaft"].set_object(_AlongX(1.0, 0.012), push_material)
    markers["push"]["head"].set_object(_AlongX(0.07, radiusTop=0.0, radiusBottom=0.032), push_material)
    markers["push"].set_property("visible", False)

    png, aspect = label_png(run_label(log))
    height = 0.22
    label = root["label"]
    _textured_plane(label, png, aspect * height, height)
    label.set_transform(_facing_camera(robot.foot_middle_x, 0.0, top + 0.15, math.radians(VIEW_AZIMUTH_DEG)))

    end_time = float(log.t[-1])
    tipping = None
    if fallen and options.fall_time > 0.0:
        tipping = tipping_motion(robot, log.q[-1], log.v[-1], float(log.icp[-1]), duration=options.fall_time)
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
    )


def _set_visible(frame_vis, run: _Run, key: str, visible: bool) -> None:
    """Key a visibility change (only when it changes: boolean tracks are step functions)."""
    if run.visible_state.get(key) is visible:
        return
    run.visible_state[key] = visible
    frame_vis[key].set_property("visible", "boolean", visible)


def _record_frame(
    animation: Animation, vis: meshcat.Visualizer, frame: int, time: float, run: _Run, arrow_scale: float
) -> None:
    """Key frame ``frame`` (simulated time ``time``) of one robot."""
    log, robot = run.log, run.robot
    frame_vis = animation.at_frame(vis, frame)[run.path]
    after = time > run.end_time + 1e-9
    step = int(min(round(time / log.meta["config"]["dt"]), len(log.t) - 1))
    q = log.q[step]
    body = np.eye(4)
    if after and run.tipping is not None:
        body = run.tipping.transform(time - run.end_time)
    frame_vis["body"].set_transform(body)

    run.viz.viewer = frame_vis["body"]
    run.viz.display(q)
    mode = MODES[int(log.mode[step])] if 0 <= int(log.mode[step]) < len(MODES) else "ankle"
    state = "fallen" if (after and run.tipping is not None) else mode
    for name in run.trunk_visuals:
        placement = run.viz.visual_data.oMg[run.viz.visual_model.getGeometryId(name)].homogeneous
        _set_visible(frame_vis, run, f"body/robot/visuals/{name}", state not in run.overlay_states)
        for overlay in run.overlay_states:
            key = f"body/overlay/{overlay}/{name}"
            frame_vis[key].set_transform(placement)
            _set_visible(frame_vis, run, key, overlay == state)

    com = np.array([log.com[step][0], 0.0, log.com[step][1], 1.0])
    com_world = body @ com
    y = run.marker_y
    frame_vis["markers/com"].set_transform(_translation(com_world[0], y, com_world[2]))
    plumb = _translation(com_world[0], y, robot.sole_z)
    frame_vis["markers/plumb"].set_transform(plumb)
    frame_vis["markers/plumb"].set_property("scale", "vector3", [1.0, 1.0, max(com_world[2] - robot.sole_z, 1e-3)])
    lane = robot.sole_z + 0.016
    frame_vis["markers/icp"].set_transform(_translation(float(log.icp[step]), y - 0.03, lane))
    frame_vis["markers/cop"].set_transform(_translation(float(log.cop[step]), y, lane))
    cop_desired = float(log.cop_desired[step])
    has_desired = math.isfinite(cop_desired)
    frame_vis["markers/cop_desired"].set_transform(_translation(cop_desired if has_desired else 0.0, y + 0.03, lane))
    _set_visible(frame_vis, run, "markers/cop", not after)
    _set_visible(frame_vis, run, "markers/cop_desired", has_desired and not after)

    force = float(log.push_force[step]) if not after else 0.0
    peak = float(np.max(np.abs(log.push_force))) if len(log.push_force) else 0.0
    acting = peak > 0.0 and abs(force) >= 0.02 * peak
    _set_visible(frame_vis, run, "markers/push", acting)
    if acting:
        point = log.push_point[step]
        arrow = _translation(float(point[0]), y, float(point[1]))
        if force < 0.0:
            arrow[:3, :3] = np.diag([-1.0, -1.0, 1.0])  # point the arrow along -x
        frame_vis["markers/push"].set_transform(arrow)
        frame_vis["markers/push/shaft"].set_property(
            "scale", "vector3", [max(abs(force) * arrow_scale, 1e-3), 1.0, 1.0]
        )
