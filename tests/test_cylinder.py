"""The capped cylinder, the shape added through the shape interface: closed-form hits and
normals, the surface of every hit, no re-hit of a spawned ray, a transform equal to the
same cylinder written directly, robustness at far scales, and the loader's checks."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import tracer
from tracer.kernel.dispatch import crossings, first_hit, surface
from tracer.kernel.shade import offset_size, spawn
from tracer.pack import pack
from tracer.shapes import cylinder
from tracer.writer import scene_to_dict

from conftest import make_scene

SEEDED = settings(derandomize=True, deadline=None, max_examples=200,
                  suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
UPRIGHT = {"shape": "cylinder", "base": [0.0, 0.0, 0.0], "top": [0.0, 2.0, 0.0], "radius": 1.0}


def packed(obj=UPRIGHT, material=None):
    data = {"object": [obj]}
    if material:
        data["material"] = {"m": material}
        data["object"] = [{**obj, "material": "m"}]
    return pack(make_scene(data))


def hit(P, o, d):
    t, part = first_hit(P, 0, tuple(map(float, o)), tuple(map(float, d)), math.inf)
    if not math.isfinite(t):
        return None
    p, n = surface(P, 0, part, tuple(map(float, o)), tuple(map(float, d)), t)
    return t, part, np.array(p), np.array(n)


def test_closed_form_side_caps_and_from_inside():
    P = packed()
    t, part, p, n = hit(P, (0, 1, -5), (0, 0, 1))                # the side, head on
    assert (t, part) == (4.0, cylinder.SIDE) and np.allclose(p, (0, 1, -1)) and np.allclose(n, (0, 0, -1))
    t, part, p, n = hit(P, (0.5, 10, 0), (0, -1, 0))             # down onto the top disc
    assert (t, part) == (8.0, cylinder.TOP_CAP) and np.allclose(n, (0, 1, 0))
    t, part, p, n = hit(P, (0.5, -3, 0), (0, 1, 0))              # up onto the base disc
    assert (t, part) == (3.0, cylinder.BASE_CAP) and np.allclose(n, (0, -1, 0))
    t, part, p, n = hit(P, (0, 1, 0), (1, 0, 0))                 # from inside: the exit, normal outwards
    assert (t, part) == (1.0, cylinder.SIDE) and np.allclose(n, (1, 0, 0))
    assert hit(P, (0, 3, -5), (0, 0, 1)) is None                 # passes over the top
    assert hit(P, (1.5, 1, -5), (0, 0, 1)) is None               # passes beside it
    assert hit(P, (0.5, 3, 0), (0, 1, 0)) is None                # parallel to the axis, going away


def test_a_shadow_ray_through_glass_counts_both_walls():
    P = packed(material={"kt": 0.5})
    assert crossings(P, 0, (0.0, 1.0, -5.0), (0.0, 0.0, 1.0), 10.0) == (2, 4.0)
    scene = make_scene({"material": {"glass": {"kt": 0.5}},
                        "light": [{"position": [0, 1, 5]}],
                        "object": [{**UPRIGHT, "material": "glass"},
                                   {"shape": "plane", "point": [0, 0, -3], "normal": [0, 0, 1]}],
                        "camera": {"vrp": [0, 1, 0], "vpn": [0, 0, 1], "eye": [0, 0, -2]}})
    tree = tracer.trace_pixel(scene.with_settings(max_depth=2, width=3, height=3), 1, 1)
    primary = tree.samples[0]
    assert primary.hit.object == 0 and primary.hit.entering      # the eye ray meets the glass first
    inside = next(c for c in primary.children if c.kind == "transmitted")
    assert inside.hit.object == 0 and not inside.hit.entering    # ... and leaves through the far wall
    assert inside.hit.point[2] == pytest.approx(1.0)


@st.composite
def rays(draw):
    """A random cylinder (any axis), and a random ray aimed near it."""
    f = st.floats(-3.0, 3.0, allow_nan=False)
    base = np.array(draw(st.tuples(f, f, f)))
    axis = np.array(draw(st.tuples(f, f, f)))
    if np.linalg.norm(axis) < 0.2:
        axis = np.array([0.0, 1.0, 0.0])
    radius = draw(st.floats(0.1, 2.0))
    target = base + draw(st.floats(-0.2, 1.2)) * axis + np.array(draw(st.tuples(f, f, f))) * radius / 3
    direction = np.array(draw(st.tuples(f, f, f)))
    if np.linalg.norm(direction) < 0.1:
        direction = np.array([0.3, -0.2, 1.0])
    direction /= np.linalg.norm(direction)
    return ({"shape": "cylinder", "base": base.tolist(), "top": (base + axis).tolist(), "radius": radius},
            target - 8.0 * direction, direction)


def inside(obj, q):
    base, top = np.array(obj["base"]), np.array(obj["top"])
    a = (top - base) / np.linalg.norm(top - base)
    s = (q - base) @ a
    return 0 <= s <= np.linalg.norm(top - base) and np.linalg.norm(q - base - s * a) <= obj["radius"]


@SEEDED
@given(rays())
def test_every_hit_lies_on_the_surface_first_and_every_miss_misses(case):
    obj, o, d = case
    P = packed(obj)
    result = hit(P, o, d)
    ts = np.linspace(0.0, 16.0, 801)
    inside_at = [inside(obj, o + t * d) for t in ts]
    if result is None:
        assert not any(inside_at[1:])                            # a sampled point inside: a missed hit
        return
    t, part, p, n = result
    base, top = np.array(obj["base"]), np.array(obj["top"])
    h = np.linalg.norm(top - base)
    a = (top - base) / h
    s = (p - base) @ a
    radial = np.linalg.norm(p - base - s * a)
    scale = 1 + np.abs(p).max()
    if part == cylinder.SIDE:
        assert abs(radial - obj["radius"]) < 1e-12 * scale and -1e-12 <= s <= h + 1e-12
        assert abs(n @ a) < 1e-12
    else:
        assert abs(s - (0.0 if part == cylinder.BASE_CAP else h)) < 1e-12 * scale and radial <= obj["radius"] * (1 + 1e-12)
        assert np.allclose(n, -a if part == cylinder.BASE_CAP else a, atol=1e-12)
    assert abs(np.linalg.norm(n) - 1) < 1e-12
    assert not any(inside_at[k] for k in range(1, len(ts)) if ts[k] < t - 1e-9)   # nothing nearer


@SEEDED
@given(rays(), st.integers(-8, 16))
def test_a_spawned_ray_never_meets_the_cylinder_it_leaves(case, k):
    """At scale 2^k, through first_hit with nothing skipped: a reflected ray leaving the
    surface outwards meets nothing; an inward one meets the far wall, not t ≈ 0.

    Left out: grazing hits (d·N = 0: the "reflection" is the ray itself, along the
    surface) and hits on the rim where the side meets a cap (no one normal there)."""
    obj, o, d = case
    s = 2.0 ** k
    obj = {**obj, "base": (np.array(obj["base"]) * s).tolist(), "top": (np.array(obj["top"]) * s).tolist(),
           "radius": obj["radius"] * s}
    P = packed(obj)
    result = hit(P, o * s, d)
    if result is None:
        return
    t, part, p, n = result
    base, top = np.array(obj["base"]), np.array(obj["top"])
    a = (top - base) / np.linalg.norm(top - base)
    along = (p - base) @ a
    radial = np.linalg.norm(p - base - along * a)
    assume(abs(d @ n) > 1e-6)
    if part == cylinder.SIDE:
        assume(min(along, np.linalg.norm(top - base) - along) > 1e-6 * s)
    else:
        assume(radial < obj["radius"] * (1 - 1e-6))
    eps = offset_size(P, tuple(p), tuple(o * s), t)
    out = tuple(d - 2 * (d @ n) * n)                             # the mirror direction: outwards
    start = spawn(tuple(p), tuple(n), out, eps)
    assert not math.isfinite(first_hit(P, 0, start, out, math.inf)[0])
    into = tuple(-n)
    start = spawn(tuple(p), tuple(n), into, eps)
    t_in = first_hit(P, 0, start, into, math.inf)[0]
    assert math.isfinite(t_in) and t_in > 1e-6 * obj["radius"]


def test_a_transformed_unit_cylinder_equals_the_same_cylinder_written_directly():
    """Scale 1.5 (uniform), rotate 40° about z, translate: the same solid as base/top/radius."""
    camera = {"vrp": [0, 1, 4], "vpn": [0, 0, 1], "eye": [0, 0, -4], "window": [-2, 2, -1.5, 1.5]}
    common = {"camera": camera, "image": {"width": 48, "height": 36}, "light": [{"position": [4, 6, -3]}]}
    rotate = {"axis": [0, 0, 1], "degrees": 40}
    moved = make_scene({**common, "object": [{"shape": "cylinder", "base": [0, 0, 0], "top": [0, 1, 0], "radius": 0.5,
                                              "transform": {"scale": 1.5, "rotate": rotate, "translate": [0.2, 0.1, 4]}}]})
    angle = math.radians(40)
    axis = np.array([-math.sin(angle), math.cos(angle), 0.0]) * 1.5
    direct = make_scene({**common, "object": [{"shape": "cylinder", "base": [0.2, 0.1, 4],
                                               "top": (np.array([0.2, 0.1, 4]) + axis).tolist(), "radius": 0.75}]})
    a, b = tracer.render(moved).image, tracer.render(direct).image
    assert (a.sum(-1) > 0).mean() > 0.1                          # it is in the picture
    assert np.abs(a - b).max() < 1e-9


@pytest.mark.parametrize("scale, shift", [(1e-3, 0.0), (1e5, 0.0), (1.0, 1e5)])
def test_no_acne_at_any_scale_or_distance(scale, shift):
    """A lit cylinder standing on a plane: the picture does not change with the scene's scale
    or its distance from the origin (no self-shadowing speckles, no light leaks)."""
    def scene(s, x):
        def p(v):
            return (np.array(v, float) * s + x).tolist()
        return make_scene({
            "camera": {"vrp": p([0, 1, 0]), "vpn": [0.3, -0.3, 1], "eye": [0, 0, -3 * s],
                       "window": [-2 * s, 2 * s, -1.5 * s, 1.5 * s]},
            "image": {"width": 64, "height": 48},
            "light": [{"position": p([3, 5, -4])}],
            "object": [{"shape": "cylinder", "base": p([0, 0, 1]), "top": p([0.3, 2, 1.5]), "radius": 0.8 * s},
                       {"shape": "plane", "point": p([0, 0, 0]), "normal": [0, 1, 0]}]})
    reference = tracer.render(scene(1.0, 0.0)).image
    image = tracer.render(scene(scale, shift)).image
    assert np.quantile(np.abs(image - reference), 0.99) < 1e-6


def test_the_loader_checks_the_cylinder_and_a_session_keeps_it():
    with pytest.raises(tracer.SceneError, match=r"object 0 \(cylinder\): base must differ from top"):
        make_scene({"object": [{**UPRIGHT, "top": [0.0, 0.0, 0.0]}]})
    with pytest.raises(tracer.SceneError, match=r"object 0 \(cylinder\): radius must be > 0"):
        make_scene({"object": [{**UPRIGHT, "radius": 0}]})
    with pytest.raises(tracer.SceneError, match=r"unknown key 'centre'.*valid keys: shape, material, name, transform, base, top, radius"):
        make_scene({"object": [{**UPRIGHT, "centre": [0, 0, 0]}]})
    scene = make_scene({"object": [{**UPRIGHT, "name": "pillar"}]})
    again = tracer.parse_scene(scene_to_dict(scene), "again")
    assert again.objects[0].shape == scene.objects[0].shape and again.objects[0].label(0) == "pillar"


def test_a_light_inside_an_opaque_cylinder_warns():
    scene = make_scene({"light": [{"position": [0, 1, 0]}], "object": [UPRIGHT]})
    assert any("inside opaque object 0 (cylinder 0)" in w for w in scene.warnings)


def test_the_preview_lies_on_the_surface_with_outward_normals():
    from viewer.geometry import object_mesh

    scene = make_scene({"object": [{"shape": "cylinder", "base": [1, 0, 0], "top": [1, 0, 3], "radius": 0.5}]})
    positions, normals, indices = object_mesh(scene.objects[0], 1.0, (0, 0, 0))
    q = positions.astype(float) - (1, 0, 0)
    radial = np.hypot(q[:, 0], q[:, 1])
    on_side = np.isclose(radial, 0.5, atol=1e-6) & (q[:, 2] > -1e-6) & (q[:, 2] < 3 + 1e-6)
    on_cap = (np.isclose(q[:, 2], 0, atol=1e-6) | np.isclose(q[:, 2], 3, atol=1e-6)) & (radial <= 0.5 + 1e-6)
    assert (on_side | on_cap).all()
    centroid = positions[indices].mean(axis=1) - (1, 0, 1.5)
    face_n = np.cross(positions[indices[:, 1]] - positions[indices[:, 0]], positions[indices[:, 2]] - positions[indices[:, 0]])
    assert (np.einsum("ij,ij->i", face_n, centroid) > 0).all()   # every triangle faces outwards (CCW)
