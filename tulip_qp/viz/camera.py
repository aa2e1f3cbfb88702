"""The playback's camera: an orthographic side view of the sagittal (x-z) plane, framing every robot.

The robots stand in a row along x, one :attr:`SagittalFrame.spacing` apart,
and the camera looks along +y at that row, orthographically, so that every
robot is drawn at one scale with no perspective: lengths along x and z can
be compared between robots and with the push arrow.

:class:`SagittalFrame` is the world box (x and z, m) the camera must show:
every robot's lane and everything a robot sweeps during the playback (its
fall included), the ICP/CoP history below the ground and a margin.

- In meshcat (any viewer) :func:`set_sagittal_camera` replaces the default
  perspective camera by an orthographic one sized for a 16:9 window;
- in the playback page :data:`FIT_JS` (``tulipFitCamera``) refits it on
  every window size, so that the box fills the space left between the
  labels' row and the controls with a margin (the page's script, see
  :mod:`tulip_qp.viz.meshcat_overlay`, calls it).

The camera sits at the box's centre, ``DISTANCE`` in front of it (-y), and
the orbit controls turn about that centre.
"""

from __future__ import annotations

from dataclasses import dataclass

import meshcat
import meshcat.geometry as mg
import numpy as np

from tulip_qp.viz import asset

#: Distance (m) of the camera from the sagittal plane (orthographic: only the clipping planes depend on it).
DISTANCE = 20.0

#: Neighbouring robots are this many robot heights apart (and never closer than their sweeps allow).
SPACING_HEIGHTS = 1.3

#: Aspect ratio (width / height) the meshcat-level camera is sized for.
NOMINAL_ASPECT = 16.0 / 9.0


@dataclass(frozen=True)
class SagittalFrame:
    """What the camera shows (world coordinates, m).

    Attributes
    ----------
    x0, x1 : float
        Left and right end of the framed box along x.
    z0, z1 : float
        Bottom and top of the framed box.
    spacing : float
        Distance between neighbouring robots along x (the width of a robot's lane).
    """

    x0: float
    x1: float
    z0: float
    z1: float
    spacing: float

    @property
    def centre(self) -> tuple[float, float]:
        """Centre (x, z) of the box: where the camera looks."""
        return 0.5 * (self.x0 + self.x1), 0.5 * (self.z0 + self.z1)

    def as_dict(self) -> dict:
        """JSON-ready form for the page script."""
        return {
            "box": [self.x0, self.x1, self.z0, self.z1],
            "centre": list(self.centre),
            "spacing": self.spacing,
            "distance": DISTANCE,
        }


def robot_spacing(height: float, swept_widths: list[float]) -> float:
    """Distance (m) between neighbouring robots: :data:`SPACING_HEIGHTS` robot heights, or more if a robot sweeps more.

    Parameters
    ----------
    height
        Height of the tallest robot (m).
    swept_widths
        Width along x (m) of what each robot sweeps during the playback (a fallen robot lying on the ground).
    """
    return max(SPACING_HEIGHTS * height, max(swept_widths, default=0.0) + 0.1 * height)


def sagittal_frame(lanes: list[float], swept: list[np.ndarray], spacing: float, below: float, margin: float):
    """The box that holds every robot's lane and sweep.

    Parameters
    ----------
    lanes
        x (m) of each robot's lane centre (its foot's middle).
    swept
        Per robot, its swept bounds (rows x, y, z; columns min, max; world, m).
    spacing
        Lane width (m).
    below
        Lowest z (m) drawn (the ICP/CoP history under the ground).
    margin
        Margin (m) added above the highest point and below ``below``.
    """
    x0 = min(min(lane - 0.5 * spacing for lane in lanes), min(float(box[0, 0]) for box in swept))
    x1 = max(max(lane + 0.5 * spacing for lane in lanes), max(float(box[0, 1]) for box in swept))
    z1 = max(float(box[2, 1]) for box in swept) + margin
    return SagittalFrame(x0=x0, x1=x1, z0=below - margin, z1=z1, spacing=spacing)


def set_sagittal_camera(vis: meshcat.Visualizer, frame: SagittalFrame) -> None:
    """Replace meshcat's camera by an orthographic one looking along +y at ``frame`` (sized for a 16:9 window)."""
    width, height = frame.x1 - frame.x0, frame.z1 - frame.z0
    half_height = 0.5 * max(height, width / NOMINAL_ASPECT)
    half_width = half_height * NOMINAL_ASPECT
    centre_x, centre_z = frame.centre
    vis["/Cameras/default"].set_transform(np.eye(4))  # the orbit controls turn about the world origin of this node
    camera = mg.OrthographicCamera(
        left=-half_width, right=half_width, top=half_height, bottom=-half_height, near=0.1, far=2.0 * DISTANCE
    )
    vis["/Cameras/default/rotated"].set_object(camera)
    # The camera's own position is in three.js's y-up frame: (x, z, -y).
    vis["/Cameras/default/rotated/<object>"].set_property("position", [centre_x, centre_z, DISTANCE])


#: ``tulipFitCamera(viewer, frame, box, px, py, scale)``: frame the world box ``box`` = [x0, x1, z0, z1] so that its
#: centre lands on pixel (px, py) at ``scale`` pixels per metre; the camera stays at ``frame.centre``.
FIT_JS = asset("camera.js")
