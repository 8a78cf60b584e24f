"""The VCS of slides 2-12: u, v, n, M, the WCS<->VCS conversions, pixels and primary rays."""

import numpy as np
import pytest

import tracer
from tracer.camera import Camera, CameraError, angles_to_vpn

from conftest import AXIS_CAMERA, make_scene


def test_default_frame_is_left_handed_with_u_to_the_right():
    cam = Camera()
    np.testing.assert_allclose(cam.n, [0, 0, 1])
    np.testing.assert_allclose(cam.v, [0, 1, 0])
    # u = n x v = (0,0,1) x (0,1,0) = (-1, 0, 0): world +x appears on the image's left.
    np.testing.assert_allclose(cam.u, [-1, 0, 0])
    assert np.linalg.det(cam.M) == pytest.approx(-1.0)


@pytest.mark.parametrize("phi, theta, up", [(90, 0, (0, 0, 1)), (45, 30, (0, 0, 1)), (120, 200, (0, 1, 0))])
def test_basis_from_angles_is_orthonormal_and_follows_slide_3_and_4(phi, theta, up):
    n = np.array(angles_to_vpn(phi, theta))
    p, t = np.radians(phi), np.radians(theta)
    np.testing.assert_allclose(n, [np.sin(p) * np.cos(t), np.sin(p) * np.sin(t), np.cos(p)], atol=1e-15)
    cam = Camera(vpn=tuple(n), up=up)
    up_prime = np.array(up) - np.dot(up, n) * n
    np.testing.assert_allclose(cam.v, up_prime / np.linalg.norm(up_prime), atol=1e-15)
    np.testing.assert_allclose(cam.u, np.cross(cam.n, cam.v), atol=1e-15)
    np.testing.assert_allclose(cam.M @ cam.M.T, np.eye(3), atol=1e-14)


def test_phi_90_theta_0_with_z_up_gives_the_closed_form_frame():
    cam = Camera(vpn=angles_to_vpn(90, 0), up=(0, 0, 1))
    np.testing.assert_allclose(cam.n, [1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(cam.v, [0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(cam.u, [0, -1, 0], atol=1e-15)


def test_to_vcs_and_to_wcs_are_inverse_and_match_slide_8():
    cam = Camera(vrp=(1, 2, 3), vpn=(1, 1, 1), up=(0, 1, 0))
    p = np.array([[4.0, -1.0, 2.5], [0.0, 0.0, 0.0]])
    abc = cam.to_vcs(p)
    np.testing.assert_allclose(abc[0], [(p[0] - cam.vrp) @ cam.u, (p[0] - cam.vrp) @ cam.v, (p[0] - cam.vrp) @ cam.n])
    np.testing.assert_allclose(cam.to_wcs(abc), p, atol=1e-14)
    np.testing.assert_allclose(cam.eye_world, np.array(cam.eye) @ cam.M + cam.vrp)


def test_pixel_points_run_from_top_left_to_bottom_right():
    cam = Camera(window=(-2, 2, -1, 1))
    np.testing.assert_allclose(cam.pixel_point(0, 0, 5, 3), [-2, 1, 0])
    np.testing.assert_allclose(cam.pixel_point(4, 2, 5, 3), [2, -1, 0])
    np.testing.assert_allclose(cam.pixel_point(2, 1, 5, 3), [0, 0, 0])
    assert cam.pixel_step(5, 3) == (1.0, 1.0)


def test_primary_ray_of_the_tree_is_slide_12s_direction(whitted):
    cam, (w, h) = whitted.camera, (whitted.image.width, whitted.image.height)
    for i, j in [(0, 0), (w - 1, h - 1), (123, 45)]:
        root = tracer.trace_pixel(whitted, i, j).samples[0]
        d = cam.primary_direction(i, j, w, h)
        np.testing.assert_allclose(root.direction, d / np.linalg.norm(d), atol=1e-15)
        np.testing.assert_allclose(root.origin, cam.eye_world, atol=1e-15)


@pytest.mark.parametrize("up", [(0, 0, 1), (0, 0, -3), (1e-9, 0, 1)])
def test_up_parallel_to_n_is_refused_with_both_vectors_named(up):
    with pytest.raises(CameraError, match=r"up .* parallel .* n = \[0\.0, 0\.0, 1\.0\]"):
        Camera(vpn=(0, 0, 1), up=up)


def test_non_unit_vpn_and_up_give_the_same_image():
    base = {**AXIS_CAMERA, "image": {"width": 24, "height": 18},
            "light": [{"position": [2, 3, -1]}],
            "object": [{"shape": "sphere", "center": [0.3, 0, 4], "radius": 1}]}
    a = tracer.render(make_scene(base)).image
    stretched = {**base, "camera": {**base["camera"], "vpn": [0, 0, 2], "up": [0, 7, 0]}}
    b = tracer.render(make_scene(stretched)).image
    np.testing.assert_array_equal(a, b)
