"""float64 against float32: what the float32 build of the kernel (:mod:`tracer.float32`)
gains in time and loses in error, on the headline scene and on the numerical hard cases.

The sweep (:mod:`benchmarks.sweep`) traces a few settings of each scene in float32 as
well, against the same converged reference; here the headline scene is timed in both,
alternating, and each hard case's float32 image is compared with its float64 one (the
model's, which the test suite holds to the exact answers of docs/hard-cases.md).
"""

from __future__ import annotations

import math

import numpy as np

import tracer
from benchmarks.errors import image_error
from benchmarks.machine import Timing


def headline(scene, repeats: int) -> dict:
    """``tracer.render`` of ``scene`` in float64 and in float32, alternating after one
    warm-up each (compiling off the clock); the ratio of medians, each pair's ratio for
    its spread, and the float32 image's error against the float64 one."""
    images, times = {}, {p: Timing() for p in ("float64", "float32")}
    for precision in times:
        tracer.render(scene, precision=precision)
    for _ in range(repeats):
        for precision, timing in times.items():
            result = tracer.render(scene, precision=precision)
            timing.runs.append(result.seconds)
            images[precision] = result
    pairs = [a / b for a, b in zip(times["float64"].runs, times["float32"].runs)]
    return {"times": times, "rays": {p: r.rays.total for p, r in images.items()},
            "speedup": times["float64"].median / times["float32"].median, "low": min(pairs), "high": max(pairs),
            "error": image_error(images["float32"].image, images["float64"].image, scene.render.gamma)}


# --- the hard cases --------------------------------------------------------------------

_CAMERA = {"vpn": [0, -0.6, 1], "up": [0, 1, 0]}


def ball_on_floor(scale: float = 1.0, shift: float = 0.0, mesh: bool = False, glass: bool = False,
                  flat: bool = False, size=(64, 48)) -> tracer.Scene:
    """A ball resting on a tilted floor, lit from the side (hard cases 1–3 and 6): every
    length times ``scale``, then moved by (shift, shift, shift). ``mesh``: the floor as
    two triangles (a ray leaving them can meet them again, so the offset itself is put
    to the test); ``glass``: a glass ball; ``flat``: the ball squashed to a tenth in y
    (hard case 16, a transformed object)."""
    n = np.array([0.3, 1.0, 0.0]) / math.hypot(0.3, 1.0)
    s, at = scale, lambda p: (np.asarray(p, float) * scale + shift).tolist()
    if mesh:
        e1 = np.cross(n, [0.0, 0.0, 1.0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(n, e1)
        floor = {"shape": "mesh", "faces": [[0, 1, 2], [0, 2, 3]], "material": "floor",
                 "vertices": [at(100 * (a * e1 + b * e2)) for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1))]}
    else:
        floor = {"shape": "plane", "point": at([0, 0, 0]), "normal": n.tolist(), "material": "floor"}
    ball = {"shape": "sphere", "center": at(n), "radius": s, "material": "ball"}
    if flat:
        ball = {"shape": "sphere", "center": [0, 0, 0], "radius": 1.0, "material": "ball",
                "transform": {"scale": [s, 0.1 * s, s], "translate": at(0.1 * n)}}
    w = 1.8 * s
    return tracer.parse_scene({
        "camera": {**_CAMERA, "vrp": at([0, 0.6, 0]), "window": [-w, w, -0.75 * w, 0.75 * w], "eye": [0, 0, -6 * s]},
        "image": {"width": size[0], "height": size[1]}, "render": {"max_depth": 4},
        "light": [{"position": at([3, 4, -2])}],
        "material": {"floor": {"color": [1, 1, 1], "ka": 0.1, "kd": 0.7, "ks": 0,
                               "checker": {"color2": [0.2, 0.2, 0.6], "size": 0.5 * s}},
                     "ball": {"color": [0.9, 0.3, 0.2], "ka": 0.1, "kd": 0.6, "ks": 0.3, "shininess": 20}
                     | ({"kd": 0.1, "kt": 0.8, "ior": 1.5} if glass else {})},
        "object": [floor, ball],
    }, "hard-case.toml")


def corridor(scale: float = 1.0, shift: float = 0.0, depth: int = 60, size=(32, 24)) -> tracer.Scene:
    """Two facing mirrors ``2·scale`` apart (hard case 26): a pixel between them is
    c(1 − kr^(d+1))/(1 − kr) for kr = 0.85, colour c from the ambient term alone."""
    at = lambda p: (np.asarray(p, float) * scale + shift).tolist()
    mirror = {"color": [1, 1, 1], "ka": 1.0, "kd": 0, "ks": 0, "kr": 0.85}
    return tracer.parse_scene({
        "camera": {"vrp": at([0, 0, 0]), "vpn": [0, 0, 1], "up": [0, 1, 0], "window": [-0.1 * scale, 0.1 * scale,
                   -0.075 * scale, 0.075 * scale], "eye": [0, 0, -1.0 * scale]},
        "image": {"width": size[0], "height": size[1]}, "render": {"max_depth": depth, "ambient": [0.1, 0.1, 0.1]},
        "material": {"mirror": mirror},
        "object": [{"shape": "plane", "point": at([0, 0, 1]), "normal": [0, 0, -1], "material": "mirror"},
                   {"shape": "plane", "point": at([0, 0, -1]), "normal": [0, 0, 1], "material": "mirror"}],
    }, "corridor.toml")


#: (name, what it tests, the scene): the cases where rounding decides the picture.
def hard_cases() -> list[tuple[str, str, tracer.Scene]]:
    return [
        ("ball on floor", "the lecture's scale (cases 1–2)", ball_on_floor()),
        ("× 1e-3", "a millimetre-sized scene (case 2)", ball_on_floor(1e-3)),
        ("× 1e5", "a scene 100 km across (case 1)", ball_on_floor(1e5)),
        ("moved 1e2", "100 units from the origin (case 3)", ball_on_floor(shift=1e2)),
        ("moved 1e4", "10,000 units from the origin (case 3)", ball_on_floor(shift=1e4)),
        ("mesh floor", "a floor of two triangles, which rays can meet again (cases 3, 13)", ball_on_floor(mesh=True)),
        ("mesh floor moved 1e2", "the same, 100 units out", ball_on_floor(shift=1e2, mesh=True)),
        ("glass ball", "transmitted rays offset inwards (case 6)", ball_on_floor(glass=True)),
        ("flattened ball", "a transformed object, scale (1, 0.1, 1) (case 16)", ball_on_floor(flat=True)),
        ("facing mirrors", "60 bounces between two mirrors (case 26)", corridor()),
        ("facing mirrors × 1e-4", "the same, 2e-4 apart", corridor(1e-4)),
    ]


def run_hard_cases() -> list[dict]:
    """Each hard case traced in float64 and float32: the float32 image's error against the
    float64 one, and the rays each traced (the images are small: their times say little)."""
    rows = []
    for name, what, scene in hard_cases():
        results = {p: tracer.render(scene, precision=p) for p in ("float64", "float32")}
        rows.append({"case": name, "what": what, "width": scene.image.width, "height": scene.image.height,
                     **image_error(results["float32"].image, results["float64"].image, scene.render.gamma),
                     "rays64": results["float64"].rays.total, "rays32": results["float32"].rays.total})
    return rows
