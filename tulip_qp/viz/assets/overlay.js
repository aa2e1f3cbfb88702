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
        box.event = element("div", "event", box, " ");  // always there: the labels keep one height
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
        var option = element("option", "", speed, value + "\u00d7");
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
        var swatch = element("span", "tulip-swatch" + (entry[0].charAt(0) === "\u2501" ? " line" : ""), row);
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
        play.textContent = state.playing ? "\u275a\u275a pause" : "\u25b6 play";
        slider.value = state.time;
        var text = "t = " + state.time.toFixed(2) + " s";
        clock.textContent = text + " / " + spec.duration.toFixed(2) + " s";
        labels.forEach(function (l, i) {
            l.time.textContent = text;
            var run = spec.runs[i], fall = run.plots.fall_time, event = " ";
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
