"""Where the image sits in its pane, and which pixel the mouse is over: pure functions, no GL, no imgui.

Units: ImGui points in, points out. The pane's origin and size, the mouse
position and the returned centres are all in the same units (ImGui's screen
points), whatever the HiDPI scale; the framebuffer scale matters only when a
point must become a framebuffer pixel (a scissor rectangle, a glReadPixels),
which is what :func:`points_to_framebuffer` does.

Pixel (i, j) is column i and row j counted from the top, as in the lecture's
image (slide 11: cols 0..MAXCOL, rows 0..MAXROW) and in ``image[j, i]``.
"""

from __future__ import annotations

import math

_EDGE = 1e-9   # image pixels of slack at the edges, relative to the image size
#: Arrow keys → (Δi, Δj); rows count from the top, so "up" is j − 1.
ARROWS = {"left": (-1, 0), "right": (1, 0), "up": (0, -1), "down": (0, 1)}


def fit_image(pane_w: float, pane_h: float, img_w: int, img_h: int) -> tuple[float, float, float]:
    """Contain-fit: the largest scale that shows the whole image in the pane, aspect kept, centred.

    Returns (x0, y0, scale): the image's top-left corner relative to the pane's
    and the pane units per image pixel; one image pixel covers
    [x0 + i·scale, x0 + (i+1)·scale) × [y0 + j·scale, y0 + (j+1)·scale).
    """
    if img_w <= 0 or img_h <= 0:
        raise ValueError(f"image size must be positive, got {img_w}×{img_h}")
    scale = max(0.0, min(pane_w / img_w, pane_h / img_h))
    return (pane_w - img_w * scale) / 2, (pane_h - img_h * scale) / 2, scale


def image_rect(pane_origin, pane_size, image_size) -> tuple[float, float, float, float]:
    """(x, y, w, h) of the displayed image in pane units, ready for a draw list's ``add_image``."""
    (ox, oy), (pw, ph), (w, h) = pane_origin, pane_size, image_size
    x0, y0, scale = fit_image(pw, ph, w, h)
    return ox + x0, oy + y0, w * scale, h * scale


def pane_to_pixel(x: float, y: float, pane_origin, pane_size, image_size) -> tuple[int, int] | None:
    """The pixel (i, j) under the point (x, y), or None where the point is off the image.

    i = ⌊(x − ox − x0) / scale⌋, j likewise; the image's far edges (x = x0 + W·scale)
    still count as column W − 1 and row H − 1, so every point of the drawn image
    picks a pixel.
    """
    (ox, oy), (pw, ph), (w, h) = pane_origin, pane_size, image_size
    x0, y0, scale = fit_image(pw, ph, w, h)
    if scale <= 0:
        return None
    u, v = (x - ox - x0) / scale, (y - oy - y0) / scale
    eps = _EDGE * max(w, h)  # the edges themselves, through float rounding, still count
    if not (-eps <= u <= w + eps and -eps <= v <= h + eps):
        return None
    return min(w - 1, max(0, math.floor(u))), min(h - 1, max(0, math.floor(v)))


def pixel_to_pane(i: int, j: int, pane_origin, pane_size, image_size) -> tuple[float, float]:
    """The centre of pixel (i, j) in pane units: the inverse of :func:`pane_to_pixel`."""
    (ox, oy), (pw, ph), (w, h) = pane_origin, pane_size, image_size
    x0, y0, scale = fit_image(pw, ph, w, h)
    return ox + x0 + (i + 0.5) * scale, oy + y0 + (j + 0.5) * scale


def points_to_framebuffer(x: float, y: float, scale) -> tuple[float, float]:
    """ImGui points → framebuffer pixels; ``scale`` is io.display_framebuffer_scale, a number or (sx, sy)."""
    sx, sy = (scale, scale) if isinstance(scale, (int, float)) else scale
    return x * sx, y * sy


def step_pixel(i: int, j: int, key: str, width: int, height: int, step: int = 1) -> tuple[int, int]:
    """The selected pixel moved by an arrow key ("left", "right", "up", "down"), kept on the image."""
    try:
        di, dj = ARROWS[key.lower()]
    except KeyError:
        raise ValueError(f"key must be one of {', '.join(ARROWS)}, got {key!r}") from None
    return min(width - 1, max(0, i + di * step)), min(height - 1, max(0, j + dj * step))
