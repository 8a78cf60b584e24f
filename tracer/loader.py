"""Scene files (TOML) → :class:`tracer.scene.Scene`, refusing what cannot be traced.

A scene is data, never code: ``tomllib`` parses it and this module checks every
key. A refusal is one :class:`SceneError` whose message names the file, the
table, the key and the valid choices, e.g.::

    scene.toml: object 3 (sphere): radius must be > 0, got -1

Objects and lights are numbered from 0 in file order, as in the ray-tree JSON.
Legal but surprising scenes load with ``Scene.warnings`` filled in.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np

from tracer import limits, shapes
from tracer.camera import Camera, CameraError, angles_to_vpn
from tracer.scene import (
    DEFAULT_MATERIAL,
    DEFAULT_MATERIAL_NAME,
    SAMPLERS,
    Checker,
    Image,
    Light,
    Material,
    RenderSettings,
    Scene,
    SceneObject,
    Transform,
    check_samples,
    check_settings,
)
from tracer.surprises import surprises
from tracer.table import SceneError, Table as _Table, did_you_mean as _did_you_mean, show as _show

ASSETS = Path(__file__).resolve().parent.parent / "assets"
DEFAULT_SCENE = ASSETS / "scenes" / "whitted.toml"

TABLES = ("camera", "image", "render", "light", "material", "object")


def load_scene(path: str | Path | None = None) -> Scene:
    """Read a scene file; ``None`` reads the built-in Whitted 1980 scene.

    The file must be a regular file (not a folder, FIFO or device) of at most
    ``limits.MAX_SCENE_BYTES``; it is read with that bound.
    """
    path = Path(path) if path is not None else DEFAULT_SCENE
    problem = limits.file_problem(path, limits.MAX_SCENE_BYTES)
    if problem == "no such file":
        raise SceneError(f"{path}: no such scene file")
    if problem:
        raise SceneError(f"{path}: {problem}: a scene is a TOML file" if "regular" in problem
                         else f"{path}: the scene file {problem}")
    try:
        text = limits.read_bounded(path, limits.MAX_SCENE_BYTES).decode("utf-8")
    except (OSError, UnicodeDecodeError, ValueError) as error:
        reason = error.strerror if isinstance(error, OSError) else error
        raise SceneError(f"{path}: cannot read the scene file: {reason}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise SceneError(f"{path}: TOML syntax error: {error}") from None
    except ValueError as error:                    # an integer of more than 4300 digits
        raise SceneError(f"{path}: cannot read the scene file: {error}") from None
    except RecursionError:
        raise SceneError(f"{path}: nests arrays or tables more than {limits.MAX_NESTING} deep "
                         f"(a scene needs 6; {limits.DOCS})") from None
    return parse_scene(data, path)


def parse_scene(data: dict, source: str | Path = "<scene>", objects: tuple | None = None) -> Scene:
    """Check a parsed TOML document (a dict) and build the :class:`Scene`. ``objects``:
    objects already checked (an edit of the other tables), used instead of ``[[object]]``;
    each must still name a material the tables define."""
    file = str(source)
    base = Path(source).parent if isinstance(source, Path) else Path(".")
    if not isinstance(data, dict):
        raise SceneError(f"{file}: a scene must be a table of tables, got {_show(data)}")
    problem = limits.structure_problem(data)
    if problem:
        where, why = problem
        raise SceneError(f"{file}: {_where(where)}{why}")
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
    warnings = []
    if objects is None:
        objects = [_object(file, base, k, t, materials, warnings)
                   for k, t in enumerate(_array_of_tables(file, data, "object"))]
    else:                                        # checked when they came in, but for their materials
        for k, obj in enumerate(objects):
            problem = _material_problem(obj.material, materials)
            if problem:
                raise SceneError(f"{file}: object {k} ({obj.kind}): material {problem}")
    scene = Scene(camera=camera, image=image, render=render, lights=lights, materials=materials,
                  objects=tuple(objects), source=Path(source) if isinstance(source, Path) else None)
    growth = limits.growth_problem(scene)
    if growth:
        raise SceneError(f"{file}: {growth}")
    warnings += surprises(scene)
    return Scene(**{**scene.__dict__, "warnings": tuple(f"{file}: {w}" for w in warnings)})


def _where(path: tuple) -> str:
    """``("object", 3, "faces", 0, 1)`` → ``"object 3: faces[0][1]: "``, as refusals name places."""
    if not path:
        return ""
    head, rest = path[0], list(path[1:])
    if head in ("object", "light") and rest and isinstance(rest[0], int):
        table = f"{head} {rest.pop(0)}"
    elif head == "material" and rest:
        table = f"material '{rest.pop(0)}'"
    else:
        table = f"[{head}]"
    keys = "".join(f"[{k}]" if isinstance(k, int) else f".{k}" for k in rest[:6]).lstrip(".")
    keys += "..." if len(rest) > 6 else ""
    return f"{table}: {keys}: " if keys else f"{table}: "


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
        vpn, vpn_key = t.direction("vpn", Camera.vpn), "vpn"
    up = t.direction("up", Camera.up)
    window = t.vector("window", Camera.window, length=4)
    wl, wr, wb, wt = window
    if not (wl < wr and wb < wt):
        t.fail(f"must have wl < wr and wb < wt, got {list(window)}", "window")
    eye = t.vector("eye", Camera.eye)
    if not eye[2] < 0:
        t.fail(f"must have en < 0 (its third component): the eye sits behind the view plane, got {list(eye)}", "eye")
    if -eye[2] < limits.MIN_POSITIVE:
        t.fail(f"must have en <= -{limits.e(limits.MIN_POSITIVE)} ({limits.DOCS}), got {list(eye)}", "eye")
    try:
        return Camera(vrp=t.vector("vrp", Camera.vrp), vpn=vpn, up=up, window=window, eye=eye)
    except CameraError as error:
        t.fail(f"{error} (from {vpn_key} and up)")


def _image(t: _Table) -> Image:
    side = limits.MAX_SIDE
    image = Image(width=t.integer("width", Image.width, minimum=2, maximum=side),
                  height=t.integer("height", Image.height, minimum=2, maximum=side))
    if image.width * image.height > limits.MAX_PIXELS:
        t.fail(f"width × height = {image.width} × {image.height} = {image.width * image.height:,} pixels, "
               f"above the limit of {limits.MAX_PIXELS:,} (4096 × 4096; {limits.DOCS})")
    return image


def _render(t: _Table) -> RenderSettings:
    d = RenderSettings
    render = RenderSettings(
        max_depth=t.integer("max_depth", d.max_depth, minimum=0, maximum=limits.MAX_DEPTH),
        min_contribution=t.number("min_contribution", d.min_contribution, minimum=0),
        samples_per_pixel=t.integer("samples_per_pixel", d.samples_per_pixel, minimum=1,
                                    maximum=limits.MAX_SAMPLES),
        sampler=t.string("sampler", d.sampler, SAMPLERS),
        seed=t.integer("seed", d.seed, minimum=0, maximum=limits.INT64_MAX),
        background=t.color("background", d.background),
        ambient=t.color("ambient", d.ambient),
        gamma=t.number("gamma", None, above=0) if t.has("gamma") else None,
    )
    check_samples(render.samples_per_pixel, lambda m: t.fail(m, "samples_per_pixel"))
    return render


def _light(t: _Table) -> Light:
    return Light(position=t.vector("position", Light.position), intensity=t.color("intensity", Light.intensity))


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
            checker = Checker(color2=c.color("color2", Checker.color2),
                              size=c.number("size", Checker.size, above=0, at_least=limits.MIN_POSITIVE))
        d = Material
        materials[name] = Material(
            color=t.color("color", d.color), specular_color=t.color("specular_color", d.specular_color),
            ka=t.number("ka", d.ka, minimum=0), kd=t.number("kd", d.kd, minimum=0),
            ks=t.number("ks", d.ks, minimum=0), shininess=t.number("shininess", d.shininess, minimum=0),
            kr=t.number("kr", d.kr, minimum=0), kt=t.number("kt", d.kt, minimum=0),
            ior=t.number("ior", d.ior, above=0, at_least=limits.MIN_POSITIVE), checker=checker,
        )
    return materials


COMMON_KEYS = ("shape", "material", "name", "transform")


def _material_problem(material: str, materials: dict) -> str | None:
    """Why an object cannot use ``material`` (it names none of ``materials``), or None."""
    if material in materials or material == DEFAULT_MATERIAL_NAME:
        return None
    valid = ", ".join(materials) or "none are defined"
    return f"names no material '{material}'{_did_you_mean(material, materials)}; defined: {valid}"


def _object(file: str, base: Path, k: int, data, materials: dict, warnings: list) -> SceneObject:
    if not isinstance(data, dict):
        raise SceneError(f"{file}: object {k}: must be a table, written [[object]]")
    if "shape" not in data:
        raise SceneError(f"{file}: object {k}: shape is missing; valid shapes: {', '.join(shapes.SHAPES)}")
    kind = data["shape"]
    if not isinstance(kind, str) or kind not in shapes.SHAPES:
        raise SceneError(
            f"{file}: object {k}: shape must be one of {', '.join(shapes.SHAPES)}, got {_show(kind)}"
            + (_did_you_mean(kind, shapes.SHAPES) if isinstance(kind, str) else "")
        )
    shape_module = shapes.module(kind)
    t = _Table(file, f"object {k} ({kind})", data, COMMON_KEYS + shape_module.KEYS)
    material = t.string("material", DEFAULT_MATERIAL_NAME)
    problem = _material_problem(material, materials)
    if problem:
        t.fail(problem, "material")
    t.base = base
    shape = shape_module.parse(t, warnings)
    transform = _transform(t) if t.has("transform") else None
    return SceneObject(shape=shape, material=material, name=t.string("name", None), transform=transform)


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
    _check_invertible(t, matrix[:3, :3])
    return Transform(matrix=tuple(tuple(float(x) for x in row) for row in matrix))


def _check_invertible(t: _Table, linear: np.ndarray) -> None:
    """Its singular values σ: σmax/σmin (the condition number) at most MAX_CONDITION, so the
    inverse that carries rays into object space keeps digits, and σmin at least MIN_POSITIVE.
    A determinant alone cannot tell: scale [1e-5, 1e5, 1] has det 1 and condition 1e10."""
    largest, smallest = (float(x) for x in np.linalg.svd(linear, compute_uv=False)[[0, -1]])
    if not smallest * limits.MAX_CONDITION >= largest:
        condition = largest / smallest if smallest > 0 else float("inf")
        t.fail(f"is singular or nearly so: its 3x3 part has condition number {condition:.3g} (largest over "
               f"smallest stretch), above the limit {limits.e(limits.MAX_CONDITION)}: it flattens the object "
               "and has no usable inverse")
    if smallest < limits.MIN_POSITIVE:
        t.fail(f"shrinks the object by {smallest:.3g} in some direction, below the limit "
               f"{limits.e(limits.MIN_POSITIVE)} ({limits.DOCS})")


def _rotation(axis, degrees: float) -> np.ndarray:
    """Rodrigues: R = I cosθ + sinθ [k]× + (1 − cosθ) k kᵀ."""
    k = limits.unit(axis)
    theta = np.radians(degrees)
    cross = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    rotation = np.eye(4)
    rotation[:3, :3] = np.cos(theta) * np.eye(3) + np.sin(theta) * cross + (1 - np.cos(theta)) * np.outer(k, k)
    return rotation


__all__ = ["DEFAULT_MATERIAL", "DEFAULT_SCENE", "SceneError", "check_settings", "load_scene", "parse_scene"]
