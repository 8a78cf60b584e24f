"""How the cost grows: time against image size, objects, triangles and lights, each with
the slope of a straight line fitted to log time against log size (1 = linear).

The scenes are generated (seeded), so every run measures the same geometry: a cloud of
spheres, a torus of n triangles (its hierarchy's build timed apart from tracing), the
Whitted scene with its light split into n.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

import tracer
from benchmarks.machine import Timing
from benchmarks.sweep import MAX_REPEATS, MIN_SECONDS, SceneTracer, Setting
from tracer.shapes.mesh import Mesh

CAMERA = {"vrp": [0.0, 0.0, 0.0], "vpn": [0.0, 0.0, 1.0], "up": [0.0, 1.0, 0.0],
          "window": [-1.2, 1.2, -0.9, 0.9], "eye": [0.0, 0.0, -3.0]}
LIGHT = {"position": [-4.0, 6.0, -6.0], "intensity": [0.9, 0.9, 0.9]}
MATTE = {"color": [0.8, 0.5, 0.3], "ka": 0.1, "kd": 0.7, "ks": 0.2, "shininess": 32}


def spheres_scene(n: int, width: int, height: int, seed: int = 12):
    """n spheres of equal size scattered (seeded) through the view: one light, no mirrors."""
    rng = np.random.default_rng(seed)
    side = math.ceil(n ** (1 / 3))
    radius = 0.9 / side
    centres = rng.uniform([-1.5, -1.1, 1.5], [1.5, 1.1, 4.5], (n, 3))
    objects = [{"shape": "sphere", "center": c.tolist(), "radius": radius, "material": "matte"} for c in centres]
    data = {"camera": CAMERA, "image": {"width": width, "height": height}, "render": {"max_depth": 1},
            "light": [LIGHT], "material": {"matte": MATTE}, "object": objects}
    return tracer.parse_scene(data, f"<{n} spheres>")


def torus(triangles: int, major: float = 1.0, minor: float = 0.4) -> tuple[np.ndarray, np.ndarray]:
    """A torus of about ``triangles`` triangles (rings × segments quads, two triangles each)."""
    segments = max(3, round(math.sqrt(triangles * 1.5)))
    rings = max(3, round(triangles / (2 * segments)))
    u = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    v = np.linspace(0.0, 2 * np.pi, rings, endpoint=False)
    U, V = np.meshgrid(u, v)
    ring = major + minor * np.cos(V)
    vertices = np.stack([ring * np.cos(U), minor * np.sin(V), ring * np.sin(U)], axis=-1).reshape(-1, 3)
    r, s = np.meshgrid(np.arange(rings), np.arange(segments), indexing="ij")
    a, b = r * segments + s, r * segments + (s + 1) % segments
    c, d = ((r + 1) % rings) * segments + s, ((r + 1) % rings) * segments + (s + 1) % segments
    faces = np.concatenate([np.stack([a, b, d], -1).reshape(-1, 3), np.stack([a, d, c], -1).reshape(-1, 3)])
    return vertices, faces.astype(np.int64)


def mesh_scene(triangles: int, width: int, height: int):
    """A torus of about n triangles, tilted towards the eye, one light."""
    data = {"camera": CAMERA, "image": {"width": width, "height": height}, "render": {"max_depth": 1},
            "light": [LIGHT], "material": {"matte": MATTE},
            "object": [{"shape": "mesh", "vertices": [[0, 0, 0], [1, 0, 0], [0, 1, 0]], "faces": [[0, 1, 2]],
                        "material": "matte", "transform": {"rotate": {"axis": [1.0, 0.0, 0.0], "degrees": 60.0},
                                                           "translate": [0.0, 0.0, 3.0]}}]}
    scene = tracer.parse_scene(data, f"<torus of {triangles} triangles>")
    vertices, faces = torus(triangles)
    return dataclasses.replace(scene, objects=(dataclasses.replace(scene.objects[0],
                                                                   shape=Mesh(vertices=vertices, faces=faces)),))


def lights_scene(n: int, width: int, height: int):
    """The Whitted scene with its lights replaced by n on a circle above it, sharing their light."""
    scene = tracer.load_scene()
    angles = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    lights = tuple(tracer.scene.Light(position=(4 * math.cos(a), 7.0, 3 + 4 * math.sin(a)),
                                      intensity=(1.2 / n,) * 3) for a in angles)
    return dataclasses.replace(scene, lights=lights).with_settings(width=width, height=height)


def slope(xs, ys) -> float:
    """d log y / d log x of the least-squares line."""
    return float(np.polyfit(np.log(xs), np.log(ys), 1)[0])


def measure(kind: str, sizes, make, width: int, height: int, repeats: int, x_of=None, fit_pack=False) -> dict:
    """Time ``make(n, width, height)`` traced at each n: the median of ``repeats`` runs, more
    for short ones as in the sweep; compile and packing off the clock, packing (a mesh's
    hierarchy) timed once beside it.
    ``x_of(scene, n)`` is what the slope is fitted against (n itself by default)."""
    points = []
    for n in sizes:
        scene = make(n, width, height)
        tr = SceneTracer(scene, scene.image.width, scene.image.height)
        setting = Setting(spp=1, max_depth=scene.render.max_depth)
        timing = Timing()
        while len(timing.runs) < repeats or (sum(timing.runs) < MIN_SECONDS and len(timing.runs) < MAX_REPEATS):
            _, rays, seconds = tr.render(setting)
            timing.runs.append(seconds)
        points.append({"n": n, "x": x_of(scene, n) if x_of else n, "timing": timing, "rays": rays,
                       "pack_seconds": tr.pack_seconds, "pixels": scene.image.width * scene.image.height})
    xs = [p["x"] for p in points]
    ys = [p["timing"].median for p in points]
    upper = len(xs) // 2
    packs = [p["pack_seconds"] for p in points]
    return {"kind": kind, "points": points, "slope": slope(xs, ys),
            "slope_upper": slope(xs[upper:], ys[upper:]) if len(xs) - upper >= 2 else None,
            "pack_slope": slope(xs, packs) if fit_pack and min(packs) > 0 else None}


def image_size(n: int, width: int, height: int):
    """The Whitted scene n pixels wide (4:3)."""
    return tracer.load_scene().with_settings(width=n, height=max(2, n * 3 // 4))


def run_scaling(config) -> list[dict]:
    w, h, r = config.scaling_width, config.scaling_height, config.repeats
    pixels = lambda scene, n: scene.image.width * scene.image.height  # noqa: E731
    return [measure("pixels", config.scaling_widths, image_size, w, h, r, x_of=pixels),
            measure("spheres", config.scaling_spheres, spheres_scene, w, h, r),
            measure("triangles", config.scaling_triangles, mesh_scene, w, h, r, fit_pack=True),
            measure("lights", config.scaling_lights, lights_scene, w, h, r)]
