"""Closed forms: hits on each shape (slides 13-14), Phong by hand (25-26), R and T (18-20)."""

import math

import numpy as np
import pytest

import tracer
from tracer.kernel.shade import reflect, refract

from conftest import AXIS_CAMERA, make_scene

# The centre pixel (1, 1) of AXIS_CAMERA: from the eye (0, 0, -2) straight along +z.
CENTRE = (1, 1)


def centre_hit(obj, **extra):
    scene = make_scene({**AXIS_CAMERA, "object": [obj], **extra})
    return tracer.trace_pixel(scene, *CENTRE).samples[0].hit


@pytest.mark.parametrize("obj, t, point", [
    ({"shape": "sphere", "center": [0, 0, 5], "radius": 1}, 6.0, [0, 0, 4]),
    ({"shape": "plane", "point": [0, 0, 3], "normal": [0, 0, -1]}, 5.0, [0, 0, 3]),
    ({"shape": "box", "min": [-1, -1, 3], "max": [1, 1, 5]}, 5.0, [0, 0, 3]),
    ({"shape": "triangle", "vertices": [[-1, -1, 3], [0, 1, 3], [1, -1, 3]]}, 5.0, [0, 0, 3]),
    ({"shape": "mesh", "vertices": [[-1, -1, 3], [1, -1, 3], [1, 1, 3], [-1, 1, 3]],
      "faces": [[0, 2, 1], [0, 3, 2]]}, 5.0, [0, 0, 3]),
    ({"shape": "sphere", "radius": 1, "transform": {"scale": [1, 1, 0.5], "translate": [0, 0, 5]}}, 6.5, [0, 0, 4.5]),
    ({"shape": "box", "transform": {"matrix": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 2, 6], [0, 0, 0, 1]]}}, 6.0, [0, 0, 4]),
])
def test_head_on_hit_of_every_shape(obj, t, point):
    """Planes and triangles face their given normal / winding ((b − a) × (c − a)):
    these face the eye, so the ray enters them."""
    hit = centre_hit(obj)
    assert hit.t == pytest.approx(t, rel=1e-14)
    np.testing.assert_allclose(hit.point, point, atol=1e-14)
    np.testing.assert_allclose(hit.normal, [0, 0, -1], atol=1e-14)
    assert hit.entering


def test_rotated_flattened_ellipsoid_normal_is_the_inverse_transpose():
    """A unit sphere scaled (1, 0.5, 0.2), rotated and moved: the normal is ∇f (hard case 16)."""
    transform = {"scale": [1, 0.5, 0.2], "rotate": {"axis": [1, 1, 0], "degrees": 35}, "translate": [0.1, 0, 5]}
    camera = {**AXIS_CAMERA["camera"], "window": [-0.1, 0.1, -0.1, 0.1]}
    scene = make_scene({"camera": camera, "image": {"width": 9, "height": 9},
                        "object": [{"shape": "sphere", "radius": 1, "transform": transform}]})
    matrix = scene.objects[0].transform.array
    A = np.linalg.inv(matrix)[:3]
    for i, j in [(4, 4), (0, 8), (8, 1), (2, 5)]:
        hit = tracer.trace_pixel(scene, i, j).samples[0].hit
        q = A @ np.append(hit.point, 1.0)
        assert np.dot(q, q) == pytest.approx(1.0, abs=1e-12)     # on the surface
        gradient = A[:, :3].T @ q                                  # ∇|A p|² / 2
        expected = gradient / np.linalg.norm(gradient)             # outward = facing the eye
        angle = math.atan2(np.linalg.norm(np.cross(hit.normal, expected)), np.dot(hit.normal, expected))
        assert angle < 1e-9


def test_a_plane_seen_from_behind_is_left_not_entered():
    hit = centre_hit({"shape": "plane", "point": [0, 0, 3], "normal": [0, 0, 1]})
    assert not hit.entering
    np.testing.assert_allclose(hit.normal, [0, 0, -1])   # still facing the ray


LIGHT = [3.0, 4.0, 0.0]
MATTE = {"color": [1.0, 0.5, 0.25], "ka": 0.1, "kd": 0.7, "ks": 0.2, "shininess": 32}


def phong_scene(*blockers, blocker_kt=0.0):
    objects = [{"shape": "sphere", "center": [0, 0, 5], "radius": 1, "material": "m"}]
    objects += [{**b, "material": "blocker"} for b in blockers]
    return make_scene({**AXIS_CAMERA, "light": [{"position": LIGHT}],
                       "material": {"m": MATTE, "blocker": {"kt": blocker_kt}}, "object": objects})


def test_a_lit_pixel_by_hand_from_slide_25():
    # P = (0, 0, 4), N = V = (0, 0, -1); L = (3, 4, -4)/√41, so N·L = R·V = 4/√41.
    n_dot_l = 4 / math.sqrt(41)
    od = np.array(MATTE["color"])
    expected = 0.1 * od + 0.7 * od * n_dot_l + 0.2 * n_dot_l ** 32
    tree = tracer.trace_pixel(phong_scene(), *CENTRE)
    np.testing.assert_allclose(tree.color, expected, rtol=1e-13)
    shadow = tree.samples[0].shadow[0]
    assert shadow.transmittance == 1.0 and shadow.blocked_by is None
    assert shadow.n_dot_l == pytest.approx(n_dot_l, rel=1e-14)
    assert shadow.r_dot_v == pytest.approx(n_dot_l, rel=1e-14)


SHADOW_POINT = (np.array([0, 0, 4.0]) + 2.5 * np.array([3, 4, -4]) / math.sqrt(41)).tolist()


def test_a_shadowed_pixel_keeps_only_ambient_slide_26():
    tree = tracer.trace_pixel(phong_scene({"shape": "sphere", "center": SHADOW_POINT, "radius": 0.5}), *CENTRE)
    np.testing.assert_allclose(tree.color, 0.1 * np.array(MATTE["color"]), rtol=1e-14)
    shadow = tree.samples[0].shadow[0]
    assert shadow.transmittance == 0.0 and shadow.blocked_by == 1
    assert shadow.blocked_t == pytest.approx(2.0, rel=1e-7)   # from the offset origin


@pytest.mark.parametrize("blocker, crossings", [
    ({"shape": "sphere", "center": SHADOW_POINT, "radius": 0.5}, 2),
    ({"shape": "plane", "point": [0, 2.6, 0], "normal": [0, 1, 0]}, 1),
])
def test_shadow_transmittance_is_kt_per_surface_crossed(blocker, crossings):
    tree = tracer.trace_pixel(phong_scene(blocker, blocker_kt=0.5), *CENTRE)
    assert tree.samples[0].shadow[0].transmittance == pytest.approx(0.5 ** crossings, rel=1e-15)


def test_no_lights_means_no_shadow_rays_and_opaque_means_no_transmitted_rays(whitted):
    import dataclasses
    dark = dataclasses.replace(whitted.with_settings(width=32, height=24), lights=())
    rays = tracer.render(dark).rays
    assert rays.shadow == 0 and rays.transmitted > 0
    opaque = make_scene({**AXIS_CAMERA, "material": {"m": {"kr": 0.5}},
                         "object": [{"shape": "sphere", "center": [0, 0, 5], "radius": 1, "material": "m"}]})
    assert tracer.render(opaque).rays.transmitted == 0


def test_reflect_is_slide_18():
    s = 1 / math.sqrt(2)
    np.testing.assert_allclose(reflect((s, -s, 0.0), (0.0, 1.0, 0.0)), (s, s, 0.0), atol=1e-16)


def test_refract_follows_snell_and_the_slide_20_formula():
    d = (math.sin(math.radians(30)), -math.cos(math.radians(30)), 0.0)
    t, tir = refract(d, (0.0, 1.0, 0.0), 1 / 1.5)
    assert not tir
    np.testing.assert_allclose(t, (1 / 3, -math.sqrt(8 / 9), 0.0), atol=1e-15)   # sin θt = sin 30° / 1.5
    assert abs(math.hypot(*t) - 1) < 1e-15


def test_total_internal_reflection_past_the_critical_angle():
    critical = math.asin(1 / 1.5)
    for angle in (critical + 1e-6, math.radians(60), math.radians(89.9)):
        _, tir = refract((math.sin(angle), -math.cos(angle), 0.0), (0.0, 1.0, 0.0), 1.5)
        assert tir
    t, tir = refract((math.sin(critical - 1e-6), -math.cos(critical - 1e-6), 0.0), (0.0, 1.0, 0.0), 1.5)
    assert not tir and abs(math.hypot(*t) - 1) < 1e-12


def test_eta_one_passes_straight_through_even_at_grazing_angles():
    for angle in (0.0, 1.0, 1.5707963):
        d = (math.sin(angle), -math.cos(angle), 0.0)
        t, tir = refract(d, (0.0, 1.0, 0.0), 1.0)
        assert not tir and t == d
