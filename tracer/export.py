"""Ray trees and scenes as pyvista data, for a notebook or ParaView.

    import pyvista, tracer
    scene = tracer.load_scene()
    tree = tracer.trace_pixel(scene, 100, 150)
    plot = pyvista.Plotter()
    plot.add_mesh(tracer.scene_to_pyvista(scene), opacity=0.4)
    plot.add_mesh(tracer.to_pyvista(tree), scalars="kind", line_width=3)
    plot.show()

:func:`to_pyvista` gives the tree's rays as line segments, each with its ray kind,
depth and weight as cell data (shadow rays run to their light, or to their blocker);
:func:`scene_to_pyvista` gives each object as a mesh: the same triangles the viewer
draws (exact shapes are tessellated for the picture only; the tracer never is). pyvista
(and VTK) are imported here only, when one of these is called.
"""

from __future__ import annotations

import numpy as np

from tracer import shapes
from tracer.raytree import PixelTree
from tracer.scene import Scene

#: Ray kinds as the ``kind`` cell array numbers them (``kind_name`` holds the names).
KINDS = ("primary", "reflected", "transmitted", "shadow", "blocked")


def to_pyvista(tree: PixelTree, miss_length: float = 1.0):
    """The rays of ``tree`` as a ``pyvista.PolyData`` of line segments.

    Cell data: ``kind`` (index into :data:`KINDS`), ``depth``, ``weight`` (a shadow
    ray: its transmittance Sₗ), ``sample``. A ray that hits nothing is drawn
    ``miss_length`` long; a shadow ray ends at its blocker if it has one, else at the light.
    """
    import pyvista  # noqa: PLC0415 -- VTK only when a tree is exported

    starts, ends, kind, depth, weight, sample = [], [], [], [], [], []
    for ray in tree.walk():
        origin = np.array(ray.origin)
        end = np.array(ray.hit.point) if ray.hit else origin + miss_length * np.array(ray.direction)
        starts.append(origin), ends.append(end)
        kind.append(KINDS.index(ray.kind)), depth.append(ray.depth), weight.append(ray.weight)
        sample.append(ray.sample)
        if ray.hit is None:
            continue
        for s in ray.shadow:
            point = np.array(ray.hit.point)
            length = s.blocked_t if s.blocked_by is not None else s.distance
            starts.append(point), ends.append(point + length * np.array(s.direction))
            kind.append(KINDS.index("blocked" if s.blocked_by is not None else "shadow"))
            depth.append(ray.depth), weight.append(s.transmittance), sample.append(ray.sample)
    n = len(starts)
    points = np.empty((2 * n, 3))
    points[0::2], points[1::2] = np.reshape(starts, (-1, 3)), np.reshape(ends, (-1, 3))
    lines = np.column_stack([np.full(n, 2), np.arange(0, 2 * n, 2), np.arange(1, 2 * n, 2)]).ravel()
    data = pyvista.PolyData(points, lines=lines)
    data.cell_data["kind"] = np.array(kind, np.int32)
    data.cell_data["depth"] = np.array(depth, np.int32)
    data.cell_data["weight"] = np.array(weight, np.float64)
    data.cell_data["sample"] = np.array(sample, np.int32)
    data.field_data["kind_name"] = np.array(KINDS)
    data.field_data["pixel"] = np.array(tree.pixel)
    return data


def scene_to_pyvista(scene: Scene, plane_size: float | None = None):
    """The scene's objects as a ``pyvista.MultiBlock`` of triangle meshes, named as the
    ray trees name them; infinite planes as squares of side ``plane_size`` (default: four
    times the size of the rest) around the scene."""
    import pyvista  # noqa: PLC0415

    finite = [p for p in (o.world_bounds() for o in scene.objects) if p is not None]
    points = np.concatenate(finite + [np.zeros((1, 3))])
    center = 0.5 * (points.min(axis=0) + points.max(axis=0))
    extent = (plane_size / 2 if plane_size else 2.0 * max(float(np.ptp(points, axis=0).max()), 1.0))
    blocks = pyvista.MultiBlock()
    for k, obj in enumerate(scene.objects):
        module = shapes.of(obj.shape)
        local_center = center if obj.transform is None else \
            np.linalg.solve(obj.transform.array, np.append(center, 1.0))[:3]
        positions, _, faces = module.preview(obj.shape, local_center, extent)
        positions = obj.to_world(positions)
        faces = np.asarray(faces, np.int64).reshape(-1, 3)
        mesh = pyvista.PolyData(positions, faces=np.column_stack([np.full(len(faces), 3), faces]).ravel())
        mesh.field_data["material"] = np.array([obj.material])
        blocks.append(mesh, obj.label(k))
    return blocks


def write_vtp(tree: PixelTree, path) -> None:
    """The tree as a VTK PolyData file (.vtp)."""
    to_pyvista(tree).save(str(path))


def write_vtm(tree: PixelTree, scene: Scene, path) -> None:
    """The tree and the scene as one VTK multiblock file (.vtm, with its folder of parts)."""
    import pyvista  # noqa: PLC0415

    blocks = pyvista.MultiBlock()
    blocks.append(to_pyvista(tree), "ray tree")
    blocks.append(scene_to_pyvista(scene), "scene")
    blocks.save(str(path))
