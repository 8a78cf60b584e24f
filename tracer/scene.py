"""The scene as data: frozen dataclasses, one per table of a scene file.

A scene is built by :func:`tracer.loader.load_scene` from TOML and never changed
afterwards; a variant is made with :func:`dataclasses.replace` (or
:meth:`Scene.with_settings`), which validates again. Every field has the
default of ``shared/spec/scene-format.md``, so a scene states only what it uses.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tracer.camera import Camera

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
    sampler: str = "grid"
    seed: int = 0
    background: Vec3 = (0.0, 0.0, 0.0)
    ambient: Vec3 = (1.0, 1.0, 1.0)
    gamma: float | None = None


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
class Sphere:
    center: Vec3 = (0.0, 0.0, 0.0)
    radius: float = 1.0


@dataclass(frozen=True)
class Plane:
    point: Vec3 = (0.0, 0.0, 0.0)
    normal: Vec3 = (0.0, 1.0, 0.0)


@dataclass(frozen=True)
class Box:
    """Axis-aligned (in object space) box from ``min`` to ``max``."""

    min: Vec3 = (-1.0, -1.0, -1.0)
    max: Vec3 = (1.0, 1.0, 1.0)


@dataclass(frozen=True)
class Triangle:
    vertices: tuple[Vec3, Vec3, Vec3] = ((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0))


@dataclass(frozen=True, eq=False)
class Mesh:
    """Triangles sharing vertices: ``vertices`` (V, 3) float, ``faces`` (F, 3) int."""

    vertices: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    faces: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), dtype=np.int64))
    file: str | None = None


Shape = Sphere | Plane | Box | Triangle | Mesh
SHAPES: dict[str, type] = {
    "sphere": Sphere,
    "plane": Plane,
    "box": Box,
    "triangle": Triangle,
    "mesh": Mesh,
}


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
    shape: Shape
    material: str = DEFAULT_MATERIAL_NAME
    name: str | None = None
    transform: Transform | None = None

    @property
    def kind(self) -> str:
        return next(k for k, v in SHAPES.items() if isinstance(self.shape, v))

    def label(self, index: int) -> str:
        """``name`` if given, else ``"sphere 2"``-style, as the ray trees show it."""
        return self.name if self.name else f"{self.kind} {index}"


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

    def with_settings(self, **changes) -> Scene:
        """A copy with image or render settings changed, checked like a scene file.

        Keys: ``width``, ``height`` (image) and any :class:`RenderSettings` field.
        """
        from tracer.loader import check_settings

        image_keys = {"width", "height"}
        image = dataclasses.replace(self.image, **{k: v for k, v in changes.items() if k in image_keys})
        render = dataclasses.replace(
            self.render, **{k: v for k, v in changes.items() if k not in image_keys}
        )
        check_settings(image, render, where="settings")
        return dataclasses.replace(self, image=image, render=render)
