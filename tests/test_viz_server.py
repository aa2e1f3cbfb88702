"""``tulip-qp view --serve``: a real meshcat server gets the scene over its real ZMQ socket (no mock)."""

from __future__ import annotations

import json
import signal
import socket
import subprocess
import sys
import time
import urllib.request

import meshcat
import pytest
from viz_logs import run

from tulip_qp.viz.cli import main
from tulip_qp.viz.meshcat_html import decode_commands
from tulip_qp.viz.meshcat_playback import PlaybackOptions
from tulip_qp.viz.meshcat_server import MeshcatServer, PortInUseError, send_scene


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


@pytest.fixture(scope="module")
def run_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("runs") / "ankle.npz"
    return run("dipm", "vmc-ankle", 6.0).save(path)


def read_json(stream, timeout: float = 60.0) -> dict:
    """Read one indented JSON object printed by the command (ends at a line '}')."""
    lines, deadline = [], time.monotonic() + timeout
    while time.monotonic() < deadline:
        line = stream.readline()
        if not line:
            break
        lines.append(line)
        if line.rstrip() == "}":
            return json.loads("".join(lines))
    raise AssertionError(f"no JSON summary from the command; got {''.join(lines)!r}")


def scene_paths(html: str) -> tuple[set, list]:
    commands = decode_commands(html)
    objects = {command["path"] for command in commands if command["type"] == "set_object"}
    animations = [command for command in commands if command["type"] == "set_animation"]
    return objects, animations


def test_view_serve_command_sends_scene_to_a_real_server(run_file):
    port = free_port()
    process = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "tulip_qp.viz.cli",
            "view",
            str(run_file),
            "--serve",
            "--port",
            str(port),
            "--json",
            "-",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        # a shell that runs the tests in the background ignores SIGINT, the child would inherit that
        # and never see the Ctrl-C this test sends
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        summary = read_json(process.stdout)
        assert summary["web_url"] == f"http://127.0.0.1:{port}/static/"
        # The viewer page is served over HTTP ...
        with urllib.request.urlopen(summary["web_url"], timeout=10) as response:
            assert response.status == 200 and b"meshcat" in response.read().lower()
        # ... and a second ZMQ client finds the scene the command sent: robot, markers, animation.
        client = meshcat.Visualizer(zmq_url=summary["zmq_url"])
        objects, animations = scene_paths(client.static_html())
        for node in ("body/robot/visuals/trunk_0", "body/robot/visuals/legs_0", "markers/icp", "ground/support"):
            assert f"/meshcat/runs/run0/{node}" in objects
        assert len(animations) == 1
        keys = {
            track["name"]: len(track["keys"])
            for clip in animations[0]["animations"]
            if clip["path"] == "/meshcat/runs/run0/body/robot/visuals/trunk_0"
            for track in clip["clip"]["tracks"]
        }
        assert keys[".position"] == summary["frames"] and keys[".quaternion"] == summary["frames"]
    finally:
        process.send_signal(signal.SIGINT)
        _, stderr = process.communicate(timeout=20)
    assert process.returncode == 0, stderr
    assert "Traceback" not in stderr


def test_busy_port_gives_a_clear_message(run_file, capsys):
    """The command in this process (the entry point is the test above's): exit 2, one clear line, no server.

    Were the busy port missed, the command would serve for ever: an alarm turns that into a failure."""

    def expire(signum, frame):
        raise AssertionError("the command did not refuse the busy port within 20 s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.alarm(20)
    try:
        with socket.socket() as busy:
            busy.bind(("127.0.0.1", 0))
            busy.listen()
            port = busy.getsockname()[1]
            code = main(["view", str(run_file), "--serve", "--port", str(port)])
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    err = capsys.readouterr().err
    assert code == 2
    assert f"port {port}" in err and "already in use" in err
    assert "Traceback" not in err and err.startswith("tulip-qp view: error: ") and len(err.splitlines()) == 1


def test_in_process_server_round_trip():
    log = run("dipm", "vmc-hip-ankle", 5.0)
    with MeshcatServer(port=free_port()) as server:
        summary = send_scene(server, [log, log], PlaybackOptions(duration=0.2, fps=20))
        assert summary["frames"] == 5
        objects, animations = scene_paths(meshcat.Visualizer(zmq_url=server.zmq_url).static_html())
        assert {"/meshcat/runs/run0/markers/com", "/meshcat/runs/run1/markers/com"} <= objects
        assert "/Cameras/default/rotated" in objects  # the orthographic side view
        assert len(animations) == 1
        # the viewer page is the playback's: its layer (labels, controls, camera fit) on meshcat's live viewer
        with urllib.request.urlopen(server.web_url, timeout=10) as response:
            page = response.read().decode("utf-8")
        assert "var TULIP_SPEC = " in page and "viewer.connect();" in page and 'src="main.min.js"' in page
        with pytest.raises(PortInUseError, match="already in use"):
            MeshcatServer(port=server.port).start()
