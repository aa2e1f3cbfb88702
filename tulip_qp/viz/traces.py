"""Traces of the playback: where each robot's CoM went, and its ICP and CoP over the last second.

Recorded frame by frame (:class:`TraceRecorder`, at the animation's frames,
from the same world positions the markers are keyed at) and drawn by the
page script :data:`TRACES_JS` as fading ribbons in the marker plane:

- the CoM path, from t = 0 to now, its older part fading towards the
  background over :data:`COM_FADE` s (never below :data:`COM_MIN_ALPHA`);
- the ICP and CoP of the last :data:`WINDOW` s as a strip chart under the
  robot's foot: the present value at the ground, older values further down
  (:attr:`TraceRecorder.depth` metres per :data:`WINDOW`), fading out, with
  the foot's heel and toe as two grey lines; a run that has ended (a fall)
  adds no more values.
"""

from __future__ import annotations

import math

import numpy as np

from tulip_qp.viz import asset
from tulip_qp.viz.colours import MARKER_COLOURS

#: Seconds of ICP / CoP history drawn under the ground.
WINDOW = 1.0

#: Seconds over which the CoM path fades to :data:`COM_MIN_ALPHA`, the opacity of its oldest part.
COM_FADE = 2.0
COM_MIN_ALPHA = 0.25

#: Legend entries of the traces (``"\u2501 "``: drawn as a line in the legend).
TRACE_LEGEND = [
    ("\u2501 CoM path (older: fainter)", MARKER_COLOURS["com"]),
    (f"\u2501 ICP / CoP, last {WINDOW:g} s, downward", MARKER_COLOURS["cop"]),
]


class TraceRecorder:
    """Per-frame world positions of one robot's CoM, ICP and CoP (m), for the page script.

    Parameters
    ----------
    frames
        Number of animation frames.
    plane_y
        y (m) of the plane the traces are drawn in (the markers' plane).
    ground_z
        z (m) of the ground (the sole).
    depth
        Metres below the ground per :data:`WINDOW` of ICP/CoP history.
    foot
        World x (m) of the heel and the toe at the start.
    """

    def __init__(self, frames: int, plane_y: float, ground_z: float, depth: float, foot: tuple[float, float]) -> None:
        self.plane_y, self.ground_z, self.depth, self.foot = plane_y, ground_z, depth, foot
        self.com = np.full((frames, 2), np.nan)
        self.icp = np.full(frames, np.nan)
        self.cop = np.full(frames, np.nan)

    def record(self, frame: int, com: tuple[float, float], ground: tuple[float, float] | None) -> None:
        """Positions shown in ``frame``: CoM (x, z) and (ICP x, CoP x), the latter None once the log has ended."""
        self.com[frame] = com
        if ground is not None:
            self.icp[frame], self.cop[frame] = ground

    def as_dict(self) -> dict:
        """JSON-ready form (0.1 mm resolution; ``null`` where a value is not shown)."""
        return {
            "plane_y": self.plane_y,
            "ground": self.ground_z,
            "depth": self.depth,
            "foot": [round(float(x), 4) for x in self.foot],
            "com": [_rounded(point) for point in self.com],
            "icp": _rounded(self.icp),
            "cop": _rounded(self.cop),
        }


def _rounded(values: np.ndarray) -> list:
    return [None if not math.isfinite(value) else round(float(value), 4) for value in values]


#: ``new TulipTraces(THREE, group, spec, background)``: the ribbons of every run of the page's ``spec``, added to
#: the three.js ``group`` (meshcat's world frame); ``update(time)`` redraws them, ``show(index)`` shows one run's only.
TRACES_JS = asset("traces.js", WINDOW=repr(WINDOW), COM_FADE=repr(COM_FADE), COM_MIN=repr(COM_MIN_ALPHA))
