"""Self-intersection, hard cases 1-6 of docs/hard-cases.md.

Each test measures the tracer against an exact reference and shows, in the same test,
that the naive approach (a fixed t_min, no offset, a raw o + t·d, an offset on the
wrong side) fails the same check. ``pytest -s`` prints the figures.
"""

import math

import numpy as np
import pytest

import tracer
from tracer.kernel.shade import offset_size, spawn
from tracer.kernel.dispatch import first_hit, surface
from tracer.shapes.sphere import roots as sphere_roots
from tracer.pack import pack

from conftest import AXIS_CAMERA, make_scene

# A tilted floor through the origin with a ball resting on it, lit from the side:
# the ball casts a shadow on the floor, and half the ball faces away from the light.
FLOOR_N = np.array([0.3, 1.0, 0.0]) / math.hypot(0.3, 1.0)
CENTER = FLOOR_N * 1.0
LIGHT = np.array([3.0, 4.0, -2.0])
KA, KD = 0.1, 0.7
T_MIN = 1e-4          # the naive fixed epsilon


def floor(s: float, shift: float, mesh: bool) -> dict:
    """The floor as a plane, or as a mesh square of side 200·s on the same plane. A ray
    leaving a plane cannot meet it again (the tracer skips it exactly); one leaving a
    mesh can, so only the mesh floor puts the offset itself to the test."""
    if not mesh:
        return {"shape": "plane", "point": [shift] * 3, "normal": FLOOR_N.tolist(), "material": "m"}
    e1 = np.cross(FLOOR_N, [0.0, 0.0, 1.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(FLOOR_N, e1)
    corners = [(100 * s * (a * e1 + b * e2) + shift).tolist() for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
    return {"shape": "mesh", "vertices": corners, "faces": [[0, 1, 2], [0, 2, 3]], "material": "m"}


def ball_on_floor(s: float = 1.0, shift: float = 0.0, size=(64, 48), mesh: bool = False) -> tracer.Scene:
    """The scene with every length times ``s``, then moved by (shift, shift, shift)."""
    w = 1.8 * s
    return make_scene({
        "camera": {"vrp": (np.array([0.0, 0.6, 0.0]) * s + shift).tolist(), "vpn": [0, -0.6, 1],
                   "window": [-w, w, -0.75 * w, 0.75 * w], "eye": [0, 0, -6 * s]},
        "image": {"width": size[0], "height": size[1]}, "render": {"max_depth": 0},
        "light": [{"position": (LIGHT * s + shift).tolist()}],
        "material": {"m": {"color": [1, 1, 1], "ka": KA, "kd": KD, "ks": 0}},
        "object": [floor(s, shift, mesh),
                   {"shape": "sphere", "center": (CENTER * s + shift).tolist(), "radius": s, "material": "m"}],
    })


def primary_rays(scene, dtype=np.float64):
    cam, w, h = scene.camera, scene.image.width, scene.image.height
    j, i = np.mgrid[0:h, 0:w]
    d = cam.primary_direction(i, j, w, h).reshape(-1, 3)
    d = d / np.linalg.norm(d, axis=1, keepdims=True)
    o = np.broadcast_to(cam.eye_world, d.shape)
    return o.astype(dtype), d.astype(dtype)


def geometry(scene, dtype=np.float64):
    ground, ball = scene.objects[0].shape, scene.objects[1].shape
    q = np.array(ground.point) if ground.kind == "plane" else np.asarray(ground.vertices).mean(0)
    return (q.astype(dtype), FLOOR_N.astype(dtype),
            np.array(ball.center, dtype), dtype(ball.radius), np.array(scene.lights[0].position, dtype))


def plane_t(q, n, o, d):
    with np.errstate(divide="ignore", invalid="ignore"):
        return ((q - o) @ n) / (d @ n)


def ball_t_stable(c, r, o, d):
    """Both roots, stable form (Ray Tracing Gems ch. 7), d unit."""
    f = o - c
    b = np.sum(f * d, axis=1)
    l = f - b[:, None] * d
    disc = r * r - np.sum(l * l, axis=1)
    with np.errstate(invalid="ignore"):
        q = -(b + np.copysign(np.sqrt(disc), b))
        t0, t1 = (np.sum(f * f, axis=1) - r * r) / q, q
    return np.where(disc >= 0, np.minimum(t0, t1), np.inf), np.where(disc >= 0, np.maximum(t0, t1), np.inf)


def ball_t_textbook(c, r, o, d):
    """t = (−b ∓ √(b² − 4ac)) / 2a, the naive form."""
    f = o - c
    a, b, cc = np.sum(d * d, axis=1), 2 * np.sum(f * d, axis=1), np.sum(f * f, axis=1) - r * r
    disc = b * b - 4 * a * cc
    with np.errstate(invalid="ignore"):
        root = np.sqrt(disc)
    return np.where(disc >= 0, (-b - root) / (2 * a), np.inf), np.where(disc >= 0, (-b + root) / (2 * a), np.inf)


def nearest(t_plane, t_ball, t_min):
    tp = np.where(t_plane > t_min, t_plane, np.inf)
    tb = np.where(t_ball[0] > t_min, t_ball[0], np.where(t_ball[1] > t_min, t_ball[1], np.inf))
    return np.minimum(tp, tb), np.where(tb < tp, 1, 0)


def reference(scene):
    """Per pixel: hit?, and lit / truly shadowed (N·L > 0, the other object blocks the light).

    Exact logic in float64: the hit point reprojected onto the surface, and the shadow
    ray tests only the *other* object (a plane or a convex ball is never met again)."""
    q, n, c, r, light = geometry(scene)
    o, d = primary_rays(scene)
    t, k = nearest(plane_t(q, n, o, d), ball_t_stable(c, r, o, d), 0.0)
    hit = np.isfinite(t)
    p = o + np.where(hit, t, 0)[:, None] * d
    radial = (p - c) / np.linalg.norm(p - c, axis=1, keepdims=True)
    p = np.where(k[:, None] == 1, c + r * radial, p - ((p - q) @ n)[:, None] * n)
    normal = np.where(k[:, None] == 1, radial, n)
    to_light = light - p
    dist = np.linalg.norm(to_light, axis=1)
    L = to_light / dist[:, None]
    facing = hit & (np.sum(normal * L, axis=1) > 0)
    tb = ball_t_stable(c, r, p, L)
    by_ball = ((tb[0] > 0) & (tb[0] < dist)) | ((tb[1] > 0) & (tb[1] < dist))
    tp = plane_t(q, n, p, L)
    by_plane = (tp > 0) & (tp < dist)
    blocked = np.where(k == 1, by_plane, by_ball)
    return hit, facing & ~blocked, facing & blocked


def naive_lit(scene, dtype, t_min=T_MIN):
    """The textbook caster: textbook quadratic, raw o + t·d, shadow ray from there with a
    fixed t_min against every object (itself included), all in ``dtype``. (Primary rays
    take any t > 0, so a small scene is still seen.)"""
    q, n, c, r, light = geometry(scene, dtype)
    o, d = primary_rays(scene, dtype)
    t, k = nearest(plane_t(q, n, o, d), ball_t_textbook(c, r, o, d), dtype(0))
    p = o + np.where(np.isfinite(t), t, 0).astype(dtype)[:, None] * d
    normal = np.where(k[:, None] == 1, (p - c) / r, n)
    to_light = light - p
    dist = np.linalg.norm(to_light, axis=1)
    L = to_light / dist[:, None]
    tb = ball_t_textbook(c, r, p, L)
    tp = plane_t(q, n, p, L)
    blocked = np.zeros(len(p), bool)
    for ti in (tb[0], tb[1], tp):
        blocked |= (ti > t_min) & (ti < dist)
    return np.isfinite(t) & (np.sum(normal * L, axis=1) > 0) & ~blocked


def tracer_lit(scene, offset_scale=None):
    kwargs = {} if offset_scale is None else {"offset_scale": offset_scale}
    image = tracer.render(scene, **kwargs).image[..., 0].reshape(-1)
    return image > KA * (1 + 1e-9)          # more than the ambient term: the light reached it


def errors(scene, lit):
    """(acne, leak): lit pixels that came out shadowed, shadowed pixels that came out lit."""
    _, truly_lit, truly_shadowed = reference(scene)
    assert truly_lit.sum() > 300 and truly_shadowed.sum() > 30   # the scene shows both
    return float(np.mean(~lit[truly_lit])), float(np.mean(lit[truly_shadowed]))


SCALES = [1e-3, 1e-2, 1.0, 1e2, 1e4, 1e5]


@pytest.mark.parametrize("mesh", [False, True], ids=["plane floor", "mesh floor"])
def test_case1_fixed_epsilon_at_large_scale_acne(mesh):
    for s in SCALES:
        scene = ball_on_floor(s, mesh=mesh)
        acne, leak = errors(scene, tracer_lit(scene))
        print(f"case 1: {'mesh' if mesh else 'plane'} floor, s = {s:g}: tracer acne {acne:.2%}, leak {leak:.2%}")
        assert acne == 0.0 and leak == 0.0
    for s in (1e4, 1e5) if not mesh else ():
        scene = ball_on_floor(s)
        acne32, _ = errors(scene, naive_lit(scene, np.float32))
        acne64, _ = errors(scene, naive_lit(scene, np.float64))
        print(f"case 1: s = {s:g}: naive t_min = 1e-4 acne {acne32:.1%} (float32), {acne64:.1%} (float64)")
        assert acne32 > 0.05


def test_case2_fixed_epsilon_at_small_scale_leaks_light():
    for s, naive_at_least in ((1e-3, 0.0), (1e-4, 0.01), (1e-5, 0.5)):
        scene = ball_on_floor(s, mesh=True)
        acne, leak = errors(scene, tracer_lit(scene))
        _, naive_leak = errors(scene, naive_lit(scene, np.float64))
        print(f"case 2: s = {s:g}: shadowed pixels lit: tracer {leak:.2%}, naive t_min = 1e-4 {naive_leak:.1%}")
        assert leak == 0.0 and acne == 0.0
        assert naive_leak >= naive_at_least


@pytest.mark.parametrize("shift", [1e4, 1e5])
def test_case3_far_from_the_origin(shift):
    acne, leak = errors(ball_on_floor(1.0, shift, mesh=True), tracer_lit(ball_on_floor(1.0, shift, mesh=True)))
    scene = ball_on_floor(1.0, shift)
    naive32 = errors(scene, naive_lit(scene, np.float32))
    naive64 = errors(scene, naive_lit(scene, np.float64))
    print(f"case 3: moved {shift:g}: tracer acne {acne:.2%} leak {leak:.2%}; naive t_min = 1e-4 acne "
          f"{naive32[0]:.1%} leak {naive32[1]:.1%} (float32), acne {naive64[0]:.1%} leak {naive64[1]:.1%} (float64)")
    assert acne == 0.0 and leak == 0.0
    assert naive32[0] > 0.05


def test_case4_the_hit_point_is_reprojected_before_the_offset():
    """A ball 1e6 away: the shadow ray leaves along the outward normal (tilted). From a raw
    o + t·d with the textbook t, the same relative offset lands inside the ball and the ray
    meets it again; from the reprojected point (the tracer's surface()) it never does."""
    D = 1e6
    scene = make_scene({"object": [{"shape": "sphere", "center": [0, 0, D], "radius": 1}]})
    P = pack(scene)
    c = np.array([0.0, 0.0, D])
    rng = np.random.default_rng(4)
    raw_off, kernel_off, naive_rehits, tracer_rehits, count = [], [], 0, 0, 400
    radius, angle = 0.95 * np.sqrt(rng.uniform(0, 1, count)), rng.uniform(0, 2 * np.pi, count)
    for h in np.c_[radius * np.cos(angle), radius * np.sin(angle)]:   # all of them hit the ball
        o, d = (0.0, 0.0, 0.0), tuple(np.array([h[0], h[1], D]) / np.linalg.norm([h[0], h[1], D]))
        out = tuple(np.array([0.3, 0.2, -1.0]) / np.linalg.norm([0.3, 0.2, -1.0]))   # towards the eye's side
        # naive: textbook t, raw point, normal from it, offset by the tracer's own rule
        t_naive = ball_t_textbook(c, 1.0, np.zeros((1, 3)), np.array([d]))[0][0]
        p_raw = np.array(d) * t_naive
        n_raw = (p_raw - c) / np.linalg.norm(p_raw - c)
        eps = 1e-11 * (np.abs(p_raw).max() + t_naive)
        origin = p_raw + (eps if np.dot(out, n_raw) > 0 else -eps) * n_raw
        raw_off.append(abs(np.linalg.norm(p_raw - c) - 1.0))
        naive_rehits += np.isfinite(first_hit(P, 0, tuple(origin), out, np.inf)[0])
        # tracer: kernel t, surface() reprojection, offset_size(), spawn()
        t, part = first_hit(P, 0, o, d, np.inf)
        p, n = surface(P, 0, part, o, d, t)
        kernel_off.append(abs(np.linalg.norm(np.array(p) - c) - 1.0))
        start = spawn(p, n, out, offset_size(P, p, o, t))
        tracer_rehits += np.isfinite(first_hit(P, 0, start, out, np.inf)[0])
    print(f"case 4: D = 1e6: |p - c| - r: raw textbook point max {max(raw_off):.2e}, reprojected max "
          f"{max(kernel_off):.2e}; shadow rays meeting the ball again: naive {naive_rehits}/{count}, "
          f"tracer {tracer_rehits}/{count}")
    assert tracer_rehits == 0 and max(kernel_off) <= 2 * np.spacing(D)   # |p - c| itself rounds to ulp(D)
    assert naive_rehits > count // 10


def test_case5_without_any_offset_acne_appears():
    """The negative control: the case 1 check with offset_scale = 0 fails, so it can fail.
    (Shadow rays leaving the plane or the ball skip it exactly: the mesh floor is the test.)"""
    for s in (1.0, 1e4):
        scene = ball_on_floor(s, mesh=True)
        acne, _ = errors(scene, tracer_lit(scene, offset_scale=0.0))
        print(f"case 5: s = {s:g}: tracer with offset_scale = 0: acne {acne:.1%}")
        assert acne > 0.05


def test_case6_the_transmitted_ray_starts_inside():
    """Glass ball r = 1, ray through the centre: the refracted ray meets the far side at t = 2."""
    glass = {"ka": 0, "kd": 0, "ks": 0, "kt": 1.0, "ior": 1.5}
    scene = make_scene({**AXIS_CAMERA, "render": {"max_depth": 2}, "material": {"glass": glass},
                        "object": [{"shape": "sphere", "center": [0, 0, 5], "radius": 1, "material": "glass"}]})
    primary = tracer.trace_pixel(scene, 1, 1).samples[0]
    inside = next(ray for ray in primary.children if ray.kind == "transmitted")
    print(f"case 6: transmitted ray meets the far side at t = {inside.hit.t!r}")
    assert inside.hit.t == pytest.approx(2.0, abs=1e-9) and not inside.hit.entering
    # naive: the offset always along the outward normal, as for a reflected ray
    P = pack(scene)
    p, n, T = (0.0, 0.0, 4.0), (0.0, 0.0, -1.0), (0.0, 0.0, 1.0)
    eps = offset_size(P, p, (0.0, 0.0, -2.0), 6.0)
    naive_origin = np.add(p, np.multiply(n, eps))
    t0, t1 = sphere_roots((0.0, 0.0, 5.0), 1.0, tuple(naive_origin), T)
    t_naive = t0 if t0 > 0 else t1
    print(f"case 6: naive offset outwards: the transmitted ray meets the ball again at t = {t_naive:.3g}")
    assert t_naive < 1e-6
