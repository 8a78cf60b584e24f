"""The 3D pane's data, without GL: object meshes in world space and the observer camera.

Closed forms: mesh vertices lie on the traced surface (an ellipsoid after a
scale), normals are n' = (M⁻¹)ᵀ n and point outwards, a plane's square has side
2·extent; the orbit target projects to the viewport centre, and the view from
the lecture's eye maps the view axis to the centre and the window onto the viewport.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tracer.camera import Camera
from tracer.scene import SceneObject, Transform
from tracer.shapes.box import Box
from tracer.shapes.mesh import Mesh
from tracer.shapes.plane import Plane
from tracer.shapes.sphere import Sphere
from tracer.shapes.triangle import Triangle
from viewer.geometry import object_mesh, scene_extent
from viewer.orbit import (OrbitCamera, fov_for_window, project, view_from_eye, window_aspect,
                          window_frustum)

VIEWPORT = (10.0, 20.0, 400.0, 300.0)          # top-left x, y, w, h


def transform(scale=(1, 1, 1), degrees=0.0, axis=(0, 0, 1), translate=(0, 0, 0)) -> Transform:
    """T · R · S, as the loader builds it."""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    t = np.radians(degrees)
    cross = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    m = np.eye(4)
    m[:3, :3] = (np.cos(t) * np.eye(3) + np.sin(t) * cross + (1 - np.cos(t)) * np.outer(k, k)) @ np.diag(scale)
    m[:3, 3] = translate
    return Transform(tuple(tuple(float(x) for x in row) for row in m))


def assert_outward_winding(positions, normals, indices):
    """Every triangle's (b − a) × (c − a) agrees with its vertex normals: CCW from outside."""
    a, b, c = (positions[indices[:, k]].astype(float) for k in range(3))
    face = np.cross(b - a, c - a)
    assert np.all(np.einsum("ij,ij->i", face, normals[indices[:, 0]]) > 0)


def test_sphere_mesh_lies_on_the_sphere_with_unit_outward_normals():
    positions, normals, indices = object_mesh(SceneObject(Sphere((1.0, 2.0, -3.0), 1.5)), 10.0, (0, 0, 0))
    assert positions.dtype == normals.dtype == np.float32 and indices.dtype == np.uint32
    offset = positions - np.array([1.0, 2.0, -3.0])
    np.testing.assert_allclose(np.linalg.norm(offset, axis=1), 1.5, atol=1e-5)
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-6)
    np.testing.assert_allclose(normals, offset / 1.5, atol=1e-5)
    assert_outward_winding(positions, normals, indices)
    assert indices.max() < len(positions)


@pytest.mark.parametrize("scale", [(2.0, 1.0, 0.5), (-1.0, 1.0, 1.0)], ids=["ellipsoid", "mirrored"])
def test_transformed_sphere_is_the_traced_ellipsoid(scale):
    tr = transform(scale, 30.0, (1, 1, 0), (0.5, -1.0, 2.0))
    positions, normals, indices = object_mesh(SceneObject(Sphere((0.2, 0.0, 0.0), 1.0), transform=tr), 1.0, (0, 0, 0))
    m = tr.array
    q = (positions.astype(float) - m[:3, 3]) @ np.linalg.inv(m[:3, :3]).T    # back to object space
    np.testing.assert_allclose(np.linalg.norm(q - [0.2, 0, 0], axis=1), 1.0, atol=1e-5)
    gradient = (q - [0.2, 0, 0]) @ np.linalg.inv(m[:3, :3])                    # (M⁻¹)ᵀ n, as rows
    gradient /= np.linalg.norm(gradient, axis=1, keepdims=True)
    np.testing.assert_allclose(normals, gradient, atol=1e-5)
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-6)
    centre = m[:3, :3] @ [0.2, 0, 0] + m[:3, 3]
    assert np.all(np.einsum("ij,ij->i", normals, positions - centre) > 0)     # outward
    assert_outward_winding(positions, normals, indices)                       # det < 0 re-wound


def test_box_has_24_vertices_and_flat_outward_normals():
    positions, normals, indices = object_mesh(SceneObject(Box((-1.0, 0.0, 2.0), (3.0, 1.0, 5.0))), 1.0, (0, 0, 0))
    assert positions.shape == (24, 3) and indices.shape == (12, 3)
    assert sorted(map(tuple, np.unique(normals, axis=0).tolist())) == sorted(
        [tuple(s * e) for e in np.eye(3) for s in (-1.0, 1.0)])
    centre = np.array([1.0, 0.5, 3.5])
    assert np.all(np.einsum("ij,ij->i", normals, positions - centre) > 0)
    assert_outward_winding(positions, normals, indices)
    np.testing.assert_array_equal(positions.min(axis=0), [-1, 0, 2])
    np.testing.assert_array_equal(positions.max(axis=0), [3, 1, 5])


def test_plane_is_a_square_of_side_twice_extent_around_the_projected_centre():
    n = np.array([0.0, 1.0, 1.0]) / np.sqrt(2.0)
    plane = SceneObject(Plane((0.0, 1.0, 0.0), tuple(n)))
    positions, normals, indices = object_mesh(plane, 3.0, (2.0, 5.0, 1.0))
    p = positions.astype(float)
    assert p.shape == (4, 3) and indices.shape == (2, 3)
    np.testing.assert_allclose((p - [0, 1, 0]) @ n, 0.0, atol=1e-6)           # on the plane
    sides = np.linalg.norm(p - np.roll(p, -1, axis=0), axis=1)
    np.testing.assert_allclose(sides, 6.0, atol=1e-5)
    np.testing.assert_allclose(np.linalg.norm(p[0] - p[2]), 6.0 * np.sqrt(2), atol=1e-5)
    c = np.array([2.0, 5.0, 1.0])
    np.testing.assert_allclose(p.mean(axis=0), c - np.dot(c - [0, 1, 0], n) * n, atol=1e-5)
    np.testing.assert_allclose(normals, np.tile(n, (4, 1)), atol=1e-6)
    assert_outward_winding(positions, normals, indices)


def test_transformed_plane_moves_with_its_transform():
    plane = SceneObject(Plane((0.0, 0.0, 0.0), (0.0, 1.0, 0.0)), transform=transform(degrees=90.0, translate=(0, 0, 4)))
    positions, normals, _ = object_mesh(plane, 1.0, (0.0, 0.0, 0.0))
    np.testing.assert_allclose(normals, np.tile([-1.0, 0.0, 0.0], (4, 1)), atol=1e-6)   # y → −x
    np.testing.assert_allclose(positions[:, 0], 0.0, atol=1e-6)
    np.testing.assert_allclose(positions.mean(axis=0), [0.0, 0.0, 0.0], atol=1e-6)   # foot of the centre


def test_triangle_and_mesh_normals():
    tri = SceneObject(Triangle(((0.0, 0.0, 0.0), (2.0, 0.0, 0.0), (0.0, 2.0, 0.0))))
    positions, normals, indices = object_mesh(tri, 1.0, (0, 0, 0))
    np.testing.assert_allclose(normals, np.tile([0.0, 0.0, 1.0], (3, 1)))
    assert indices.tolist() == [[0, 1, 2]]
    tetra = Mesh(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float),
                 np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]))
    flat = object_mesh(SceneObject(tetra), 1.0, (0, 0, 0))
    assert flat[0].shape == (12, 3)
    assert_outward_winding(*flat)
    smooth = Mesh(tetra.vertices, tetra.faces, smooth=True)
    positions, normals, _ = object_mesh(SceneObject(smooth), 1.0, (0, 0, 0))
    assert positions.shape == (4, 3)
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-6)
    assert np.all(np.einsum("ij,ij->i", normals, positions - positions.mean(axis=0)) > 0)  # outward
    np.testing.assert_allclose(normals[0], -np.ones(3) / np.sqrt(3), atol=1e-6)  # 3 equal faces


def test_scene_extent_bounds_objects_lights_and_camera(whitted):
    center, radius = scene_extent(whitted)
    points = [light.position for light in whitted.lights] + [whitted.camera.eye_world, whitted.camera.vrp]
    points += list(whitted.camera.window_corners_world())
    for obj in whitted.objects:
        points += list(object_mesh(obj, 1.0, center)[0])
    assert np.all(np.linalg.norm(np.asarray(points, float) - center, axis=1) <= radius + 1e-6)
    plane_only = dataclasses.replace(whitted, objects=(SceneObject(Plane()),))
    assert scene_extent(plane_only)[1] < radius                   # an infinite plane adds nothing


@pytest.mark.parametrize("yaw, pitch", [(0, 0), (150, 25), (-70, -60), (200, 89)])
def test_orbit_target_projects_to_the_viewport_centre(yaw, pitch):
    orbit = OrbitCamera((1.0, -2.0, 3.0), 7.0, yaw, pitch)
    view, proj = orbit.view_matrix(), orbit.projection_matrix(VIEWPORT[2] / VIEWPORT[3])
    assert view.dtype == proj.dtype == np.float32 and view.shape == proj.shape == (4, 4)
    screen, depth, visible = project([orbit.target], view, proj, VIEWPORT)
    np.testing.assert_allclose(screen[0], [210.0, 170.0], atol=1e-3)
    assert visible[0] and 0.0 < depth[0] < 1.0
    np.testing.assert_allclose(np.linalg.norm(orbit.eye_position() - orbit.target), 7.0)
    behind = orbit.eye_position() + (orbit.eye_position() - orbit.target)
    assert not project([behind], view, proj, VIEWPORT)[2][0]


def test_orbit_up_is_screen_up_and_pan_follows_the_mouse():
    orbit = OrbitCamera((0.0, 0.0, 0.0), 5.0, 30.0, 20.0)
    view, proj = orbit.view_matrix(), orbit.projection_matrix(4 / 3)
    screen, _, _ = project([[0.0, 0.0, 0.0], [0.0, 0.5, 0.0]], view, proj, VIEWPORT)
    assert screen[1, 1] < screen[0, 1]                            # world +y is up on screen (y down)
    old_target = orbit.target.copy()
    orbit.pan(12.0, -7.0, viewport_height=VIEWPORT[3])
    screen, _, _ = project([old_target], orbit.view_matrix(), proj, VIEWPORT)
    np.testing.assert_allclose(screen[0], [210.0 + 12.0, 170.0 - 7.0], atol=1e-3)
    orbit.zoom(2)
    assert orbit.distance == pytest.approx(5.0 * 0.81)
    orbit.rotate(0.0, 1e6)
    assert orbit.pitch == pytest.approx(89.0)


def test_fit_keeps_the_bounding_sphere_in_view():
    orbit = OrbitCamera((0, 0, 0), 1.0, 40.0, 30.0)
    orbit.fit((1.0, 2.0, 3.0), 2.0, aspect=0.5)
    view, proj = orbit.view_matrix(), orbit.projection_matrix(0.5)
    rows = view[:3, :3].astype(float)
    extremes = np.array([1.0, 2.0, 3.0]) + 2.0 * np.vstack([rows[0], -rows[0], rows[1], -rows[1]])
    assert project(extremes, view, proj, (0, 0, 200, 400))[2].all()


def test_fov_for_window_closed_form():
    assert fov_for_window((-1.0, 1.0, -1.0, 1.0), -1.0) == pytest.approx(90.0)
    assert fov_for_window((-2.4, 2.4, -1.8, 1.8), -7.0) == pytest.approx(2 * np.degrees(np.arctan(1.8 / 7.0)))
    assert window_aspect((-2.4, 2.4, -1.8, 1.8)) == pytest.approx(4 / 3)


def test_look_from_the_eye_lines_up_with_the_lecture_camera(whitted):
    cam = whitted.camera
    orbit = view_from_eye(cam)
    np.testing.assert_allclose(orbit.eye_position(), cam.eye_world, atol=1e-9)
    view, proj = orbit.view_matrix(), orbit.projection_matrix(window_aspect(cam.window))
    axis_point = cam.eye_world + 5.0 * cam.n                     # on the view axis
    screen, _, visible = project([axis_point], view, proj, (0, 0, 320, 240))
    np.testing.assert_allclose(screen[0], [160.0, 120.0], atol=1e-3)
    # The window fills the viewport: (wl, wt) top-left, (wr, wb) bottom-right, as pixel (0, 0) is.
    screen, _, visible = project(cam.window_corners_world(), view, proj, (0, 0, 320, 240))
    np.testing.assert_allclose(screen, [[0, 240], [320, 240], [320, 0], [0, 0]], atol=1e-3)
    # A primary ray's direction lands on its pixel (slide 12).
    i, j = 50, 30
    point = cam.eye_world + cam.primary_direction(i, j, 320, 240)
    screen, _, _ = project([point], view, proj, (0, 0, 320, 240))
    du, dv = cam.pixel_step(320, 240)
    np.testing.assert_allclose(screen[0], [i * du / 4.8 * 320, j * dv / 3.6 * 240], atol=1e-3)


def test_window_frustum_for_an_off_axis_eye():
    cam = Camera(vrp=(0, 0, 0), vpn=(0.3, 0.1, 1.0), up=(0, 1, 0), window=(-1.0, 3.0, -0.5, 2.5), eye=(0.4, -0.2, -3.0))
    orbit = view_from_eye(cam)
    view, proj = orbit.view_matrix(), window_frustum(cam, 0.1, 100.0)
    screen, _, _ = project(cam.window_corners_world(), view, proj, (0, 0, 400, 300))
    np.testing.assert_allclose(screen, [[0, 300], [400, 300], [400, 0], [0, 0]], atol=1e-2)

