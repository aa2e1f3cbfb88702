"""The exported playback HTML, opened from disk by a real headless Chromium.

Chromium takes screenshots of the page paused at two times (the page's own
``#t=SECONDS`` fragment): the robots must be drawn (their URDF colours fill
enough pixels in the middle of the picture) and the pictures must differ,
with the fallen robots' red trunks appearing only after their falls.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from viz_logs import four_runs, run

from tulip_qp.viz.colours import FALLEN_COLOUR, hex_to_rgb
from tulip_qp.viz.meshcat_export import write_html
from tulip_qp.viz.meshcat_html import decode_commands
from tulip_qp.viz.meshcat_playback import PlaybackOptions

CHROMIUM = shutil.which("chromium") or ("/usr/bin/chromium" if os.path.exists("/usr/bin/chromium") else None)
WIDTH, HEIGHT = 1280, 800

needs_chromium = pytest.mark.skipif(CHROMIUM is None, reason="Chromium is not installed (Debian package 'chromium')")


def screenshot(html: Path, time: float, out: Path) -> np.ndarray:
    """RGB screenshot (H x W x 3) of ``html`` paused at ``time`` s, by a fresh headless Chromium."""
    with tempfile.TemporaryDirectory(prefix="chromium-profile-") as profile:
        command = [
            CHROMIUM,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            f"--user-data-dir={profile}",
            f"--window-size={WIDTH},{HEIGHT}",
            "--virtual-time-budget=4000",
            f"--screenshot={out}",
            f"{html.resolve().as_uri()}#t={time}",
        ]
        subprocess.run(command, check=True, timeout=90, capture_output=True)
    return np.asarray(Image.open(out).convert("RGB")).astype(int)


def colour_mask(image: np.ndarray, colour: tuple[int, int, int], tolerance: int) -> np.ndarray:
    """Pixels whose hue matches ``colour`` (channel ratios within ``tolerance`` of 255 scale), any shading."""
    peak = np.maximum(image.max(axis=2, keepdims=True), 1)
    normalised = image * 255 // peak
    target = np.array(colour) * 255 // max(max(colour), 1)
    return np.all(np.abs(normalised - target) <= tolerance, axis=2) & (image.max(axis=2) > 60)


def saturated(image: np.ndarray) -> np.ndarray:
    """Strongly coloured pixels (the background, grid and label panels are grey or white)."""
    return (image.max(axis=2) - image.min(axis=2)) > 80


@pytest.fixture(scope="module")
def comparison(tmp_path_factory) -> tuple[Path, dict]:
    html = tmp_path_factory.mktemp("view") / "comparison.html"
    summary = write_html(four_runs(), html, PlaybackOptions(duration=3.0))
    return html, summary


def test_html_is_self_contained_and_small(comparison):
    html, summary = comparison
    text = html.read_text(encoding="utf-8")
    assert summary["bytes"] == html.stat().st_size < 20e6  # the budget for 3 s and 4 robots
    assert summary["frames"] == 151  # 3 s at 50 fps, both ends
    external = re.findall(r"<(?:script|link|img|iframe)\b[^>]*\b(?:src|href)=", text)
    assert external == []  # nothing is loaded from elsewhere: the viewer script and scene are inline
    commands = decode_commands(text)
    animations = [command for command in commands if command["type"] == "set_animation"]
    assert len(animations) == 1
    clips = {clip["path"] for clip in animations[0]["animations"]}
    objects = {command["path"] for command in commands if command["type"] == "set_object"}
    for index in range(4):
        trunk = f"/meshcat/runs/run{index}/body/robot/visuals/trunk_0"
        assert trunk in objects and trunk in clips
    # the fallen runs (1: CoM over the toe, 2: hip out of range) have a red trunk overlay, the others none
    fallen = {path.split("/")[3] for path in objects if "/overlay/fallen/" in path}
    assert fallen == {"run1", "run2"}


@needs_chromium
def test_chromium_draws_robots_and_animation_moves(comparison, tmp_path):
    html, _ = comparison
    early = screenshot(html, 0.05, tmp_path / "early.png")
    late = screenshot(html, 2.5, tmp_path / "late.png")
    assert early.shape == (HEIGHT, WIDTH, 3)

    # The robots: the URDF's orange trunks and blue legs fill many pixels in the middle of the picture.
    middle = (slice(HEIGHT // 10, 9 * HEIGHT // 10), slice(WIDTH // 8, 7 * WIDTH // 8))
    orange = colour_mask(early, (230, 128, 25), 40)[middle].sum()
    blue = colour_mask(early, (51, 102, 204), 40)[middle].sum()
    assert orange > 3000, f"trunks not drawn ({orange} orange pixels)"
    assert blue > 1000, f"legs not drawn ({blue} blue pixels)"
    outside = saturated(early).sum() - saturated(early)[middle].sum()
    assert saturated(early)[middle].sum() > 4 * outside

    # Advancing the animation changes the picture; the two fallen robots turn red only after their falls.
    changed = np.any(np.abs(early - late) > 40, axis=2).sum()
    assert changed > 2000, f"only {changed} pixels changed between t = 0.05 s and 2.5 s"
    red = hex_to_rgb(FALLEN_COLOUR)
    assert colour_mask(early, red, 30).sum() < 200
    assert colour_mask(late, red, 30).sum() > 2000


@needs_chromium
def test_single_robot_is_drawn_where_the_camera_looks(tmp_path):
    html = tmp_path / "one.html"
    write_html([run("dipm", "vmc-ankle", 5.0)], html, PlaybackOptions(duration=0.5))
    image = screenshot(html, 0.0, tmp_path / "one.png")
    mask = colour_mask(image, (230, 128, 25), 40) | colour_mask(image, (51, 102, 204), 40)
    rows, columns = np.nonzero(mask)
    assert len(rows) > 3000
    # the robot stands in the middle third of the picture, upright (taller than wide)
    assert WIDTH / 3 < np.median(columns) < 2 * WIDTH / 3
    assert np.ptp(rows) > np.ptp(columns)
