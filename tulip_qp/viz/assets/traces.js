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
