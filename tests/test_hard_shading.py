"""Refraction, shading, output, camera and recursion: hard cases 17-26 of
docs/hard-cases.md. Each test measures the tracer and, beside it, the naive
variant, which must show the problem. ``pytest -s`` prints the figures."""

import math
import sys

import numpy as np
import pytest

import tracer
from tracer.camera import Camera, CameraError
from tracer.kernel.shade import offset_size, phong_power, refract, spawn
from tracer.kernel.dispatch import first_hit
from tracer.loader import SceneError
from tracer.output import to_8bit, write_image
from tracer.pack import pack

from conftest import AXIS_CAMERA, make_scene


def unit_rows(x):
    return x / np.linalg.norm(x, axis=-1, keepdims=True)


def naive_refract(d, n, eta):
    """T = ηD + (η cos θi − √k)N with k = 1 − η²(1 − cos²θi), no normalisation, k ≤ 0 → TIR."""
    cos_i = -np.sum(d * n, axis=-1)
    k = 1 - eta * eta * (1 - cos_i * cos_i)
    with np.errstate(invalid="ignore"):
        T = eta * d + (eta * cos_i - np.sqrt(k))[..., None] * n
    return T, k <= 0


def test_case17_refracted_directions_are_unit():
    rng = np.random.default_rng(17)
    n = unit_rows(rng.normal(size=(3000, 3)))
    d = unit_rows(rng.normal(size=(3000, 3)))
    d = np.where((np.sum(d * n, axis=1) > 0)[:, None], -d, d)       # D meets N head-on
    worst, refracted = 0.0, 0
    for eta in (1 / 1.5, 1.5, 1 / 2.42, 1.33):
        for di, ni in zip(d, n):
            T, tir = refract(tuple(di), tuple(ni), eta)
            if not tir:
                refracted += 1
                worst = max(worst, abs(math.hypot(*T) - 1))
    # naive: D as the model's primary direction dir_ij = ((u, v, 0) − e)M, not normalised
    raw = d * rng.uniform(1.5, 3.0, (3000, 1))
    T, tir = naive_refract(raw, n, 1 / 1.5)
    naive = np.abs(np.linalg.norm(T[~tir], axis=1) - 1).max()
    print(f"case 17: max ||T| - 1| over {refracted} refractions: tracer {worst:.1e}, naive (D not unit) {naive:.2f}")
    assert worst <= 1e-12 and naive > 0.1


def test_case18_exactly_the_critical_angle():
    """Glass → air at θc = asin(1/η) and its neighbours 1e-17 apart: T finite and unit, or
    TIR; a transmitted ray spawned from the ball never meets it again."""
    P = pack(make_scene({"object": [{"shape": "sphere", "center": [0, 0, 0], "radius": 1}]}))
    p, n_out, eta = (0.0, 0.0, 1.0), (0.0, 0.0, 1.0), 1.5
    angles = math.asin(1 / eta) + np.arange(-300, 301) * 1e-17
    tir_count, rehits = 0, 0
    for theta in angles:
        D = (math.sin(theta), 0.0, math.cos(theta))          # from inside, leaving through the top
        T, tir = refract(D, (0.0, 0.0, -1.0), eta)
        tir_count += tir
        if not tir:
            assert np.isfinite(T).all() and abs(math.hypot(*T) - 1) <= 1e-12
            start = spawn(p, n_out, T, offset_size(P, p, tuple(np.subtract(p, D)), 1.0))
            rehits += math.isfinite(first_hit(P, 0, start, T, math.inf)[0])
    # naive: TIR judged on η·|D × N| > 1, but cos θt from 1 − η²(1 − (D·N)²): two sines disagree
    d = np.c_[np.sin(angles), np.zeros_like(angles), np.cos(angles)]
    with np.errstate(invalid="ignore"):
        not_tir = eta * np.abs(d[:, 0]) <= 1
        cos_t = np.sqrt(1 - eta * eta * (1 - d[:, 2] ** 2))
    naive_nan = int(np.isnan(cos_t[not_tir]).sum())
    print(f"case 18: {len(angles)} rays at θc: tracer TIR {tir_count}, refracted {len(angles) - tir_count} "
          f"(all unit), re-hits {rehits}; naive NaN directions {naive_nan}")
    assert rehits == 0 and 0 < tir_count < len(angles)
    assert naive_nan > 0


def test_case19_eta_one_is_invisible_and_never_tir():
    scene = make_scene({**AXIS_CAMERA, "image": {"width": 48, "height": 48}, "render": {"background": [0.2, 0.4, 0.6]},
                        "light": [{"position": [2, 3, -1]}],
                        "material": {"matched": {"ka": 0, "kd": 0, "ks": 0, "kt": 1.0, "ior": 1.0}},
                        "object": [{"shape": "sphere", "center": [0, 0, 3], "radius": 1.5, "material": "matched"}]})
    result = tracer.render(scene)
    error = np.abs(result.image - [0.2, 0.4, 0.6]).max()
    # grazing incidence: cos θi from 1e-12 to 1e-4
    cos_i = np.geomspace(1e-12, 1e-4, 2000)
    d = np.c_[np.sqrt(1 - cos_i ** 2), np.zeros_like(cos_i), -cos_i]
    n = np.tile([0.0, 0.0, 1.0], (2000, 1))
    _, naive_tir = naive_refract(d, n, 1.0)
    tracer_tir = sum(refract(tuple(di), (0.0, 0.0, 1.0), 1.0)[1] for di in d)
    print(f"case 19: index-matched ball: max |image - background| = {error:.1e} ({result.rays.transmitted} "
          f"transmitted rays); grazing TIR flagged: tracer {tracer_tir}/2000, naive {naive_tir.sum()}/2000")
    assert error <= 1e-15 and result.rays.transmitted > 0 and tracer_tir == 0
    assert naive_tir.sum() > 100


@pytest.mark.parametrize("ior", [-0.0, -1e-300, -1.0])
def test_case20_non_positive_ior_is_refused(ior):
    with pytest.raises(SceneError, match=r"material 'm': ior must be > 0"):
        make_scene({"material": {"m": {"kt": 0.5, "ior": ior}}})
    # naive, with η = 1/ior < 0: the ray bends to the wrong side of the normal (Snell broken)
    d, n = np.array([[0.6, -0.8, 0.0]]), np.array([[0.0, 1.0, 0.0]])
    T, _ = naive_refract(d, n, 1 / -1.5)
    print(f"case 20: ior = {ior}: refused at load; naive with ior = -1.5: tangential part of D "
          f"{d[0, 0]:.2f}, of T {T[0, 0]:.2f}")
    assert T[0, 0] * d[0, 0] < 0


def test_case21_tir_trapped_in_a_ball_beyond_the_recursion_limit():
    depth = 3 * sys.getrecursionlimit()
    scene = make_scene({
        "camera": {"vrp": [0, 0, 0], "vpn": [0, 0, 1], "window": [-1, 1, -1, 1], "eye": [0, 0, -0.9]},
        "image": {"width": 3, "height": 3}, "render": {"max_depth": depth},
        "material": {"glass": {"ka": 0, "kd": 0, "ks": 0, "kt": 1.0, "ior": 1.5}},
        "object": [{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": "glass"}]})
    tree = tracer.trace_pixel(scene, 2, 0)
    rays = list(tree.walk())
    image = tracer.render(scene).image

    def naive(o, d, level):                        # the recursion written as the slide has it
        if level > depth:
            return 0.0
        p = unit_rows(o - 2 * np.dot(o, d) * d)    # the other root of |o + t d| = 1, o on the ball
        return 0.0 + 1.0 * naive(p, unit_rows(d - 2 * np.dot(d, p) * p), level + 1)

    start = np.array(rays[1].origin) / np.linalg.norm(rays[1].origin)
    with pytest.raises(RecursionError):
        naive(start, np.array(rays[1].direction), 1)
    print(f"case 21: max_depth {depth} (recursion limit {sys.getrecursionlimit()}): tracer {len(rays)} rays, "
          f"last stop '{rays[-1].stop}'; naive recursion: RecursionError")
    assert len(rays) == depth + 1 and rays[-1].stop == "depth" and np.isfinite(image).all()


def test_case22_phong_degeneracies():
    with np.errstate(invalid="ignore"):
        naive = np.power(-0.5, 10.5)
    assert phong_power(0.0, 10.5) == 0.0 and phong_power(0.0, 0.0) == 1.0
    assert phong_power(0.3, 10.5) == pytest.approx(0.3 ** 10.5, rel=1e-15)
    # R·V < 0 with a fractional exponent, and a light exactly at the centre pixel's hit point
    matte = {"color": [1, 0.5, 0.25], "ka": 0.1, "kd": 0.6, "ks": 0.3, "shininess": 10.5}
    scene = make_scene({**AXIS_CAMERA, "image": {"width": 15, "height": 15},
                        "light": [{"position": [0, 0, 4]}, {"position": [0, -3, 8]}],
                        "material": {"m": matte},
                        "object": [{"shape": "sphere", "center": [0, 0, 5], "radius": 1, "material": "m"}]})
    image = tracer.render(scene).image
    centre = tracer.trace_pixel(scene, 7, 7)
    with np.errstate(invalid="ignore", divide="ignore"):
        to_light = np.array([0.0, 0.0, 4.0]) - centre.samples[0].hit.point
        naive_l = to_light / np.linalg.norm(to_light)
    print(f"case 22: np.power(-0.5, 10.5) = {naive}; light at the hit point: naive L = {naive_l}, "
          f"tracer pixel {centre.color} (ambient only), image finite: {np.isfinite(image).all()}")
    assert np.isnan(naive) and np.isnan(naive_l).all()
    assert np.isfinite(image).all()
    np.testing.assert_allclose(centre.color, 0.1 * np.array(matte["color"]), rtol=1e-14)


def test_case23_output_conversion_clips_and_rounds(tmp_path):
    values = np.array([[[306 / 255, np.nan, -1 / 255], [0.5, 1.0, 0.0]]])
    with np.errstate(invalid="ignore"):
        naive = (values * 255).astype(np.uint8)
    print(f"case 23: 306, NaN, -1 -> tracer {to_8bit(values)[0, 0].tolist()}, naive astype(uint8) "
          f"{naive[0, 0].tolist()}")
    np.testing.assert_array_equal(to_8bit(values), [[[255, 0, 0], [128, 255, 0]]])
    assert naive[0, 0, 0] == 50 and naive[0, 0, 2] == 255
    from PIL import Image
    written = np.asarray(Image.open(write_image(tmp_path / "x.png", values)))
    np.testing.assert_array_equal(written, to_8bit(values))


@pytest.mark.parametrize("gamma", [None, 2.2, 0.5])
def test_case23_the_compiled_conversion_is_numpy_s_formula_value_for_value(gamma):
    """to_8bit is one compiled loop; it must give what the documented numpy formula gives
    for every value: the ends, NaN, ±inf, the smallest numbers, and each level's half-way
    point (which rounds to even), in float64 and float32 images and strided views."""
    rng = np.random.default_rng(23)
    special = [np.nan, np.inf, -np.inf, -0.0, 0.0, 1.0, np.nextafter(1.0, 2.0), 5e-324, -5e-324, 1e300, -1e300]
    values = np.concatenate([special, (np.arange(256) + 0.5) / 255, rng.uniform(-0.5, 1.5, 30_000)])
    image = values[: len(values) // 3 * 3].reshape(-1, 1, 3)

    def numpy_formula(x):
        x = np.clip(np.nan_to_num(np.asarray(x, np.float64), nan=0.0, posinf=1.0, neginf=0.0), 0.0, 1.0)
        return np.rint(255.0 * (x ** (1.0 / gamma) if gamma else x)).astype(np.uint8)

    with np.errstate(over="ignore"):
        single = image.astype(np.float32)
    for x in (image, single, image[::2], image.reshape(1, -1, 3)[:, ::3]):
        np.testing.assert_array_equal(to_8bit(x, gamma), numpy_formula(x))


def test_case24_up_parallel_to_n_never_gives_nan():
    def naive_v(up, n):
        up, n = np.array(up, float), np.array(n, float) / np.linalg.norm(n)
        with np.errstate(invalid="ignore"):
            up_prime = up - (up @ n) * n
            return up_prime / np.linalg.norm(up_prime)

    for up in [(0, 0, 1), (0, 0, -2), (1e-7, 0, 1)]:
        with pytest.raises(CameraError, match="parallel"):
            Camera(vpn=(0, 0, 1), up=up)
    with pytest.raises(SceneError, match="parallel"):
        make_scene({"camera": {"angles": [0, 0], "up": [0, 0, 1]}})
    near = Camera(vpn=(0, 0, 1), up=(2e-6, 0, 1))                   # just above the threshold: accepted
    np.testing.assert_allclose(near.v, [1, 0, 0], atol=1e-15)
    image = tracer.render(make_scene({"camera": {"vpn": [0, 0, 1], "up": [2e-6, 0, 1]}, "image": {"width": 8, "height": 6},
                                      "object": [{"shape": "sphere", "center": [0, 0, 3]}]})).image
    nan_v = naive_v((0, 0, 1), (0, 0, 1))
    print(f"case 24: up = n: tracer refuses; naive v = {nan_v}; up 2e-6 off n: image finite {np.isfinite(image).all()}")
    assert np.isnan(nan_v).all() and np.isfinite(image).all()


def test_case25_non_unit_inputs_give_the_same_image():
    def scene(vpn, up, normal):
        return make_scene({"camera": {"vrp": [0, 0.5, 0], "vpn": vpn, "up": up, "window": [-1, 1, -0.75, 0.75]},
                           "image": {"width": 32, "height": 24}, "light": [{"position": [2, 4, -3]}],
                           "object": [{"shape": "plane", "point": [0, -1, 0], "normal": normal},
                                      {"shape": "sphere", "center": [0.3, 0, 4], "radius": 1}]})

    base = tracer.render(scene([0.1, -0.2, 1], [0, 1, 0], [0.1, 1, 0])).image
    worst = 0.0
    for k in (1e-3, 7.0, 1e5):
        other = tracer.render(scene([0.1 * k, -0.2 * k, k], [0, 3 * k, 0], [0.1 * k, k, 0])).image
        worst = max(worst, float(np.abs(other - base).max()))
    # naive: M built from vpn as given (|n| = 7), so the primary directions change
    cam = Camera(vrp=(0, 0.5, 0), vpn=(0.1, -0.2, 1), window=(-1, 1, -0.75, 0.75))
    w, h = 32, 24
    j, i = np.mgrid[0:h, 0:w]
    good = unit_rows(cam.primary_direction(i, j, w, h))
    M = np.vstack([cam.u, cam.v, 7.0 * cam.n])
    naive = unit_rows((cam.pixel_point(i, j, w, h) - cam.eye) @ M)
    naive_angle = float(np.arccos(np.clip(np.sum(good * naive, axis=-1), -1, 1)).max())
    print(f"case 25: vpn, up, plane normal scaled by 1e-3..1e5: max image difference {worst:.1e}; "
          f"naive unnormalised n: primary rays off by up to {naive_angle:.2f} rad")
    assert worst <= 1e-12 and naive_angle > 0.1


C, KR = 0.1, 0.9


def corridor(scale: float, shift: float, depth: int):
    """Two facing mirrors z = shift ± scale; the eye between them looks along +z."""
    return make_scene({
        "camera": {"vrp": [0, 0, shift + 0.5 * scale], "vpn": [0, 0, 1], "eye": [0, 0, -scale],
                   "window": [-0.1 * scale, 0.1 * scale, -0.1 * scale, 0.1 * scale]},
        "image": {"width": 3, "height": 3}, "render": {"max_depth": depth},
        "material": {"mirror": {"color": [1, 1, 1], "ka": C, "kd": 0, "ks": 0, "kr": KR}},
        "object": [{"shape": "plane", "point": [0, 0, shift + scale], "normal": [0, 0, -1], "material": "mirror"},
                   {"shape": "plane", "point": [0, 0, shift - scale], "normal": [0, 0, 1], "material": "mirror"}]})


def naive_corridor(scale: float, depth: int, t_min: float = 1e-4) -> float:
    """The same series with a fixed t_min: each bounce must travel more than t_min."""
    z, dz, total, weight = 0.5 * scale, 1.0, 0.0, 1.0
    for _ in range(depth + 1):
        t = (scale * dz - z) / dz           # to the mirror ahead
        if not t > t_min:
            break
        total += weight * C
        z, dz, weight = scale * dz, -dz, weight * KR
    return total


@pytest.mark.parametrize("scale, shift", [(1e-5, 0.0), (1.0, 1e5), (1e5, 0.0)])
def test_case26_two_facing_mirrors_at_any_scale(scale, shift):
    depth = 60
    expected = C * (1 - KR ** (depth + 1)) / (1 - KR)
    color = tracer.trace_pixel(corridor(scale, shift, depth), 1, 1).color
    naive = naive_corridor(scale, depth)
    print(f"case 26: mirrors {2 * scale:g} apart, moved {shift:g}: tracer relative error "
          f"{abs(color[0] - expected) / expected:.1e}, naive t_min = 1e-4 {abs(naive - expected) / expected:.1e}")
    np.testing.assert_allclose(color, expected, rtol=1e-12)
    if scale < 1e-4:
        assert abs(naive - expected) / expected > 0.5
