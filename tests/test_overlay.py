"""What the 3D pane draws, as data: the lecture's frame and a pixel's ray tree."""

import numpy as np
import pytest

import tracer
from viewer.lines import DASHED, DOTTED, SOLID, LineSet
from viewer.overlay import frame_lines, numbered, pixel_grid, tree_lines
from viewer.style import AXIS_COLOURS, RAY_COLOURS


def distance_to_segment(p, a, b):
    t = np.clip(np.dot(p - a, b - a) / np.dot(b - a, b - a), 0, 1)
    return np.linalg.norm(a + t * (b - a) - p)


def test_frame_has_both_coordinate_systems_the_window_and_the_eye(whitted):
    lines, labels = frame_lines(whitted, extent=10.0)
    kinds = lines.kinds
    for kind in ("wcs-x", "wcs-y", "wcs-z", "vcs-u", "vcs-v", "vcs-n"):
        assert kinds.count(kind) == 1
    cam = whitted.camera
    u = lines.select([k == "vcs-u" for k in kinds])
    np.testing.assert_allclose(u.starts[0], cam.vrp)
    direction = (u.ends[0] - u.starts[0]) / np.linalg.norm(u.ends[0] - u.starts[0])
    np.testing.assert_allclose(direction, cam.u, atol=1e-12)
    np.testing.assert_allclose(u.colors[0], AXIS_COLOURS[0])
    assert u.dash[0] == DASHED and lines.select([k == "wcs-x" for k in kinds]).dash[0] == SOLID
    window = lines.select([k == "window" for k in kinds])
    assert len(window) == 4
    np.testing.assert_allclose(cam.to_vcs(window.starts)[:, 2], 0, atol=1e-12)     # on the view plane
    np.testing.assert_allclose(sorted(cam.to_vcs(window.starts)[:, 0]), [-2.4, -2.4, 2.4, 2.4], atol=1e-12)
    frustum = lines.select([k == "frustum" for k in kinds])
    assert len(frustum) == 8
    np.testing.assert_allclose(frustum.starts[:4], np.repeat(cam.eye_world[None], 4, 0))
    assert {label.text for label in labels} >= {"X", "Y", "Z", "u", "v", "n", "VRP", "eye", "window"}
    assert "pixel-grid" not in kinds                       # 320x240 is too fine to draw


def test_pixel_grid_borders_every_pixel_cell():
    scene = tracer.parse_scene({"camera": {"window": [-2, 2, -1, 1]}, "image": {"width": 5, "height": 3}})
    grid = pixel_grid(scene)
    assert len(grid) == (5 + 1) + (3 + 1)
    abc = scene.camera.to_vcs(grid.starts)
    # Δu = 1, Δv = 1: vertical borders at u = -2.5 .. 2.5, horizontal at v = -1.5 .. 1.5.
    np.testing.assert_allclose(np.unique(np.round(abc[:6, 0], 12)), [-2.5, -1.5, -0.5, 0.5, 1.5, 2.5])
    np.testing.assert_allclose(np.unique(np.round(abc[6:, 1], 12)), [-1.5, -0.5, 0.5, 1.5])
    assert "pixel-grid" in frame_lines(scene, 5.0)[0].kinds


def test_tree_lines_draw_every_ray_shadow_and_normal(whitted):
    tree = tracer.trace_pixel(whitted, 100, 150)
    rays = numbered(tree)
    lines = tree_lines(tree, whitted, extent=10.0)
    hits = [r for r in rays if r.hit]
    shadows = [s for r in hits for s in r.shadow]
    blocked = [s for s in shadows if s.blocked_t is not None]
    assert lines.kinds.count("normal") == len(hits)
    assert lines.kinds.count("shadow") == len(shadows) and lines.kinds.count("shadow-blocked") == len(blocked) > 0
    for kind in ("primary", "reflected", "transmitted"):
        assert lines.kinds.count(kind) == sum(r.kind == kind for r in rays)
        segs = lines.select([k == kind for k in lines.kinds])
        np.testing.assert_allclose(segs.colors, np.repeat([RAY_COLOURS["dark"][kind]], len(segs), 0))
    assert set(lines.dash[[k == "shadow" for k in lines.kinds]]) == {DOTTED}
    # Segments end at the hit points; a blocked shadow ray turns dark exactly at its blocker.
    for k, ray in enumerate(rays):
        seg = lines.select([t == k and kind == ray.kind for t, kind in zip(lines.tags, lines.kinds)])
        np.testing.assert_allclose(seg.starts[0], ray.origin)
        if ray.hit:
            np.testing.assert_allclose(seg.ends[0], ray.hit.point)
    dark = lines.select([k == "shadow-blocked" for k in lines.kinds])
    lit = lines.select([k == "shadow" for k in lines.kinds])
    assert all(any(np.allclose(d, e) for e in lit.ends) for d in dark.starts)


@pytest.mark.parametrize("i, j", [(0, 0), (100, 150), (319, 239)])
def test_the_primary_ray_passes_through_its_pixel_on_the_window(whitted, i, j):
    """Even where it hits a ball in front of the window (the VRP is the scene's centre),
    its dotted continuation reaches the pixel point (u_i, v_j, 0) on the window."""
    tree = tracer.trace_pixel(whitted, i, j)
    lines = tree_lines(tree, whitted, 10.0)
    primary = lines.select([k in ("primary", "primary-to-window") for k in lines.kinds])
    cam = whitted.camera
    pixel = cam.to_wcs(cam.pixel_point(i, j, whitted.image.width, whitted.image.height))
    assert min(distance_to_segment(pixel, a, b) for a, b in zip(primary.starts, primary.ends)) < 1e-12


def test_show_hide_prune_and_highlight(whitted):
    tree = tracer.trace_pixel(whitted, 100, 150)
    only_primary = tree_lines(tree, whitted, 10.0, show=frozenset({"primary"}))
    assert set(only_primary.kinds) <= {"primary", "primary-to-window"} and "primary" in only_primary.kinds
    pruned = tree_lines(tree, whitted, 10.0, min_weight=0.05)
    kept = {t for t in pruned.tags}
    rays = numbered(tree)
    assert all(rays[t].weight >= 0.05 for t in kept) and len(kept) < len(rays)
    lit = tree_lines(tree, whitted, 10.0, highlight=1)
    assert set(lit.width[[t == 1 for t in lit.tags]]) == {4.0}


def test_ten_thousand_segments_join_into_flat_arrays():
    parts = [LineSet.of(np.zeros((100, 3)), np.ones((100, 3)), (1, 0, 0, 1), "primary") for _ in range(100)]
    joined = LineSet.join(parts)
    assert len(joined) == 10_000 and joined.starts.shape == (10_000, 3) and joined.colors.shape == (10_000, 4)


def test_a_ray_that_hits_a_mesh_outlines_the_triangle_it_hit():
    from conftest import make_scene

    vertices = [[-1, -1, 3], [1, -1, 3], [1, 1, 3], [-1, 1, 3]]
    faces = [[0, 1, 2], [0, 2, 3]]
    scene = make_scene({"camera": {"vpn": [0, 0, 1], "window": [-0.3, 0.3, -0.3, 0.3]},
                        "image": {"width": 5, "height": 5},
                        "object": [{"shape": "mesh", "vertices": vertices, "faces": faces,
                                    "transform": {"translate": [0.1, 0, 0]}}]})
    for pixel in ((0, 4), (4, 0)):
        tree = tracer.trace_pixel(scene, *pixel)
        lines = tree_lines(tree, scene, 1.0)
        outline = lines.select(np.array([k == "hit-triangle" for k in lines.kinds]))
        corners = np.array(vertices, float)[faces[tree.samples[0].hit.triangle]] + [0.1, 0, 0]
        assert sorted(map(tuple, outline.starts.round(9))) == sorted(map(tuple, corners)), pixel
