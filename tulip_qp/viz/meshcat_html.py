"""Self-contained meshcat HTML without a running server.

:class:`SceneRecorder` stands in for meshcat's ZMQ window: a
``meshcat.Visualizer(window=SceneRecorder())`` (and Pinocchio's
``MeshcatVisualizer`` on top of it) records every command into the same scene
tree that meshcat's server keeps, and :meth:`SceneRecorder.get_scene` turns it
into the same static HTML as the server's ``static_html()`` (viewer script and
msgpack commands inlined), so the file plays from disk with no network.

The page is meshcat's viewer plus the playback's own layer
(:mod:`tulip_qp.viz.meshcat_overlay`: labels, legend, controls, traces,
camera fit; a URL fragment ``#t=SECONDS`` opens it paused at that time).
:func:`live_html` is the same page for a running meshcat server, which sends
the scene over its WebSocket instead.

Animation tracks are written in three.js's own keyframe format (``times``
and flat ``values`` arrays, which ``THREE.AnimationClip.parse`` reads as it
reads meshcat's list of ``{time, value}`` keys), a third smaller.
"""

from __future__ import annotations

import base64
import html
import re
from pathlib import Path
from string import Template

import meshcat
import umsgpack
from meshcat.servers.tree import SceneTree, find_node, walk

from tulip_qp.viz import asset
from tulip_qp.viz.meshcat_overlay import CSS, overlay_script

VIEWER_SCRIPT = Path(meshcat.__file__).resolve().parent / "viewer" / "dist" / "main.min.js"

#: The page (``$title``, ``$css``, ``$viewer``, ``$overlay``, ``$commands``) and one scene command's script
#: (``$data``: the command's msgpack bytes in base64), package data under ``assets/``.
PAGE = Template(asset("page.html"))
COMMAND = Template(asset("command.js"))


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
        if data["type"] == "set_animation":
            data = compact_animation(data)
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

    def get_scene(self, spec: dict) -> str:
        """The self-contained HTML page of the recorded scene and its layer described by ``spec``."""
        return scene_html(self.tree, spec, self.title)

    def close(self) -> None:
        """Nothing to close (meshcat's window interface)."""


def compact_animation(command: dict) -> dict:
    """A ``set_animation`` command with each track's ``keys`` as three.js's ``times`` and flat ``values``."""
    animations = []
    for animation in command["animations"]:
        tracks = []
        for track in animation["clip"]["tracks"]:
            values = []
            for key in track["keys"]:
                value = key["value"]
                values.extend(value if isinstance(value, list) else [value])
            tracks.append(
                {
                    "name": track["name"],
                    "type": track["type"],
                    "times": [k["time"] for k in track["keys"]],
                    "values": values,
                }
            )
        animations.append({"path": animation["path"], "clip": {**animation["clip"], "tracks": tracks}})
    return {**command, "animations": animations}


def scene_html(tree, spec: dict, title: str = "tulip_qp playback") -> str:
    """Self-contained page: meshcat's viewer script, the playback layer and the tree's commands inlined (server
    order: per node object, properties, transform, animation)."""
    commands = []
    for node in walk(tree):
        blobs = [node.object, *node.properties, node.transform, node.animation]
        commands.extend(
            COMMAND.substitute(data=base64.b64encode(blob).decode("ascii")) for blob in blobs if blob is not None
        )
    return PAGE.substitute(
        title=html.escape(title),
        css=CSS,
        viewer="<script>\n" + VIEWER_SCRIPT.read_text(encoding="utf-8") + "\n</script>",
        overlay=overlay_script(spec, len(commands)),
        commands="".join(commands),
    )


def live_html(spec: dict, title: str = "tulip_qp playback") -> str:
    """The same page for a meshcat server: the viewer script from the server, the scene over its WebSocket."""
    return PAGE.substitute(
        title=html.escape(title),
        css=CSS,
        viewer='<script src="main.min.js"></script>',
        overlay=overlay_script(spec, None),
        commands="viewer.connect();",
    )


def decode_commands(html: str) -> list[dict]:
    """The meshcat commands inlined in a static HTML page (ours or meshcat server's), decoded from msgpack."""
    blobs = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html)
    return [umsgpack.unpackb(base64.b64decode(blob)) for blob in blobs]
