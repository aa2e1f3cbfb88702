"""Meshcat building blocks of the playback: transforms, marker shapes, animation keys, visual sizes.

Split from :mod:`tulip_qp.viz.meshcat_playback`, which composes them into the scene.
"""

from __future__ import annotations

import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin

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


def key_position(frame_vis, key: str, x: float, y: float, z: float) -> None:
    """Key the position of node ``key`` in this frame (a node that only moves, never turns: no rotation keys)."""
    frame_vis[key].set_property("position", "vector3", [float(x), float(y), float(z)])


def visual_bounds(
    model: pin.Model, geom_model: pin.GeometryModel, configuration: np.ndarray, transform: np.ndarray | None = None
) -> np.ndarray:
    """Axis-aligned bounds of the robot's box / cylinder / sphere visuals (m): rows x, y, z; columns min, max.

    Parameters
    ----------
    model, geom_model
        The Pinocchio model (fixed or floating) and its visual geometry.
    configuration
        A configuration of ``model``.
    transform
        Optional 4x4 rigid transform applied to the whole robot (a fall's tipping).
    """
    data, geom_data = model.createData(), geom_model.createData()
    pin.forwardKinematics(model, data, configuration)
    pin.updateGeometryPlacements(model, data, geom_model, geom_data)
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
    points = []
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
        points.append(corners * half @ placement.rotation.T + placement.translation)
    world = np.vstack(points)
    if transform is not None:
        world = world @ transform[:3, :3].T + transform[:3, 3]
    return np.column_stack([world.min(axis=0), world.max(axis=0)])


def foot_half_width(model: pin.Model, geom_model: pin.GeometryModel, fallback: float) -> float:
    """Half width (y) of the foot's visual box, the support polygon's width (m); ``fallback`` without one."""
    joint = foot_joint(model)
    for obj in geom_model.geometryObjects:
        if obj.parentJoint == joint and hasattr(obj.geometry, "halfSide"):
            return float(obj.geometry.halfSide[1])
    return fallback
