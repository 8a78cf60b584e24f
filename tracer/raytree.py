"""The ray tree of one pixel (slides 21–23), built from the rows the kernel recorded.

Each :class:`Ray` is a node: its hit, its local Phong term and shadow rays, and
its reflected / transmitted children. Its colour is the lecture's recursion
evaluated on the recorded tree: ``color = local + Σ k·child.color`` (kr for a
reflected child, kt for a transmitted one, kr + kt for a TIR reflection), or
the background for a ray that leaves the scene (:func:`tracer.reference.ray_color`).
``PixelTree.color`` is the kernel's own sum for the pixel: the value the rendered
image holds.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field

import numpy as np

from tracer import layout as L
from tracer.pack import face_of, pack
from tracer.tracing import record_pixel
from tracer.scene import Scene


def _v(row: np.ndarray, start: int) -> list[float]:
    return [float(x) for x in row[start:start + 3]]


@dataclass
class Hit:
    t: float
    point: list[float]
    normal: list[float]          # unit, facing the incoming ray
    object: int
    object_name: str
    entering: bool
    material: str
    surface_color: list[float]   # Od at the point (the checker resolved)
    ambient: list[float]         # ka·Ia·Od
    kr: float
    kt: float
    triangle: int | None = None  # the face hit, for a triangle or a mesh


@dataclass
class ShadowRay:
    light: int
    direction: list[float]
    transmittance: float         # Sₗ
    blocked_by: int | None       # nearest surface crossed, where Sₗ < 1
    blocked_t: float | None
    distance: float              # to the light
    n_dot_l: float
    r_dot_v: float
    diffuse: list[float]         # kd·Od·(N·L)
    specular: list[float]        # ks·Os·(R·V)^n

    def to_json(self) -> dict:
        return dict(self.__dict__)


@dataclass
class Ray:
    kind: str                    # primary | reflected | transmitted
    depth: int
    weight: float
    origin: list[float]
    direction: list[float]
    hit: Hit | None
    local: list[float]
    shadow: list[ShadowRay]
    children: list[Ray]
    tir: bool
    stop: str | None             # miss | depth | contribution | None
    color: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    sample: int = 0

    def walk(self):
        """This ray and all below it, depth first (iteratively: trees can be deep)."""
        stack = [self]
        while stack:
            ray = stack.pop()
            yield ray
            stack.extend(reversed(ray.children))

    def to_json(self) -> dict:
        """The ray-tree JSON of docs/cli.md, built bottom-up without recursion."""
        rays = list(self.walk())
        built: dict[int, dict] = {}
        for ray in reversed(rays):
            built[id(ray)] = {
                "kind": ray.kind, "depth": ray.depth, "weight": ray.weight,
                "origin": ray.origin, "direction": ray.direction,
                "hit": dict(ray.hit.__dict__) if ray.hit else None,
                "local": ray.local, "shadow": [s.to_json() for s in ray.shadow],
                "children": [built.pop(id(c)) for c in ray.children],
                "tir": ray.tir, "stop": ray.stop, "color": ray.color,
            }
        return built[id(self)]


@dataclass
class PixelTree:
    pixel: tuple[int, int]
    color: list[float]            # mean over samples: the image's value at [j, i]
    samples: list[Ray]            # one tree per primary ray
    truncated: bool = False       # recording stopped at MAX_RECORDED_RAYS
    rays: dict = field(default_factory=dict)

    def walk(self):
        for root in self.samples:
            yield from root.walk()

    def to_json(self) -> dict:
        return {"pixel": list(self.pixel), "color": self.color,
                "samples": [s.to_json() for s in self.samples],
                "truncated": self.truncated, "rays": self.rays}


def trace_pixel(scene: Scene, i: int, j: int, max_rays: int | None = None) -> PixelTree:
    """Trace pixel (i, j) — column i, row j from the top — and return its ray tree."""
    width, height = scene.image.width, scene.image.height
    if not (0 <= i < width and 0 <= j < height):
        raise ValueError(f"pixel ({i}, {j}) is outside the {width}x{height} image "
                         f"(columns 0..{width - 1}, rows 0..{height - 1})")
    spp = scene.render.samples_per_pixel
    kwargs = {} if max_rays is None else {"max_rays": max_rays}
    packed = pack(scene)
    rgb, nodes, shadows, truncated, counts = record_pixel(packed, i, j, spp, **kwargs)
    rays = [_ray(scene, packed, row, shadows) for row in nodes]
    roots = []
    for ray, row in zip(rays, nodes):
        parent = int(row[L.N_PARENT])
        (rays[parent].children if parent >= 0 else roots).append(ray)
    _evaluate(rays, scene.render.background)
    return PixelTree(pixel=(i, j), color=[float(x) for x in rgb / spp], samples=roots,
                     truncated=truncated, rays=dict(zip(L.KIND_NAMES, (int(c) for c in counts))))


def _ray(scene: Scene, packed, row: np.ndarray, shadows: np.ndarray) -> Ray:
    hit = None
    if row[L.N_HIT]:
        k = int(row[L.N_OBJECT])
        obj = scene.objects[k]
        hit = Hit(t=float(row[L.N_T]), point=_v(row, L.N_POINT), normal=_v(row, L.N_NORMAL),
                  object=k, object_name=obj.label(k), entering=bool(row[L.N_ENTERING]),
                  material=obj.material, surface_color=_v(row, L.N_OD),
                  ambient=_v(row, L.N_AMBIENT), kr=float(row[L.N_KR]), kt=float(row[L.N_KT]),
                  triangle=face_of(packed, k, int(row[L.N_PART])))
    first, count = int(row[L.N_SHADOW_FIRST]), int(row[L.N_SHADOW_COUNT])
    return Ray(
        kind=L.KIND_NAMES[int(row[L.N_KIND])], depth=int(row[L.N_DEPTH]),
        weight=float(row[L.N_WEIGHT]), origin=_v(row, L.N_ORIGIN),
        direction=_v(row, L.N_DIRECTION), hit=hit, local=_v(row, L.N_LOCAL),
        shadow=[_shadow(s) for s in shadows[first:first + count]], children=[],
        tir=bool(row[L.N_TIR]), stop=L.STOP_NAMES[int(row[L.N_STOP])], sample=int(row[L.N_SAMPLE]),
    )


def _shadow(row: np.ndarray) -> ShadowRay:
    s = float(row[L.S_TRANSMITTANCE])
    blocked = s < 1.0 and row[L.S_BLOCKER] >= 0
    return ShadowRay(
        light=int(row[L.S_LIGHT]), direction=_v(row, L.S_DIRECTION), transmittance=s,
        blocked_by=int(row[L.S_BLOCKER]) if blocked else None,
        blocked_t=float(row[L.S_BLOCK_T]) if blocked else None,
        distance=float(row[L.S_DISTANCE]), n_dot_l=float(row[L.S_N_DOT_L]),
        r_dot_v=float(row[L.S_R_DOT_V]), diffuse=_v(row, L.S_DIFFUSE),
        specular=_v(row, L.S_SPECULAR),
    )


def _evaluate(rays: list[Ray], background) -> None:
    """I(P) = I_local + kr·I(P_r) + kt·I(P_t) on the recorded tree (slide 27).

    ``rays`` is in recording (depth-first) order, so every child comes after its
    parent: walking it backwards evaluates children first, with no recursion. The
    formula itself is :func:`tracer.reference.ray_color`, the reference's own.
    """
    from tracer.reference import ray_color  # noqa: PLC0415 -- reference imports this module's dataclasses

    for ray in reversed(rays):
        ray.color = ray_color(ray, background)


#: Levels of indentation in the text and JSON of a tree; deeper rays are written at this
#: indentation (they carry their depth), so the output grows with the rays, not with depth².
MAX_INDENT = 16


def to_json_text(tree: PixelTree) -> str:
    """:meth:`PixelTree.to_json` as text, one ray a line, as ``raytree inspect --json`` prints it.

    A ray's line holds its fields up to ``"children": [``; its children follow, each
    indented by one more level (up to MAX_INDENT), then a line closes it with ``tir``,
    ``stop`` and ``color``. Built without recursion, so no depth needs a recursion
    limit. A NaN or infinity raises ValueError: it would not be JSON.
    """
    def dump(x) -> str:
        return json.dumps(x, allow_nan=False)

    def closing(ray: Ray) -> str:
        return f'"tir": {dump(ray.tir)}, "stop": {dump(ray.stop)}, "color": {dump(ray.color)}}}'

    lines = [f'{{"pixel": {dump(list(tree.pixel))}, "color": {dump(tree.color)}, "samples": [']
    stack = [(root, 0, False, k == len(tree.samples) - 1) for k, root in reversed(list(enumerate(tree.samples)))]
    while stack:
        ray, level, done, last = stack.pop()
        pad, comma = "  " * (1 + min(level, MAX_INDENT)), "" if last else ","
        if done:
            lines.append(f"{pad}], {closing(ray)}{comma}")
            continue
        head = dump({"kind": ray.kind, "depth": ray.depth, "weight": ray.weight, "origin": ray.origin,
                     "direction": ray.direction, "hit": dict(ray.hit.__dict__) if ray.hit else None,
                     "local": ray.local, "shadow": [s.to_json() for s in ray.shadow]})[:-1]
        if not ray.children:
            lines.append(f'{pad}{head}, "children": [], {closing(ray)}{comma}')
            continue
        lines.append(f'{pad}{head}, "children": [')
        stack.append((ray, level, True, last))
        n = len(ray.children)
        stack.extend((child, level + 1, False, k == n - 1) for k, child in reversed(list(enumerate(ray.children))))
    lines.append(f'], "truncated": {dump(tree.truncated)}, "rays": {dump(tree.rays)}}}')
    return "\n".join(lines)


def format_tree(tree: PixelTree, scene: Scene, digits: int = 4) -> str:
    """The tree as indented text, one ray a few lines, as ``raytree inspect`` prints it;
    past MAX_INDENT levels the indentation stops growing and each line gives its depth."""
    def vec(v):
        return "(" + ", ".join(f"{x:.{digits}g}" for x in v) + ")"

    lights = scene.lights
    lines = [f"pixel ({tree.pixel[0]}, {tree.pixel[1]})  colour {vec(tree.color)}  "
             f"{len(tree.samples)} sample(s), {sum(tree.rays.values())} rays "
             + ", ".join(f"{n} {k}" for k, n in tree.rays.items() if n)]
    if tree.truncated:
        lines.append("  (recording stopped at the ray cap; the colour above is still exact)")

    def head(ray: Ray, indent: str):
        lines.append(f"{indent}{ray.kind}{' (TIR)' if ray.tir else ''}  depth {ray.depth}  "
                     f"weight {ray.weight:.{digits}g}  from {vec(ray.origin)} along {vec(ray.direction)}")
        pad = indent + "  "
        if ray.hit is None:
            lines.append(f"{pad}misses everything: background {vec(ray.color)}")
            return
        h = ray.hit
        side = "entering" if h.entering else "leaving"
        face = "" if h.triangle is None else f", triangle {h.triangle}"
        lines.append(f"{pad}hits {h.object_name} (object {h.object}{face}) at t = {h.t:.{digits}g}, "
                     f"point {vec(h.point)}, normal {vec(h.normal)}, {side}")
        lines.append(f"{pad}ambient ka·Ia·Od = {vec(h.ambient)}   (Od = {vec(h.surface_color)})")
        for s in ray.shadow:
            if s.transmittance == 1.0:
                state = "lit"
            elif s.blocked_by is not None:
                state = f"blocked by {scene.objects[s.blocked_by].label(s.blocked_by)} at t = {s.blocked_t:.{digits}g}"
            else:
                state = "shadowed"
            lines.append(f"{pad}shadow ray to L{s.light} at {vec(lights[s.light].position)}: "
                         f"S = {s.transmittance:.{digits}g} ({state}); N·L = {s.n_dot_l:.{digits}g}, "
                         f"R·V = {s.r_dot_v:.{digits}g}, diffuse {vec(s.diffuse)}, specular {vec(s.specular)}")
        lines.append(f"{pad}local {vec(ray.local)}   kr = {h.kr:g}, kt = {h.kt:g}")

    def tail(ray: Ray, indent: str, capped: bool):
        if ray.hit is None:
            return
        pad = indent + "  "
        if ray.stop:
            reason = {"depth": "max_depth reached", "contribution": "weight below min_contribution"}[ray.stop]
            lines.append(f"{pad}(no further rays: {reason})")
        lines.append(f"{pad}colour I{f' of depth {ray.depth}' if capped else ''} = {vec(ray.color)}")

    def emit(root: Ray, indent: str):
        stack = [(root, 0, False)]               # (ray, level, children done?)
        while stack:
            ray, level, done = stack.pop()
            ind = indent + "  " * min(level, MAX_INDENT)     # deeper rays say their depth instead
            if done:
                tail(ray, ind, level >= MAX_INDENT)
                continue
            head(ray, ind)
            stack.append((ray, level, True))
            stack.extend((child, level + 1, False) for child in reversed(ray.children))

    for root in tree.samples:
        if len(tree.samples) > 1:
            lines.append(f"sample {root.sample}")
        emit(root, "  " if len(tree.samples) > 1 else "")
    return "\n".join(lines)
