"""Self-contained meshcat HTML without a running server.

:class:`SceneRecorder` stands in for meshcat's ZMQ window: a
``meshcat.Visualizer(window=SceneRecorder())`` (and Pinocchio's
``MeshcatVisualizer`` on top of it) records every command into the same scene
tree that meshcat's server keeps, and :meth:`SceneRecorder.get_scene` turns it
into the same static HTML as the server's ``static_html()`` (viewer script and
msgpack commands inlined), so the file plays from disk with no network.

One addition to meshcat's page: a URL fragment ``#t=SECONDS`` pauses the
animation at that time once it is loaded (for links to a moment of a run and
for the browser tests); the page title then becomes ``meshcat t=SECONDS``.
"""

from __future__ import annotations

import base64
import re
from pathlib import Path

import meshcat
import umsgpack
from meshcat.servers.tree import SceneTree, find_node, walk

VIEWER_SCRIPT = Path(meshcat.__file__).resolve().parent / "viewer" / "dist" / "main.min.js"

#: Seeks the animation to the time in ``#t=...`` and pauses it.
SEEK_SCRIPT = """
(function () {
    var match = /[#&]t=([0-9.eE+-]+)/.exec(window.location.hash);
    if (!match) { return; }
    var time = parseFloat(match[1]);
    function seek() {
        var animator = viewer.animator;
        if (!animator || animator.actions.length === 0) { window.setTimeout(seek, 50); return; }
        animator.pause();
        animator.seek(time);
        animator.display_progress(time);
        document.title = "meshcat t=" + time;
    }
    seek();
})();
"""

PAGE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title></head>
<body>
<div id="meshcat-pane"></div>
<script>
{viewer}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
{commands}
</script>
<script>
{seek}
</script>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
</style>
</body>
</html>
"""

COMMAND = """fetch("data:application/octet-binary;base64,{}")
    .then(res => res.arrayBuffer())
    .then(buffer => viewer.handle_command_bytearray(new Uint8Array(buffer)));
"""


class SceneRecorder:
    """An offline meshcat window: keeps the scene tree as meshcat's server does, no sockets."""

    def __init__(self, title: str = "tulip_qp playback") -> None:
        self.tree = SceneTree()
        self.title = title
        self.commands_sent = 0

    def send(self, command) -> None:
        """Record one meshcat command (set_object, set_transform, set_property, set_animation, delete)."""
        data = command.lower()
        path = [part for part in data["path"].split("/") if part]
        packed = umsgpack.packb(data)
        self.commands_sent += 1
        kind = data["type"]
        if kind == "delete":
            if path:
                parent = find_node(self.tree, path[:-1])
                parent.pop(path[-1], None)
            else:
                self.tree = SceneTree()
            return
        node = find_node(self.tree, path)
        if kind == "set_transform":
            node.transform = packed
        elif kind == "set_object":
            node.object = packed
            node.properties = []
        elif kind == "set_property":
            node.properties.append(packed)
        elif kind == "set_animation":
            node.animation = packed
        else:
            raise ValueError(f"meshcat command '{kind}' cannot be recorded")

    def get_scene(self) -> str:
        """The self-contained HTML page of the recorded scene (what ``Visualizer.static_html()`` returns)."""
        return scene_html(self.tree, self.title)

    def close(self) -> None:
        """Nothing to close (meshcat's window interface)."""


def scene_html(tree, title: str = "tulip_qp playback") -> str:
    """HTML page with meshcat's viewer script and the tree's commands inlined (server order: per node
    object, properties, transform, animation)."""
    commands = []
    for node in walk(tree):
        blobs = [node.object, *node.properties, node.transform, node.animation]
        commands.extend(COMMAND.format(base64.b64encode(blob).decode("ascii")) for blob in blobs if blob is not None)
    return PAGE.format(
        title=title, viewer=VIEWER_SCRIPT.read_text(encoding="utf-8"), commands="".join(commands), seek=SEEK_SCRIPT
    )


def decode_commands(html: str) -> list[dict]:
    """The meshcat commands inlined in a static HTML page (ours or meshcat server's), decoded from msgpack."""
    blobs = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html)
    return [umsgpack.unpackb(base64.b64decode(blob)) for blob in blobs]
