"""The scene as data: frozen dataclasses, one per table of a scene file.

A scene is built by :func:`tracer.loader.load_scene` from TOML and never changed
afterwards; a variant is made with :func:`dataclasses.replace` (or
:meth:`Scene.with_settings`, which validates again). Every field has its
scene-file default (docs/scene-format.md), stated here once, so a scene states
only what it uses. The shapes are in :mod:`tracer.shapes`, one module each.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tracer import limits
from tracer.camera import Camera
from tracer.table import SceneError, show

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class Image:
    """Image size: cols 0..MAXCOL = width − 1, rows 0..MAXROW = height − 1 (slide 11)."""

    width: int = 320
    height: int = 240


@dataclass(frozen=True)
class RenderSettings:
    """How deep and how finely to trace (slides 24, 30–31)."""

    max_depth: int = 5
    min_contribution: float = 0.0
    samples_per_pixel: int = 1
    sampler: str = "grid"             # one of SAMPLERS
    seed: int = 0
    background: Vec3 = (0.0, 0.0, 0.0)
    ambient: Vec3 = (1.0, 1.0, 1.0)
    gamma: float | None = None


SAMPLERS = ("grid", "jitter")


@dataclass(frozen=True)
class Light:
    """A point light: position Lₗ and RGB intensity Iₗ (slide 25)."""

    position: Vec3 = (5.0, 5.0, -5.0)
    intensity: Vec3 = (1.0, 1.0, 1.0)


@dataclass(frozen=True)
class Checker:
    """Solid checker (the Whitted 1980 floor): ``color2`` where
    ⌊x/size⌋ + ⌊y/size⌋ + ⌊z/size⌋ is odd, in world coordinates."""

    color2: Vec3 = (0.0, 0.0, 0.0)
    size: float = 1.0


@dataclass(frozen=True)
class Material:
    """Phong and Whitted coefficients (slides 25–27).

    ``color`` is Od, ``specular_color`` Os, ``shininess`` the exponent n.
    """

    color: Vec3 = (1.0, 1.0, 1.0)
    specular_color: Vec3 = (1.0, 1.0, 1.0)
    ka: float = 0.1
    kd: float = 0.7
    ks: float = 0.2
    shininess: float = 32.0
    kr: float = 0.0
    kt: float = 0.0
    ior: float = 1.0
    checker: Checker | None = None


#: Material of an object that names none: a grey Phong surface.
DEFAULT_MATERIAL = Material(color=(0.8, 0.8, 0.8))
DEFAULT_MATERIAL_NAME = "default"


@dataclass(frozen=True)
class Transform:
    """Object → world: p_world = matrix · [p_object, 1] (scale, then rotate, then translate).

    The tracer carries each ray into object space by the inverse and each
    normal back by the inverse transpose (slide 14, "transforming an object
    equals applying the inverse transformation to the ray").
    """

    matrix: tuple[tuple[float, ...], ...]

    @property
    def array(self) -> np.ndarray:
        return np.array(self.matrix, dtype=np.float64)


@dataclass(frozen=True)
class SceneObject:
    shape: object                      # a tracer.shapes.<name>.Shape
    material: str = DEFAULT_MATERIAL_NAME
    name: str | None = None
    transform: Transform | None = None

    @property
    def kind(self) -> str:
        """The shape's scene-file name: sphere, plane, box, triangle, mesh, cylinder."""
        return self.shape.kind

    def label(self, index: int) -> str:
        """``name`` if given, else ``"sphere 2"``-style, as the ray trees show it."""
        return self.name if self.name else f"{self.kind} {index}"

    def world_bounds(self) -> np.ndarray | None:
        """Points in world space whose convex hull holds the object (its shape's
        ``bounds`` carried by its transform); None for an infinite one (a plane)."""
        from tracer import shapes  # noqa: PLC0415 -- the shape modules bring numba; a scene alone does not

        points = shapes.of(self.shape).bounds(self.shape)
        return None if points is None else self.to_world(points)

    def to_world(self, points) -> np.ndarray:
        """Object-space points (n, 3) carried to world space by the object's transform."""
        points = np.asarray(points, np.float64)
        if self.transform is None:
            return points
        m = self.transform.array
        return points @ m[:3, :3].T + m[:3, 3]


@dataclass(frozen=True)
class Scene:
    camera: Camera = field(default_factory=Camera)
    image: Image = field(default_factory=Image)
    render: RenderSettings = field(default_factory=RenderSettings)
    lights: tuple[Light, ...] = ()
    materials: dict[str, Material] = field(default_factory=dict)
    objects: tuple[SceneObject, ...] = ()
    source: Path | None = None
    warnings: tuple[str, ...] = ()

    def material_of(self, obj: SceneObject) -> Material:
        if obj.material == DEFAULT_MATERIAL_NAME and obj.material not in self.materials:
            return DEFAULT_MATERIAL
        return self.materials[obj.material]

    def with_settings(self, where: str = "settings", names: dict | None = None, **changes) -> Scene:
        """A copy with image or render settings changed, checked like a scene file.

        Keys: ``width``, ``height`` (image) and any :class:`RenderSettings` field.
        A refusal starts with ``where`` and calls each key by its ``names`` entry, if any.
        """
        image_keys = {"width", "height"}
        image = dataclasses.replace(self.image, **{k: v for k, v in changes.items() if k in image_keys})
        render = dataclasses.replace(
            self.render, **{k: v for k, v in changes.items() if k not in image_keys}
        )
        check_settings(image, render, where=where, names=names)
        scene = dataclasses.replace(self, image=image, render=render)
        growth = limits.growth_problem(scene)
        if growth:
            raise SceneError(f"{where}: {growth}")
        return scene


def check_samples(s: int, fail) -> None:
    """samples_per_pixel must be 1 or a square k² (slide 31: a k × k grid per pixel)."""
    k = math.isqrt(s)
    if k * k != s:
        fail(f"must be 1 or a square k*k (1, 4, 9, 16, ...), got {s}")


#: The integer settings: (least, most); the limits' reasons are in tracer.limits.
INTEGER_SETTINGS = {
    "width": (2, limits.MAX_SIDE), "height": (2, limits.MAX_SIDE),
    "max_depth": (0, limits.MAX_DEPTH), "samples_per_pixel": (1, limits.MAX_SAMPLES),
    "seed": (0, limits.INT64_MAX),
}


def check_settings(image: Image, render: RenderSettings, where: str = "settings",
                   names: dict | None = None) -> None:
    """Check settings changed outside a file (command-line overrides, the viewer), with the
    limits of a scene file; ``names`` calls a key otherwise (``{"max_depth": "--depth"}``)."""
    def fail(key, message):
        raise SceneError(f"{where}: {(names or {}).get(key, key)} {message}")
    for key, (least, most) in INTEGER_SETTINGS.items():
        value = getattr(image if key in ("width", "height") else render, key)
        if isinstance(value, bool) or not isinstance(value, int) or not least <= value <= most:
            fail(key, f"must be an integer from {least} to {most} ({limits.DOCS}), got {show(value)}")
    if image.width * image.height > limits.MAX_PIXELS:
        raise SceneError(f"{where}: width × height = {image.width} × {image.height} = "
                         f"{image.width * image.height:,} pixels, above the limit of {limits.MAX_PIXELS:,} "
                         f"(4096 × 4096; {limits.DOCS})")
    c = render.min_contribution
    if isinstance(c, bool) or not isinstance(c, (int, float)) or not (math.isfinite(c) and 0 <= c <= limits.MAX_MAGNITUDE):
        fail("min_contribution", f"must be a number from 0 to {limits.e(limits.MAX_MAGNITUDE)}, got {show(c)}")
    check_samples(render.samples_per_pixel, lambda m: fail("samples_per_pixel", m))
    if render.sampler not in SAMPLERS:
        fail("sampler", f"must be one of {', '.join(SAMPLERS)}, got {show(render.sampler)}")
