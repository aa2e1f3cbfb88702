"""Self-contained HTML of a side-by-side playback (opens from disk, plays offline)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import meshcat

from tulip_qp.simulation import RunLog
from tulip_qp.viz.meshcat_html import SceneRecorder
from tulip_qp.viz.meshcat_playback import PlaybackOptions, build_scene


def page_title(logs: Sequence[RunLog]) -> str:
    """Title of a playback page: the controllers shown."""
    return "tulip_qp: " + ", ".join(str(log.meta["controller"]) for log in logs)


def scene_page(logs: Sequence[RunLog], options: PlaybackOptions | None = None) -> tuple[str, dict, dict]:
    """HTML page of the playback of ``logs``, the scene summary and the page description (no server, no file)."""
    recorder = SceneRecorder(title=page_title(logs))
    summary = build_scene(meshcat.Visualizer(window=recorder), logs, options)
    return recorder.get_scene(summary.page), summary.as_dict(), summary.page


def write_html(logs: Sequence[RunLog], path: str | Path, options: PlaybackOptions | None = None) -> dict:
    """Write the playback of ``logs`` as one self-contained HTML file.

    The page is meshcat's static viewer with the scene, its animation and the
    playback's labels, legend, controls and traces inlined (see
    :mod:`tulip_qp.viz.meshcat_html`); it needs no server or network. It
    opens paused at t = 0; append ``#t=1.5`` to its URL to open it at 1.5 s.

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
    page, summary, _ = scene_page(logs, options)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(page, encoding="utf-8")
    return {"html": str(path), "bytes": path.stat().st_size, **summary}
