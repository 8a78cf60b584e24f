"""viewer.picking: the image's place in its pane, mouse → pixel and back, arrow keys."""

from __future__ import annotations

import itertools

import pytest

from viewer.picking import (fit_image, image_rect, pane_to_pixel, pixel_to_pane, points_to_framebuffer,
                            step_pixel)

PANES = [(100, 50), (333, 777), (1600, 900)]
IMAGES = [(320, 240), (7, 5)]
SCALES = [1.0, 1.5, 2.0]
ORIGIN = (12.5, 40.25)   # a pane that does not start at the window's corner


def _pixels_of(w, h):
    """All pixels of a small image; a stride plus the borders of a large one."""
    if w * h <= 100:
        return list(itertools.product(range(w), range(h)))
    cols = sorted(set(range(0, w, 13)) | {0, w - 1})
    rows = sorted(set(range(0, h, 11)) | {0, h - 1})
    return list(itertools.product(cols, rows))


@pytest.mark.parametrize("pane", PANES)
@pytest.mark.parametrize("image", IMAGES)
def test_fit_contains_keeps_aspect_and_centres(pane, image):
    (pw, ph), (w, h) = pane, image
    x0, y0, scale = fit_image(pw, ph, w, h)
    assert scale == pytest.approx(min(pw / w, ph / h))
    assert x0 >= -1e-9 and y0 >= -1e-9
    assert x0 + w * scale <= pw + 1e-9 and y0 + h * scale <= ph + 1e-9
    assert x0 == pytest.approx(pw - (x0 + w * scale)) and y0 == pytest.approx(ph - (y0 + h * scale))
    assert min(x0, y0) == pytest.approx(0, abs=1e-9)           # it touches two sides
    x, y, rw, rh = image_rect(ORIGIN, pane, image)
    assert (x, y) == pytest.approx((ORIGIN[0] + x0, ORIGIN[1] + y0))
    assert rw / rh == pytest.approx(w / h)


def test_fit_known_numbers():
    assert fit_image(100, 50, 320, 240) == pytest.approx((50 / 3, 0, 50 / 240))   # height-bound, bars left and right
    assert fit_image(640, 480, 320, 240) == (0, 0, 2)
    assert fit_image(700, 480, 320, 240) == (30, 0, 2)
    with pytest.raises(ValueError, match="positive"):
        fit_image(100, 100, 0, 5)


@pytest.mark.parametrize("pane", PANES)
@pytest.mark.parametrize("image", IMAGES)
@pytest.mark.parametrize("hidpi", SCALES)
def test_round_trip_pixel_centre(pane, image, hidpi):
    """ImGui points in, points out: at any framebuffer scale the same point picks the same pixel,
    and the same computation done in framebuffer pixels agrees with points → framebuffer."""
    origin_fb = points_to_framebuffer(*ORIGIN, hidpi)
    pane_fb = points_to_framebuffer(*pane, hidpi)
    for i, j in _pixels_of(*image):
        x, y = pixel_to_pane(i, j, ORIGIN, pane, image)
        assert pane_to_pixel(x, y, ORIGIN, pane, image) == (i, j)
        fx, fy = pixel_to_pane(i, j, origin_fb, pane_fb, image)
        assert (fx, fy) == pytest.approx(points_to_framebuffer(x, y, hidpi))
        assert pane_to_pixel(fx, fy, origin_fb, pane_fb, image) == (i, j)


@pytest.mark.parametrize("pane", PANES)
@pytest.mark.parametrize("image", IMAGES)
def test_edges_and_outside(pane, image):
    (w, h) = image
    x, y, rw, rh = image_rect(ORIGIN, pane, image)
    mid_x, mid_y = x + rw / 2, y + rh / 2
    assert pane_to_pixel(x, mid_y, ORIGIN, pane, image)[0] == 0
    assert pane_to_pixel(x + rw, mid_y, ORIGIN, pane, image)[0] == w - 1
    assert pane_to_pixel(mid_x, y, ORIGIN, pane, image)[1] == 0
    assert pane_to_pixel(mid_x, y + rh, ORIGIN, pane, image)[1] == h - 1
    assert pane_to_pixel(x, y, ORIGIN, pane, image) == (0, 0)
    assert pane_to_pixel(x + rw, y + rh, ORIGIN, pane, image) == (w - 1, h - 1)
    scale = rw / w
    off = 1e-3 * scale                                   # a thousandth of a pixel beyond the edge
    for px, py in [(x - off, mid_y), (x + rw + off, mid_y), (mid_x, y - off), (mid_x, y + rh + off),
                   (ORIGIN[0] - 5, ORIGIN[1] - 5), (ORIGIN[0] + pane[0] + 5, mid_y)]:
        assert pane_to_pixel(px, py, ORIGIN, pane, image) is None
    # the letterbox bars of the pane are outside the image too
    if x - ORIGIN[0] > 1:
        assert pane_to_pixel(ORIGIN[0] + 0.5, mid_y, ORIGIN, pane, image) is None
    if y - ORIGIN[1] > 1:
        assert pane_to_pixel(mid_x, ORIGIN[1] + 0.5, ORIGIN, pane, image) is None


def test_every_point_picks_the_pixel_it_lies_in():
    """A fine scan of a 7×5 image in a 100×50 pane: each pixel owns a scale × scale square."""
    pane, image = (100, 50), (7, 5)
    x0, y0, scale = fit_image(*pane, *image)
    seen = set()
    for a in range(0, 1001):
        for b in range(0, 501, 7):
            x, y = a * 0.1, b * 0.1
            got = pane_to_pixel(ORIGIN[0] + x, ORIGIN[1] + y, ORIGIN, pane, image)
            u, v = (x - x0) / scale, (y - y0) / scale
            if not (0 <= u <= 7 and 0 <= v <= 5):
                assert got is None, (x, y)
                continue
            assert got == (min(6, int(u)), min(4, int(v))), (x, y)
            seen.add(got)
    assert seen == set(itertools.product(range(7), range(5)))


def test_empty_pane_picks_nothing():
    assert pane_to_pixel(0, 0, (0, 0), (0, 0), (320, 240)) is None
    assert pane_to_pixel(5, 5, (0, 0), (0, 300), (320, 240)) is None


def test_framebuffer_scale_per_axis():
    assert points_to_framebuffer(10, 20, 2) == (20, 40)
    assert points_to_framebuffer(10, 20, (1.5, 2.0)) == (15, 40)


def test_step_pixel_moves_and_clamps():
    assert step_pixel(3, 3, "left", 7, 5) == (2, 3)
    assert step_pixel(3, 3, "Right", 7, 5) == (4, 3)
    assert step_pixel(3, 3, "up", 7, 5) == (3, 2)        # rows count from the top
    assert step_pixel(3, 3, "down", 7, 5) == (3, 4)
    assert step_pixel(0, 0, "left", 7, 5) == (0, 0)
    assert step_pixel(0, 0, "up", 7, 5) == (0, 0)
    assert step_pixel(6, 4, "right", 7, 5) == (6, 4)
    assert step_pixel(6, 4, "down", 7, 5) == (6, 4)
    assert step_pixel(3, 3, "right", 7, 5, step=10) == (6, 3)
    with pytest.raises(ValueError, match="left, right, up, down"):
        step_pixel(0, 0, "pageup", 7, 5)
