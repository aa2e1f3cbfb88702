"""The playback page's own layer over meshcat's viewer: labels, legend, controls, traces and the camera fit.

meshcat draws the 3D scene; this script (:func:`overlay_script`, given the
page's ``spec`` from :func:`~tulip_qp.viz.meshcat_playback.build_scene`)
adds what a person reading the playback needs, in plain HTML over it:

- one label per robot (controller, push, outcome, time), all of one size,
  in a row above the robots, each centred on its robot; their font shrinks
  (down to :data:`MIN_FONT` px) where the robots' lanes are narrow, so that
  no two labels overlap;
- the legend in the bottom-right corner, the playback controls in the
  bottom-left (play / pause, time slider, speed, loop, reset view, meshcat's
  scene tree); the two wrap into two rows in a narrow window;
- the push force in N next to the push arrow's tail while it acts; the fall's reason in the robot's
  label from the moment it falls, and after its log ends a note that the fall is drawn, not simulated;
- the time plots (:mod:`tulip_qp.viz.time_plots`) in the bottom bar, with a cursor at the playback's time;
- the traces (:mod:`tulip_qp.viz.traces`) and the camera fit
  (:mod:`tulip_qp.viz.camera`): the robots fill the space between the
  labels' row and the bottom bar at any window size.

It takes over meshcat's animation clock: the page opens paused at t = 0 (or
at ``#t=SECONDS`` of its URL), or playing if ``spec.autoplay``; the script
seeks meshcat's animation to its own time at every frame it changes.
Space toggles play / pause.

For tests and the filmstrip the page has a global ``tulip`` with ``ready()``,
``seek(t)``, ``play()``, ``pause()``, ``state()``, ``layout()`` (window
rectangles of labels, legend, controls, force labels and robots) and
``isolate(index, box)`` (one robot alone, framing a world box, no HTML).
"""

from __future__ import annotations

import json

from tulip_qp.viz.camera import FIT_JS
from tulip_qp.viz.time_plots import PLOTS_JS
from tulip_qp.viz.traces import TRACES_JS

#: Label font size (px) where the lanes are wide enough, and the smallest it shrinks to.
FONT = 15
MIN_FONT = 9

CSS = """
.tulip-hud { position: fixed; left: 0; top: 0; width: 100vw; height: 100vh; pointer-events: none;
    font-family: "DejaVu Sans", "Helvetica Neue", Arial, sans-serif; color: #282828; }
.tulip-hud.hidden { display: none; }
.tulip-labels { position: absolute; left: 0; top: 0; width: 100%; }
.tulip-label { position: absolute; box-sizing: border-box; padding: 0.3em 0.6em; line-height: 1.3;
    background: rgba(255, 255, 255, 0.93); border: 1px solid #969696; border-radius: 4px; white-space: nowrap;
    overflow: hidden; }
.tulip-label div { overflow: hidden; text-overflow: ellipsis; }
.tulip-label .title { font-weight: bold; }
.tulip-label .time, .tulip-clock { font-variant-numeric: tabular-nums; }
.tulip-label .time { color: #555555; }
.tulip-force { position: absolute; display: none; font-size: 13px; font-weight: bold; color: #d01aa0;
    background: rgba(255, 255, 255, 0.85); padding: 0 3px; border-radius: 3px; white-space: nowrap; }
.tulip-bottom { position: absolute; left: 0; bottom: 0; width: 100%; box-sizing: border-box; padding: 6px;
    display: flex; flex-wrap: wrap; justify-content: space-between; align-items: flex-end; gap: 6px; }
.tulip-controls, .tulip-legend { pointer-events: auto; background: rgba(255, 255, 255, 0.93);
    border: 1px solid #969696; border-radius: 4px; padding: 4px 8px; font-size: 13px; }
.tulip-controls { display: flex; align-items: center; gap: 8px; }
.tulip-controls button, .tulip-controls select { font: inherit; }
.tulip-controls input[type=range] { width: 160px; }
.tulip-legend { display: grid; grid-auto-flow: column; grid-template-rows: repeat(5, auto); column-gap: 14px;
    row-gap: 1px; margin-left: auto; }
.tulip-swatch { display: inline-block; width: 10px; height: 10px; border-radius: 50%; margin-right: 5px;
    vertical-align: -1px; }
.tulip-swatch.line { width: 16px; height: 4px; border-radius: 2px; vertical-align: 2px; }
.tulip-plots { flex: 1 0 100%; position: relative; background: rgba(255, 255, 255, 0.93);
    border: 1px solid #969696; border-radius: 4px; }
.tulip-plot-layer { position: absolute; left: 0; top: 0; }
.tulip-label .event { color: #e0102f; }
"""

HUD_JS = """
var tulip = (function () {
    "use strict";
    var spec = TULIP_SPEC, THREE = MeshCat.THREE, frame = spec.frame;
    var MARGIN = 12, GAP = 8, LABEL_GAP = 12, FONT = @FONT@, MIN_FONT = @MIN_FONT@;
    var state = {time: 0, playing: spec.autoplay, loop: spec.loop, speed: spec.speed, actions: null, camera: null,
                 size: "", applied: null, commands: 0, lastCommand: performance.now(), isolated: null,
                 labelTop: 0, labelHeight: 0, labelWidth: 0, font: FONT, anchor: [0, 0], fitted: false};
    var seekTo = /[#&]t=([0-9.eE+-]+)/.exec(window.location.hash);
    if (seekTo) { state.time = parseFloat(seekTo[1]); state.playing = false; }

    var handle = viewer.handle_command.bind(viewer);
    viewer.handle_command = function (command) {
        handle(command);
        state.commands += 1;
        state.lastCommand = performance.now();
        state.applied = null;
    };
    viewer.gui.domElement.style.display = "none";

    function element(tag, cls, parent, text) {
        var node = document.createElement(tag);
        if (cls) { node.className = cls; }
        if (text !== undefined) { node.textContent = text; }
        parent.appendChild(node);
        return node;
    }
    var hud = element("div", "tulip-hud", document.body);
    var labelRow = element("div", "tulip-labels", hud);
    var labels = spec.runs.map(function (run) {
        var box = element("div", "tulip-label", labelRow);
        run.label.forEach(function (line, i) {
            var row = element("div", i === 0 ? "title" : "", box, line[0]);
            if (line[1]) { row.style.color = line[1]; }
        });
        box.time = element("div", "time", box, "");
        box.event = element("div", "event", box, "\u00a0");  // always there: the labels keep one height
        return box;
    });
    var forces = spec.runs.map(function () { return element("div", "tulip-force", hud); });
    var bottom = element("div", "tulip-bottom", hud);
    var plots = new TulipPlots(bottom, spec);
    var controls = element("div", "tulip-controls", bottom);
    var play = element("button", "", controls, "");
    play.title = "play / pause (space)";
    var slider = element("input", "", controls);
    slider.type = "range"; slider.min = 0; slider.max = spec.duration; slider.step = 1 / spec.fps;
    slider.title = "time";
    var clock = element("span", "tulip-clock", controls, "");
    var speed = element("select", "", controls);
    speed.title = "playback speed";
    spec.speeds.forEach(function (value) {
        var option = element("option", "", speed, value + "\\u00d7");
        option.value = value;
    });
    speed.value = spec.speed;
    var loopLabel = element("label", "", controls);
    var loop = element("input", "", loopLabel);
    loop.type = "checkbox"; loop.checked = spec.loop;
    element("span", "", loopLabel, " loop");
    var reset = element("button", "", controls, "reset view");
    var tree = element("button", "", controls, "scene tree");
    var legend = element("div", "tulip-legend", bottom);
    spec.legend.forEach(function (entry) {
        var row = element("div", "", legend);
        var swatch = element("span", "tulip-swatch" + (entry[0].charAt(0) === "\\u2501" ? " line" : ""), row);
        swatch.style.background = entry[1];
        element("span", "", row, entry[0].slice(2));
    });

    var root = viewer.scene_tree.find(["meshcat"]).object;
    var traces = new TulipTraces(THREE, viewer.scene_tree.find(["meshcat", "traces"]).object, spec,
                                 new THREE.Color(spec.trace.background[0], spec.trace.background[1],
                                                 spec.trace.background[2]));

    // While playing, the time follows the page's clock from an anchor (clock, time) set at every change,
    // so that it runs at the chosen speed however often frames are drawn.
    function wallClock() { return performance.now() / 1000; }
    function complete() {
        var quiet = TULIP_COMMANDS === null ? performance.now() - state.lastCommand > 500
                                            : state.commands >= TULIP_COMMANDS;
        return state.actions !== null && quiet;
    }
    function clampTime(time) { return Math.max(0, Math.min(spec.duration, time)); }
    function setTime(time) { state.time = clampTime(time); state.anchor = [wallClock(), state.time]; }
    function advance() {
        if (!state.playing) { return; }
        if (!complete()) { setTime(state.time); return; }  // the clock starts once the whole scene is there
        var time = state.anchor[1] + (wallClock() - state.anchor[0]) * state.speed;
        if (time >= spec.duration) {
            if (state.loop && spec.duration > 0) {
                setTime(time % spec.duration);
                return;
            }
            time = spec.duration;
            state.playing = false;
        }
        state.time = time;
    }
    function togglePlay() {
        advance();
        if (!state.playing && state.time >= spec.duration - 1e-9) { state.time = 0; }
        state.playing = !state.playing;
        setTime(state.time);
        updateControls();
    }
    setTime(state.time);
    play.addEventListener("click", togglePlay);
    slider.addEventListener("input", function () { setTime(parseFloat(slider.value)); });
    speed.addEventListener("change", function () {
        advance();
        state.speed = parseFloat(speed.value);
        setTime(state.time);
    });
    loop.addEventListener("change", function () { state.loop = loop.checked; });
    reset.addEventListener("click", function () {
        viewer.camera.zoom = 1;
        viewer.camera.position.set(frame.centre[0], frame.centre[1], frame.distance);
        state.size = "";
    });
    tree.addEventListener("click", function () {
        var style = viewer.gui.domElement.style;
        style.display = style.display === "none" ? "" : "none";
    });
    window.addEventListener("keydown", function (event) {
        if (event.code === "Space" && event.target.tagName !== "INPUT" && event.target.tagName !== "SELECT") {
            event.preventDefault();
            togglePlay();
        }
    });

    function widest() { return Math.max.apply(null, labels.map(function (l) { return l.offsetWidth; })); }
    function tallest() { return Math.max.apply(null, labels.map(function (l) { return l.offsetHeight; })); }
    function sizeLabels(lane) {
        var room = Math.max(40, lane - LABEL_GAP), font = FONT;
        labelRow.style.fontSize = font + "px";
        labels.forEach(function (l) { l.style.width = "auto"; l.style.height = "auto"; });
        var natural = widest();
        if (natural > room) {
            font = Math.max(MIN_FONT, Math.floor(FONT * room / natural));
            labelRow.style.fontSize = font + "px";
            natural = widest();
        }
        var width = Math.min(natural, room);
        labels.forEach(function (l) { l.style.width = width + "px"; });
        var height = tallest();
        labels.forEach(function (l) { l.style.height = height + "px"; });
        return {width: width, height: height, font: font};
    }
    function layout() {
        var width = window.innerWidth, height = window.innerHeight;
        if (state.isolated !== null) {
            var box = state.isolated.box;
            var scale = 0.96 * Math.min(width / (box[1] - box[0]), height / (box[3] - box[2]));
            state.fitted = tulipFitCamera(viewer, frame, box, width / 2, height / 2, scale);
            return;
        }
        var free = width - 2 * MARGIN, tall = height - bottom.offsetHeight - 2 * MARGIN;
        var bw = frame.box[1] - frame.box[0], bh = frame.box[3] - frame.box[2];
        var labelHeight = state.labelHeight || 5 * FONT, scale = 1, fit = null;
        for (var i = 0; i < 3; i++) {
            scale = Math.max(1e-3, Math.min(free / bw, (tall - labelHeight - GAP) / bh));
            fit = sizeLabels(frame.spacing * scale);
            labelHeight = fit.height;
        }
        var top = MARGIN + Math.max(0, (tall - bh * scale - labelHeight - GAP) / 2);
        state.labelTop = top; state.labelHeight = labelHeight; state.labelWidth = fit.width; state.font = fit.font;
        labelRow.style.top = top + "px";
        state.fitted = tulipFitCamera(viewer, frame, frame.box, MARGIN + free / 2,
                                      top + labelHeight + GAP + bh * scale / 2, scale);
    }

    function project(x, z) {
        root.updateMatrixWorld(true);
        var point = new THREE.Vector3(x, 0, z).applyMatrix4(root.matrixWorld).project(viewer.camera);
        return [(point.x + 1) / 2 * window.innerWidth, (1 - point.y) / 2 * window.innerHeight];
    }
    function placeLabels() {
        var width = window.innerWidth;
        spec.runs.forEach(function (run, i) {
            var centre = project(run.x, frame.box[3])[0];
            var left = Math.max(2, Math.min(width - 2 - state.labelWidth, centre - state.labelWidth / 2));
            labels[i].style.left = left + "px";
        });
    }
    function placeForces() {
        var frameIndex = Math.floor(state.time * spec.fps + 1e-6);
        spec.runs.forEach(function (run, i) {
            var push = run.push, k = frameIndex - push.first, label = forces[i];
            var force = (k >= 0 && k < push.force.length && state.time <= run.end + 1e-9) ? push.force[k] : null;
            if (force === null || state.isolated !== null) { label.style.display = "none"; return; }
            var tip = push.point[k], sign = force < 0 ? -1 : 1;
            var tail = project(tip[0] - sign * Math.abs(force) * spec.arrow_scale, tip[1]);
            label.textContent = Math.round(Math.abs(force)) + " N";
            label.style.display = "block";
            var left = sign > 0 ? tail[0] - 6 - label.offsetWidth : tail[0] + 6;
            label.style.left = left + "px";
            label.style.top = (tail[1] - label.offsetHeight / 2) + "px";
        });
    }
    function updateControls() {
        play.textContent = state.playing ? "\\u275a\\u275a pause" : "\\u25b6 play";
        slider.value = state.time;
        var text = "t = " + state.time.toFixed(2) + " s";
        clock.textContent = text + " / " + spec.duration.toFixed(2) + " s";
        labels.forEach(function (l, i) {
            l.time.textContent = text;
            var run = spec.runs[i], fall = run.plots.fall_time, event = "\u00a0";
            if (fall !== null && state.time >= fall - 1e-9) {  // the fall's reason from the moment it happens
                event = "fell: " + run.plots.fall_reason.replace(/ at t = [0-9.]+ s$/, "");
                if (state.time > run.end + 1e-9) { event += " (after the log: drawn, not simulated)"; }
            }
            l.event.textContent = event;
        });
    }
    function takeOver() {
        var animator = viewer.animator;
        animator.pause();
        animator.actions.forEach(function (action) {
            action.setLoop(THREE.LoopOnce, 1);
            action.clampWhenFinished = true;
            action.play();
        });
        state.actions = animator.actions;
        state.applied = null;
    }
    function apply() {
        viewer.animator.seek(state.time);
        viewer.animator.display_progress(state.time);
        traces.update(state.time);
        plots.update(state.time);
        updateControls();
        state.applied = state.time;
    }
    function tick() {
        requestAnimationFrame(tick);
        if (viewer.animator.actions.length > 0 && viewer.animator.actions !== state.actions) { takeOver(); }
        advance();
        plots.update(state.time);  // first: a new window height resizes the plots, and so the bottom bar
        refit();
        if (state.actions !== null && state.applied !== state.time) { apply(); }
        placeLabels();
        placeForces();
    }
    function refit() {
        var size = window.innerWidth + "x" + window.innerHeight + ":" + bottom.offsetHeight;
        if (viewer.camera !== state.camera || size !== state.size || !state.fitted) {
            state.camera = viewer.camera;
            state.size = size;
            layout();
        }
    }
    updateControls();
    requestAnimationFrame(tick);

    function rect(node) {
        var r = node.getBoundingClientRect();
        return {left: r.left, top: r.top, right: r.right, bottom: r.bottom, text: node.textContent};
    }
    function robotRect(run) {
        var body = viewer.scene_tree.find(["meshcat"].concat(run.path.split("/"), ["body"])).object;
        viewer.scene.updateMatrixWorld(true);
        var box = new THREE.Box3().setFromObject(body), xs = [], ys = [];
        [box.min.x, box.max.x].forEach(function (x) {
            [box.min.y, box.max.y].forEach(function (y) {
                [box.min.z, box.max.z].forEach(function (z) {
                    var p = new THREE.Vector3(x, y, z).project(viewer.camera);
                    xs.push((p.x + 1) / 2 * window.innerWidth);
                    ys.push((1 - p.y) / 2 * window.innerHeight);
                });
            });
        });
        return {left: Math.min.apply(null, xs), right: Math.max.apply(null, xs),
                top: Math.min.apply(null, ys), bottom: Math.max.apply(null, ys)};
    }
    return {
        ready: function () {
            return complete() && state.fitted && state.applied === state.time;
        },
        seek: function (time) {
            state.playing = false;
            setTime(time);
            plots.update(state.time);
            refit();
            if (state.actions !== null) { apply(); }
            placeLabels();
            placeForces();
            return state.time;
        },
        plots: function () { return plots.state(); },
        play: function () { if (!state.playing) { togglePlay(); } },
        pause: function () { if (state.playing) { togglePlay(); } },
        state: function () {
            advance();
            return {time: state.time, playing: state.playing, loop: state.loop, speed: state.speed, font: state.font,
                    clock: wallClock()};
        },
        layout: function () {
            plots.update(state.time);
            refit();
            placeLabels();
            placeForces();
            return {
                window: [window.innerWidth, window.innerHeight],
                labels: labels.map(rect),
                legend: rect(legend),
                controls: rect(controls),
                plots: rect(plots.box),
                forces: forces.filter(function (f) { return f.style.display !== "none"; }).map(rect),
                robots: spec.runs.map(robotRect),
                font: state.font
            };
        },
        isolate: function (index, box) {
            state.isolated = index === null ? null : {index: index, box: box};
            hud.className = index === null ? "tulip-hud" : "tulip-hud hidden";
            spec.runs.forEach(function (run, i) {
                viewer.scene_tree.find(["meshcat"].concat(run.path.split("/"))).object.visible =
                    index === null || index === i;
            });
            traces.show(index);
            layout();
            if (state.actions !== null) { apply(); }
        }
    };
}());
""".replace("@FONT@", str(FONT)).replace("@MIN_FONT@", str(MIN_FONT))


def overlay_script(spec: dict, commands: int | None) -> str:
    """The ``<script>`` of the page's layer (module docstring), to come after the viewer is made.

    Parameters
    ----------
    spec
        The page description from :func:`~tulip_qp.viz.meshcat_playback.build_scene`.
    commands
        Number of scene commands the page will receive (an exported page), or None (a live server's page:
        ``ready()`` then waits until no command came for half a second).
    """
    data = json.dumps(spec, separators=(",", ":")).replace("</", "<\\/")
    count = "null" if commands is None else str(int(commands))
    return (
        f"<script>\nvar TULIP_SPEC = {data};\nvar TULIP_COMMANDS = {count};\n"
        f"{FIT_JS}\n{TRACES_JS}\n{PLOTS_JS}\n{HUD_JS}\n</script>\n"
    )
