"""Intersections, hard cases 7-16 of docs/hard-cases.md: spheres, planes and
boxes, triangles, transforms. Each test runs the kernel's own function (or the whole
tracer) and, beside it, the naive textbook variant, which must show the problem.
``pytest -s`` prints the figures."""

import math

import numpy as np
import pytest

import tracer
import tracer.kernel.dispatch
from tracer.kernel.dispatch import first_hit, surface
from tracer.shapes.box import slabs as box_slabs
from tracer.shapes.plane import root as plane_root
from tracer.shapes.sphere import roots as sphere_roots
from tracer.shapes.triangle import watertight as triangle_hit
from tracer.loader import SceneError
from tracer.pack import pack

from conftest import AXIS_CAMERA, make_scene

INF = math.inf


def nearest_root(roots):
    t0, t1 = roots
    return t0 if t0 > 0 else (t1 if t1 > 0 else INF)


def textbook_root(c, r, o, d):
    """The naive quadratic: a t² + b t + c = 0, t = (−b ∓ √(b² − 4ac)) / 2a."""
    f = np.subtract(o, c)
    a, b, cc = np.dot(d, d), 2 * np.dot(f, d), np.dot(f, f) - r * r
    disc = b * b - 4 * a * cc
    if disc < 0:
        return INF
    t0, t1 = (-b - math.sqrt(disc)) / (2 * a), (-b + math.sqrt(disc)) / (2 * a)
    return t0 if t0 > 0 else (t1 if t1 > 0 else INF)


# --- spheres ---------------------------------------------------------------------------

@pytest.mark.parametrize("D", [1e4, 1e6, 1e8])
def test_case7_sphere_far_away_stable_quadratic(D):
    """Unit ball at distance D, rays along +z passing it at offset h: exact t = D − √(1 − h²)."""
    hs = np.random.default_rng(7).uniform(-1.5, 1.5, 2000)
    figures = {}
    for name, root in (("tracer", lambda c: nearest_root(sphere_roots(c, 1.0, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0)))),
                       ("naive", lambda c: textbook_root(c, 1.0, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0)))):
        wrong, error = 0, 0.0
        for h in hs:
            exact = D - math.sqrt(1 - h * h) if abs(h) < 1 else INF
            t = root((float(h), 0.0, D))
            if math.isinf(t) != math.isinf(exact):
                wrong += 1
            elif not math.isinf(t):
                error = max(error, abs(t - exact))     # distance of the hit point from the truth, in radii
        figures[name] = (wrong / len(hs), error)
    print(f"case 7: D = {D:g}: hit/miss wrong: tracer {figures['tracer'][0]:.2%}, naive {figures['naive'][0]:.2%}; "
          f"max |t - t_exact| / r: tracer {figures['tracer'][1]:.2e}, naive {figures['naive'][1]:.2e}")
    assert figures["tracer"][0] == 0 and figures["tracer"][1] <= 2 * np.spacing(D)
    if D >= 1e6:
        assert figures["naive"][0] > 0.01 or figures["naive"][1] > 1e-4


@pytest.mark.parametrize("D", [10.0, 1.2345678e4, 1.2345678e5, 1.2345678e6])
def test_case8_tangent_rays(D):
    """Rays passing the centre at 1.00001..1.001 r miss; at 0.999..0.99999 r they hit.
    (D is not a round number, whose squares the textbook form would get exactly.)"""
    r = 2.0
    ratios = np.r_[1 + np.geomspace(1e-5, 1e-3, 40), 1 - np.geomspace(1e-5, 1e-3, 40)]
    o, d = (0.0, 0.0, 0.0), (0.0, 0.0, 1.0)
    wrong = {"tracer": 0, "naive": 0}
    for ratio in ratios:
        c = (float(ratio * r), 0.0, D)
        should_hit = ratio < 1
        wrong["tracer"] += (nearest_root(sphere_roots(c, r, o, d)) < INF) != should_hit
        wrong["naive"] += (textbook_root(c, r, o, d) < INF) != should_hit
    print(f"case 8: D = {D:g}: wrong of {len(ratios)} tangent rays: tracer {wrong['tracer']}, naive {wrong['naive']}")
    assert wrong["tracer"] == 0
    if D > 1e6:
        assert wrong["naive"] > 0


def test_case9_ray_starting_inside():
    """From the centre every ray meets the ball at t = r, leaving it: normal flipped to face
    the ray. From an inside point off the centre, Snell runs with η_i = ior, η_t = 1."""
    glass = {"ka": 0, "kd": 0, "ks": 0, "kt": 1.0, "ior": 1.5}
    centred = make_scene({**AXIS_CAMERA, "render": {"max_depth": 1}, "material": {"g": glass},
                          "object": [{"shape": "sphere", "center": [0, 0, -2], "radius": 0.7, "material": "g"}]})
    worst = 0.0
    for i, j in [(1, 1), (0, 0), (2, 1), (0, 2)]:
        hit = tracer.trace_pixel(centred, i, j).samples[0].hit
        worst = max(worst, abs(hit.t - 0.7) / 0.7)
        outward = (np.array(hit.point) - [0, 0, -2]) / 0.7
        assert not hit.entering
        np.testing.assert_allclose(hit.normal, -outward, atol=1e-12)
    off = make_scene({**AXIS_CAMERA, "render": {"max_depth": 1}, "material": {"g": glass},
                      "object": [{"shape": "sphere", "center": [0.4, 0, -2], "radius": 1, "material": "g"}]})
    primary = tracer.trace_pixel(off, 1, 1).samples[0]
    n_out = -np.array(primary.hit.normal)
    T = np.array(next(c for c in primary.children if c.kind == "transmitted").direction)
    sin_i, sin_t = 0.4, np.linalg.norm(np.cross(T, n_out))
    naive_sin_t = sin_i / 1.5     # η not inverted: as if the ray were entering
    print(f"case 9: t = r to {worst:.1e} relative; sin θt = {sin_t:.15f} (expected ior·sin θi = 0.6, "
          f"naive {naive_sin_t:.4f})")
    assert worst <= 1e-12 and not primary.hit.entering
    assert sin_t == pytest.approx(1.5 * sin_i, abs=1e-12)
    assert abs(naive_sin_t - 1.5 * sin_i) > 0.1


# --- planes and boxes ------------------------------------------------------------------

def test_case10_ray_parallel_to_a_plane_with_its_origin_on_it():
    with np.errstate(invalid="ignore", divide="ignore"):
        naive = np.dot([0, 1, 0], np.subtract([0, 0, 0], [1, 0, 2])) / np.float64(np.dot([0, 1, 0], [1, 0, 0]))
    tracer_t = plane_root((0.0, 0.0, 0.0), (0.0, 1.0, 0.0), (1.0, 0.0, 2.0), (1.0, 0.0, 0.0))
    print(f"case 10: d·n = 0, origin on the plane: tracer t = {tracer_t}, naive t = {naive}")
    assert tracer_t == INF and np.isnan(naive)
    # The eye on the floor y = 0 looking along it at a wall: the middle row runs parallel to it.
    scene = make_scene({**AXIS_CAMERA, "image": {"width": 9, "height": 9}, "light": [{"position": [0, 3, -2]}],
                        "object": [{"shape": "plane", "point": [0, 0, 0], "normal": [0, 1, 0]},
                                   {"shape": "plane", "point": [0, 0, 5], "normal": [0, 0, -1]}]})
    image = tracer.render(scene).image
    assert np.isfinite(image).all()
    assert all(tracer.trace_pixel(scene, i, 4).samples[0].hit.object == 1 for i in range(9))


def test_case11_slab_test_with_a_zero_direction_component():
    lo, hi, o, d = (0.0, 0.0, 0.0), (1.0, 1.0, 1.0), (1.0, 0.5, -1.0), (0.0, 0.0, 1.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        t1, t2 = (np.array(lo) - o) / np.array(d), (np.array(hi) - o) / np.array(d)
        naive_near, naive_far = np.max(np.minimum(t1, t2)), np.min(np.maximum(t1, t2))
    t_near, t_far, face_near, face_far = box_slabs(lo, hi, o, d)
    print(f"case 11: o on the slab x = 1, d_x = 0: tracer (t_near, t_far) = ({t_near}, {t_far}), "
          f"naive ({naive_near}, {naive_far})")
    assert (t_near, t_far, face_near, face_far) == (1.0, 2.0, 4, 5)
    assert np.isnan(naive_near) and np.isnan(naive_far)
    # Exactly through a corner and along an edge: a finite unit normal, the lowest axis's face.
    P = pack(make_scene({"object": [{"shape": "box"}]}))
    for o, d, normal in [((-3.0, -3.0, -3.0), (1.0, 1.0, 1.0), (-1.0, 0.0, 0.0)),
                         ((3.0, 3.0, 0.25), (-1.0, -1.0, 0.0), (1.0, 0.0, 0.0)),
                         ((0.5, -3.0, -3.0), (0.0, 1.0, 1.0), (0.0, -1.0, 0.0))]:
        d = tuple(np.divide(d, np.linalg.norm(d)))
        t, part = first_hit(P, 0, o, d, INF)
        p, n = surface(P, 0, part, o, d, t)
        assert np.isfinite(p).all() and n == normal, (o, n)


def test_a_box_s_shadow_test_agrees_with_counting_its_crossings():
    """A shadow ray past an opaque box asks only whether it meets the box, and turns away
    before any division a ray outside a slab that does not move towards it. On every
    kind of ray (from outside, inside, on a face; along an axis, away from the box,
    towards it, tangent along a face; a transformed box too) the answer is the one the
    recorded ray tree gets by counting crossings."""
    rng = np.random.default_rng(11)
    for transform in (None, {"scale": [2, 0.5, 1], "rotate": {"axis": [1, 2, 3], "degrees": 30}}):
        box = {"shape": "box", "min": [-1, -0.25, -2], "max": [1, 0, 2]}
        P = pack(make_scene({"object": [{**box, "transform": transform} if transform else box]}))
        starts = np.concatenate([rng.uniform(-3, 3, (300, 3)),
                                 rng.choice([-1.0, -0.25, 0.0, 1.0, 2.0, -2.0], (300, 3)),   # on faces, edges
                                 rng.uniform(-0.5, 0.5, (100, 3)) * [1, 0.2, 3] + [0, -0.1, 0]])  # inside
        agreed = blocked = 0
        for o in starts:
            for d in (*rng.normal(size=(4, 3)), *np.eye(3), *-np.eye(3), (1.0, 0.0, 1.0), (0.0, -0.0, -1.0)):
                d = tuple(np.divide(d, np.linalg.norm(d)))
                for t_max in (0.5, 3.0, INF):
                    count, _ = tracer.kernel.dispatch.crossings(P, 0, tuple(o), d, t_max)
                    meets = tracer.kernel.dispatch.occludes(P, 0, tuple(o), d, t_max)
                    assert meets == (count > 0), (transform, tuple(o), d, t_max)
                    agreed += 1
                    blocked += meets
        assert 0.1 < blocked / agreed < 0.9     # both answers are common among these rays


def coplanar_scene(box_first: bool):
    """A floor plane y = 0 lying on the top face of a box: red plane, blue box."""
    objects = [{"shape": "plane", "point": [0, 0, 0], "normal": [0, 1, 0], "material": "red"},
               {"shape": "box", "min": [-1, -1, -1], "max": [1, 0, 1], "material": "blue"}]
    return make_scene({
        "camera": {"vrp": [0, 0, 0], "vpn": [0.1, -1, 0.3], "up": [0, 1, 0], "window": [-0.5, 0.5, -0.5, 0.5],
                   "eye": [0, 0, -3]},
        "image": {"width": 48, "height": 48}, "render": {"max_depth": 0}, "light": [{"position": [0.3, 5, -1]}],
        "material": {"red": {"color": [1, 0, 0]}, "blue": {"color": [0, 0, 1]}},
        "object": objects[::-1] if box_first else objects})


def test_case12_coplanar_surfaces_tie_to_the_earlier_object_with_a_warning():
    later_seen = {}
    for box_first in (False, True):
        scene = coplanar_scene(box_first)
        assert any("lies in the plane of" in w and "box" in w for w in scene.warnings)
        image = tracer.render(scene).image
        red = image[..., 0] > image[..., 2]
        later_seen[box_first] = float(np.mean(red if box_first else ~red))
    # naive: the plane's t as n·(q − o) / (n·d), the box's as (lo − o)·(1/d): the two round apart
    scene = coplanar_scene(False)
    cam, w, h = scene.camera, scene.image.width, scene.image.height
    j, i = np.mgrid[0:h, 0:w]
    d = cam.primary_direction(i, j, w, h).reshape(-1, 3)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    o = cam.eye_world
    t_plane = (0.0 - o[1]) / d[:, 1]
    t_box = (0.0 - o[1]) * (1.0 / d[:, 1])
    naive = float(np.mean(t_box < t_plane))
    print(f"case 12: pixels showing the later object: tracer {later_seen[False]:.1%} (plane first), "
          f"{later_seen[True]:.1%} (box first); naive division vs reciprocal: {naive:.1%}")
    assert later_seen == {False: 0.0, True: 0.0}
    assert naive > 0.05
    # Planes with one plane equation are pointed out too; parallel planes apart are not.
    planes = [{"shape": "plane", "point": [0, 0, 0], "normal": [1, 2, 3]},
              {"shape": "plane", "point": [3, 0, -1], "normal": [-2, -4, -6]},
              {"shape": "plane", "point": [0, 0, 1], "normal": [1, 2, 3]}]
    warnings = make_scene({"object": planes}).warnings
    assert len(warnings) == 1 and "object 0" in warnings[0] and "object 1" in warnings[0]


# --- triangles -------------------------------------------------------------------------

def moller_trumbore(a, b, c, o, d, eps=0.0):
    """The textbook test, vectorised over rays: hit t, or inf; NaN where det = 0 and eps = 0."""
    e1, e2 = b - a, c - a
    pvec = np.cross(d, e2)
    det = pvec @ e1
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / det
        tvec = o - a
        u = np.sum(tvec * pvec, axis=-1) * inv
        qvec = np.cross(tvec, e1)
        v = np.sum(d * qvec, axis=-1) * inv
        t = (qvec @ e2) * inv
        ok = (np.abs(det) > eps) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)
    return np.where(ok, t, np.inf), u


def test_case13_no_ray_slips_through_a_shared_edge():
    """A quad split along a–c, rays aimed exactly at points of the diagonal."""
    rng = np.random.default_rng(13)
    a, b, c, d4 = (np.array(v) for v in ([-1.3, 0.2, 4.1], [1.1, -0.7, 3.3], [0.9, 1.6, 5.2], [-0.8, 1.9, 4.4]))
    count = 20000
    s = rng.uniform(0, 1, count)
    targets = a + s[:, None] * (c - a)
    origins = rng.uniform(-3, 3, (count, 3)) * [1, 1, 0.2] + [0, 0, -4]
    dirs = targets - origins
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    naive = (np.isinf(moller_trumbore(a, b, c, origins, dirs)[0])
             & np.isinf(moller_trumbore(a, c, d4, origins, dirs)[0])).sum()
    A, B, C, D4 = (tuple(v) for v in (a, b, c, d4))
    misses = sum(math.isinf(triangle_hit(A, B, C, tuple(o), tuple(d))[0])
                 and math.isinf(triangle_hit(A, C, D4, tuple(o), tuple(d))[0]) for o, d in zip(origins, dirs))
    print(f"case 13: rays at the shared diagonal missing both triangles: tracer {misses}/{count}, "
          f"naive Möller–Trumbore {naive}/{count} ({naive / count:.2%})")
    assert misses == 0 and naive > 0


def test_case14_tiny_triangles_are_hit():
    """Legs 1e-4: |det| ≈ 1e-8·cos θ falls under a fixed ε = 1e-8."""
    a, b, c = np.array([0.0, 0.0, 2.0]), np.array([1e-4, 0.0, 2.0]), np.array([0.0, 1e-4, 2.0])
    rng = np.random.default_rng(14)
    w = rng.dirichlet([1, 1, 1], 500)
    targets = w @ np.array([a, b, c])
    origins = np.array([0.3, -0.2, 0.0]) + rng.normal(0, 0.05, (500, 3))
    dirs = targets - origins
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    naive_hits = np.isfinite(moller_trumbore(a, b, c, origins, dirs, eps=1e-8)[0]).sum()
    worst, hits = 0.0, 0
    for o, d, p in zip(origins, dirs, targets):
        t = triangle_hit(tuple(a), tuple(b), tuple(c), tuple(o), tuple(d))[0]
        hits += math.isfinite(t)
        worst = max(worst, abs(t - np.linalg.norm(p - o)) / np.linalg.norm(p - o))
    print(f"case 14: edge 1e-4: tracer hits {hits}/500 (t relative error {worst:.1e}), "
          f"Möller–Trumbore |det| > 1e-8 hits {naive_hits}/500")
    assert hits == 500 and worst < 1e-12
    assert naive_hits < 50


def test_case15_zero_area_triangles_never_hit_and_warn():
    a, b, c = np.array([0.0, 0.0, 3.0]), np.array([1.0, 1.0, 3.0]), np.array([2.0, 2.0, 3.0])
    o = np.zeros((50, 3))
    d = np.c_[np.linspace(0, 0.6, 50), np.linspace(0, 0.6, 50), np.full(50, 1.0)]   # at the segment
    naive_t, naive_u = moller_trumbore(a, b, c, o, d)
    results = [triangle_hit(tuple(a), tuple(b), tuple(c), tuple(oo), tuple(dd)) for oo, dd in zip(o, d)]
    print(f"case 15: rays at a zero-area triangle: tracer hits {sum(math.isfinite(r[0]) for r in results)}, "
          f"NaN {sum(not np.isfinite(r[1:]).all() for r in results)}; naive barycentrics NaN "
          f"{np.isnan(naive_u).sum()}/50")
    assert all(r[0] == INF and np.isfinite(r[1:]).all() for r in results)
    assert np.isnan(naive_u).sum() > 25
    scene = make_scene({**AXIS_CAMERA, "object": [{"shape": "triangle", "vertices": [a.tolist(), b.tolist(), c.tolist()]}]})
    assert any("zero area" in w for w in scene.warnings)
    assert np.isfinite(tracer.render(scene).image).all()


# --- transforms ------------------------------------------------------------------------

def angle(a, b):
    """The angle between two vectors, accurate near 0 (arccos is not: arccos(1 − 1e-16) ≈ 1.5e-8)."""
    return math.atan2(np.linalg.norm(np.cross(a, b)), np.dot(a, b))


CUBE_FACES = [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
              [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]


def test_case27_a_ray_along_a_mesh_s_face_plane_meets_its_edge():
    """A cube mesh at ±1 (planes a float32 holds exactly), met by rays along an axis that
    lie in the plane of one of its faces: each meets the edge of the face in front of it.
    The naive slab test takes 1/0 as a huge number, so for such a ray (plane − o)·1e300
    is 0, and read as a far plane that 0 cuts the segment off at t = 0: it turns the ray
    away at the mesh's bounds. The tracer takes 1/0 as ±inf, lets the 0·inf = NaN of a
    plane the ray lies in constrain nothing, and finds the edge at t = 4."""
    corners = [[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]
    P = pack(make_scene({"object": [{"shape": "mesh", "vertices": corners, "faces": CUBE_FACES}]}))
    rays = [((-5.0, 1.0, 0.0), (1.0, 0.0, 0.0)),
            ((-5.0, -1.0, 0.4), (1.0, -0.0, 0.0)),                 # −0: the far plane is y = −1
            ((0.2, 5.0, 1.0), (0.0, -1.0, 0.0)), ((1.0, 0.3, -5.0), (0.0, 0.0, 1.0)),
            ((-5.0, 1.0, 1.0), (1.0, 0.0, 0.0))]                   # along the cube's edge itself
    found = []
    for o, d in rays:
        t, part = first_hit(P, 0, o, d, INF)
        blocked = tracer.kernel.dispatch.occludes(P, 0, o, d, 10.0)
        count, _ = tracer.kernel.dispatch.crossings(P, 0, o, d, 10.0)
        found.append((t, blocked, count))
        inv = [1.0 / x if x != 0.0 else math.copysign(1e300, x) for x in d]
        near = [min((-1.0 - a) * i, (1.0 - a) * i) for a, i in zip(o, inv)]
        far = [max((-1.0 - a) * i, (1.0 - a) * i) for a, i in zip(o, inv)]
        naive_enters = max(max(near), 0.0) <= min(far)
        assert not naive_enters, (o, d)
    print(f"case 27: rays along a cube mesh's face planes at its edges: tracer (t, any hit, crossings) {found}; "
          "naive slab test: every one turned away at the bounds")
    assert all(t == 4.0 and blocked and count >= 1 for t, blocked, count in found)


def test_case16_flattened_rotated_ball_normal_and_world_t():
    transform = {"scale": [1, 1, 0.01], "rotate": {"axis": [1, -1, 2], "degrees": 50}, "translate": [0, 0, 5]}
    camera = {**AXIS_CAMERA["camera"], "window": [-0.3, 0.3, -0.3, 0.3]}
    scene = make_scene({"camera": camera, "image": {"width": 7, "height": 7},
                        "object": [{"shape": "sphere", "radius": 1, "transform": transform}]})
    M = scene.objects[0].transform.array
    A = np.linalg.inv(M)
    worst_angle, worst_naive, worst_t, naive_t, count = 0.0, 0.0, 0.0, 0.0, 0
    for i in range(7):
        for j in range(7):
            ray = tracer.trace_pixel(scene, i, j).samples[0]
            if ray.hit is None:
                continue
            count += 1
            o, d = np.array(ray.origin), np.array(ray.direction)
            oo, dd = A[:3, :3] @ o + A[:3, 3], A[:3, :3] @ d     # |oo + t·dd|² = 1, solved in world t
            b, cc = oo @ dd, oo @ oo - 1
            t_exact = (-b - math.sqrt(b * b - dd @ dd * cc)) / (dd @ dd)
            worst_t = max(worst_t, abs(ray.hit.t - t_exact) / t_exact)
            q = A[:3, :3] @ np.array(ray.hit.point) + A[:3, 3]
            grad = A[:3, :3].T @ q
            grad *= -np.sign(grad @ d) / np.linalg.norm(grad)      # facing the ray, as hit.normal does
            worst_angle = max(worst_angle, angle(ray.hit.normal, grad))
            wrong = M[:3, :3] @ q                                  # naive: the normal carried like a point
            worst_naive = max(worst_naive, angle(wrong * np.sign(wrong @ grad), grad))
            unit_dd = dd / np.linalg.norm(dd)                      # naive: renormalised, t left in object units
            bn = oo @ unit_dd
            naive_t = max(naive_t, abs((-bn - math.sqrt(bn * bn - cc)) - t_exact) / t_exact)
    print(f"case 16: {count} hits: normal error tracer {worst_angle:.1e} rad, naive M·n {worst_naive:.2f} rad; "
          f"world t relative error tracer {worst_t:.1e}, naive renormalised {naive_t:.2f}")
    assert count > 10 and worst_angle < 1e-9 and worst_t < 1e-12
    assert worst_naive > 0.1 and naive_t > 0.1
    with pytest.raises(SceneError, match="singular"):
        make_scene({"object": [{"shape": "sphere", "transform": {"scale": [1, 1, 1e-13]}}]})
