"""The free foot in the meshcat playback: placed from the floating model, contact markers, fall continuation.

The scene is recorded offline (:class:`~tulip_qp.viz.meshcat_html.SceneRecorder`)
and its commands decoded back from the HTML, as the viewer gets them: the
tests read the animation tracks (three.js's ``times`` / ``values``; a key per
frame for what moves, a key per change for visibility, none while a node stands
still) of the robot's visuals and markers, and evaluate them as three.js does.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest
from viz_logs import foot_run, run

from tulip_qp.model import load_robot
from tulip_qp.viz.fall import tipping_motion
from tulip_qp.viz.meshcat_export import scene_page
from tulip_qp.viz.meshcat_html import decode_commands
from tulip_qp.viz.meshcat_playback import PlaybackOptions
from tulip_qp.viz.sole_markers import MARKER_RADIUS, edge_contact

ROBOT = load_robot("dipm")
RUN = "/meshcat/runs/run0"
FPS = 100.0


WIDTH = {"vector3": 3, "quaternion": 4, "boolean": 1}


def decode(page: str) -> tuple[set, dict]:
    """Paths with an object, and per animated path its tracks: name -> list of (frame, value)."""
    commands = decode_commands(page)
    objects = {command["path"] for command in commands if command["type"] == "set_object"}
    (animation,) = [command for command in commands if command["type"] == "set_animation"]
    tracks = {}
    for clip in animation["animations"]:
        tracks[clip["path"]] = {}
        for track in clip["clip"]["tracks"]:
            width = WIDTH[track["type"]]
            values = [track["values"][i * width : (i + 1) * width] for i in range(len(track["times"]))]
            tracks[clip["path"]][track["name"]] = [
                (t, v if width > 1 else v[0]) for t, v in zip(track["times"], values, strict=True)
            ]
    return objects, tracks


def value_at(keys: list, frame: int) -> np.ndarray:
    """A vector track's value at ``frame`` as three.js plays it: linear between keys, held beyond the ends."""
    times = np.array([time for time, _ in keys], dtype=float)
    values = np.array([value for _, value in keys], dtype=float)
    return np.array([np.interp(frame, times, values[:, i]) for i in range(values.shape[1])])


def matrix(tracks: dict, path: str, frame: int) -> np.ndarray:
    """The 4x4 transform shown for ``path`` at ``frame`` (three.js quaternion order x, y, z, w; no quaternion
    track: no rotation)."""
    position = value_at(tracks[path][".position"], frame)
    keys = tracks[path].get(".quaternion")
    x, y, z, w = value_at(keys, frame) if keys else (0.0, 0.0, 0.0, 1.0)
    placement = np.eye(4)
    placement[:3, :3] = pin.Quaternion(w, x, y, z).normalized().toRotationMatrix()
    placement[:3, 3] = position
    return placement


def visible(tracks: dict, path: str, frame: int) -> bool:
    """Visibility of ``path`` at ``frame`` (boolean tracks are keyed where they change)."""
    keys = [value for time, value in tracks[path][".visible"] if time <= frame]
    return bool(keys[-1])


def step_of(log, frame: int) -> int:
    """The log step the playback shows in ``frame`` (real-time playback at FPS)."""
    return int(min(round(frame / FPS / log.meta["config"]["dt"]), len(log.t) - 1))


def pitch_about_y(rotation: np.ndarray) -> float:
    """Angle (rad) of a rotation about +y, after checking that it is one."""
    np.testing.assert_allclose(rotation[1], [0.0, 1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(rotation[:, 1], [0.0, 1.0, 0.0], atol=1e-12)
    return math.atan2(rotation[0, 2], rotation[0, 0])


def floating_placements(log, step: int) -> dict[str, np.ndarray]:
    """World placement of each visual of the floating model at log step ``step``."""
    model = ROBOT.floating_model
    geom = pin.buildGeomFromUrdf(model, str(ROBOT.path), pin.GeometryType.VISUAL)
    data, geom_data = model.createData(), geom.createData()
    pin.forwardKinematics(model, data, ROBOT.floating_configuration(log.q[step], log.foot_q[step]))
    pin.updateGeometryPlacements(model, data, geom, geom_data)
    return {obj.name: geom_data.oMg[i].homogeneous for i, obj in enumerate(geom.geometryObjects)}


@pytest.fixture(scope="module")
def foot_scene():
    log = foot_run()
    page, summary, _ = scene_page([log], PlaybackOptions(fps=FPS))
    return log, summary, *decode(page)


def test_foot_contact_run_tips_over_the_toe_and_falls():
    log = foot_run()
    assert log.meta["config"]["contact"] == "foot"
    assert log.meta["outcome"]["fell"] and log.t[-1] < 1.0
    assert log.foot_q[-1, 2] > 0.15  # toe down, heel up
    assert log.sole_height[-1, 0] > 0.02 and log.contact_forces[-1, 1] == 0.0
    assert log.contact_forces[-1, 3] > 0.0  # the toe carries the robot


def test_foot_is_drawn_turned_by_the_logged_pitch(foot_scene):
    log, summary, _, tracks = foot_scene
    foot = f"{RUN}/body/robot/visuals/foot_0"
    first, last = matrix(tracks, foot, 0), matrix(tracks, foot, summary["frames"] - 1)
    np.testing.assert_allclose(first[:3, :3], np.eye(3), atol=1e-12)
    # the last frame (after the log) holds the last logged foot pose: turned about y by the last pitch
    turn = first[:3, :3].T @ last[:3, :3]
    assert pitch_about_y(turn) == pytest.approx(log.foot_q[-1, 2], abs=1e-9)
    assert pitch_about_y(turn) > 0.15
    # frame by frame the foot and the trunk are where the floating model puts them at the logged state
    for frame in (0, 30, 60, int(log.t[-1] * FPS)):
        step = step_of(log, frame)
        expected = floating_placements(log, step)
        for name in ("foot_0", "trunk_0"):
            np.testing.assert_allclose(
                matrix(tracks, f"{RUN}/body/robot/visuals/{name}", frame), expected[name], atol=1e-9
            )
        assert pitch_about_y(matrix(tracks, foot, frame)[:3, :3]) == pytest.approx(log.foot_q[step, 2], abs=1e-9)


def test_markers_are_drawn_in_world_coordinates(foot_scene):
    log, _, _, tracks = foot_scene
    for frame in (10, 50, int(log.t[-1] * FPS)):
        step = step_of(log, frame)
        foot_x = log.foot_q[step, 0]
        com = matrix(tracks, f"{RUN}/markers/com", frame)[:3, 3]
        np.testing.assert_allclose(com[[0, 2]], [log.com[step, 0] + foot_x, log.com[step, 1]], atol=1e-12)
        icp = matrix(tracks, f"{RUN}/markers/icp", frame)[:3, 3]
        assert icp[0] == pytest.approx(log.icp[step] + foot_x, abs=1e-12)
        cop = matrix(tracks, f"{RUN}/markers/cop", frame)[:3, 3]
        assert cop[0] == pytest.approx(log.cop[step] + foot_x, abs=1e-12)
    assert abs(log.foot_q[step_of(log, frame), 0]) > 1e-3  # the foot did move, so the offset matters


def test_heel_and_toe_markers_show_which_edge_carries(foot_scene):
    log, _, objects, tracks = foot_scene
    assert {f"{RUN}/contact/{edge}/{state}" for edge in ("heel", "toe") for state in ("carrying", "lifted")} <= objects
    end = int(log.t[-1] * FPS)
    contact = edge_contact(log)
    for frame in range(end + 1):
        step = step_of(log, frame)
        for index, edge in enumerate(("heel", "toe")):
            assert visible(tracks, f"{RUN}/contact/{edge}/carrying", frame) == contact[step, index]
            assert visible(tracks, f"{RUN}/contact/{edge}/lifted", frame) != contact[step, index]
    assert contact[0].all() and not contact[-1, 0] and contact[-1, 1]  # both down at first; at the end the toe only
    # the heel's marker rises with the heel
    heel = matrix(tracks, f"{RUN}/contact/heel", end)[:3, 3]
    assert heel[2] == pytest.approx(ROBOT.sole_z + log.sole_height[step_of(log, end), 0] + MARKER_RADIUS, abs=1e-9)


def test_edge_contact_needs_normal_force_and_no_lift():
    log = foot_run()
    forces = np.array([[0.0, 10.0, 0.0, 10.0], [0.0, 0.0, 0.0, 10.0], [0.0, 5.0, 0.0, 10.0], [0.0, 5.0, 0.0, 1.0]])
    heights = np.array([[0.0, 0.0], [0.0, 0.0], [1e-3, 0.0], [3e-9, -1e-4]])
    synthetic = dataclasses.replace(log, contact_forces=forces, sole_height=heights)
    np.testing.assert_array_equal(edge_contact(synthetic), [[True, True], [False, True], [False, True], [True, True]])


def test_fall_continues_about_the_toe_from_the_floating_state(foot_scene):
    log, summary, _, tracks = foot_scene
    assert summary["runs"][0]["fall_shown"]
    end, last = int(log.t[-1] * FPS), summary["frames"] - 1
    np.testing.assert_allclose(matrix(tracks, f"{RUN}/body", end), np.eye(4), atol=1e-12)
    body = matrix(tracks, f"{RUN}/body", last)
    assert pitch_about_y(body[:3, :3]) > 0.5  # tipping on forward, about the toe
    model, data = ROBOT.floating_model, ROBOT.floating_model.createData()
    pin.framesForwardKinematics(model, data, ROBOT.floating_configuration(log.q[-1], log.foot_q[-1]))
    toe = np.append(data.oMf[model.getFrameId("toe")].translation, 1.0)
    np.testing.assert_allclose(body @ toe, toe, atol=1e-9)  # the toe stays where the log left it
    assert visible(tracks, f"{RUN}/body/overlay/fallen/trunk_0", last)
    assert visible(tracks, f"{RUN}/contact/toe/carrying", last) and visible(tracks, f"{RUN}/contact/heel/lifted", last)
    motion = tipping_motion(
        ROBOT, log.q[-1], log.v[-1], float(log.icp[-1]), duration=2.0, foot_q=log.foot_q[-1], foot_v=log.foot_v[-1]
    )
    assert motion.edge == "toe" and pitch_about_y(body[:3, :3]) == pytest.approx(motion.theta[-1], abs=1e-9)


def test_fixed_foot_log_is_drawn_as_on_the_fixed_model():
    log = run("dipm", "vmc-ankle", 5.0)
    assert log.meta["config"]["contact"] == "fixed" and not np.any(log.foot_q)
    page, summary, _ = scene_page([log], PlaybackOptions(fps=FPS, duration=1.0))
    objects, tracks = decode(page)
    model = ROBOT.model
    geom = pin.buildGeomFromUrdf(model, str(ROBOT.path), pin.GeometryType.VISUAL)
    data, geom_data = model.createData(), geom.createData()
    foot_offset = geom.geometryObjects[geom.getGeometryId("foot_0")].placement.homogeneous
    for frame in range(summary["frames"]):
        step = step_of(log, frame)
        # the foot stays put (its visual's own offset in the foot frame, no rotation) ...
        np.testing.assert_array_equal(matrix(tracks, f"{RUN}/body/robot/visuals/foot_0", frame), foot_offset)
        np.testing.assert_array_equal(matrix(tracks, f"{RUN}/body", frame), np.eye(4))
        # ... and the trunk is where the fixed model puts it
        pin.forwardKinematics(model, data, log.q[step])
        pin.updateGeometryPlacements(model, data, geom, geom_data)
        trunk = geom_data.oMg[geom.getGeometryId("trunk_0")].homogeneous
        np.testing.assert_allclose(matrix(tracks, f"{RUN}/body/robot/visuals/trunk_0", frame), trunk, atol=1e-15)
        com = matrix(tracks, f"{RUN}/markers/com", frame)[:3, 3]
        assert com[0] == log.com[step, 0]
    assert not any("/contact/" in path for path in objects)  # no sole-edge markers on a fixed foot
    assert ".position" not in tracks.get(f"{RUN}/ground/support", {})  # the support plate stays heel to toe
