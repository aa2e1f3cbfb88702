"""Text labels as small PNG images drawn with Pillow (the filmstrip's run labels, :mod:`tulip_qp.viz.filmstrip`)."""

from __future__ import annotations

import io
from collections.abc import Sequence

from PIL import Image, ImageDraw, ImageFont

from tulip_qp.viz.colours import hex_to_rgb


def label_png(lines: Sequence[tuple[str, str]], font_size: int = 40, padding: int = 14) -> tuple[bytes, float]:
    """A PNG of coloured text lines on a white panel.

    Parameters
    ----------
    lines
        ``(text, "#rrggbb")`` per line; a colour of ``""`` draws a plain line
        in dark grey. Text starting with ``"\u25cf "`` is drawn as a coloured
        disc followed by the rest of the text in dark grey (a legend entry).
    font_size
        Font size in pixels.
    padding
        Margin around the text in pixels.

    Returns
    -------
    png : bytes
        The encoded image (RGB, opaque: a white panel with a grey border).
    aspect : float
        Width / height of the image, so the plane that shows it is not distorted.
    """
    font = ImageFont.load_default(size=font_size)
    probe = ImageDraw.Draw(Image.new("RGBA", (1, 1)))
    boxes = [probe.textbbox((0, 0), text, font=font) for text, _ in lines]
    line_height = int(font_size * 1.25)
    width = max(box[2] for box in boxes) + 2 * padding + font_size
    height = line_height * len(lines) + 2 * padding
    image = Image.new("RGB", (width, height), (255, 255, 255))
    draw = ImageDraw.Draw(image)
    draw.rectangle((0, 0, width - 1, height - 1), outline=(150, 150, 150), width=3)
    dark = (40, 40, 40)
    for row, (text, colour) in enumerate(lines):
        y = padding + row * line_height
        rgb = hex_to_rgb(colour) if colour else dark
        if text.startswith("\u25cf "):
            radius = font_size // 3
            centre = (padding + radius, y + font_size // 2 + 2)
            draw.ellipse((centre[0] - radius, centre[1] - radius, centre[0] + radius, centre[1] + radius), fill=rgb)
            draw.text((padding + 3 * radius, y), text[2:], font=font, fill=dark)
        else:
            draw.text((padding, y), text, font=font, fill=rgb)
    buffer = io.BytesIO()
    image.save(buffer, format="PNG", optimize=True)
    return buffer.getvalue(), width / height
