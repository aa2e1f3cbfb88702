"""Meshcat building blocks of the playback: transforms, marker shapes, label planes, visual sizes.

Split from :mod:`tulip_qp.viz.meshcat_playback`, which composes them into the scene.
"""

from __future__ import annotations

import math

import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin

from tulip_qp.model import Robot
from tulip_qp.viz.colours import hex_to_int


def translation(x: float, y: float, z: float) -> np.ndarray:
    """4x4 homogeneous translation by (x, y, z) (m)."""
    matrix = np.eye(4)
    matrix[:3, 3] = (x, y, z)
    return matrix


class AlongZ(mg.Cylinder):
    """A cylinder along +z from z = 0 to z = height (meshcat's own runs along y, centred).

    meshcat writes an object's matrix row by row but three.js reads it column
    by column, so the intrinsic transform is returned transposed.
    """

    def intrinsic_transform(self) -> np.ndarray:
        """Shape-to-node transform (transposed for three.js, see class docstring)."""
        return np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, self.height / 2], [0, 0, 0, 1]], dtype=float).T


class AlongX(mg.Cylinder):
    """A cylinder (or cone, wide end first) along +x ending at x = 0, so a node's origin is the arrow tip."""

    def intrinsic_transform(self) -> np.ndarray:
        """Shape-to-node transform (transposed for three.js, see :class:`AlongZ`)."""
        return np.array([[0, 1, 0, -self.height / 2], [-1, 0, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]], dtype=float).T


def facing_camera(x: float, y: float, z: float, azimuth: float) -> np.ndarray:
    """Transform of a label plane (drawn in the x-z plane) turned about z to face the camera."""
    c, s = math.cos(azimuth), math.sin(azimuth)
    matrix = translation(x, y, z)
    matrix[:3, :3] = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return matrix


def textured_plane(node: meshcat.Visualizer, png: bytes, width: float, height: float) -> None:
    """An opaque thin box in the x-z plane showing the PNG ``png`` (a label)."""
    texture = mg.ImageTexture(image=mg.PngImage(png))
    material = mg.MeshBasicMaterial(map=texture, transparent=False)
    node.set_object(mg.Box([width, 0.002, height]), material)  # opaque: the back face must not show through


def sphere(node: meshcat.Visualizer, radius: float, colour: str) -> None:
    """A sphere of ``radius`` (m) in ``colour`` ("#rrggbb")."""
    node.set_object(mg.Sphere(radius), mg.MeshLambertMaterial(color=hex_to_int(colour)))


def key_visible(frame_vis, state: dict, key: str, visible: bool) -> None:
    """Key a visibility change of node ``key`` (only when it changes: boolean tracks are step functions).

    Parameters
    ----------
    frame_vis
        The animation frame's visualizer (``Animation.at_frame(...)[path]``).
    state
        The last keyed visibility of each node, updated in place.
    key
        Node path below ``frame_vis``.
    visible
        Whether the node shows from this frame on.
    """
    if state.get(key) is visible:
        return
    state[key] = visible
    frame_vis[key].set_property("visible", "boolean", visible)


def foot_joint(model: pin.Model) -> int:
    """Pinocchio joint id carrying the foot link: 0 (the universe) when fixed, the root joint when free."""
    return int(model.parents[model.getJointId("ankle_pitch")])


def visual_extent(
    robot: Robot, model: pin.Model, geom_model: pin.GeometryModel, configuration: np.ndarray
) -> tuple[float, float]:
    """Highest z and largest |y| of the robot's box / cylinder / sphere visuals (m).

    Parameters
    ----------
    robot
        The robot (for its sole height).
    model, geom_model
        The Pinocchio model (fixed or floating) and its visual geometry.
    configuration
        A configuration of ``model``.
    """
    data, geom_data = model.createData(), geom_model.createData()
    pin.forwardKinematics(model, data, configuration)
    pin.updateGeometryPlacements(model, data, geom_model, geom_data)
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


def foot_half_width(model: pin.Model, geom_model: pin.GeometryModel, fallback: float) -> float:
    """Half width (y) of the foot's visual box, the support polygon's width (m); ``fallback`` without one."""
    joint = foot_joint(model)
    for obj in geom_model.geometryObjects:
        if obj.parentJoint == joint and hasattr(obj.geometry, "halfSide"):
            return float(obj.geometry.halfSide[1])
    return fallback
