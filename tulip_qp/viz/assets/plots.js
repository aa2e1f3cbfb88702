function TulipPlots(parent, spec) {
    "use strict";
    var PANEL = 34, STRIP = 5, LEFT = 150, PAD = 4;
    var runs = spec.runs, names = spec.plot_panels;
    var box = document.createElement("div");
    box.className = "tulip-plots";
    parent.appendChild(box);
    var canvas = document.createElement("canvas"), cursor = document.createElement("canvas");
    [canvas, cursor].forEach(function (c) { c.className = "tulip-plot-layer"; box.appendChild(c); });
    var width = 0, windowHeight = 0, height = 0, x0 = LEFT, span = 1;
    function resize() {  // the panels take a share of the window's height: the robots keep most of it
        windowHeight = window.innerHeight;
        PANEL = Math.max(14, Math.min(34, Math.round(0.03 * windowHeight)));
        STRIP = PANEL > 20 ? 5 : 3;
        height = names.length * (PANEL + PAD) + runs.length * (STRIP + 1) + PAD;
        canvas.height = height; cursor.height = height;
        box.style.height = height + "px";
    }
    resize();
    function px(time) { return x0 + time / spec.duration * span; }
    function line(context, values, top, colour, dashed) {
        context.strokeStyle = colour; context.lineWidth = 1.2; context.setLineDash(dashed ? [3, 2] : []);
        context.beginPath();
        var drawing = false;
        values.forEach(function (value, k) {
            if (value === null) { drawing = false; return; }
            var y = top + PANEL - Math.max(-0.2, Math.min(1.2, value)) * PANEL;
            var x = px(k / spec.fps);
            if (drawing) { context.lineTo(x, y); } else { context.moveTo(x, y); drawing = true; }
        });
        context.stroke();
    }
    function draw() {
        width = Math.max(200, box.clientWidth);
        canvas.width = width; cursor.width = width;
        span = width - x0 - PAD;
        var c = canvas.getContext("2d");
        c.clearRect(0, 0, width, height);
        c.font = "11px sans-serif"; c.fillStyle = "#333";
        names.forEach(function (name, p) {
            var top = PAD + p * (PANEL + PAD);
            c.fillStyle = "#f4f4f4"; c.fillRect(x0, top, span, PANEL);
            c.strokeStyle = "#aaa"; c.setLineDash([]); c.lineWidth = 1;
            c.strokeRect(x0, top, span, PANEL);  // the panel's edges are the limits
            if (p === 2) {  // zero torque
                c.beginPath(); c.moveTo(x0, top + PANEL / 2); c.lineTo(x0 + span, top + PANEL / 2); c.stroke();
            }
            c.fillStyle = "#333"; c.fillText(name, 4, top + PANEL / 2 + 4);
            runs.forEach(function (run) {
                var s = run.plots, colour = run.colour;
                if (p === 0) { line(c, s.cop, top, colour, false); line(c, s.icp, top, colour, true); }
                if (p === 1) { s.joints.forEach(function (v, j) { line(c, v, top, colour, j % 2 === 1); }); }
                if (p === 2) { s.torques.forEach(function (v, j) { line(c, v, top, colour, j % 2 === 1); }); }
                if (p === 3) { line(c, s.edges[0], top, colour, true); line(c, s.edges[1], top, colour, false); }
            });
        });
        var strips = PAD + names.length * (PANEL + PAD);
        runs.forEach(function (run, i) {
            var top = strips + i * (STRIP + 1);
            c.fillStyle = "#333"; c.fillText(i === 0 ? "active constraints" : "", 4, top + STRIP + 2);
            run.plots.active.forEach(function (on, k) {
                c.fillStyle = on ? run.colour : "#e8e8e8";
                c.fillRect(px(k / spec.fps), top, Math.max(1, span / spec.frames + 0.5), STRIP);
            });
        });
        c.fillStyle = "#e0102f";
        runs.forEach(function (run) {
            if (run.plots.fall_time !== null) { c.fillRect(px(run.plots.fall_time) - 1, 0, 2, PAD + 2); }
        });
    }
    var shown = -1;
    function update(time) {
        if (window.innerHeight !== windowHeight) { resize(); width = -1; }
        if (box.clientWidth !== width) { draw(); shown = -1; }
        if (time === shown) { return; }
        var c = cursor.getContext("2d");
        c.clearRect(0, 0, width, height);
        c.strokeStyle = "#000"; c.lineWidth = 1.5; c.setLineDash([]);
        c.beginPath(); c.moveTo(px(time), 0); c.lineTo(px(time), height); c.stroke();
        shown = time;
    }
    return {
        box: box,
        update: update,
        state: function () { return {cursor: px(shown), left: x0, width: span, panels: names.length}; },
        show: function (visible) { box.style.display = visible ? "" : "none"; }
    };
}
