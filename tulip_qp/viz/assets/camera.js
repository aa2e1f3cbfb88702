function tulipFitCamera(viewer, frame, box, px, py, scale) {
    var camera = viewer.camera;
    if (camera.type !== "OrthographicCamera") { return false; }
    var width = window.innerWidth, height = window.innerHeight;
    var dx = 0.5 * (box[0] + box[1]) - frame.centre[0], dz = 0.5 * (box[2] + box[3]) - frame.centre[1];
    camera.left = dx - px / scale;
    camera.right = camera.left + width / scale;
    camera.top = dz + py / scale;
    camera.bottom = camera.top - height / scale;
    camera.updateProjectionMatrix();
    // orbit about the box's centre (three.js's y-up world: x, z, -y), which the camera faces
    viewer.controls.target.set(frame.centre[0], frame.centre[1], 0.0);
    viewer.controls.update();
    viewer.set_dirty();
    return true;
}
