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

from tulip_qp.viz import asset
from tulip_qp.viz.camera import FIT_JS
from tulip_qp.viz.time_plots import PLOTS_JS
from tulip_qp.viz.traces import TRACES_JS

#: Label font size (px) where the lanes are wide enough, and the smallest it shrinks to.
FONT = 15
MIN_FONT = 9

#: The layer's style sheet and script (``@FONT@`` and ``@MIN_FONT@`` filled in), package data under ``assets/``.
CSS = asset("overlay.css")
HUD_JS = asset("overlay.js", FONT=str(FONT), MIN_FONT=str(MIN_FONT))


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
        f"<script>\nvar TULIP_SPEC = {data};\nvar TULIP_COMMANDS = {count};\n\n"
        f"{FIT_JS}\n\n{TRACES_JS}\n\n{PLOTS_JS}\n\n{HUD_JS}\n</script>\n"
    )
