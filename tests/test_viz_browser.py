"""The playback page in a real headless Chromium: layout at several window sizes, controls, pictures.

One Chromium is started for this module (:class:`~tulip_qp.viz.chromium.HeadlessChromium`,
driven over the DevTools protocol) and reused: the exported 4-robot page is loaded once and
the window resized, and the page's own ``tulip.layout()`` gives the window rectangles of its
labels, legend, controls and of every robot (the three.js bounding box of its body,
projected by the camera). Screenshots are what Chromium draws. Skipped where Chromium is
not installed.
"""

from __future__ import annotations

import io
import itertools
import re
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from viz_logs import four_runs, run

from tulip_qp.viz.chromium import HeadlessChromium, find_chromium
from tulip_qp.viz.colours import FALLEN_COLOUR, controller_colour, hex_to_rgb
from tulip_qp.viz.filmstrip import KEY_FRAMES, READY, key_times, write_filmstrip, write_screenshot
from tulip_qp.viz.meshcat_export import write_html
from tulip_qp.viz.meshcat_html import decode_commands
from tulip_qp.viz.meshcat_playback import PlaybackOptions
from tulip_qp.viz.meshcat_server import MeshcatServer, send_scene
from tulip_qp.viz.run_info import fell

needs_chromium = pytest.mark.skipif(find_chromium() is None, reason="Chromium is not installed (Debian: chromium)")

SIZES = {"800x600": (800, 600), "1400x800": (1400, 800), "1920x1080": (1920, 1080)}


@pytest.fixture(scope="module")
def comparison(tmp_path_factory) -> tuple[Path, dict]:
    html = tmp_path_factory.mktemp("view") / "comparison.html"
    summary = write_html(four_runs(), html, PlaybackOptions(duration=3.0))
    return html, summary


@pytest.fixture(scope="module")
def browser():
    if find_chromium() is None:
        pytest.skip("Chromium is not installed")
    with HeadlessChromium(1400, 800) as chromium:
        yield chromium


@pytest.fixture(scope="module")
def opened(browser, comparison) -> dict:
    """The state of the comparison page right after it loaded, and half a second later."""
    browser.open_file(comparison[0], ready=READY)
    first = browser.evaluate("tulip.state()")
    time.sleep(0.3)
    return {"first": first, "later": browser.evaluate("tulip.state()")}


@pytest.fixture
def page(browser, comparison, opened) -> HeadlessChromium:
    """The browser showing the comparison page (reloaded if a test went elsewhere)."""
    if not browser.evaluate("location.href").startswith(comparison[0].resolve().as_uri()):
        browser.open_file(comparison[0], ready=READY)
    return browser


def layout(browser: HeadlessChromium, size: tuple[int, int], at: float) -> dict:
    """``tulip.layout()`` in a window of ``size`` at simulated time ``at``."""
    browser.set_window(*size)
    browser.evaluate(f"tulip.seek({at})")
    return browser.evaluate("tulip.layout()")


def overlap(a: dict, b: dict) -> bool:
    return a["left"] < b["right"] and b["left"] < a["right"] and a["top"] < b["bottom"] and b["top"] < a["bottom"]


def inside(box: dict, width: float, height: float) -> bool:
    return box["left"] >= 0 and box["top"] >= 0 and box["right"] <= width and box["bottom"] <= height


def rgb(png: bytes) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def colour_mask(image: np.ndarray, colour: tuple[int, int, int], tolerance: int) -> np.ndarray:
    """Pixels whose hue matches ``colour`` (channel ratios within ``tolerance`` of 255 scale), any shading."""
    peak = np.maximum(image.max(axis=2, keepdims=True), 1)
    normalised = image * 255 // peak
    target = np.array(colour) * 255 // max(max(colour), 1)
    return np.all(np.abs(normalised - target) <= tolerance, axis=2) & (image.max(axis=2) > 60)


def test_html_is_self_contained_small_and_seen_from_the_side(comparison):
    html, summary = comparison
    text = html.read_text(encoding="utf-8")
    assert summary["bytes"] == html.stat().st_size < 3e6  # the budget
    assert summary["frames"] == 151  # 3 s at 50 fps, both ends
    external = re.findall(r"<(?:script|link|img|iframe)\b[^>]*\b(?:src|href)=", text)
    assert external == []  # nothing is loaded from elsewhere: the viewer script, layer and scene are inline
    commands = decode_commands(text)
    animations = [command for command in commands if command["type"] == "set_animation"]
    assert len(animations) == 1
    clips = {clip["path"] for clip in animations[0]["animations"]}
    objects = {command["path"]: command for command in commands if command["type"] == "set_object"}
    for index in range(4):
        trunk = f"/meshcat/runs/run{index}/body/robot/visuals/trunk_0"
        assert trunk in objects and trunk in clips
    # the fallen runs (1: CoM over the toe, 2: hip out of range) have a red trunk overlay, the others none
    fallen = {path.split("/")[3] for path in objects if "/overlay/fallen/" in path}
    assert fallen == {"run1", "run2"}
    assert objects["/Cameras/default/rotated"]["object"]["object"]["type"] == "OrthographicCamera"


@needs_chromium
def test_page_opens_paused_at_zero(opened):
    assert opened["first"]["time"] == 0.0 and not opened["first"]["playing"]
    assert opened["later"]["time"] == 0.0 and not opened["later"]["playing"]


@needs_chromium
@pytest.mark.parametrize("size", list(SIZES.values()), ids=list(SIZES))
def test_labels_lie_inside_the_window_apart_and_above_the_robots(page, size):
    shown = layout(page, size, 0.0)
    boxes = [*shown["labels"], shown["legend"], shown["controls"], shown["plots"]]
    for box in boxes:
        assert inside(box, *size), box
    for a, b in itertools.combinations(boxes, 2):
        assert not overlap(a, b), (a, b)
    widths = {round(box["right"] - box["left"], 3) for box in shown["labels"]}
    heights = {round(box["bottom"] - box["top"], 3) for box in shown["labels"]}
    assert len(widths) == 1 and len(heights) == 1  # all of one size
    assert all("t = 0.00 s" in box["text"] and "N s" in box["text"] for box in shown["labels"])
    tops = {box["top"] for box in shown["labels"]}
    assert len(tops) == 1  # one row ...
    assert max(box["bottom"] for box in shown["labels"]) <= min(robot["top"] for robot in shown["robots"])  # above
    if size == SIZES["1400x800"]:
        assert shown["font"] >= 14  # readable


@needs_chromium
@pytest.mark.parametrize("size", [SIZES["800x600"], SIZES["1920x1080"]], ids=["800x600", "1920x1080"])
def test_every_robot_lies_inside_the_frame(page, size):
    for at in (0.0, 0.6, 1.5, 3.0):
        shown = layout(page, size, at)
        bar = min(shown["controls"]["top"], shown["legend"]["top"], shown["plots"]["top"])
        for robot in shown["robots"]:
            assert inside(robot, size[0], bar), (at, robot)
        for a, b in itertools.pairwise(shown["robots"]):
            assert a["right"] < b["left"], (at, a, b)  # spaced apart, falls included


@needs_chromium
def test_time_plots_are_drawn_and_their_cursor_follows_the_playback(page):
    """The plots under the robots have lines in the controllers' colours and a cursor at the playback's
    time: it moves by the elapsed share of the plots' width."""
    shown = layout(page, SIZES["1400x800"], 0.5)
    first = page.evaluate("tulip.plots()")
    page.evaluate("tulip.seek(1.5)")
    second = page.evaluate("tulip.plots()")
    duration = page.evaluate("TULIP_SPEC.duration")
    assert first["panels"] == 4
    assert second["cursor"] - first["cursor"] == pytest.approx(1.0 / duration * first["width"], abs=1.0)
    assert first["left"] < first["cursor"] < second["cursor"] < first["left"] + first["width"]
    box = shown["plots"]
    image = rgb(page.screenshot())[int(box["top"]) : int(box["bottom"]), int(box["left"]) : int(box["right"])]
    for log in four_runs()[:1]:
        colour = hex_to_rgb(controller_colour(log.meta["controller"]))
        assert colour_mask(image, colour, 30).sum() > 200  # its lines


@needs_chromium
def test_the_fall_reason_shows_from_the_moment_of_the_fall(page):
    """A fallen robot's label names the reason once it has fallen, not before, and says when the motion
    shown is past the log (drawn, not simulated)."""
    logs = four_runs()
    for index, log in enumerate(logs):
        outcome = log.meta["outcome"]
        before = layout(page, SIZES["1400x800"], max(0.0, float(outcome["time"]) - 0.05))["labels"][index]["text"]
        assert "fell:" not in before
        if not fell(log):  # recovered, or not recovered at the end of the horizon: no fall to name
            continue
        reason = outcome["reason"].split(" at t = ")[0]
        at_fall = layout(page, SIZES["1400x800"], float(outcome["time"]))["labels"][index]["text"]
        assert f"fell: {reason}" in at_fall and "not simulated" not in at_fall  # the log's last step
        later = layout(page, SIZES["1400x800"], float(log.t[-1]) + 0.5)["labels"][index]["text"]
        assert "drawn, not simulated" in later


@needs_chromium
def test_picture_changes_between_0_and_1_s(page):
    page.set_window(800, 600)
    page.evaluate("tulip.seek(0)")
    early = rgb(page.screenshot())
    page.evaluate("tulip.seek(1)")
    late = rgb(page.screenshot())
    assert early.shape == (600, 800, 3)
    # the robots: the URDF's orange trunks and blue legs
    assert colour_mask(early, (230, 128, 25), 40).sum() > 1000
    assert colour_mask(early, (51, 102, 204), 40).sum() > 500
    changed = np.any(np.abs(early - late) > 40, axis=2).sum()
    assert changed > 1000, f"only {changed} pixels changed between t = 0 and 1 s"
    # the two fallen robots' trunks turn red after their falls (0.59 and 0.61 s; the labels' "fell at" are
    # red at both times; the ICP markers are dark grey, not red)
    red = hex_to_rgb(FALLEN_COLOUR)
    assert colour_mask(late, red, 30).sum() - colour_mask(early, red, 30).sum() > 1500


@needs_chromium
def test_push_arrow_is_labelled_in_newtons(page):
    shown = layout(page, SIZES["1400x800"], 0.1)  # the push's peak
    logs = four_runs()
    assert len(shown["forces"]) == 4
    for box, log in zip(shown["forces"], logs, strict=True):
        assert box["text"] == f"{round(abs(float(log.push_force[100])))} N"
        assert not any(overlap(box, label) for label in shown["labels"])
    assert layout(page, SIZES["1400x800"], 0.5)["forces"] == []  # gone after the push


@needs_chromium
def test_controls_autoplay_pause_speed_loop_and_reset_view(browser, tmp_path):
    html = tmp_path / "one.html"
    options = PlaybackOptions(duration=5.0, fps=10, autoplay=True, loop=False)  # what 'view --autoplay' asks for
    write_html([run("dipm", "vmc-ankle", 5.0)], html, options)
    browser.open_file(html, ready=READY)
    time.sleep(0.2)
    state = browser.evaluate("tulip.state()")
    assert state["playing"] and 0.0 < state["time"] < 5.0 and not state["loop"]  # --autoplay: plays, once
    browser.evaluate("document.querySelector('.tulip-controls button').click()")  # pause
    paused = browser.evaluate("tulip.state()")
    time.sleep(0.1)
    assert not paused["playing"] and browser.evaluate("tulip.state()")["time"] == paused["time"]
    browser.evaluate(
        "(function () { var s = document.querySelector('.tulip-controls select'); s.value = '0.25';"
        " s.dispatchEvent(new Event('change')); document.querySelector('.tulip-controls button').click(); })()"
    )
    first = browser.evaluate("tulip.state()")
    time.sleep(0.3)
    then = browser.evaluate("tulip.state()")
    assert then["speed"] == 0.25 and then["playing"]
    ratio = (then["time"] - first["time"]) / (then["clock"] - first["clock"])  # the page's own clock
    assert ratio == pytest.approx(0.25, rel=1e-2)  # a quarter of real time (the page clock ticks in 0.1 ms)
    browser.evaluate(
        "(function () { var s = document.querySelector('.tulip-controls select'); s.value = '1';"
        " s.dispatchEvent(new Event('change')); tulip.seek(4.9); tulip.play(); })()"
    )
    time.sleep(0.3)
    state = browser.evaluate("tulip.state()")
    assert state["time"] == 5.0 and not state["playing"]  # loop off: stops at the end
    browser.evaluate("document.querySelector('.tulip-controls input[type=checkbox]').click()")  # loop on
    browser.evaluate("tulip.seek(4.9); tulip.play()")
    time.sleep(0.3)
    state = browser.evaluate("tulip.state()")
    assert state["loop"] and state["playing"] and state["time"] < 4.9  # wrapped round to the start
    # "reset view" brings an orbited, zoomed camera back to the side view
    browser.evaluate("viewer.camera.position.set(3, 2, 1); viewer.camera.zoom = 3")
    browser.evaluate("Array.from(document.querySelectorAll('.tulip-controls button')).at(-2).click()")
    camera = browser.evaluate("[viewer.camera.position.toArray(), viewer.camera.zoom, TULIP_SPEC.frame]")
    assert camera[0] == pytest.approx([*camera[2]["centre"], camera[2]["distance"]]) and camera[1] == 1


@needs_chromium
def test_served_page_frames_every_robot(browser):
    logs = [run("dipm", "vmc-ankle", 5.0), run("tulip", "vmc-hip-ankle", 5.0)]
    with MeshcatServer(port=_free_port()) as server:
        send_scene(server, logs, PlaybackOptions(duration=1.0, fps=20))
        browser.open(server.web_url, ready=READY)
        shown = layout(browser, SIZES["800x600"], 0.5)
    assert len(shown["robots"]) == 2
    for box in [*shown["robots"], *shown["labels"]]:
        assert inside(box, *SIZES["800x600"]), box


def _free_port() -> int:
    import socket

    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def test_key_frames_are_push_start_peak_and_end_largest_lean_and_end():
    log = run("dipm", "vmc-ankle", 5.0)
    fps, frames = 50.0, 151
    start, strongest, end, lean, last = key_times(log, fps, frames)
    steps = lambda t: int(round(t / log.meta["config"]["dt"]))  # noqa: E731
    peak = np.abs(log.push_force).max()
    shown = np.abs(log.push_force[[steps(k / fps) for k in range(frames) if k / fps <= log.t[-1]]])
    assert abs(log.push_force[steps(strongest)]) == shown.max() >= 0.9 * peak  # the frame of the longest arrow
    assert abs(log.push_force[steps(start)]) >= 0.1 * peak > abs(log.push_force[steps(start - 1 / fps)])
    assert abs(log.push_force[steps(end)]) >= 0.1 * peak > abs(log.push_force[steps(end + 1 / fps)])
    assert start < 0.1 < end  # around the push's centre
    excursion = np.abs(log.com[:, 0] - log.com[0, 0])
    assert excursion[steps(lean)] >= excursion[:: int(1000 / fps)].max() - 1e-12
    assert last == (frames - 1) / fps


@needs_chromium
def test_filmstrip_has_a_panel_per_run_and_key_frame(browser, tmp_path):
    logs = [run("dipm", "vmc-ankle", 5.0), run("dipm", "vmc-ankle", 6.0)]
    summary = write_filmstrip(logs, tmp_path / "strip.png", PlaybackOptions(duration=1.0, fps=25), browser=browser)
    image = np.asarray(Image.open(tmp_path / "strip.png").convert("L")).astype(int)
    assert list(image.shape[::-1]) == summary["size"]
    # panels: the blocks of the picture whose every pixel row and column is shaded (not white paper)
    shaded = image < 250
    rows = _runs(shaded.mean(axis=1) > 0.5)
    panels = 0
    for top, bottom in rows:
        panels += len(_runs(shaded[top:bottom].mean(axis=0) > 0.9))
    assert panels == len(logs) * len(KEY_FRAMES) == 10
    assert summary["panels"] == [2, 5]


@needs_chromium
def test_screenshot_has_the_window_size(browser, tmp_path):
    options = PlaybackOptions(duration=0.5, fps=20)
    shot = write_screenshot([run("dipm", "vmc-ankle", 5.0)], tmp_path / "shot.png", (640, 480), 0.5, options, browser)
    assert Image.open(tmp_path / "shot.png").size == (640, 480) and shot["time_s"] == 0.5


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(start, end) of each run of True in a 1-D mask longer than 50 samples."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(int), [0]])))
    return [(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2], strict=True) if b - a > 50]
