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


class SceneError(ValueError):
    """A scene (or a setting) that cannot be traced; the message says where and why."""


class _Table:
    """One table of the file being read: checks its keys and names it in errors."""

    def __init__(self, file: str, name: str, data, valid: tuple[str, ...]):
        self.file, self.name = file, name
        if not isinstance(data, dict):
            self.fail(f"must be a table, got {_show(data)}")
        self.data = data
        for key in data:
            if key not in valid:
                self.fail(f"unknown key '{key}'{_did_you_mean(key, valid)}; valid keys: {', '.join(valid)}")

    def fail(self, message: str, key: str | None = None):
        subject = f"{key} {message}" if key else message
        raise SceneError(f"{self.file}: {self.name}: {subject}")

    def has(self, key: str) -> bool:
        return key in self.data

    def number(self, key: str, default: float, *, minimum=None, above=None) -> float:
        if key not in self.data:
            return default
        raw = self.data[key]
        x = self._number(raw, key)
        if minimum is not None and x < minimum:
            self.fail(f"must be >= {minimum}, got {_show(raw)}", key)
        if above is not None and not x > above:
            self.fail(f"must be > {above}, got {_show(raw)}", key)
        return x

    def integer(self, key: str, default: int, *, minimum: int) -> int:
        if key not in self.data:
            return default
        x = self.data[key]
        if isinstance(x, bool) or not isinstance(x, int):
            self.fail(f"must be an integer, got {_show(x)}", key)
        if x < minimum:
            self.fail(f"must be >= {minimum}, got {x}", key)
        return x

    def vector(self, key: str, default, length: int = 3, value=None) -> tuple[float, ...]:
        if value is None:
            if key not in self.data:
                return default
            value = self.data[key]
        if not isinstance(value, list) or len(value) != length:
            self.fail(f"must be a list of {length} numbers, got {_show(value)}", key)
        return tuple(self._number(x, key) for x in value)

    def color(self, key: str, default) -> tuple[float, float, float]:
        c = self.vector(key, default)
        if min(c) < 0:
            self.fail(f"must have no negative component, got {list(c)}", key)
        return c

    def direction(self, key: str, default) -> tuple[float, float, float]:
        d = self.vector(key, default)
        if not np.linalg.norm(d) > 0:
            self.fail(f"must not be the zero vector, got {list(d)}", key)
        return d

    def string(self, key: str, default: str | None, choices: tuple[str, ...] | None = None):
        if key not in self.data:
            return default
        s = self.data[key]
        if not isinstance(s, str):
            self.fail(f"must be a string, got {_show(s)}", key)
        if choices and s not in choices:
            self.fail(f"must be one of {', '.join(choices)}, got '{s}'{_did_you_mean(s, choices)}", key)
        return s

    def _number(self, x, key: str) -> float:
        if isinstance(x, bool) or not isinstance(x, (int, float)):
            self.fail(f"must be a number, got {_show(x)}", key)
        if not math.isfinite(x):
            self.fail(f"must be a finite number, got {x}", key)
        return float(x)


def _show(x) -> str:
    text = repr(x)
    return text if len(text) <= 60 else text[:57] + "..."


def _did_you_mean(word: str, valid) -> str:
    """The nearest valid names by edit distance (a swap of two letters counts as one
    edit, and an anagram wins a tie: "vnp" → "vpn", not "vrp")."""
    if not isinstance(word, str) or not valid:
        return ""
    scored = sorted((_edits(word, v), sorted(word) != sorted(v), v) for v in valid)
    best = scored[0]
    if best[0] > max(1, len(word) // 3 + 1):
        return ""
    return f" (did you mean '{best[2]}'?)"


def _edits(a: str, b: str) -> int:
    """Damerau–Levenshtein distance (optimal string alignment)."""
    d = [[i + j if i * j == 0 else 0 for j in range(len(b) + 1)] for i in range(len(a) + 1)]
    for i in range(1, len(a) + 1):
        for j in range(1, len(b) + 1):
            d[i][j] = min(d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] != b[j - 1]))
            if i > 1 and j > 1 and a[i - 1] == b[j - 2] and a[i - 2] == b[j - 1]:
                d[i][j] = min(d[i][j], d[i - 2][j - 2] + 1)
    return d[len(a)][len(b)]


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
    warnings += _surprises(scene)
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


def _surprises(scene: Scene) -> list[str]:
    """Warnings for legal scenes that a teacher would want pointed out."""
    warnings = []
    used = {obj.material for obj in scene.objects}
    for name, m in scene.materials.items():
        total = m.ka + m.kd + m.ks + m.kr + m.kt
        if name in used and total > 1 + 1e-9:
            warnings.append(f"material '{name}': ka + kd + ks + kr + kt = {total:.3g} > 1, so the surface gives back more light than it receives")
    for k, light in enumerate(scene.lights):
        for m, obj in enumerate(scene.objects):
            if scene.material_of(obj).kt == 0 and _inside(obj, np.array(light.position)):
                warnings.append(f"light {k} at {list(light.position)} is inside opaque object {m} ({obj.label(m)}): it lights nothing outside")
    return warnings + _coplanar(scene.objects)


# Relative distance below which two plane equations count as the same plane.
COPLANAR_TOLERANCE = 1e-9


def _coplanar(objects) -> list[str]:
    """Planes with one plane equation n·p = h, or a plane lying on a face of a box
    (untransformed objects): the surfaces coincide, and which one a ray sees is decided
    by object order alone (hard case 12)."""
    surfaces = []   # (object, what, unit n, h, size of the numbers that made h)
    for k, obj in enumerate(objects):
        if obj.transform is not None:
            continue
        shape = obj.shape
        if isinstance(shape, Plane):
            n, q = np.array(shape.normal), np.array(shape.point)
            surfaces.append((k, "", n, float(n @ q), float(np.abs(q).max())))
        elif isinstance(shape, Box):
            for axis, name in enumerate("xyz"):
                for side, value in (("min", shape.min[axis]), ("max", shape.max[axis])):
                    n = np.eye(3)[axis]
                    surfaces.append((k, f"'s face {name} = {side}", n, value, abs(value)))
    warnings = []
    for a, (k, what, n, h, size) in enumerate(surfaces):
        if not isinstance(objects[k].shape, Plane):
            continue
        for m, what2, n2, h2, size2 in surfaces[:a] + surfaces[a + 1:]:
            if m == k or (isinstance(objects[m].shape, Plane) and m < k):
                continue
            for sign in (1.0, -1.0):
                if (np.abs(n - sign * n2).max() <= COPLANAR_TOLERANCE
                        and abs(h - sign * h2) <= COPLANAR_TOLERANCE * max(size, size2)):
                    first, second = sorted((k, m))
                    warnings.append(
                        f"object {k} ({objects[k].label(k)}) lies in the plane of object {m} "
                        f"({objects[m].label(m)}{what2}): where the two overlap a ray meets both at "
                        f"the same t, and the tie goes to the earlier object, {first}, not {second}")
                    break
    return warnings


def _inside(obj: SceneObject, p: np.ndarray) -> bool:
    if obj.transform is not None:
        p = (np.linalg.inv(obj.transform.array) @ np.append(p, 1.0))[:3]
    shape = obj.shape
    if isinstance(shape, Sphere):
        return float(np.linalg.norm(p - np.array(shape.center))) < shape.radius
    if isinstance(shape, Box):
        return bool(np.all(p > shape.min) and np.all(p < shape.max))
    return False


__all__ = ["DEFAULT_MATERIAL", "DEFAULT_SCENE", "SceneError", "load_scene", "parse_scene", "check_settings"]
