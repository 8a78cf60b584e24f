"""What the 3D pane draws over the objects, as data (no GL here).

- :func:`frame_lines`: the lecture's set-up (slides 1–12): the WCS axes X, Y, Z at the
  origin, the VCS axes u, v, n at the VRP, the view window on the view plane with its
  pixel grid, the eye and the frustum lines through the window's corners.
- :func:`tree_lines`: one pixel's ray tree (slides 15–23): primary, reflected,
  transmitted and shadow rays, shadow rays dark past their blocker, and normals.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tracer.raytree import PixelTree, Ray
from tracer.scene import Scene
from viewer.lines import DASHED, DOTTED, SOLID, LineSet
from viewer.style import AXIS_COLOURS, FRAME_COLOUR, GRID_COLOUR, NORMAL_COLOUR, RAY_COLOURS, RAY_DASH

#: Pixel grids are drawn on the window only up to this many columns or rows.
GRID_LIMIT = 40


@dataclass
class Label:
    text: str
    position: np.ndarray     # world
    color: tuple


def frame_lines(scene: Scene, extent: float, theme: str = "dark") -> tuple[LineSet, list[Label]]:
    """The WCS and VCS frames, the window with its pixel grid, the eye and its frustum."""
    cam = scene.camera
    width, height = scene.image.width, scene.image.height
    parts, labels = [], []
    axis = 0.5 * extent
    origin = np.zeros(3)
    for k, name in enumerate("XYZ"):
        tip = np.eye(3)[k] * axis
        parts.append(LineSet.of(origin, tip, AXIS_COLOURS[k], f"wcs-{name.lower()}", SOLID, 2.5))
        labels.append(Label(name, tip * 1.06, AXIS_COLOURS[k]))
    wl, wr, wb, wt = cam.window
    vcs_length = 0.6 * max(wr - wl, wt - wb)
    r = np.asarray(cam.vrp, dtype=np.float64)
    for k, (name, direction) in enumerate(zip("uvn", (cam.u, cam.v, cam.n))):
        tip = r + direction * vcs_length
        parts.append(LineSet.of(r, tip, AXIS_COLOURS[k], f"vcs-{name}", DASHED, 2.5))
        labels.append(Label(name, tip + direction * 0.06 * vcs_length, AXIS_COLOURS[k]))
    labels.append(Label("VRP", r, FRAME_COLOUR[theme]))

    corners = cam.window_corners_world()
    parts.append(LineSet.of(corners, np.roll(corners, -1, axis=0), FRAME_COLOUR[theme], "window", SOLID, 2.0))
    labels.append(Label("window", corners[3], FRAME_COLOUR[theme]))
    if max(width, height) <= GRID_LIMIT:
        parts.append(pixel_grid(scene, theme))

    eye = cam.eye_world
    far = corners + (corners - eye) * 0.5
    parts.append(LineSet.of(np.repeat(eye[None], 4, axis=0), corners, FRAME_COLOUR[theme], "frustum", SOLID, 1.0))
    parts.append(LineSet.of(corners, far, FRAME_COLOUR[theme], "frustum", DOTTED, 1.0))
    labels.append(Label("eye", eye, FRAME_COLOUR[theme]))
    return LineSet.join(parts), labels


def pixel_grid(scene: Scene, theme: str = "dark") -> LineSet:
    """Cell borders around the pixel points (u_i, v_j): pixel (i, j) owns
    [u_i ± Δu/2] × [v_j ± Δv/2] (slide 11; the supersampling cell of slide 31)."""
    cam = scene.camera
    width, height = scene.image.width, scene.image.height
    du, dv = cam.pixel_step(width, height)
    wl, wr, wb, wt = cam.window
    us = wl - du / 2 + du * np.arange(width + 1)
    vs = wb - dv / 2 + dv * np.arange(height + 1)
    lo_v, hi_v, lo_u, hi_u = vs[0], vs[-1], us[0], us[-1]
    starts = [(u, lo_v, 0.0) for u in us] + [(lo_u, v, 0.0) for v in vs]
    ends = [(u, hi_v, 0.0) for u in us] + [(hi_u, v, 0.0) for v in vs]
    return LineSet.of(cam.to_wcs(starts), cam.to_wcs(ends), GRID_COLOUR[theme], "pixel-grid", SOLID, 1.0)


def numbered(tree: PixelTree) -> list[Ray]:
    """The tree's rays in one stable order (depth first, sample by sample): a ray's
    index here is its tag in the 3D pane, the inspector and the tree diagram."""
    return list(tree.walk())


def tree_lines(tree: PixelTree, scene: Scene, extent: float, theme: str = "dark",
               show: frozenset = frozenset({"primary", "reflected", "transmitted", "shadow", "normal"}),
               min_weight: float = 0.0, highlight: int | None = None) -> LineSet:
    """Segments of a pixel's ray tree. A ray that leaves the scene is drawn ``extent`` long.

    Tags are ray indices of :func:`numbered`; shadow segments carry the index of the ray
    at whose hit they start. Rays lighter than ``min_weight`` are pruned with their subtree.
    """
    colours = RAY_COLOURS[theme]
    parts = []
    pruned: set[int] = set()
    rays = numbered(tree)
    index = {id(ray): k for k, ray in enumerate(rays)}
    for k, ray in enumerate(rays):
        if ray.weight < min_weight:
            pruned.update(index[id(r)] for r in ray.walk())
        if k in pruned:
            continue
        width = 4.0 if k == highlight else 2.0
        end = np.array(ray.hit.point) if ray.hit else np.array(ray.origin) + extent * np.array(ray.direction)
        if ray.kind in show:
            parts.append(LineSet.of(ray.origin, end, colours[ray.kind], ray.kind, RAY_DASH[ray.kind], width, k))
            if ray.kind == "primary":
                parts.append(_on_to_the_window(ray, end, scene, colours, k))
        if ray.hit is None:
            continue
        point = np.array(ray.hit.point)
        if "normal" in show:
            parts.append(LineSet.of(point, point + 0.08 * extent * np.array(ray.hit.normal),
                                    NORMAL_COLOUR[theme], "normal", SOLID, 1.5, k))
        if "shadow" in show:
            parts.extend(_shadow_segments(ray, point, scene, colours, width, k))
        if ray.hit.triangle is not None:
            parts.append(hit_triangle(ray, scene, colours[ray.kind], k))
    return LineSet.join(parts)


def hit_triangle(ray: Ray, scene: Scene, colour, tag: int) -> LineSet:
    """The outline of the triangle a ray hit on a mesh (or a lone triangle), in world space:
    which of its thousands of faces the number in the inspector belongs to."""
    obj = scene.objects[ray.hit.object]
    shape = obj.shape
    vertices = np.asarray(shape.vertices, np.float64)
    corners = vertices[np.asarray(shape.faces)[ray.hit.triangle]] if shape.kind == "mesh" else vertices
    if obj.transform is not None:
        m = obj.transform.array
        corners = corners @ m[:3, :3].T + m[:3, 3]
    return LineSet.of(corners, np.roll(corners, -1, axis=0), colour, "hit-triangle", SOLID, 2.5, tag)


def _on_to_the_window(ray: Ray, end: np.ndarray, scene: Scene, colours, tag: int) -> LineSet:
    """The window sits at the VRP, often inside the scene: a primary ray that hits
    something before the view plane is continued, thin and dotted, to its pixel on the
    window, so the student sees that the ray goes through that pixel (slide 12)."""
    cam = scene.camera
    origin, direction = np.asarray(ray.origin), np.asarray(ray.direction)
    along = float(np.dot(direction, cam.n))
    if along <= 0:
        return LineSet()
    t_window = float(np.dot(np.asarray(cam.vrp) - origin, cam.n)) / along
    if t_window <= float(np.dot(end - origin, direction)):
        return LineSet()
    window_point = origin + t_window * direction
    faint = (*colours["primary"][:3], 0.6)
    return LineSet.of(end, window_point, faint, "primary-to-window", DOTTED, 1.0, tag)


def _shadow_segments(ray: Ray, point: np.ndarray, scene: Scene, colours, width: float, tag: int):
    for s in ray.shadow:
        light = np.array(scene.lights[s.light].position)
        if s.blocked_t is None:
            yield LineSet.of(point, light, colours["shadow"], "shadow", RAY_DASH["shadow"], width, tag)
            continue
        blocker = point + s.blocked_t * np.array(s.direction)
        yield LineSet.of(point, blocker, colours["shadow"], "shadow", RAY_DASH["shadow"], width, tag)
        # Past its blocker the shadow ray is drawn dark: that light reaches P only by S.
        yield LineSet.of(blocker, light, colours["blocked"], "shadow-blocked", RAY_DASH["blocked"], width, tag)


def lights_and_eye(scene: Scene, theme: str = "dark") -> tuple[np.ndarray, np.ndarray, list[Label]]:
    """Point markers: each light (its colour is its intensity) and the eye."""
    positions = [np.array(l.position) for l in scene.lights] + [scene.camera.eye_world]
    colors = [(*np.clip(np.array(l.intensity) / max(max(l.intensity), 1e-9), 0, 1), 1.0) for l in scene.lights]
    colors.append(FRAME_COLOUR[theme])
    labels = [Label(f"L{k}", np.array(l.position), FRAME_COLOUR[theme]) for k, l in enumerate(scene.lights)]
    return np.array(positions).reshape(-1, 3), np.array(colors).reshape(-1, 4), labels
