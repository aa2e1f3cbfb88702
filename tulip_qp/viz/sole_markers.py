"""The free foot in the playback: heel and toe contact markers and the support polygon on the ground.

Only for foot-contact logs (``log.meta["config"]["contact"] == "foot"``): a
small sphere at each sole edge (heel, toe), beside the foot on the camera's
side and resting at the edge's height, green while that edge carries normal force and red once it has lifted;
and the support polygon (the green plate) reduced to the edges on the ground:
heel to toe while both carry, a thin strip at the one edge that does, hidden
while neither does. Fixed-foot logs keep the static heel-to-toe plate.

After a fall the last logged state stays, except that the edge the robot tips
over (:class:`~tulip_qp.viz.fall.Tipping`) carries and the other is lifted.
"""

from __future__ import annotations

import meshcat
import numpy as np
import pinocchio as pin

from tulip_qp.model import Robot
from tulip_qp.simulation import RunLog
from tulip_qp.viz.colours import MARKER_COLOURS
from tulip_qp.viz.fall import Tipping
from tulip_qp.viz.meshcat_shapes import key_position, key_visible, sphere

#: The sole edges, in the order of ``RunLog.sole_height`` and of the (f_x, f_z) pairs of ``contact_forces``.
EDGES = ("heel", "toe")

#: Sole height (m) above which an edge counts as lifted even if a force is logged (rigid contact leaves ~1e-9 m).
LIFT_TOLERANCE = 1e-5

#: Length (m) of the support strip drawn at a single edge on the ground.
STRIP = 0.01

#: Radius (m) of the contact markers.
MARKER_RADIUS = 0.018


def free_foot(log: RunLog) -> bool:
    """True for a foot-contact log (``meta["config"]["contact"] == "foot"``; logs without it are fixed-foot)."""
    return log.meta.get("config", {}).get("contact", "fixed") == "foot"


def edge_contact(log: RunLog) -> np.ndarray:
    """Per step and edge (heel, toe): True while it carries normal force (f_z > 0) and has not lifted.

    An edge has lifted when its ``sole_height`` exceeds :data:`LIFT_TOLERANCE` or its f_z is not positive.
    """
    normal = np.asarray(log.contact_forces, dtype=float)[:, [1, 3]]
    height = np.asarray(log.sole_height, dtype=float)
    return (normal > 0.0) & (height <= LIFT_TOLERANCE)


class SoleMarkers:
    """The heel and toe markers of one foot-contact run, and its support plate, keyed frame by frame.

    Parameters
    ----------
    root
        The run's scene node (``runs/run<i>``); markers go to ``contact/<edge>/{carrying,lifted}``.
    robot, log
        The robot and its foot-contact log.
    side_y
        y (m) of the markers: just outside the foot on the camera's side.
    plate_y
        y (m) of the support plate's middle.
    """

    def __init__(self, root: meshcat.Visualizer, robot: Robot, log: RunLog, side_y: float, plate_y: float) -> None:
        self.robot, self.log = robot, log
        self.model = robot.floating_model
        self.data = self.model.createData()
        self.frames = [self.model.getFrameId(edge) for edge in EDGES]
        self.side_y, self.plate_y = side_y, plate_y
        self.contact = edge_contact(log)
        for edge in EDGES:
            sphere(root["contact"][edge]["carrying"], MARKER_RADIUS, MARKER_COLOURS["edge_carrying"])
            sphere(root["contact"][edge]["lifted"], MARKER_RADIUS, MARKER_COLOURS["edge_lifted"])

    def state(self, step: int, tipping: Tipping | None) -> np.ndarray:
        """Contact of heel and toe shown at ``step``; with ``tipping`` (after a fall) only its edge carries."""
        if tipping is not None:
            return np.array([edge == tipping.edge for edge in EDGES])
        return self.contact[step]

    def record(
        self, frame_vis, visible: dict, step: int, body: np.ndarray, tipping: Tipping | None = None
    ) -> np.ndarray:
        """Key the markers and the support plate of one frame.

        Parameters
        ----------
        frame_vis
            The run's node in this animation frame.
        visible
            The run's last keyed visibilities (see :func:`~tulip_qp.viz.meshcat_shapes.key_visible`).
        step
            Log step shown.
        body
            The robot's rigid transform in this frame (identity until a fall's tipping).
        tipping
            The fall's tipping once it is shown, else None.

        Returns
        -------
        ndarray
            World x of heel and toe (m) in this frame.
        """
        configuration = self.robot.floating_configuration(self.log.q[step], self.log.foot_q[step])
        pin.framesForwardKinematics(self.model, self.data, configuration)
        points = [body @ np.append(self.data.oMf[frame].translation, 1.0) for frame in self.frames]
        carrying = self.state(step, tipping)
        for edge, point, on in zip(EDGES, points, carrying, strict=True):
            # resting on the ground beside the edge while it is down, rising with it when it lifts
            key_position(frame_vis, f"contact/{edge}", point[0], self.side_y, point[2] + MARKER_RADIUS)
            key_visible(frame_vis, visible, f"contact/{edge}/carrying", bool(on))
            key_visible(frame_vis, visible, f"contact/{edge}/lifted", not on)
        xs = np.array([point[0] for point in points])
        key_visible(frame_vis, visible, "ground/support", bool(np.any(carrying)))
        if np.any(carrying):
            low, high = float(xs[carrying].min()), float(xs[carrying].max())
            if high - low < STRIP:
                low, high = 0.5 * (low + high - STRIP), 0.5 * (low + high + STRIP)
            length = self.robot.toe_x - self.robot.heel_x
            key_position(frame_vis, "ground/support", 0.5 * (low + high), self.plate_y, self.robot.sole_z + 0.002)
            frame_vis["ground/support"].set_property("scale", "vector3", [(high - low) / length, 1.0, 1.0])
        return xs
