"""When to stop (slide 24): depth and contribution, on closed-form series (hard case 26)."""

import math

import numpy as np
import pytest

import tracer

from conftest import make_scene

KR, C = 0.9, 0.1


def corridor(**render):
    """Two facing mirrors z = ±1; the eye between them looks along +z. Each bounce adds
    the ambient c = ka·Ia·Od = 0.1 and passes on kr = 0.9 (no lights, black sky)."""
    return make_scene({
        "camera": {"vrp": [0, 0, 0.5], "vpn": [0, 0, 1], "window": [-0.1, 0.1, -0.1, 0.1], "eye": [0, 0, -1]},
        "image": {"width": 3, "height": 3},
        "render": render,
        "material": {"mirror": {"color": [1, 1, 1], "ka": C, "kd": 0, "ks": 0, "kr": KR}},
        "object": [{"shape": "plane", "point": [0, 0, 1], "normal": [0, 0, -1], "material": "mirror"},
                   {"shape": "plane", "point": [0, 0, -1], "normal": [0, 0, 1], "material": "mirror"}],
    })


@pytest.mark.parametrize("depth", [0, 1, 2, 5, 20, 100, 300])
def test_two_mirrors_sum_the_geometric_series_to_depth(depth):
    expected = C * (1 - KR ** (depth + 1)) / (1 - KR)
    color = tracer.trace_pixel(corridor(max_depth=depth), 1, 1).color
    np.testing.assert_allclose(color, expected, rtol=1e-12)


@pytest.mark.parametrize("tau", [1e-1, 1e-3, 1e-6])
def test_two_mirrors_stop_at_the_contribution_threshold(tau):
    tree = tracer.trace_pixel(corridor(max_depth=10_000, min_contribution=tau), 1, 1)
    bounces = tree.rays["reflected"]
    assert bounces == math.ceil(math.log(tau) / math.log(KR)) - 1   # weights 0.9^k ≥ τ, k ≥ 1
    infinite = C / (1 - KR)
    error = infinite - tree.color[0]
    assert 0 < error <= C * tau / (1 - KR)
    deepest = list(tree.walk())[-1]
    assert deepest.stop == "contribution"


def test_tir_trapped_in_a_ball_stops_at_max_depth_without_recursion_limits():
    """A ray inside a glass ball passing the centre at more than r/ior reflects totally for
    ever (every chord meets the surface at the same angle); the explicit
    stack walks 2000 bounces without Python's recursion limit (hard case 21)."""
    scene = make_scene({
        "camera": {"vrp": [0, 0, 0], "vpn": [0, 0, 1], "window": [-1, 1, -1, 1], "eye": [0, 0, -0.9]},
        "image": {"width": 3, "height": 3},
        "render": {"max_depth": 2000},
        "material": {"glass": {"ka": 0, "kd": 0, "ks": 0, "kt": 1.0, "ior": 1.5}},
        "object": [{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": "glass"}],
    })
    tree = tracer.trace_pixel(scene, 2, 0)   # its distance from the centre 0.786 > r/ior: TIR
    rays = list(tree.walk())
    assert rays[1].tir and all(r.tir for r in rays[1:])
    assert len(rays) == 2001 and rays[-1].stop == "depth"
    assert all(np.isfinite(r.color).all() for r in rays)


def test_ray_casting_is_max_depth_zero(whitted):
    result = tracer.render(whitted.with_settings(width=40, height=30, max_depth=0))
    assert result.rays.reflected == result.rays.transmitted == 0
