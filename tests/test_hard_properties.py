"""Seeded property tests for the hard cases (docs/hard-cases.md):
a spawned ray never meets the convex shape it leaves, refracted and reflected directions
stay unit, random valid scenes give finite images, and an image does not change when the
whole scene is scaled by a power of two or moved by an even number of checker cells.

Every test is derandomized: the same examples run every time.
"""

import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import tracer
from tracer.kernel.shade import offset_size, reflect, refract, spawn
from tracer.kernel.dispatch import first_hit, surface
from tracer.pack import pack

from conftest import make_scene

SEEDED = settings(derandomize=True, deadline=None, max_examples=150,
                  suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])

unit_floats = st.floats(-1.0, 1.0, allow_nan=False)
vectors = st.tuples(unit_floats, unit_floats, unit_floats).filter(lambda v: math.hypot(*v) > 0.1)


def unit(v):
    v = np.asarray(v, dtype=float)
    return tuple(v / np.linalg.norm(v))


@st.composite
def convex_hits(draw):
    """A sphere or a box at scale 2^k, moved up to 1e5, and a ray that hits it."""
    s = 2.0 ** draw(st.integers(-10, 16))
    shift = np.array(draw(st.tuples(*[st.floats(-1e5, 1e5)] * 3)))
    if draw(st.booleans()):
        obj, half = {"shape": "sphere", "center": shift.tolist(), "radius": s}, np.full(3, 0.5 * s)
    else:
        half = np.array(draw(st.tuples(*[st.floats(0.05, 2.0)] * 3))) * s
        obj = {"shape": "box", "min": (shift - half).tolist(), "max": (shift + half).tolist()}
    target = shift + 0.9 * half * np.array(draw(vectors))       # a point inside the object
    o = tuple(target - 5 * s * np.array(unit(draw(vectors))))
    return make_scene({"object": [obj]}), o, unit(np.subtract(target, o)), draw(vectors), s


@SEEDED
@given(convex_hits())
def test_a_spawned_ray_never_meets_the_convex_shape_it_leaves(case):
    """Through first_hit itself, with nothing skipped: outwards no hit at all; into a
    sphere the ray meets the far side at the chord length 2r·|d·n| (less the offset), not at t ≈ 0."""
    scene, o, d, random_dir, s = case
    P = pack(scene)
    t, part = first_hit(P, 0, o, d, math.inf)
    assert math.isfinite(t)
    p, n = surface(P, 0, part, o, d, t)
    eps = offset_size(P, p, o, t)
    out = np.array(unit(random_dir))
    if np.dot(out, n) < 0:
        out = out - 2 * np.dot(out, n) * np.array(n)              # mirror it to the outside
    out = unit(out)
    if np.dot(out, n) > 0:
        assert first_hit(P, 0, spawn(p, n, out, eps), out, math.inf)[0] == math.inf
    inward = unit(-np.array(out))
    cos = -np.dot(inward, n)
    if scene.objects[0].kind == "sphere" and cos > 1e-3:
        t_in = first_hit(P, 0, spawn(p, n, inward, eps), inward, math.inf)[0]
        # the start lies eps inside, which shortens the chord by at most eps/cos
        assert abs(t_in - 2 * s * cos) <= 2 * eps / cos + 8 * np.spacing(max(map(abs, p)))


@SEEDED
@given(vectors, vectors, st.floats(0.25, 4.0) | st.sampled_from([1.0, 1 / 1.5, 1.5]))
def test_refracted_and_reflected_directions_stay_unit(dv, nv, eta):
    d, n = unit(dv), unit(nv)
    if np.dot(d, n) > 0:
        n = tuple(-x for x in n)                                  # N faces D, as the tracer passes it
    R = reflect(d, n)
    assert abs(math.hypot(*R) - 1) <= 1e-12
    T, tir = refract(d, n, eta)
    assert np.isfinite(T).all()
    if not tir:
        assert abs(math.hypot(*T) - 1) <= 1e-12
    if eta == 1.0:
        assert not tir and T == d


materials = st.fixed_dictionaries({
    "color": st.tuples(*[st.floats(0, 1)] * 3).map(list),
    "ka": st.floats(0, 0.3), "kd": st.floats(0, 0.8), "ks": st.floats(0, 0.5),
    "shininess": st.floats(0, 200) | st.sampled_from([0.0, 1.0, 10.5, 64.0]),
    "kr": st.floats(0, 0.6), "kt": st.floats(0, 0.9), "ior": st.sampled_from([1.0, 1.33, 1.5, 2.42]) | st.floats(0.5, 3),
    "checker": st.fixed_dictionaries({"size": st.just(0.5), "color2": st.just([0.1, 0.2, 0.3])}),
})


@st.composite
def shapes(draw):
    kind = draw(st.sampled_from(["sphere", "plane", "box", "triangle"]))
    c = np.array(draw(st.tuples(st.floats(-2, 2), st.floats(-1, 2), st.floats(2, 7))))
    if kind == "sphere":
        return {"shape": kind, "center": c.tolist(), "radius": draw(st.floats(0.1, 1.5))}
    if kind == "plane":
        return {"shape": kind, "point": [0.0, draw(st.floats(-2, 0)), 0.0], "normal": list(draw(vectors))}
    if kind == "box":
        half = np.array(draw(st.tuples(*[st.floats(0.1, 1.0)] * 3)))
        return {"shape": kind, "min": (c - half).tolist(), "max": (c + half).tolist()}
    corners = [(c + np.array(draw(vectors))).tolist() for _ in range(3)]
    return {"shape": kind, "vertices": corners}


@st.composite
def scenes(draw):
    """Scene data: 1-4 shapes with their own materials, 1-2 lights, max_depth 0-4."""
    objects = draw(st.lists(shapes(), min_size=1, max_size=4))
    mats = {f"m{k}": draw(materials) for k in range(len(objects))}
    for k, obj in enumerate(objects):
        obj["material"] = f"m{k}"
        if not draw(st.booleans()):
            del mats[f"m{k}"]["checker"]
    lights = [{"position": list(draw(st.tuples(st.floats(-5, 5), st.floats(0, 6), st.floats(-4, 6))))}
              for _ in range(draw(st.integers(1, 2)))]
    return {"camera": {"vrp": [0.0, 0.5, 0.0], "vpn": [0.0, -0.1, 1.0], "window": [-1.0, 1.0, -0.75, 0.75],
                       "eye": [0.0, 0.0, -2.0]},
            "image": {"width": 16, "height": 12},
            "render": {"max_depth": draw(st.integers(0, 4)), "background": [0.1, 0.1, 0.2]},
            "light": lights, "material": mats, "object": objects}


QUICK = settings(SEEDED, max_examples=40)


@QUICK
@given(scenes())
def test_random_valid_scenes_give_finite_images(data):
    image = tracer.render(make_scene(data)).image
    assert image.shape == (12, 16, 3) and np.isfinite(image).all()


def transformed(data: dict, scale: float, shift: float) -> dict:
    """Every length times ``scale``, every point then moved by (shift, shift, shift)."""
    out = {**data, "camera": dict(data["camera"]), "material": {}, "object": [], "light": []}
    move = lambda v: (np.array(v) * scale + shift).tolist()                      # noqa: E731
    out["camera"]["vrp"] = move(data["camera"]["vrp"])
    out["camera"]["window"] = [x * scale for x in data["camera"]["window"]]
    out["camera"]["eye"] = [x * scale for x in data["camera"]["eye"]]
    out["light"] = [{"position": move(light["position"])} for light in data["light"]]
    for name, m in data["material"].items():
        out["material"][name] = {**m, **({"checker": {**m["checker"], "size": m["checker"]["size"] * scale}}
                                          if "checker" in m else {})}
    for obj in data["object"]:
        obj = dict(obj)
        for key in ("center", "min", "max", "point"):
            if key in obj:
                obj[key] = move(obj[key])
        if "vertices" in obj:
            obj["vertices"] = [move(v) for v in obj["vertices"]]
        if "radius" in obj:
            obj["radius"] *= scale
        out["object"].append(obj)
    return out


def assert_same_image(a, b):
    """The tolerance of tests/test_scale.py."""
    difference = np.abs(a - b).max(axis=2)
    assert (difference > 1 / 255).mean() < 0.002, f"{(difference > 1 / 255).sum()} pixels differ visibly"
    assert np.quantile(difference, 0.99) < 1e-6


@QUICK
@given(scenes(), st.integers(-10, 16))
def test_the_image_is_the_same_scaled_by_a_power_of_two(data, k):
    reference = tracer.render(make_scene(data)).image
    assert_same_image(tracer.render(make_scene(transformed(data, 2.0 ** k, 0.0))).image, reference)


@QUICK
@given(scenes(), st.integers(-10_000, 10_000))
def test_the_image_is_the_same_moved_by_an_even_number_of_checker_cells(data, cells):
    reference = tracer.render(make_scene(data)).image
    shift = 2 * 0.5 * cells                     # checker size 0.5: whole pairs of cells
    assert_same_image(tracer.render(make_scene(transformed(data, 1.0, shift))).image, reference)
