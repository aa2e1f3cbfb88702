"""Still pictures of the playback rendered by a headless Chromium: the filmstrip of key frames, and screenshots.

The playback page (:func:`~tulip_qp.viz.meshcat_export.scene_page`) is
written to a temporary file and opened in a headless Chromium
(:mod:`tulip_qp.viz.chromium`); the pictures are what a browser draws.

The filmstrip (:func:`write_filmstrip`) is one PNG with a row per robot and
a column per key frame (:data:`KEY_FRAMES`, :func:`key_times`):

- **push start** and **push end**: the first and last frame in which the push
  force is above :data:`PUSH_FRACTION` of its peak; **push peak**: the frame of
  its largest force;
- **largest lean**: the frame in which the robot's CoM is farthest along x
  from where it started (while its log lasts: a fall ends it);
- **end**: the playback's last frame (a fallen robot lying on the ground).

Key frames are animation frames, so a panel shows what the playback shows
at that moment.

Each panel shows one robot alone (``tulip.isolate``), at one scale for all
panels, with its time (and the push force while it acts) below; each row
starts with the run's label, and the legend of the markers and traces is
at the bottom.
"""

from __future__ import annotations

import io
import json
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from tulip_qp.simulation import RunLog
from tulip_qp.viz.chromium import HeadlessChromium
from tulip_qp.viz.colours import hex_to_rgb
from tulip_qp.viz.labels import label_png
from tulip_qp.viz.meshcat_export import scene_page
from tulip_qp.viz.meshcat_playback import PlaybackOptions
from tulip_qp.viz.sole_markers import free_foot

#: The filmstrip's columns.
KEY_FRAMES = ("push start", "push peak", "push end", "largest lean", "end")

#: Share of the peak force above which the push counts as acting (its start and end).
PUSH_FRACTION = 0.1

#: Height (px) of a panel; its width follows from what the robots sweep.
PANEL_HEIGHT = 360

#: White space (px) between panels and around the picture.
GUTTER = 12

#: The page is ready once this JavaScript expression is true.
READY = "window.tulip !== undefined && tulip.ready()"

TEXT, GREY = (40, 40, 40), (150, 150, 150)


def key_times(log: RunLog, fps: float, frames: int) -> list[float]:
    """Times (s) of the :data:`KEY_FRAMES` of one run, each at one of the playback's ``frames`` (``fps``).

    Without a push, push start, peak and end are 0 s. The peak is the frame of the largest force (the
    push's arrow at its longest).
    """
    times = np.arange(frames) / fps
    steps = np.minimum(np.round(times / log.meta["config"]["dt"]).astype(int), len(log.t) - 1)
    logged = times <= float(log.t[-1]) + 1e-9
    force = np.abs(np.asarray(log.push_force, dtype=float))[steps] * logged
    peak = float(force.max())
    acting = np.nonzero(force >= PUSH_FRACTION * peak)[0] if peak > 0.0 else np.array([0])
    origin = log.foot_q[steps, 0] if free_foot(log) else 0.0
    com_x = log.com[steps, 0] + origin
    lean = int(np.argmax(np.abs(com_x - com_x[0]) * logged))
    strongest = int(np.argmax(force)) if peak > 0.0 else 0
    return [
        float(times[acting[0]]),
        float(times[strongest]),
        float(times[acting[-1]]),
        float(times[lean]),
        float(times[-1]),
    ]


def _render_page(logs: Sequence[RunLog], options: PlaybackOptions | None, browser: HeadlessChromium | None, work):
    """Open the playback page (from a temporary file) in ``browser`` or a new one; return ``work(browser, spec)``."""
    page, _, spec = scene_page(logs, options)
    own = browser is None
    with tempfile.TemporaryDirectory(prefix="tulip-pictures-") as folder:
        html = Path(folder) / "playback.html"
        html.write_text(page, encoding="utf-8")
        browser = browser or HeadlessChromium()
        try:
            browser.open_file(html, ready=READY)
            return work(browser, spec)
        finally:
            if own:
                browser.close()


def write_screenshot(
    logs: Sequence[RunLog],
    path: str | Path,
    size: tuple[int, int] = (1400, 800),
    time: float = 1.0,
    options: PlaybackOptions | None = None,
    browser: HeadlessChromium | None = None,
) -> dict:
    """The playback page as a browser window of ``size`` shows it at ``time`` s, as a PNG.

    Parameters
    ----------
    logs
        Runs shown side by side.
    path
        Output PNG; parent folders are created.
    size
        Window width and height (px).
    time
        Simulated time shown (s), clipped to the playback.
    options
        Playback settings.
    browser
        A running Chromium to use (else one is started and closed).

    Returns
    -------
    dict
        ``screenshot`` (path), ``bytes``, ``window``, ``time_s``.

    Raises
    ------
    ~tulip_qp.viz.chromium.ChromiumError
        If Chromium is missing or fails.
    """

    def work(browser: HeadlessChromium, spec: dict) -> tuple[bytes, float]:
        browser.set_window(*size)
        shown = browser.evaluate(f"tulip.seek({float(time)!r})")
        return browser.screenshot(), shown

    png, shown = _render_page(logs, options, browser, work)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(png)
    return {"screenshot": str(path), "bytes": path.stat().st_size, "window": list(size), "time_s": shown}


def write_filmstrip(
    logs: Sequence[RunLog],
    path: str | Path,
    options: PlaybackOptions | None = None,
    browser: HeadlessChromium | None = None,
) -> dict:
    """Write the filmstrip of ``logs`` (module docstring) as one PNG.

    Parameters
    ----------
    logs
        Runs, one row each.
    path
        Output PNG; parent folders are created.
    options
        Playback settings (the fall time shown, the duration).
    browser
        A running Chromium to use (else one is started and closed).

    Returns
    -------
    dict
        ``filmstrip`` (path), ``bytes``, ``panels`` (rows x columns), ``size`` (px) and per run its
        ``key_times_s``.

    Raises
    ------
    ~tulip_qp.viz.chromium.ChromiumError
        If Chromium is missing or fails.
    """

    def work(browser: HeadlessChromium, spec: dict) -> tuple[list[list[Image.Image]], list[list[float]], dict]:
        boxes, width = _panel_boxes(spec)
        browser.set_window(width, PANEL_HEIGHT)
        times = [key_times(log, spec["fps"], spec["frames"]) for log in logs]
        panels = []
        for index, box in enumerate(boxes):
            browser.evaluate(f"tulip.isolate({index}, {json.dumps(box)})")
            row = []
            for time in times[index]:
                browser.evaluate(f"tulip.seek({time!r})")
                row.append(Image.open(io.BytesIO(browser.screenshot())).convert("RGB"))
            panels.append(row)
        browser.evaluate("tulip.isolate(null, null)")
        return panels, times, spec

    panels, times, spec = _render_page(logs, options, browser, work)
    image = _compose(panels, times, spec)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    image.save(path, format="PNG", optimize=True)
    return {
        "filmstrip": str(path),
        "bytes": path.stat().st_size,
        "panels": [len(panels), len(KEY_FRAMES)],
        "size": list(image.size),
        "runs": [
            {"controller": str(log.meta["controller"]), "key_times_s": row}
            for log, row in zip(logs, times, strict=True)
        ],
    }


def _panel_boxes(spec: dict) -> tuple[list[list[float]], int]:
    """Per run the world box [x0, x1, z0, z1] of its panel (one size for all) and the panel width (px)."""
    z0, z1 = spec["frame"]["box"][2], spec["frame"]["box"][3]
    extents = []
    for run in spec["runs"]:
        left, right = run["sweep"][0], run["sweep"][1]
        push = run["push"]
        for force, point in zip(push["force"], push["point"], strict=True):
            if force is not None:  # the arrow's tail
                tail = point[0] - np.sign(force) * abs(force) * spec["arrow_scale"]
                left, right = min(left, tail), max(right, tail)
        extents.append((left, right))
    margin = 0.04 * (z1 - z0)
    width = max(right - left for left, right in extents) + 2.0 * margin
    boxes = [
        [0.5 * (left + right) - 0.5 * width, 0.5 * (left + right) + 0.5 * width, z0, z1] for left, right in extents
    ]
    return boxes, int(round(PANEL_HEIGHT * width / (z1 - z0)))


def _font(size: int) -> ImageFont.ImageFont:
    return ImageFont.load_default(size=size)


def _compose(panels: list[list[Image.Image]], times: list[list[float]], spec: dict) -> Image.Image:
    """The panels in a grid with run labels on the left, key-frame names above, times below, legend at the bottom."""
    header_font, caption_font = _font(22), _font(17)
    labels = [Image.open(io.BytesIO(label_png(run["label"], font_size=20)[0])).convert("RGB") for run in spec["runs"]]
    label_width = max(label.width for label in labels)
    panel_width, panel_height = panels[0][0].size
    caption = 28
    header = 36
    legend = _legend(spec["legend"], label_width + len(KEY_FRAMES) * (panel_width + GUTTER), caption_font)
    width = GUTTER + label_width + len(KEY_FRAMES) * (GUTTER + panel_width) + GUTTER
    height = GUTTER + header + len(panels) * (panel_height + caption + GUTTER) + legend.height + GUTTER
    image = Image.new("RGB", (width, height), (255, 255, 255))
    draw = ImageDraw.Draw(image)
    for column, name in enumerate(KEY_FRAMES):
        left = GUTTER + label_width + GUTTER + column * (panel_width + GUTTER)
        draw.text((left + panel_width / 2, GUTTER + header / 2), name, font=header_font, fill=TEXT, anchor="mm")
    fps = spec["fps"]
    for row, (run, label) in enumerate(zip(spec["runs"], labels, strict=True)):
        top = GUTTER + header + row * (panel_height + caption + GUTTER)
        image.paste(label, (GUTTER, top + (panel_height - label.height) // 2))
        for column, panel in enumerate(panels[row]):
            left = GUTTER + label_width + GUTTER + column * (panel_width + GUTTER)
            image.paste(panel, (left, top))
            draw.rectangle((left - 1, top - 1, left + panel_width, top + panel_height), outline=GREY)
            time = times[row][column]
            text = f"t = {time:.2f} s"
            push, k = run["push"], int(np.floor(time * fps + 1e-6)) - run["push"]["first"]
            if 0 <= k < len(push["force"]) and push["force"][k] is not None and time <= run["end"] + 1e-9:
                text += f", push {abs(push['force'][k]):.0f} N"
            draw.text(
                (left + panel_width / 2, top + panel_height + caption / 2),
                text,
                font=caption_font,
                fill=TEXT,
                anchor="mm",
            )
    image.paste(legend, (GUTTER, height - GUTTER - legend.height))
    return image


def _legend(entries: list[list[str]], width: int, font: ImageFont.ImageFont) -> Image.Image:
    """The legend's entries (disc or line swatch, text) flowing in rows across ``width`` px."""
    probe = ImageDraw.Draw(Image.new("RGB", (1, 1)))
    items = [(text[2:], colour, text.startswith("\u2501")) for text, colour in entries]
    sizes = [probe.textbbox((0, 0), text, font=font)[2] + 34 for text, _, _ in items]
    rows, row, used = [], [], 0
    for item, size in zip(items, sizes, strict=True):
        if row and used + size > width:
            rows.append(row)
            row, used = [], 0
        row.append((item, size))
        used += size
    rows.append(row)
    line = 26
    image = Image.new("RGB", (width, line * len(rows)), (255, 255, 255))
    draw = ImageDraw.Draw(image)
    for index, entries_of_row in enumerate(rows):
        x, y = 0, index * line + line // 2
        for (text, colour, is_line), size in entries_of_row:
            rgb = hex_to_rgb(colour)
            if is_line:
                draw.rounded_rectangle((x, y - 2, x + 18, y + 2), radius=2, fill=rgb)
            else:
                draw.ellipse((x + 3, y - 6, x + 15, y + 6), fill=rgb)
            draw.text((x + 24, y), text, font=font, fill=TEXT, anchor="lm")
            x += size
    return image
