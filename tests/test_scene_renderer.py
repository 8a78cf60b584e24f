"""The 3D pane drawn offscreen (viewer/gl/scene_renderer.py): pinned to Mesa llvmpipe via EGL.

Pixels are checked where the geometry says they must be: points are projected
with ``viewer.orbit.project`` and the colour read there. The scene preview, the
traced image on the view window (orientation: row 0 at wt, column 0 at wl),
solid and dashed lines, RayTree's see-through pass, a 10 000-segment tree in one
draw call and then from the line cache (which must look as drawn lines do and follow every
change), a light count's own shader, and a viewport that leaves the rest of the
framebuffer alone.
"""

from __future__ import annotations

import contextlib
import dataclasses
import time

import numpy as np
import pytest

from conftest import gl_target

moderngl = pytest.importorskip("moderngl")
pytest.importorskip("imgui_bundle")

import tracer  # noqa: E402
from viewer.geometry import scene_extent  # noqa: E402
from viewer.gl.scene_renderer import SEE_THROUGH_ALPHA, SceneRenderer  # noqa: E402
from viewer.lines import DASHED, DOTTED, SOLID, LineSet  # noqa: E402
from viewer.orbit import OrbitCamera, project, view_from_eye  # noqa: E402

SIZE = (480, 360)
BACKGROUND = (0.1, 0.2, 0.3, 1.0)
BG = np.round(np.array(BACKGROUND[:3]) * 255)


@pytest.fixture(scope="module")
def target():
    with gl_target(SIZE) as target:
        yield target


@contextlib.contextmanager
def scene_renderer(target):
    renderer = SceneRenderer(target.ctx)
    try:
        yield renderer
    finally:
        renderer.release()
    assert target.ctx.error == "GL_NO_ERROR"


def draw(target, renderer, orbit, viewport=(0, 0, *SIZE)):
    """Render the full frame (or a GL viewport); returns (rgb top row first, top-left rect, view, proj)."""
    target.fbo.use()
    view, proj = orbit.view_matrix(), orbit.projection_matrix(viewport[2] / viewport[3])
    renderer.draw(viewport, view, proj, BACKGROUND)
    assert target.ctx.error == "GL_NO_ERROR"
    x, y, w, h = viewport
    return target.read_rgb().astype(int), (x, SIZE[1] - y - h, w, h), view, proj


def pixels_at(rgb, points, view, proj, rect):
    screen, _, visible = project(points, view, proj, rect)
    assert visible.all()
    cols, rows = screen[:, 0].astype(int), screen[:, 1].astype(int)
    return rgb[rows, cols]


def one_sphere_scene():
    return tracer.parse_scene({
        "camera": {"vrp": [0, 0, 0], "vpn": [0, 0, 1], "up": [0, 1, 0], "eye": [0, 0, -5]},
        "light": [{"position": [0, 5, 5]}],
        "material": {"red": {"color": [0.9, 0.1, 0.1]}},
        "object": [{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": "red"}],
    }, "one_sphere.toml")


def front_orbit():
    """On +z looking at the origin: world x is screen right."""
    return OrbitCamera((0.0, 0.0, 0.0), 6.0, 0.0, 0.0)


def test_default_scene_preview(target):
    scene = tracer.load_scene()
    with scene_renderer(target) as renderer:
        renderer.set_scene(scene)
        orbit = OrbitCamera((0, 0, 0), 1.0, 200.0, 55.0)
        orbit.fit(*scene_extent(scene), aspect=SIZE[0] / SIZE[1])
        orbit.zoom(4)
        rgb, rect, view, proj = draw(target, renderer, orbit)
    np.testing.assert_array_equal(rgb[2, 2], BG)                  # sky above the scene
    # The floor's top (y = 0) at cell centres, away from the balls: the tracer's checker rule.
    s = 0.75
    cells = [(i, k) for i in (-6, -5, 4, 5) for k in (0, 1, 10, 11)]
    points = [((i + 0.5) * s, 0.0, (k + 0.5) * s) for i, k in cells]
    colours = pixels_at(rgb, points, view, proj, rect)
    for (i, k), (r, g, b) in zip(cells, colours):
        if (i - 1 + k) % 2:                                       # ⌊y/s⌋ = −1 just inside the top
            assert r > 150 and g > 120 and b < 90, ("yellow", i, k, (r, g, b))
        else:
            assert r > 150 and g < 80 and b < 80, ("red", i, k, (r, g, b))
    # The mirror ball: grey, a little blue (0.7, 0.7, 0.75), not the background.
    r, g, b = pixels_at(rgb, [(-0.9, 2.2, 4.2)], view, proj, rect)[0]
    assert abs(r - g) < 25 and b >= g - 5 and r > 60, (r, g, b)
    # The glass ball (kt = 0.7) is translucent: drawn (it changes the pixels) but the floor's
    # red and yellow cells still show through it.
    glass = next(o for o in scene.objects if o.name == "glass ball")
    with scene_renderer(target) as renderer:
        renderer.set_scene(dataclasses.replace(scene, objects=tuple(o for o in scene.objects if o is not glass)))
        bare, *_ = draw(target, renderer, orbit)
    centre = np.array(glass.shape.center)
    right, up = view[0, :3].astype(float), view[1, :3].astype(float)
    disk = [centre + 0.6 * glass.shape.radius * (a * right + b * up)
            for a in np.linspace(-1, 1, 7) for b in np.linspace(-1, 1, 7) if a * a + b * b <= 1]
    under, through = pixels_at(bare, disk, view, proj, rect), pixels_at(rgb, disk, view, proj, rect)
    yellow, red = under[:, 1] > 120, under[:, 1] < 80
    assert yellow.any() and red.any() and (through != under).any()
    assert through[yellow, 1].mean() > through[red, 1].mean() + 30


def test_a_new_light_count_shades_the_same_meshes_with_that_many_lights(target):
    """The mesh shader is compiled per light count; an edit that adds or removes a light
    keeps the meshes' buffers and draws them with the new count's program."""
    scene = one_sphere_scene()
    lit_from = {"above": dataclasses.replace(scene.lights[0], position=(0.0, 5.0, 5.0)),
                "below": dataclasses.replace(scene.lights[0], position=(0.0, -5.0, 5.0))}
    top, bottom = (0.0, 0.7, 0.7), (0.0, -0.7, 0.7)               # on the sphere, facing the viewer
    with scene_renderer(target) as renderer:
        seen = {}
        for name, lights in (("one", ("above",)), ("none", ()), ("two", ("above", "below")), ("one again", ("above",))):
            renderer.set_scene(dataclasses.replace(scene, lights=tuple(lit_from[k] for k in lights)))
            vbo = renderer._geometry[next(iter(renderer._geometry))]["vbo"]
            rgb, rect, view, proj = draw(target, renderer, front_orbit())
            seen[name] = (vbo, pixels_at(rgb, [top, bottom], view, proj, rect)[:, 0])
    (vbo, one), (_, none), (_, two), (vbo_again, again) = seen.values()
    assert vbo_again is vbo                                       # the same buffers all along
    np.testing.assert_array_equal(again, one)
    assert one[0] > none[0] + 40 and abs(one[1] - none[1]) <= 2   # the light above brightens the top only
    assert two[1] > none[1] + 40 and abs(two[0] - one[0]) <= 2    # the one below, the bottom


def test_window_image_in_place_and_orientation(target):
    scene = tracer.load_scene()
    cam = scene.camera
    image = np.zeros((60, 80, 3), np.uint8)
    image[:30, :40] = (255, 0, 255)   # top-left: magenta
    image[:30, 40:] = (0, 255, 0)     # top-right: green
    image[30:, :40] = (0, 0, 255)     # bottom-left: blue
    image[30:, 40:] = (255, 255, 255)
    wl, wr, wb, wt = cam.window
    quarter = {(255, 0, 255): (0.25, 0.25), (0, 255, 0): (0.75, 0.25), (0, 0, 255): (0.25, 0.75),
               (255, 255, 255): (0.75, 0.75)}                     # (across from wl, down from wt)
    points = cam.to_wcs([[wl + a * (wr - wl), wt - d * (wt - wb), 0.0] for a, d in quarter.values()])
    with scene_renderer(target) as renderer:
        renderer.set_scene(dataclasses.replace(scene, objects=()))
        renderer.set_window_image(image, cam.window_corners_world())
        for orbit in (view_from_eye(cam), OrbitCamera(cam.vrp, 9.0, 150.0, 20.0)):
            rgb, rect, view, proj = draw(target, renderer, orbit)
            np.testing.assert_array_equal(pixels_at(rgb, points, view, proj, rect), list(quarter))
        # Seen from the eye with the window's aspect, the window fills the view.
        rgb, rect, view, proj = draw(target, renderer, view_from_eye(cam), viewport=(0, 0, 320, 240))
        np.testing.assert_array_equal(rgb[-240 + 3, 3], (255, 0, 255))
        np.testing.assert_array_equal(rgb[-4, 316], (255, 255, 255))
        # ... pixel for pixel: seen from the eye, screen pixel (i, j) shows image pixel (i, j).
        noise = np.random.default_rng(1).integers(0, 256, (240, 320, 3)).astype(np.uint8)
        renderer.set_window_image(noise, cam.window_corners_world())
        rgb, *_ = draw(target, renderer, view_from_eye(cam), viewport=(0, 0, 320, 240))
        np.testing.assert_array_equal(rgb[-240:, :320], noise)
        # A float image (NaN: not traced yet) is updated in place and NaN shows through.
        floats = np.full((60, 80, 3), np.nan)
        floats[:, :40] = (1.0, 0.5, 0.0)
        renderer.set_window_image(floats, cam.window_corners_world())
        rgb, *_ = draw(target, renderer, view_from_eye(cam), viewport=(0, 0, 320, 240))
        np.testing.assert_array_equal(rgb[-120, 80], (255, 128, 0))
        np.testing.assert_array_equal(rgb[-120, 240], BG)


def test_line_in_its_colour_inside_the_viewport_only(target):
    viewport = (40, 30, 320, 240)                                 # GL pixels, bottom-left origin
    with scene_renderer(target) as renderer:
        renderer.set_lines("axes", LineSet.of([[-1.0, 0.0, 0.0]], [[1.0, 0.0, 0.0]], (0, 1, 0, 1), "x", SOLID, 4.0))
        target.fbo.use()
        target.fbo.clear(1.0, 0.0, 0.0, 1.0)
        rgb, rect, view, proj = draw(target, renderer, front_orbit(), viewport)
    np.testing.assert_array_equal(pixels_at(rgb, [[0.0, 0.0, 0.0], [0.7, 0.0, 0.0]], view, proj, rect),
                                  [(0, 255, 0)] * 2)
    col, row = project([[0.0, 0.0, 0.0]], view, proj, rect)[0][0].astype(int)
    np.testing.assert_array_equal(rgb[row - 4, col], BG)          # 4 px wide: nothing 4 px above
    np.testing.assert_array_equal(rgb[row + 3, col], BG)
    np.testing.assert_array_equal(rgb[5, 5], (255, 0, 0))         # outside the viewport: untouched
    np.testing.assert_array_equal(rgb[-5, -5], (255, 0, 0))
    np.testing.assert_array_equal(rgb[SIZE[1] - 30 - 2, 42], BG)  # just inside its corner: cleared


def test_line_from_behind_the_observer_is_clipped_not_lost(target):
    with scene_renderer(target) as renderer:                      # the observer's eye is at z = 6
        renderer.set_lines("ray", LineSet.of([[0.5, 0.3, 30.0]], [[0.5, 0.3, 0.0]], (1, 0, 1, 1), "r", SOLID, 4.0))
        rgb, rect, view, proj = draw(target, renderer, front_orbit())
    np.testing.assert_array_equal(pixels_at(rgb, [[0.5, 0.3, 0.0], [0.5, 0.3, 4.0]], view, proj, rect),
                                  [(255, 0, 255)] * 2)


@pytest.mark.parametrize("dash", [SOLID, DASHED])
def test_line_passing_close_by_the_observer_is_drawn_whole(target, dash):
    """The world's y axis seen from a lesson's eye, 0.71 in front of it: its ends project far
    above and below the view. With llvmpipe's own noperspective interpolation every fragment
    of it came out uncovered: the line was missing, and (drawn without discard) it hid what
    lay behind it."""
    from viewer.orbit import look_at, perspective

    eye = np.array([0.0, 2.0856, -0.7139])
    view = look_at(eye, eye + np.array([0.0, -0.371, 0.928]), (0.0, 1.0, 0.0))
    proj = perspective(27.4, SIZE[0] / SIZE[1], 0.05, 100.0)
    with scene_renderer(target) as renderer:
        renderer.set_lines("axis", LineSet.of([[0.0, 0.0, 0.0]], [[0.0, 2.39, 0.0]], (0.0, 1.0, 0.0, 1.0), "y", dash, 2.5))
        target.fbo.use()
        renderer.draw((0, 0, *SIZE), view, proj, BACKGROUND)
        rgb = target.read_rgb().astype(int)
    green = (rgb[..., 1] > 200) & (rgb[..., 0] < 100)
    rows = green.any(axis=1)
    assert rows.mean() > (0.99 if dash == SOLID else 0.5)         # from the top of the view to the bottom
    assert np.abs(np.nonzero(green)[1] - SIZE[0] / 2).max() <= 3  # down its middle


@pytest.mark.parametrize("dash", [DASHED, DOTTED])
def test_dashes_leave_gaps(target, dash):
    with scene_renderer(target) as renderer:
        samples = {}
        for pattern in (SOLID, dash):
            renderer.set_lines("ray", LineSet.of([[-2.0, 0.0, 0.0]], [[2.0, 0.0, 0.0]], (1, 1, 0, 1), "r", pattern, 3.0))
            rgb, rect, view, proj = draw(target, renderer, front_orbit())
            xs = np.linspace(-1.5, 1.5, 200)
            samples[pattern] = pixels_at(rgb, np.c_[xs, 0 * xs, 0 * xs], view, proj, rect)
    on = lambda px: np.all(px == (255, 255, 0), axis=1)          # noqa: E731
    off = lambda px: np.all(px == BG, axis=1)                    # noqa: E731
    assert on(samples[SOLID]).all()
    assert on(samples[dash]).sum() > 20 and off(samples[dash]).sum() > 20


@pytest.mark.parametrize("see_through", [False, True])
def test_see_through_lines_show_dimmed_behind_objects(target, see_through):
    line = LineSet.of([[-3.0, 0.0, -2.0]], [[3.0, 0.0, -2.0]], (0, 0, 1, 1), "shadow", SOLID, 5.0)
    behind, clear = [[0.0, 0.0, -2.0]], [[2.5, 0.0, -2.0]]
    with scene_renderer(target) as renderer:
        renderer.set_scene(one_sphere_scene())
        rgb0, rect, view, proj = draw(target, renderer, front_orbit())
        renderer.set_lines("rays", line, see_through=see_through)
        rgb, *_ = draw(target, renderer, front_orbit())
    sphere = pixels_at(rgb0, behind, view, proj, rect)[0]
    seen = pixels_at(rgb, behind, view, proj, rect)[0]
    np.testing.assert_array_equal(pixels_at(rgb, clear, view, proj, rect)[0], (0, 0, 255))
    if not see_through:
        np.testing.assert_array_equal(seen, sphere)               # hidden by the sphere
    else:
        expected = (1 - SEE_THROUGH_ALPHA) * sphere + SEE_THROUGH_ALPHA * np.array([0, 0, 255])
        np.testing.assert_allclose(seen, expected, atol=2)        # dimmer: 0.3 over the sphere


def test_ten_thousand_segments_in_one_draw_call_then_from_the_cache(target, monkeypatch):
    rng = np.random.default_rng(7)
    n = 10_000
    starts = rng.uniform(-2, 2, (n, 3))
    lines = LineSet(starts, starts + rng.normal(0, 0.5, (n, 3)), rng.uniform(0.2, 1, (n, 4)),
                    rng.integers(0, 4, n).astype(np.int32), rng.uniform(1, 4, n), ["ray"] * n, [None] * n)
    calls = []
    render = moderngl.VertexArray.render
    monkeypatch.setattr(moderngl.VertexArray, "render", lambda self, *a, **k: (calls.append(k), render(self, *a, **k)))
    with scene_renderer(target) as renderer:
        renderer.set_lines("tree", lines)
        draw(target, renderer, front_orbit())                     # warm-up: shader compilation
        renderer.set_lines("tree", lines)                         # the layer anew
        instanced, pictures = [], []
        for _ in range(3):          # drawn; still for a frame: drawn into the cache; then from it
            calls.clear()
            t0 = time.perf_counter()
            rgb, *_ = draw(target, renderer, front_orbit())
            target.ctx.finish()
            elapsed = time.perf_counter() - t0
            instanced.append([k["instances"] for k in calls if "instances" in k])
            pictures.append(rgb)
    print(f"\n10,000 segments: {elapsed * 1000:.1f} ms per draw from the cache (llvmpipe, {SIZE[0]}x{SIZE[1]})")
    solid = int((lines.dash == SOLID).sum())
    assert instanced == [[solid, n - solid], [solid, n - solid], []]   # solid lines, the others; then none
    assert (np.abs(pictures[2] - pictures[0]).max(axis=2) > 4).sum() <= 3
    assert (np.abs(rgb - BG).sum(axis=2) > 0).mean() > 0.2      # the lines cover the frame


def many_lines_over_the_default_scene(rng, n):
    scene = tracer.load_scene()
    centre, radius = scene_extent(scene)
    starts, ends = (centre + radius * rng.uniform(-0.5, 0.5, (n, 3)) for _ in range(2))
    return scene, LineSet.of(starts, ends, (0.34, 0.71, 0.91, 1.0), "primary", 0, 1.5), \
        LineSet.of(0.5 * starts[:40], 0.5 * ends[:40], (0.9, 0.6, 0.0, 1.0), "reflected", 1, 2.0)


@pytest.mark.parametrize("change", ["nothing", "camera", "lines", "window", "scene"])
def test_cached_lines_look_as_drawn_ones_and_follow_every_change(target, monkeypatch, change):
    """Over CACHED_SEGMENTS the line layers come from a texture: the picture must be the one
    drawing them gives (see-through and solid passes, dashes, markers, glass in front of and
    behind them, in a viewport off the corner), before and after whatever they depend on changes."""
    from viewer.gl import scene_renderer as module

    rng = np.random.default_rng(11)
    scene, rays, reflected = many_lines_over_the_default_scene(rng, 150)
    image = tracer.render(scene.with_settings(width=32, height=24)).image
    pictures = {}
    for how, limit in (("drawn", 10**9), ("cached", 100)):
        monkeypatch.setattr(module, "CACHED_SEGMENTS", limit)
        with scene_renderer(target) as renderer:
            renderer.set_scene(scene)
            renderer.set_window_image(image, scene.camera.window_corners_world())
            renderer.set_lines("rays", rays, see_through=True)
            renderer.set_lines("reflected", reflected)
            renderer.set_points("markers", rays.starts[:12], (1.0, 1.0, 1.0, 1.0), 10.0)
            orbit = OrbitCamera((0, 0, 0), 1.0, 200.0, 35.0)
            orbit.fit(*scene_extent(scene), aspect=400 / 300)
            orbit.zoom(2)
            viewport = (40, 30, 400, 300)
            draw(target, renderer, orbit, viewport)
            before, *_ = draw(target, renderer, orbit, viewport)  # still for a frame: cached
            if change == "camera":
                orbit.rotate(40.0, 10.0)
            elif change == "lines":
                renderer.set_lines("reflected", LineSet.of(rays.starts[:60], rays.ends[:60] * 0.3, (0.0, 0.62, 0.45, 1.0),
                                                           "transmitted", 3, 3.0))
            elif change == "window":
                moved = dataclasses.replace(scene.camera, vrp=(0.0, 1.5, 3.0))
                renderer.set_window_image(image, moved.window_corners_world())
            elif change == "scene":
                renderer.set_scene(dataclasses.replace(scene, objects=scene.objects[1:]))
            moved, *_ = draw(target, renderer, orbit, viewport)   # just changed: drawn
            after, *_ = draw(target, renderer, orbit, viewport)   # still again: cached anew
        pictures[how] = before, moved, after
    for drawn, cached in zip(pictures["drawn"], pictures["cached"]):
        off = (np.abs(drawn - cached).max(axis=2) > 4).sum()     # a depth tie may fall the other way
        assert off <= 3, f"{off} pixels of the cached lines are not the drawn ones"
    assert (np.abs(pictures["drawn"][0] - pictures["drawn"][2]).max(axis=2) > 8).any() == (change != "nothing")


def test_a_moving_view_over_many_lines_is_a_draft_until_it_stands_still(target, monkeypatch):
    """With ``draft_when_moving`` (the window's setting) a frame whose camera or lines just
    changed is drawn at 1/DRAFT_SCALE and scaled up: the same picture, softer; the next
    frame, nothing having moved, is the exact one. Without it (snapshots) every frame is."""
    from viewer.gl import scene_renderer as module

    monkeypatch.setattr(module, "CACHED_SEGMENTS", 100)
    rng = np.random.default_rng(5)
    scene, rays, reflected = many_lines_over_the_default_scene(rng, 400)
    orbit = OrbitCamera((0, 0, 0), 1.0, 200.0, 35.0)
    orbit.fit(*scene_extent(scene), aspect=SIZE[0] / SIZE[1])
    pictures, sizes = {}, []
    for draft in (False, True):
        with scene_renderer(target) as renderer:
            renderer.draft_when_moving = draft
            renderer.set_scene(scene)
            renderer.set_lines("rays", rays, see_through=True)
            renderer.set_lines("reflected", reflected)
            original = renderer._draw_scene
            monkeypatch.setattr(renderer, "_draw_scene", lambda viewport, *a, **k: (sizes.append(viewport[2:]),
                                                                                    original(viewport, *a, **k)))
            moving, *_ = draw(target, renderer, orbit)
            still, *_ = draw(target, renderer, orbit)
            background, *_ = draw(target, renderer, orbit, viewport=(0, 0, *SIZE))   # no change: exact
            pictures[draft] = moving, still
            renderer.set_lines("reflected", None)                 # an edit moves it too
            edited, *_ = draw(target, renderer, orbit)
            pictures[draft] += (edited,)
            renderer.set_lines("rays", None)
            bare, *_ = draw(target, renderer, orbit)
    half = (-(-SIZE[0] // module.DRAFT_SCALE), -(-SIZE[1] // module.DRAFT_SCALE))
    assert sizes == [SIZE, SIZE, SIZE, SIZE, SIZE, half, SIZE, SIZE, half, SIZE]
    exact_moving, exact_still, exact_edited = pictures[False]
    draft_moving, draft_still, draft_edited = pictures[True]
    assert np.array_equal(draft_still, exact_still)               # standing still: the exact picture
    diff = np.abs(draft_moving - exact_moving).max(axis=2)
    assert (diff > 4).mean() > 0.01                               # softer: not the exact picture ...
    assert np.abs(draft_moving.mean(axis=(0, 1)) - exact_moving.mean(axis=(0, 1))).max() < 3   # ... but the same one
    ink = [np.abs(p - bare).sum() for p in (exact_moving, draft_moving)]
    assert 0.8 < ink[1] / ink[0] < 1.25                           # the lines as wide and bright, if softer
    assert not np.array_equal(draft_edited, exact_edited)
    assert np.abs(draft_edited.mean(axis=(0, 1)) - exact_edited.mean(axis=(0, 1))).max() < 3


def test_more_lines_still_make_a_coarser_draft(target, monkeypatch):
    """Past COARSE_DRAFT_SEGMENTS the moving frame is drawn at 1/COARSE_DRAFT_SCALE, still
    with every line as wide and bright; standing still, the exact picture again."""
    from viewer.gl import scene_renderer as module

    monkeypatch.setattr(module, "CACHED_SEGMENTS", 100)
    monkeypatch.setattr(module, "COARSE_DRAFT_SEGMENTS", 300)
    rng = np.random.default_rng(5)
    scene, rays, reflected = many_lines_over_the_default_scene(rng, 400)
    orbit = OrbitCamera((0, 0, 0), 1.0, 200.0, 35.0)
    orbit.fit(*scene_extent(scene), aspect=SIZE[0] / SIZE[1])
    sizes = []
    with scene_renderer(target) as renderer:
        renderer.set_scene(scene)
        bare = draw(target, renderer, orbit)[0]
        renderer.set_lines("rays", rays, see_through=True)
        renderer.set_lines("reflected", reflected)
        exact = draw(target, renderer, orbit)[0]
        exact_still = draw(target, renderer, orbit)[0]
        renderer.draft_when_moving = True
        original = renderer._draw_scene
        monkeypatch.setattr(renderer, "_draw_scene", lambda viewport, *a, **k: (sizes.append(viewport[2:]),
                                                                                original(viewport, *a, **k)))
        renderer.set_lines("reflected", reflected)             # the lines changed: a draft
        coarse = draw(target, renderer, orbit)[0]
        still = draw(target, renderer, orbit)[0]
    third = (-(-SIZE[0] // module.COARSE_DRAFT_SCALE), -(-SIZE[1] // module.COARSE_DRAFT_SCALE))
    assert sizes == [third, SIZE]
    assert np.array_equal(still, exact_still)
    ink = [np.abs(p - bare).sum() for p in (exact, coarse)]
    assert 0.75 < ink[1] / ink[0] < 1.3


def test_points_and_release(target):
    with scene_renderer(target) as renderer:
        renderer.set_points("lights", [[0.0, 0.0, 0.0], [1.0, 0.5, 0.0]], (1.0, 0.9, 0.3, 1.0), 14.0)
        renderer.set_lines("frame", LineSet.of([[0, 0, 0]], [[0, 1, 0]], (1, 1, 1, 1), "v"))
        renderer.set_lines("frame", None)                         # removes the layer
        assert "frame" not in renderer.lines
        rgb, rect, view, proj = draw(target, renderer, front_orbit())
        np.testing.assert_array_equal(pixels_at(rgb, [[0.0, 0.0, 0.0], [1.0, 0.5, 0.0]], view, proj, rect),
                                      [(255, 230, 76)] * 2)
        col, row = project([[0.0, 0.0, 0.0]], view, proj, rect)[0][0].astype(int)
        np.testing.assert_array_equal(rgb[row, col + 9], BG)       # round, 14 px across
        renderer.set_scene(one_sphere_scene())
        renderer.set_window_image(np.zeros((4, 4, 3), np.uint8), np.eye(4)[:, :3])
        renderer.set_lines("frame", LineSet.of([[0, 0, 0]], [[0, 1, 0]], (1, 1, 1, 1), "v"), see_through=True)
        owned = list(gl_objects(vars(renderer)))
        assert len(owned) >= 14                                  # programs, corners, mesh, image, 2 layers
    assert all(type(obj.mglo).__name__ == "InvalidObject" for obj in owned)   # all released
    renderer.release()                                            # idempotent


def gl_objects(value):
    """Every moderngl object reachable through dicts and lists (the renderer's own state)."""
    if isinstance(value, (moderngl.Buffer, moderngl.VertexArray, moderngl.Program, moderngl.Texture)):
        yield value
    elif isinstance(value, dict):
        for item in value.values():
            yield from gl_objects(item)
    elif isinstance(value, list):
        for item in value:
            yield from gl_objects(item)
