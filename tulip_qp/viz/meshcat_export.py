"""Self-contained HTML of a side-by-side playback (opens from disk, plays offline)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import meshcat

from tulip_qp.simulation import RunLog
from tulip_qp.viz.meshcat_html import SceneRecorder
from tulip_qp.viz.meshcat_playback import PlaybackOptions, build_scene


def scene_page(logs: Sequence[RunLog], options: PlaybackOptions | None = None) -> tuple[str, dict]:
    """HTML page of the playback of ``logs`` and the scene summary (no server, no file)."""
    recorder = SceneRecorder(title="tulip_qp: " + ", ".join(str(log.meta["controller"]) for log in logs))
    summary = build_scene(meshcat.Visualizer(window=recorder), logs, options)
    return recorder.get_scene(), summary.as_dict()


def write_html(logs: Sequence[RunLog], path: str | Path, options: PlaybackOptions | None = None) -> dict:
    """Write the playback of ``logs`` as one self-contained HTML file.

    The page is meshcat's static viewer with the scene and its animation
    inlined (see :mod:`tulip_qp.viz.meshcat_html`); it needs no server or
    network. Append ``#t=1.5`` to its URL to open it paused at t = 1.5 s.

    Parameters
    ----------
    logs
        Runs to show side by side.
    path
        Output file (``.html``); parent folders are created.
    options
        Playback settings.

    Returns
    -------
    dict
        Summary: ``html`` (path), ``bytes``, ``frames``, ``fps``, ``duration_s``, ``runs``.
    """
    page, summary = scene_page(logs, options)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(page, encoding="utf-8")
    return {"html": str(path), "bytes": path.stat().st_size, **summary}
