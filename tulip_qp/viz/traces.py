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
TRACES_JS = (
    """
function TulipTraces(THREE, group, spec, background) {
    var WINDOW = @WINDOW@, COM_FADE = @COM_FADE@, COM_MIN = @COM_MIN@;
    var fps = spec.fps, half = 0.5 * spec.trace.width, colours = spec.trace.colours, traces = [];
    function ribbon(colour, points) {
        var capacity = 2 * Math.max(points, 2);
        var geometry = new THREE.BufferGeometry();
        geometry.setAttribute("position", new THREE.BufferAttribute(new Float32Array(3 * capacity), 3));
        geometry.setAttribute("color", new THREE.BufferAttribute(new Float32Array(3 * capacity), 3));
        var index = [];
        for (var i = 0; 2 * i + 3 < capacity; i++) {
            index.push(2 * i, 2 * i + 1, 2 * i + 2, 2 * i + 1, 2 * i + 3, 2 * i + 2);
        }
        geometry.setIndex(index);
        geometry.setDrawRange(0, 0);
        var mesh = new THREE.Mesh(geometry, new THREE.MeshBasicMaterial({vertexColors: true, side: THREE.DoubleSide}));
        mesh.frustumCulled = false;
        group.add(mesh);
        return {mesh: mesh, colour: new THREE.Color(colour)};
    }
    function draw(trace, points, alphas, y) {
        var geometry = trace.mesh.geometry, position = geometry.attributes.position.array;
        var colour = geometry.attributes.color.array, n = points.length, nx = 0, nz = 1;
        for (var i = 0; i < n; i++) {
            var a = points[Math.max(i - 1, 0)], b = points[Math.min(i + 1, n - 1)];
            var tx = b[0] - a[0], tz = b[1] - a[1], length = Math.sqrt(tx * tx + tz * tz);
            if (length > 1e-9) { nx = -tz / length; nz = tx / length; }
            for (var side = 0; side < 2; side++) {
                var k = 3 * (2 * i + side), offset = side === 0 ? half : -half, alpha = alphas[i];
                position[k] = points[i][0] + offset * nx;
                position[k + 1] = y;
                position[k + 2] = points[i][1] + offset * nz;
                colour[k] = alpha * trace.colour.r + (1 - alpha) * background.r;
                colour[k + 1] = alpha * trace.colour.g + (1 - alpha) * background.g;
                colour[k + 2] = alpha * trace.colour.b + (1 - alpha) * background.b;
            }
        }
        geometry.attributes.position.needsUpdate = true;
        geometry.attributes.color.needsUpdate = true;
        geometry.setDrawRange(0, Math.max(0, 6 * (n - 1)));
    }
    spec.runs.forEach(function (run) {
        var t = run.traces, trace = {data: t, meshes: []};
        t.foot.forEach(function (x) {
            var edge = ribbon(colours.edge, 2);
            draw(edge, [[x, t.ground], [x, t.ground - t.depth]], [0.7, 0.15], t.plane_y + 0.01);
            trace.meshes.push(edge.mesh);
        });
        trace.com = ribbon(colours.com, spec.frames);
        trace.icp = ribbon(colours.icp, spec.frames);
        trace.cop = ribbon(colours.cop, spec.frames);
        trace.meshes.push(trace.com.mesh, trace.icp.mesh, trace.cop.mesh);
        traces.push(trace);
    });
    this.update = function (time) {
        var now = Math.min(spec.frames - 1, Math.floor(time * fps + 1e-6));
        var first = Math.max(0, now - Math.ceil(WINDOW * fps));
        traces.forEach(function (trace) {
            var t = trace.data, com = [], comAlpha = [];
            for (var k = 0; k <= now; k++) {
                if (t.com[k] === null) { continue; }
                com.push(t.com[k]);
                comAlpha.push(Math.max(COM_MIN, 1 - (time - k / fps) / COM_FADE));
            }
            draw(trace.com, com, comAlpha, t.plane_y + 0.005);
            ["icp", "cop"].forEach(function (name, which) {
                var points = [], alphas = [];
                for (var k = first; k <= now; k++) {
                    var age = time - k / fps;
                    if (t[name][k] === null || age > WINDOW) { continue; }
                    points.push([t[name][k], t.ground - t.depth * age / WINDOW]);
                    alphas.push(1 - age / WINDOW);
                }
                draw(trace[name], points, alphas, t.plane_y + 0.002 * which);
            });
        });
    };
    this.show = function (index) {
        traces.forEach(function (trace, i) {
            trace.meshes.forEach(function (mesh) { mesh.visible = index === null || index === i; });
        });
    };
}
""".replace("@WINDOW@", repr(WINDOW))
    .replace("@COM_FADE@", repr(COM_FADE))
    .replace("@COM_MIN@", repr(COM_MIN_ALPHA))
)
