"""The readable path and the fast path compute the same numbers (STYLE.md §6):
tracer.reference (plain Python, the slides' recursion) against the numba kernel,
image and ray trees, to 1e-12, on the Whitted scene, a mixed scene and hard cases.
``pytest -s`` prints the largest difference of each scene."""

import copy
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest

import tracer
from tracer import reference

from conftest import AXIS_CAMERA, MIXED, make_scene

TOLERANCE = 1e-12


def tree_difference(a, b) -> float:
    """Largest |x − y| / max(1, |x|, |y|) over the numbers of two ray-tree JSONs; everything
    else (keys, lengths, kinds, stops, objects, None, bool, int) must be equal. Iterative:
    trees can be thousands of levels deep."""
    worst, stack = 0.0, [(a, b, "")]
    while stack:
        x, y, path = stack.pop()
        if isinstance(x, dict):
            assert isinstance(y, dict) and x.keys() == y.keys(), path
            stack.extend((x[k], y[k], f"{path}/{k}") for k in x)
        elif isinstance(x, list):
            assert isinstance(y, list) and len(x) == len(y), path
            stack.extend((u, v, f"{path}[{n}]") for n, (u, v) in enumerate(zip(x, y)))
        elif isinstance(x, float):
            assert type(y) is float, (path, x, y)
            worst = max(worst, abs(x - y) / max(1.0, abs(x), abs(y)))
        else:
            assert type(x) is type(y) and x == y, (path, x, y)
    return worst


def features(trees) -> set[str]:
    """What the compared trees exercise: ray kinds, TIR, stops, leaving hits, shadow states."""
    seen = set()
    for tree in trees:
        for ray in tree.walk():
            seen |= {ray.kind, ray.stop} | ({"tir"} if ray.tir else set())
            if ray.hit:
                seen.add("hit" if ray.hit.entering else "leaving")
            for s in ray.shadow:
                seen.add("lit" if s.transmittance == 1 else "shadowed" if s.transmittance == 0 else "through glass")
    return seen - {None}


def assert_same(scene, pixels=None, label=""):
    """reference.render and reference.trace_pixel against the kernel's; returns the features seen."""
    kernel = tracer.render(scene).image
    image = reference.render(scene)
    assert image.shape == kernel.shape and image.dtype == np.float64
    image_diff = float(np.abs(image - kernel).max())
    if pixels is None:
        pixels = [(i, j) for j in range(scene.image.height) for i in range(scene.image.width)]
    trees, tree_diff = [], 0.0
    for i, j in pixels:
        ours, theirs = reference.trace_pixel(scene, i, j), tracer.trace_pixel(scene, i, j)
        tree_diff = max(tree_diff, tree_difference(ours.to_json(), theirs.to_json()))
        trees.append(ours)
    print(f"{label}: {scene.image.width}x{scene.image.height}, {len(pixels)} trees, "
          f"{sum(1 for t in trees for _ in t.walk())} rays: max |image difference| {image_diff:.1e}, "
          f"max relative tree difference {tree_diff:.1e}")
    assert image_diff <= TOLERANCE and tree_diff <= TOLERANCE
    return features(trees)


# --- the Whitted scene (slide 28) ------------------------------------------------------

WHITTED_VARIANTS = {
    "1 sample": ({}, {"primary", "reflected", "transmitted", "miss", "leaving", "lit", "shadowed"}),
    "4 grid samples": ({"samples_per_pixel": 4}, {"reflected", "transmitted"}),
    "4 jittered samples": ({"samples_per_pixel": 4, "sampler": "jitter", "seed": 7}, {"transmitted"}),
    "max_depth 0": ({"max_depth": 0}, {"depth"}),
    "max_depth 8": ({"max_depth": 8}, {"transmitted", "depth"}),
    "min_contribution 0.05": ({"min_contribution": 0.05}, {"contribution"}),
}


@pytest.mark.parametrize("variant", WHITTED_VARIANTS)
def test_the_whitted_scene(whitted, variant):
    settings, expected = WHITTED_VARIANTS[variant]
    scene = whitted.with_settings(width=24, height=18, **settings)
    assert expected <= assert_same(scene, label=f"Whitted, {variant}")


# --- every shape, transforms, glass, two lights ----------------------------------------

def _mixed() -> dict:
    """The numpy peer's mixed scene (conftest.MIXED), small, with an opaque shiny box and a
    transformed glass cylinder added: every shape."""
    data = copy.deepcopy(MIXED)
    data["image"] = {"width": 20, "height": 15}
    data["material"]["shiny"] = {"color": [0.8, 0.3, 0.3], "kd": 0.6, "ks": 0.4, "shininess": 10.5}
    data["object"].insert(2, {"shape": "box", "min": [1.6, 0.0, 6.0], "max": [2.6, 0.8, 6.6], "material": "shiny"})
    data["object"].append({
        "shape": "cylinder", "base": [0.0, 0.0, 0.0], "top": [0.0, 1.0, 0.0], "radius": 0.5, "material": "glass",
        "transform": {"scale": [1.0, 1.3, 0.6], "rotate": {"axis": [0.0, 0.0, 1.0], "degrees": -20.0},
                      "translate": [-1.2, 0.0, 1.6]}})
    return data




def test_a_mixed_scene_with_every_shape_a_transform_glass_and_two_lights():
    seen = assert_same(make_scene(_mixed()), label="mixed")
    assert {"reflected", "transmitted", "tir", "leaving", "through glass", "shadowed"} <= seen


# --- hard cases (tests/test_hard_*.py) ------------------

GLASS = {"ka": 0, "kd": 0, "ks": 0, "kt": 1.0, "ior": 1.5}


def tir_ball(depth):
    """Hard case 21: a ray trapped in a glass ball by total internal reflection."""
    return make_scene({
        "camera": {"vrp": [0, 0, 0], "vpn": [0, 0, 1], "window": [-1, 1, -1, 1], "eye": [0, 0, -0.9]},
        "image": {"width": 3, "height": 3}, "render": {"max_depth": depth},
        "material": {"glass": GLASS},
        "object": [{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": "glass"}]})


def index_matched_ball():
    """Hard case 19: η = 1, the ball is invisible and never reflects totally."""
    return make_scene({**AXIS_CAMERA, "image": {"width": 12, "height": 12}, "render": {"background": [0.2, 0.4, 0.6]},
                       "light": [{"position": [2, 3, -1]}],
                       "material": {"matched": {"ka": 0, "kd": 0, "ks": 0, "kt": 1.0, "ior": 1.0}},
                       "object": [{"shape": "sphere", "center": [0, 0, 3], "radius": 1.5, "material": "matched"}]})


def coplanar(box_first):
    """Hard case 12: a floor plane lying on a box's top face; ties go to the earlier object."""
    objects = [{"shape": "plane", "point": [0, 0, 0], "normal": [0, 1, 0], "material": "red"},
               {"shape": "box", "min": [-1, -1, -1], "max": [1, 0, 1], "material": "blue"}]
    return make_scene({
        "camera": {"vrp": [0, 0, 0], "vpn": [0.1, -1, 0.3], "window": [-0.5, 0.5, -0.5, 0.5], "eye": [0, 0, -3]},
        "image": {"width": 16, "height": 16}, "render": {"max_depth": 0}, "light": [{"position": [0.3, 5, -1]}],
        "material": {"red": {"color": [1, 0, 0]}, "blue": {"color": [0, 0, 1]}},
        "object": objects[::-1] if box_first else objects})


def mirrors(scale, shift, **render):
    """Hard case 26: two facing mirrors z = shift ± scale, the eye between them."""
    return make_scene({
        "camera": {"vrp": [0, 0, shift + 0.5 * scale], "vpn": [0, 0, 1], "eye": [0, 0, -scale],
                   "window": [-0.1 * scale, 0.1 * scale, -0.1 * scale, 0.1 * scale]},
        "image": {"width": 3, "height": 3}, "render": render,
        "material": {"mirror": {"color": [1, 1, 1], "ka": 0.1, "kd": 0, "ks": 0, "kr": 0.9}},
        "object": [{"shape": "plane", "point": [0, 0, shift + scale], "normal": [0, 0, -1], "material": "mirror"},
                   {"shape": "plane", "point": [0, 0, shift - scale], "normal": [0, 0, 1], "material": "mirror"}]})


def light_at_the_hit_point():
    """Hard case 22: a light exactly at the centre pixel's hit point, a fractional exponent."""
    matte = {"color": [1, 0.5, 0.25], "ka": 0.1, "kd": 0.6, "ks": 0.3, "shininess": 10.5}
    return make_scene({**AXIS_CAMERA, "image": {"width": 9, "height": 9},
                       "light": [{"position": [0, 0, 4]}, {"position": [0, -3, 8]}], "material": {"m": matte},
                       "object": [{"shape": "sphere", "center": [0, 0, 5], "radius": 1, "material": "m"}]})


def ball_on_a_mesh_floor(s):
    """Hard cases 1-3: every length times s (1e-3 .. 1e5); the mesh floor can be met again,
    so the offset itself is what keeps its reflected and shadow rays off it."""
    corners = [[-100 * s, 0, -100 * s], [100 * s, 0, -100 * s], [100 * s, 0, 100 * s], [-100 * s, 0, 100 * s]]
    return make_scene({
        "camera": {"vrp": [0, 0.6 * s, 0], "vpn": [0, -0.6, 1], "window": [-1.8 * s, 1.8 * s, -1.35 * s, 1.35 * s],
                   "eye": [0, 0, -6 * s]},
        "image": {"width": 16, "height": 12}, "render": {"max_depth": 3},
        "light": [{"position": [3 * s, 4 * s, -2 * s]}],
        "material": {"floor": {"color": [1, 1, 1], "ka": 0.1, "kd": 0.6, "ks": 0.1, "kr": 0.3},
                     "ball": {"color": [0.9, 0.9, 1], "ka": 0.05, "kd": 0.2, "ks": 0.2, "kr": 0.2, "kt": 0.5,
                              "ior": 1.3}},
        "object": [{"shape": "mesh", "vertices": corners, "faces": [[0, 1, 2], [0, 2, 3]], "material": "floor"},
                   {"shape": "sphere", "center": [0.3 * s, s, 2 * s], "radius": s, "material": "ball"}]})


def behind_glass():
    """Slides 17, 26 and model §5: Sₗ is kt per surface crossed (a glass ball twice, a pane once)."""
    light = [3.0, 4.0, 0.0]
    on_the_way = (np.array([0, 0, 4.0]) + 2.5 * np.array([3, 4, -4]) / np.sqrt(41)).tolist()
    return make_scene({**AXIS_CAMERA, "image": {"width": 5, "height": 5}, "light": [{"position": light}],
                       "material": {"m": {"color": [1.0, 0.5, 0.25], "ka": 0.1, "kd": 0.7, "ks": 0.2},
                                    "glass": {"kt": 0.5, "kr": 0.1, "ior": 1.5}},
                       "object": [{"shape": "sphere", "center": [0, 0, 5], "radius": 1, "material": "m"},
                                  {"shape": "sphere", "center": on_the_way, "radius": 0.5, "material": "glass"},
                                  {"shape": "plane", "point": [0, 2.6, 0], "normal": [0, 1, 0], "material": "glass"}]})


HARD = {
    "TIR in a ball, max_depth 2000": (lambda: tir_ball(2000), {"tir", "depth"}),
    "eta = 1": (index_matched_ball, {"transmitted", "leaving", "miss"}),
    "coplanar, plane first": (lambda: coplanar(False), {"lit"}),
    "coplanar, box first": (lambda: coplanar(True), {"lit"}),
    "mirrors 2e-5 apart, depth 60": (lambda: mirrors(1e-5, 0.0, max_depth=60), {"depth"}),
    "mirrors moved 1e5, depth 60": (lambda: mirrors(1.0, 1e5, max_depth=60), {"depth"}),
    "mirrors 2e5 apart, depth 60": (lambda: mirrors(1e5, 0.0, max_depth=60), {"depth"}),
    "mirrors, min_contribution 1e-3": (lambda: mirrors(1.0, 0.0, max_depth=10_000, min_contribution=1e-3),
                                       {"contribution"}),
    "light at the hit point": (light_at_the_hit_point, {"hit", "miss"}),
    "scaled 1e-3": (lambda: ball_on_a_mesh_floor(1e-3), {"reflected", "transmitted", "leaving", "through glass"}),
    "scaled 1e5": (lambda: ball_on_a_mesh_floor(1e5), {"reflected", "transmitted", "leaving", "through glass"}),
    "shadow through glass": (behind_glass, {"through glass"}),
}


@pytest.mark.parametrize("case", HARD)
def test_hard_cases(case):
    build, expected = HARD[case]
    assert expected <= assert_same(build(), label=case)


def test_a_tree_deeper_than_the_recursion_limit_is_traced_and_the_limit_restored():
    limit = sys.getrecursionlimit()
    rays = list(reference.trace_pixel(tir_ball(2 * limit), 2, 0).walk())
    assert len(rays) == 2 * limit + 1 and rays[-1].stop == "depth"
    assert sys.getrecursionlimit() == limit


# --- the comparison can fail -------------------------------------------------------------

def wrong_reflect(D, N):
    """R = D + 2(D·N)N: slide 18 with the sign of the normal term flipped."""
    return reference.unit(reference.add(D, reference.scale(N, 2.0 * reference.dot(D, N))))


def swapped_k(kind, tir, kr, kt):
    return RIGHT_K(kind, tir, kt, kr)


RIGHT_K = reference.k_of


@pytest.mark.parametrize("name, wrong", [("reflect", wrong_reflect), ("k_of", swapped_k)],
                         ids=["reflected direction with a wrong sign", "kr and kt swapped"])
def test_negative_control_a_wrong_reference_does_not_match(whitted, monkeypatch, name, wrong):
    scene = whitted.with_settings(width=24, height=18)
    kernel = tracer.render(scene).image
    monkeypatch.setattr(reference, name, wrong)
    difference = float(np.abs(reference.render(scene) - kernel).max())
    print(f"negative control, {name} wrong: max |image difference| {difference:.3f}")
    assert difference > 0.05
    with pytest.raises(AssertionError):
        assert_same(scene, pixels=[(7, 11), (15, 9)])


# --- what is shared and what is not ------------------------------------------------------

def test_the_shape_code_is_the_kernels_run_as_python():
    """The same code objects as the kernel's, and nothing reachable from them is compiled."""
    from tracer.kernel import dispatch
    plain = reference.kernel_shapes()
    for name in ("first_hit", "crossings", "surface", "cannot_rehit"):
        assert getattr(plain, name).__code__ is getattr(dispatch, name).py_func.__code__
    functions, seen = [getattr(plain, name) for name in vars(plain)], set()
    while functions:
        f = functions.pop()
        if id(f) in seen:
            continue
        seen.add(id(f))
        for called in f.__code__.co_names:
            value = f.__globals__.get(called)
            assert not hasattr(value, "py_func"), f"{f.__name__} calls compiled {called}"
            if callable(value) and hasattr(value, "__code__"):
                functions.append(value)
            elif isinstance(value, SimpleNamespace):     # a shape module the dispatch calls into
                for member in (vars(value).get(attr) for attr in f.__code__.co_names):
                    assert not hasattr(member, "py_func"), f"{f.__name__} calls compiled {called}"
                    if callable(member) and hasattr(member, "__code__"):
                        functions.append(member)
    assert len(seen) > 10          # the four, their shape helpers and the vector helpers


def test_importing_the_reference_loads_no_numba():
    code = "import sys, tracer.reference, viewer.explain; print('numba' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
