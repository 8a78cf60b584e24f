"""The numbers a lesson asks about, computed from the tracer: never typed into a lesson file.

A :class:`Quantity` names one number (or vector, name, yes/no) of the model: the camera's
u, v, n (slides 3–4), a point's (a, b, c) (slide 8), a pixel's window point and ray
(slides 11–12), and from the pixel's ray tree (``tracer.trace_pixel``, slides 21–23) a ray's
hit, N·L, S, R·V, weight, TIR... :func:`evaluate` computes it in the scene as it is now, so
a task is checked against what the student sees, after whatever they changed.

    q = Quantity("shadow.n_dot_l", pixel=(40, 30), light=0)
    evaluate(q, Model(scene))        # 0.4331: N·L of light L0 at that pixel's first hit
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

import tracer
from lessons import params

XYZ, RGB, ABC, UVN = ("x", "y", "z"), ("r", "g", "b"), ("a", "b", "c"), ("u", "v", "n")
RAY_KINDS = ("primary", "reflected", "transmitted")
TREE_KINDS = ("primary", "reflected", "transmitted", "shadow")


class Unavailable(Exception):
    """The quantity has no value in the scene as it is (the ray misses, the light is behind)."""


class Pending(Unavailable):
    """Not known yet: the image is still being traced."""


@dataclass(frozen=True)
class Spec:
    kind: str                       # number | vector | text | bool
    needs: tuple[str, ...]          # keys it takes besides of and component
    what: str                       # how a message names it
    components: tuple[str, ...] = ()
    required: tuple[str, ...] = ()


_PIXEL, _RAY, _SHADOW = ("pixel",), ("pixel", "ray", "sample"), ("pixel", "ray", "sample", "light")
SPECS = {
    "param": Spec("value", ("param",), "{param}", XYZ, ("param",)),
    "camera.n": Spec("vector", (), "n", XYZ),
    "camera.u": Spec("vector", (), "u", XYZ),
    "camera.v": Spec("vector", (), "v", XYZ),
    "camera.up_prime": Spec("vector", (), "up′", XYZ),
    "camera.eye_world": Spec("vector", (), "the eye in the world", XYZ),
    "camera.fov": Spec("number", (), "the horizontal field of view in degrees"),
    "camera.du": Spec("number", (), "Δu = (wr − wl)/MAXCOL"),
    "camera.dv": Spec("number", (), "Δv = (wt − wb)/MAXROW"),
    "vcs": Spec("vector", ("point", "object"), "(a, b, c) of {where}", ABC),
    "pixel.window_point": Spec("vector", _PIXEL, "the window point (u_i, v_j, 0) of {pixel}", UVN),
    "pixel.direction": Spec("vector", _PIXEL, "dir = (u_i, v_j, E)M of {pixel}", XYZ),
    "pixel.color": Spec("vector", _PIXEL, "the colour of {pixel}", RGB),
    "pixel.change_with_depth": Spec("number", _PIXEL, "how much {pixel} changes (in 1/255) if max_depth goes up by one"),
    "tree.rays": Spec("number", ("pixel", "kind"), "the number of {kind}rays in the tree of {pixel}"),
    "tree.depth": Spec("number", _PIXEL, "the depth of the tree of {pixel}"),
    "tree.growth_with_depth": Spec("number", _PIXEL, "the rays the tree of {pixel} gains if max_depth goes up by one"),
    "ray.object": Spec("text", _RAY, "what {ray} hits"),
    "ray.triangle": Spec("number", _RAY, "which face of its mesh {ray} hits"),
    "ray.t": Spec("number", _RAY, "t at the hit of {ray}"),
    "ray.weight": Spec("number", _RAY, "the weight of {ray}"),
    "ray.depth": Spec("number", _RAY, "the depth of {ray}"),
    "ray.cos_i": Spec("number", _RAY, "cos θ_i = −D·N at the hit of {ray}"),
    "ray.sin_t": Spec("number", _RAY, "sin θ_t = η sin θ_i at the hit of {ray}"),
    "ray.tir": Spec("bool", _RAY, "total internal reflection at the hit of {ray}"),
    "ray.origin": Spec("vector", _RAY, "the origin of {ray}", XYZ),
    "ray.direction": Spec("vector", _RAY, "the direction of {ray}", XYZ),
    "ray.point": Spec("vector", _RAY, "the hit point of {ray}", XYZ),
    "ray.normal": Spec("vector", _RAY, "the normal N at the hit of {ray}", XYZ),
    "ray.local": Spec("vector", _RAY, "I_local at the hit of {ray}", RGB),
    "ray.surface": Spec("vector", _RAY, "the surface colour Od at the hit of {ray}", RGB),
    "ray.object_origin": Spec("vector", _RAY, "o′ = A⁻¹(o − b), the origin of {ray} in its object's space", XYZ),
    "ray.object_direction": Spec("vector", _RAY, "d′ = A⁻¹d, the direction of {ray} in its object's space", XYZ),
    "ray.object_point": Spec("vector", _RAY, "p′ = o′ + t·d′, the hit of {ray} in its object's space", XYZ),
    "ray.object_radius": Spec("number", _RAY, "|p′ − c|, the distance of the hit of {ray} from the sphere's "
                              "centre, in its own space"),
    "ray.color": Spec("vector", _RAY, "the colour I that {ray} brings back", RGB),
    "shadow.S": Spec("number", _SHADOW, "S for L{light} at the hit of {ray}", (), ("light",)),
    "shadow.n_dot_l": Spec("number", _SHADOW, "N·L for L{light} at the hit of {ray}", (), ("light",)),
    "shadow.r_dot_v": Spec("number", _SHADOW, "R·V for L{light} at the hit of {ray}", (), ("light",)),
    "shadow.diffuse": Spec("vector", _SHADOW, "kd·Od·(N·L) for L{light} at the hit of {ray}", RGB, ("light",)),
    "shadow.specular": Spec("vector", _SHADOW, "ks·Os·(R·V)ⁿ for L{light} at the hit of {ray}", RGB, ("light",)),
    "shadow.blocked_by": Spec("text", _SHADOW, "what blocks the shadow ray to L{light} from the hit of {ray}",
                              (), ("light",)),
    "image.rays": Spec("number", ("kind",), "the {kind}rays traced for the whole image"),
    "image.difference": Spec("number", (), "the largest change of a pixel from this step's image (in 1/255)"),
}


@dataclass(frozen=True)
class Quantity:
    of: str
    pixel: tuple[int, int] | None = None      # None: the selected pixel
    ray: tuple[str, ...] = ("primary",)       # path from the primary ray, kind by kind
    sample: int = 0
    light: int | None = None
    kind: str | None = None
    component: int | None = None
    point: tuple[float, float, float] | None = None
    object: str | None = None
    param: str | None = None

    @property
    def spec(self) -> Spec:
        return SPECS[self.of]

    def describe(self, default_pixel=None) -> str:
        """How a message names it: "N·L for L0 at the hit of the primary ray of pixel (40, 30)"."""
        pixel = self.pixel or default_pixel
        pixel_text = f"pixel ({pixel[0]}, {pixel[1]})" if pixel else "the selected pixel"
        ray = " → ".join(self.ray)
        where = f"the {self.object}" if self.object else (f"p = {fmt(list(self.point))}" if self.point else "")
        text = self.spec.what.format(pixel=pixel_text, ray=f"the {ray} ray of {pixel_text}", light=self.light,
                                     kind=f"{self.kind} " if self.kind else "", param=self.param, where=where)
        if self.component is not None:
            names = self.spec.components or XYZ
            name = names[self.component]
            if self.of == "vcs":
                text = f"{name} = (p − r)·{'uvn'[self.component]} of {where}"
            else:
                text = f"{name} of {text}"
        return text


def fmt(value) -> str:
    """A value as the lesson panel shows it: 4 significant digits."""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, (int, float, np.floating)):
        x = float(value)
        if abs(x) < 1e-12:
            return "0"
        return f"{x:.4g}" if x != int(x) or abs(x) >= 1e6 else str(int(x))
    if isinstance(value, (list, tuple, np.ndarray)):
        return "(" + ", ".join(fmt(float(x)) for x in value) + ")"
    return str(value)


# ---- what a quantity is computed from ---------------------------------------------------------

class TreeCache:
    """Ray trees by (scene, pixel): a frozen scene is the same scene while it is the same object."""

    def __init__(self, size: int = 16):
        self.size, self._entries = size, []

    def get(self, scene: tracer.Scene, pixel) -> tracer.PixelTree:
        pixel = tuple(int(x) for x in pixel)
        for s, p, tree in self._entries:
            if s is scene and p == pixel:
                return tree
        tree = tracer.trace_pixel(scene, *pixel)
        self.put(scene, pixel, tree)
        return tree

    def put(self, scene, pixel, tree) -> None:
        self._entries = [(scene, tuple(pixel), tree)] + self._entries[: self.size - 1]


@dataclass
class Model:
    """A scene and, in the viewer, what it traced: the quantities are read from it."""

    scene: tracer.Scene
    pixel: tuple[int, int] | None = None           # the selected pixel
    trees: TreeCache = dataclasses.field(default_factory=TreeCache)
    image: np.ndarray | None = None                # the finished image of ``scene``, if known
    image_rays: dict | None = None                 # its rays by kind, with "total"
    reference: np.ndarray | None = None            # this step's own image, for image.difference
    render_ok: bool = False                        # may trace a whole image itself (no render running)

    def tree(self, pixel) -> tracer.PixelTree:
        pixel = pixel or self.pixel
        if pixel is None:
            raise Unavailable("no pixel is selected: click one in the image")
        w, h = self.scene.image.width, self.scene.image.height
        if not (0 <= pixel[0] < w and 0 <= pixel[1] < h):
            raise Unavailable(f"pixel ({pixel[0]}, {pixel[1]}) is outside the {w}x{h} image")
        return self.trees.get(self.scene, pixel)


def evaluate(q: Quantity, model: Model):
    """The quantity's value now: a float, a bool, a name, or a list of floats (a vector)."""
    value = _value(q, model)
    if q.component is not None:
        if not isinstance(value, list) or q.component >= len(value):
            raise Unavailable(f"{q.describe(model.pixel)}: {fmt(value)} has no component {q.component}")
        return value[q.component]
    return value


def _value(q: Quantity, m: Model):
    cam = m.scene.camera
    of = q.of
    if of == "param":
        try:
            return params.read(m.scene, q.param)
        except (KeyError, IndexError, ValueError, AttributeError):
            raise Unavailable(f"the scene has no parameter {q.param}") from None
    if of.startswith("camera."):
        if of == "camera.fov":
            wl, wr, _, _ = cam.window
            eu, _, en = cam.eye
            return math.degrees(math.atan((wr - eu) / -en) + math.atan((eu - wl) / -en))
        if of == "camera.du" or of == "camera.dv":
            du, dv = cam.pixel_step(m.scene.image.width, m.scene.image.height)
            return du if of == "camera.du" else dv
        up = np.asarray(cam.up, np.float64)
        vectors = {"camera.n": cam.n, "camera.u": cam.u, "camera.v": cam.v, "camera.eye_world": cam.eye_world,
                   "camera.up_prime": up - np.dot(up, cam.n) * cam.n}
        return _list(vectors[of])
    if of == "vcs":
        return _list(cam.to_vcs(q.point if q.point is not None else object_anchor(m.scene, q.object)))
    if of == "image.rays" or of == "image.difference":
        return _image(q, m)
    pixel = q.pixel or m.pixel
    if of.startswith("pixel.") and of != "pixel.color" and of != "pixel.change_with_depth":
        if pixel is None:
            raise Unavailable("no pixel is selected: click one in the image")
        w, h = m.scene.image.width, m.scene.image.height
        point = cam.pixel_point(pixel[0], pixel[1], w, h)
        return _list(point if of == "pixel.window_point" else cam.primary_direction(pixel[0], pixel[1], w, h))
    tree = m.tree(pixel)
    if of == "pixel.color":
        return _list(tree.color)
    if of == "pixel.change_with_depth":
        deeper = m.scene.with_settings(max_depth=m.scene.render.max_depth + 1)
        return float(np.abs(np.subtract(m.trees.get(deeper, tree.pixel).color, tree.color)).max() * 255)
    if of == "tree.growth_with_depth":
        deeper = m.scene.with_settings(max_depth=m.scene.render.max_depth + 1)
        return float(sum(m.trees.get(deeper, tree.pixel).rays.values()) - sum(tree.rays.values()))
    if of == "tree.rays":
        return sum(tree.rays.values()) if q.kind is None else tree.rays.get(q.kind, 0)
    if of == "tree.depth":
        return max(ray.depth for ray in tree.walk())
    ray = find_ray(tree, q.ray, q.sample)
    if of.startswith("shadow."):
        return _shadow(q, ray, m.scene)
    return _ray(q, ray, m.scene)


def _ray(q: Quantity, ray: tracer.Ray, scene: tracer.Scene):
    field = q.of.split(".", 1)[1]
    if field in ("origin", "direction", "color"):
        return _list(getattr(ray, field))
    if field == "weight" or field == "depth":
        return float(getattr(ray, field))
    if field == "object":
        return ray.hit.object_name if ray.hit else "sky"
    if ray.hit is None:
        raise Unavailable(f"the {' → '.join(q.ray)} ray hits nothing: it leaves the scene (slide 24)")
    h = ray.hit
    if field == "t":
        return h.t
    if field == "triangle":
        if h.triangle is None:
            raise Unavailable(f"the {' → '.join(q.ray)} ray hits a {scene.objects[h.object].kind}, not a mesh")
        return float(h.triangle)
    if field in ("point", "normal"):
        return _list(getattr(h, field))
    if field == "local":
        return _list(ray.local)
    if field == "surface":
        return _list(h.surface_color)
    if field.startswith("object_"):
        o, d, p = object_space_ray(ray, scene)
        if field == "object_radius":
            shape = scene.objects[h.object].shape
            if shape.kind != "sphere":
                raise Unavailable(f"the {' → '.join(q.ray)} ray hits a {shape.kind}, not a sphere")
            return float(np.linalg.norm(p - np.asarray(shape.center)))
        return _list({"object_origin": o, "object_direction": d, "object_point": p}[field])
    if field == "tir":
        return any(child.tir for child in ray.children)
    cos_i = -float(np.dot(ray.direction, h.normal))
    if field == "cos_i":
        return cos_i
    ior = scene.material_of(scene.objects[h.object]).ior
    eta = 1.0 / ior if h.entering else ior          # η = η_i/η_t (slide 19)
    return eta * math.sqrt(max(0.0, 1.0 - cos_i * cos_i))


def _shadow(q: Quantity, ray: tracer.Ray, scene: tracer.Scene):
    if ray.hit is None:
        raise Unavailable(f"the {' → '.join(q.ray)} ray hits nothing, so it has no shadow rays")
    if q.light >= len(scene.lights):
        raise Unavailable(f"the scene has no light L{q.light}")
    for s in ray.shadow:
        if s.light == q.light:
            field = q.of.split(".", 1)[1]
            if field == "S":
                return s.transmittance
            if field == "blocked_by":
                return scene.objects[s.blocked_by].label(s.blocked_by) if s.blocked_by is not None else "nothing"
            value = getattr(s, field)
            return _list(value) if isinstance(value, list) else float(value)
    raise Unavailable(f"L{q.light} is behind the surface at that hit (N·L ≤ 0): no shadow ray goes to it, "
                      "the point faces away from the light")


def _image(q: Quantity, m: Model):
    if m.image is None or m.image_rays is None:
        if not m.render_ok:
            raise Pending("the image is still being traced")
        # Only when no progressive render runs: numba's parallel kernels want one launcher.
        result = tracer.render(m.scene)
        m.image, m.image_rays = result.image, result.rays.as_dict()
    if q.of == "image.rays":
        return float(m.image_rays["total" if q.kind is None else q.kind])
    if m.reference is None:
        raise Pending("this step's own image is still being traced")
    if m.reference.shape != m.image.shape:
        raise Unavailable("the image size changed: there is nothing to compare with")
    return float(np.abs(np.clip(m.image, 0, 1) - np.clip(m.reference, 0, 1)).max() * 255)


def find_ray(tree: tracer.PixelTree, path: tuple[str, ...], sample: int = 0) -> tracer.Ray:
    """The ray at ``path`` ("primary", "reflected", ...) from the primary ray of ``sample``."""
    if sample >= len(tree.samples):
        raise Unavailable(f"the pixel has {len(tree.samples)} sample(s), not {sample + 1}")
    ray = tree.samples[sample]
    for k, kind in enumerate(path[1:], 1):
        below = [child for child in ray.children if child.kind == kind]
        if not below:
            why = ("it hits nothing" if ray.hit is None else
                   "max_depth stops it" if ray.stop == "depth" else
                   "its weight is below min_contribution" if ray.stop == "contribution" else
                   "total internal reflection: no ray gets out" if kind == "transmitted" and any(c.tir for c in ray.children)
                   else f"{ray.hit.object_name} has k{'r' if kind == 'reflected' else 't'} = 0")
            raise Unavailable(f"the {' → '.join(path[:k])} ray has no {kind} ray: {why}")
        ray = below[0]
    return ray


def object_space_ray(ray: tracer.Ray, scene: tracer.Scene):
    """The ray in its hit object's own space (slide 14): o′ = A⁻¹(o − b), d′ = A⁻¹d, and the hit
    p′ = o′ + t·d′ with the world's t (d′ is not renormalised)."""
    obj = scene.objects[ray.hit.object]
    if obj.transform is None:
        a, b = np.eye(3), np.zeros(3)
    else:
        m = obj.transform.array
        a, b = m[:3, :3], m[:3, 3]
    inverse = np.linalg.inv(a)
    o = inverse @ (np.asarray(ray.origin) - b)
    d = inverse @ np.asarray(ray.direction)
    return o, d, o + ray.hit.t * d


def object_anchor(scene: tracer.Scene, name: str) -> np.ndarray:
    """Where a label points at an object: the centre of its bounds (a plane: its point)."""
    obj = scene.objects[object_index(scene, name)]
    points = obj.world_bounds()
    if points is None:
        points = obj.to_world([getattr(obj.shape, "point", (0.0, 0.0, 0.0))])
    return 0.5 * (points.min(axis=0) + points.max(axis=0))


def object_index(scene: tracer.Scene, name: str) -> int:
    labels = [obj.label(k) for k, obj in enumerate(scene.objects)]
    if name.isdigit() and int(name) < len(labels):
        return int(name)
    if name not in labels:
        raise Unavailable(f"the scene has no object '{name}' (objects: {', '.join(labels)})")
    return labels.index(name)


def _list(v) -> list[float]:
    return [float(x) for x in v]
