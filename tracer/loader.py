"""Scene files (TOML) → :class:`tracer.scene.Scene`, refusing what cannot be traced.

A scene is data, never code: ``tomllib`` parses it and this module checks every
key. A refusal is one :class:`SceneError` whose message names the file, the
table, the key and the valid choices, e.g.::

    scene.toml: object 3 (sphere): radius must be > 0, got -1

Objects and lights are numbered from 0 in file order, as in the ray-tree JSON.
Legal but surprising scenes load with ``Scene.warnings`` filled in.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np

from tracer.camera import Camera, CameraError, angles_to_vpn
from tracer.surprises import surprises
from tracer.table import SceneError, Table as _Table, did_you_mean as _did_you_mean, show as _show
from tracer.scene import (
    DEFAULT_MATERIAL,
    DEFAULT_MATERIAL_NAME,
    SHAPES,
    Box,
    Checker,
    Image,
    Light,
    Material,
    Mesh,
    Plane,
    RenderSettings,
    Scene,
    SceneObject,
    Sphere,
    Transform,
    Triangle,
)

ASSETS = Path(__file__).resolve().parent.parent / "assets"
DEFAULT_SCENE = ASSETS / "scenes" / "whitted.toml"

TABLES = ("camera", "image", "render", "light", "material", "object")
SAMPLERS = ("grid", "jitter")
# Relative size below which a transform's linear part counts as singular.
SINGULAR_TOLERANCE = 1e-12


def load_scene(path: str | Path | None = None) -> Scene:
    """Read a scene file; ``None`` reads the built-in Whitted 1980 scene."""
    path = Path(path) if path is not None else DEFAULT_SCENE
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SceneError(f"{path}: no such scene file") from None
    except (OSError, UnicodeDecodeError) as error:
        raise SceneError(f"{path}: cannot read the scene file: {error}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise SceneError(f"{path}: TOML syntax error: {error}") from None
    return parse_scene(data, path)


def parse_scene(data: dict, source: str | Path = "<scene>") -> Scene:
    """Check a parsed TOML document (a dict) and build the :class:`Scene`."""
    file = str(source)
    base = Path(source).parent if isinstance(source, Path) else Path(".")
    for key in data:
        if key not in TABLES:
            raise SceneError(
                f"{file}: unknown table [{key}]{_did_you_mean(key, TABLES)}; valid tables: "
                "[camera], [image], [render], [[light]], [material.NAME], [[object]]"
            )
    camera = _camera(_Table(file, "[camera]", data.get("camera", {}),
                            ("vrp", "vpn", "angles", "up", "window", "eye")))
    image = _image(_Table(file, "[image]", data.get("image", {}), ("width", "height")))
    render = _render(_Table(file, "[render]", data.get("render", {}), tuple(
        ("max_depth", "min_contribution", "samples_per_pixel", "sampler", "seed",
         "background", "ambient", "gamma"))))
    lights = tuple(_light(_Table(file, f"light {k}", t, ("position", "intensity")))
                   for k, t in enumerate(_array_of_tables(file, data, "light")))
    materials = _materials(file, data.get("material", {}))
    objects, warnings = [], []
    for k, t in enumerate(_array_of_tables(file, data, "object")):
        objects.append(_object(file, base, k, t, materials, warnings))
    scene = Scene(camera=camera, image=image, render=render, lights=lights, materials=materials,
                  objects=tuple(objects), source=Path(source) if isinstance(source, Path) else None)
    warnings += surprises(scene)
    return Scene(**{**scene.__dict__, "warnings": tuple(f"{file}: {w}" for w in warnings)})


def _array_of_tables(file: str, data: dict, key: str) -> list:
    tables = data.get(key, [])
    if not isinstance(tables, list):
        raise SceneError(f"{file}: [{key}] must be an array of tables, written [[{key}]]")
    return tables


def _camera(t: _Table) -> Camera:
    if t.has("vpn") and t.has("angles"):
        t.fail("gives both vpn and angles: give the view-plane normal one way only")
    if t.has("angles"):
        phi, theta = t.vector("angles", None, length=2)
        vpn, vpn_key = angles_to_vpn(phi, theta), "angles"
    else:
        vpn, vpn_key = t.direction("vpn", (0.0, 0.0, 1.0)), "vpn"
    up = t.direction("up", (0.0, 1.0, 0.0))
    window = t.vector("window", (-1.0, 1.0, -0.75, 0.75), length=4)
    wl, wr, wb, wt = window
    if not (wl < wr and wb < wt):
        t.fail(f"must have wl < wr and wb < wt, got {list(window)}", "window")
    eye = t.vector("eye", (0.0, 0.0, -2.0))
    if not eye[2] < 0:
        t.fail(f"en (the third component) must be < 0: the eye sits behind the view plane, got {list(eye)}", "eye")
    try:
        return Camera(vrp=t.vector("vrp", (0.0, 0.0, 0.0)), vpn=vpn, up=up, window=window, eye=eye)
    except CameraError as error:
        t.fail(f"{error} (from {vpn_key} and up)", "up")


def _image(t: _Table) -> Image:
    image = Image(width=t.integer("width", 320, minimum=2), height=t.integer("height", 240, minimum=2))
    return image


def _render(t: _Table) -> RenderSettings:
    render = RenderSettings(
        max_depth=t.integer("max_depth", 5, minimum=0),
        min_contribution=t.number("min_contribution", 0.0, minimum=0),
        samples_per_pixel=t.integer("samples_per_pixel", 1, minimum=1),
        sampler=t.string("sampler", "grid", SAMPLERS),
        seed=t.integer("seed", 0, minimum=0),
        background=t.color("background", (0.0, 0.0, 0.0)),
        ambient=t.color("ambient", (1.0, 1.0, 1.0)),
        gamma=t.number("gamma", None, above=0) if t.has("gamma") else None,
    )
    _check_samples(render.samples_per_pixel, lambda m: t.fail(m, "samples_per_pixel"))
    return render


def _check_samples(s: int, fail):
    k = math.isqrt(s)
    if k * k != s:
        fail(f"must be 1 or a square k*k (1, 4, 9, 16, ...), got {s}")


def check_settings(image: Image, render: RenderSettings, where: str = "settings"):
    """Check settings changed outside a file (command-line overrides, the viewer)."""
    def fail(message):
        raise SceneError(f"{where}: {message}")
    for key in ("width", "height"):
        value = getattr(image, key)
        if not isinstance(value, int) or value < 2:
            fail(f"{key} must be an integer >= 2, got {value}")
    if not isinstance(render.max_depth, int) or render.max_depth < 0:
        fail(f"max_depth must be an integer >= 0, got {render.max_depth}")
    if not (math.isfinite(render.min_contribution) and render.min_contribution >= 0):
        fail(f"min_contribution must be >= 0, got {render.min_contribution}")
    if not isinstance(render.samples_per_pixel, int) or render.samples_per_pixel < 1:
        fail(f"samples_per_pixel must be an integer >= 1, got {render.samples_per_pixel}")
    _check_samples(render.samples_per_pixel, lambda m: fail(f"samples_per_pixel {m}"))
    if render.sampler not in SAMPLERS:
        fail(f"sampler must be one of {', '.join(SAMPLERS)}, got '{render.sampler}'")


def _light(t: _Table) -> Light:
    return Light(position=t.vector("position", (5.0, 5.0, -5.0)), intensity=t.color("intensity", (1.0, 1.0, 1.0)))


MATERIAL_KEYS = ("color", "specular_color", "ka", "kd", "ks", "shininess", "kr", "kt", "ior", "checker")


def _materials(file: str, tables) -> dict[str, Material]:
    if not isinstance(tables, dict):
        raise SceneError(f"{file}: [material] must hold named tables, written [material.NAME]")
    materials = {}
    for name, data in tables.items():
        t = _Table(file, f"material '{name}'", data, MATERIAL_KEYS)
        checker = None
        if t.has("checker"):
            c = _Table(file, f"material '{name}': checker", t.data["checker"], ("color2", "size"))
            checker = Checker(color2=c.color("color2", (0.0, 0.0, 0.0)), size=c.number("size", 1.0, above=0))
        materials[name] = Material(
            color=t.color("color", (1.0, 1.0, 1.0)),
            specular_color=t.color("specular_color", (1.0, 1.0, 1.0)),
            ka=t.number("ka", 0.1, minimum=0), kd=t.number("kd", 0.7, minimum=0),
            ks=t.number("ks", 0.2, minimum=0), shininess=t.number("shininess", 32.0, minimum=0),
            kr=t.number("kr", 0.0, minimum=0), kt=t.number("kt", 0.0, minimum=0),
            ior=t.number("ior", 1.0, above=0), checker=checker,
        )
    return materials


SHAPE_KEYS = {
    "sphere": ("center", "radius"),
    "plane": ("point", "normal"),
    "box": ("min", "max"),
    "triangle": ("vertices",),
    "mesh": ("file", "vertices", "faces"),
}
COMMON_KEYS = ("shape", "material", "name", "transform")


def _object(file: str, base: Path, k: int, data, materials: dict, warnings: list) -> SceneObject:
    if not isinstance(data, dict):
        raise SceneError(f"{file}: object {k}: must be a table, written [[object]]")
    if "shape" not in data:
        raise SceneError(f"{file}: object {k}: shape is missing; valid shapes: {', '.join(SHAPES)}")
    kind = data["shape"]
    if kind not in SHAPES:
        raise SceneError(
            f"{file}: object {k}: shape must be one of {', '.join(SHAPES)}, got {_show(kind)}"
            + (_did_you_mean(kind, SHAPES) if isinstance(kind, str) else "")
        )
    t = _Table(file, f"object {k} ({kind})", data, COMMON_KEYS + SHAPE_KEYS[kind])
    material = t.string("material", DEFAULT_MATERIAL_NAME)
    if material not in materials and material != DEFAULT_MATERIAL_NAME:
        valid = ", ".join(materials) or "none are defined"
        t.fail(f"names no material '{material}'{_did_you_mean(material, materials)}; defined: {valid}", "material")
    t.base = base
    shape = _shape(t, kind, warnings)
    transform = _transform(t) if t.has("transform") else None
    return SceneObject(shape=shape, material=material, name=t.string("name", None), transform=transform)


def _shape(t: _Table, kind: str, warnings: list):
    if kind == "sphere":
        return Sphere(center=t.vector("center", (0.0, 0.0, 0.0)), radius=t.number("radius", 1.0, above=0))
    if kind == "plane":
        normal = t.direction("normal", (0.0, 1.0, 0.0))
        return Plane(point=t.vector("point", (0.0, 0.0, 0.0)), normal=tuple(np.divide(normal, np.linalg.norm(normal)).tolist()))
    if kind == "box":
        lo, hi = t.vector("min", (-1.0, -1.0, -1.0)), t.vector("max", (1.0, 1.0, 1.0))
        if not all(a < b for a, b in zip(lo, hi)):
            t.fail(f"must be < max on every axis, got min {list(lo)}, max {list(hi)}", "min")
        return Box(min=lo, max=hi)
    if kind == "triangle":
        vertices = _vertex_list(t, "vertices", exactly=3)
        if _doubled_areas(np.array(vertices), np.array([[0, 1, 2]]))[0] == 0:
            warnings.append(f"{t.name}: the triangle has zero area, so no ray can hit it")
        return Triangle(vertices=tuple(vertices))
    return _mesh(t, warnings)


def _vertex_list(t: _Table, key: str, exactly: int | None = None) -> list:
    value = t.data.get(key)
    if not isinstance(value, list) or (exactly is not None and len(value) != exactly):
        count = f"{exactly} " if exactly else ""
        t.fail(f"must be a list of {count}[x, y, z] points, got {_show(value)}", key)
    return [t.vector(key, None, value=v) for v in value]


def _doubled_areas(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    a, b, c = (vertices[faces[:, m]] for m in range(3))
    return np.linalg.norm(np.cross(b - a, c - a), axis=-1)


def _mesh(t: _Table, warnings: list) -> Mesh:
    if t.has("file") == t.has("vertices"):
        t.fail("needs either file = \"...\" or inline vertices and faces (one of the two)")
    if t.has("file"):
        vertices, faces = _read_mesh_file(t)
        name = t.data["file"]
    else:
        if not t.has("faces"):
            t.fail("gives vertices but no faces = [[0, 1, 2], ...]")
        vertices = np.array(_vertex_list(t, "vertices"), dtype=np.float64).reshape(-1, 3)
        faces = t.data["faces"]
        if not isinstance(faces, list) or not all(
            isinstance(f, list) and len(f) == 3 and all(isinstance(x, int) and not isinstance(x, bool) for x in f)
            for f in faces
        ):
            t.fail(f"must be a list of [a, b, c] vertex indices, got {_show(faces)}", "faces")
        faces = np.array(faces, dtype=np.int64).reshape(-1, 3)
        name = None
    if faces.size and (faces.min() < 0 or faces.max() >= len(vertices)):
        t.fail(f"index out of range: faces must index 0..{len(vertices) - 1}, got {int(faces.min())}..{int(faces.max())}", "faces")
    degenerate = _doubled_areas(vertices, faces) == 0 if faces.size else np.zeros(0, bool)
    if degenerate.any():
        warnings.append(f"{t.name}: dropped {int(degenerate.sum())} zero-area face(s), which no ray can hit")
        faces = faces[~degenerate]
    if not faces.size:
        t.fail("has no triangle of non-zero area")
    return Mesh(vertices=vertices, faces=faces, file=name)


def _read_mesh_file(t: _Table):
    value = t.string("file", None)
    path = Path(value) if Path(value).is_absolute() else t.base / value
    if not path.is_file():
        t.fail(f"'{value}' not found (looked for {path}; paths are relative to the scene file)", "file")
    try:
        import pyvista  # noqa: PLC0415 -- heavy (VTK): only where a mesh file is read
    except ImportError:
        t.fail(f"'{value}': reading mesh files needs pyvista (pip install 'raytree[meshes]')", "file")
    try:
        mesh = pyvista.read(path).extract_surface().triangulate()
    except Exception as error:  # noqa: BLE001 -- any reader failure is an unreadable file
        t.fail(f"'{value}' is unreadable as a mesh: {error}", "file")
    faces = mesh.faces.reshape(-1, 4)[:, 1:]
    return np.asarray(mesh.points, dtype=np.float64), np.asarray(faces, dtype=np.int64)


def _transform(obj: _Table) -> Transform:
    t = _Table(obj.file, f"{obj.name}: transform", obj.data["transform"], ("matrix", "scale", "rotate", "translate"))
    if t.has("matrix"):
        if len(t.data) > 1:
            t.fail("gives matrix with scale/rotate/translate: give one or the other")
        rows = t.data["matrix"]
        if not isinstance(rows, list) or len(rows) != 4:
            t.fail(f"must be 4 rows of 4 numbers, got {_show(rows)}", "matrix")
        matrix = np.array([t.vector("matrix", None, length=4, value=row) for row in rows])
        if not np.array_equal(matrix[3], [0.0, 0.0, 0.0, 1.0]):
            t.fail(f"last row must be [0, 0, 0, 1] (an affine transform), got {matrix[3].tolist()}", "matrix")
    else:
        matrix = np.eye(4)
        if t.has("scale"):
            s = t.data["scale"]
            scale = (t._number(s, "scale"),) * 3 if isinstance(s, (int, float)) and not isinstance(s, bool) else t.vector("scale", None)
            matrix = np.diag([*scale, 1.0]) @ matrix
        if t.has("rotate"):
            r = _Table(t.file, f"{t.name}: rotate", t.data["rotate"], ("axis", "degrees"))
            matrix = _rotation(r.direction("axis", None) if r.has("axis") else r.fail("needs axis = [x, y, z]"),
                               r.number("degrees", 0.0)) @ matrix
        if t.has("translate"):
            translate = np.eye(4)
            translate[:3, 3] = t.vector("translate", None)
            matrix = translate @ matrix
    linear = matrix[:3, :3]
    if abs(np.linalg.det(linear)) <= SINGULAR_TOLERANCE * np.linalg.norm(linear) ** 3:
        t.fail(f"is singular (its 3x3 part has determinant {np.linalg.det(linear):.3g}): it flattens the object and has no inverse")
    return Transform(matrix=tuple(tuple(float(x) for x in row) for row in matrix))


def _rotation(axis, degrees: float) -> np.ndarray:
    """Rodrigues: R = I cosθ + sinθ [k]× + (1 − cosθ) k kᵀ."""
    k = np.asarray(axis) / np.linalg.norm(axis)
    theta = np.radians(degrees)
    cross = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    rotation = np.eye(4)
    rotation[:3, :3] = np.cos(theta) * np.eye(3) + np.sin(theta) * cross + (1 - np.cos(theta)) * np.outer(k, k)
    return rotation



__all__ = ["DEFAULT_MATERIAL", "DEFAULT_SCENE", "SceneError", "load_scene", "parse_scene", "check_settings"]
