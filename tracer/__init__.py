"""raytree's tracer: the lecture's recursive (Whitted) ray tracer, headless.

    scene = tracer.load_scene("assets/scenes/whitted.toml")   # or load_scene() for the default
    image = tracer.render(scene).image      # (height, width, 3) linear float64
    single = tracer.render(scene, precision="float32").image   # the float32 build (tracer.float32)
    tree  = tracer.trace_pixel(scene, i, j) # the ray tree of pixel (i, j)

``tracer.reference`` is the same tracer as plain Python, written as the slides read
(``reference.render(scene)``, ``reference.trace_pixel(scene, i, j)``): slow, for small
images and for reading beside the lecture; a test keeps it equal to the kernel.

No GL, window, GUI or VTK module is imported here, nor numba (it comes with
the first scene loaded: each shape module in :mod:`tracer.shapes` holds its
kernel code). The model every number follows is docs/model.md.
"""

from tracer.camera import Camera, CameraError
from tracer.loader import DEFAULT_SCENE, SceneError, load_scene, parse_scene
from tracer.raytree import PixelTree, Ray, format_tree, trace_pixel
from tracer.tracing import RenderResult, render, render_image
from tracer.scene import Scene


def to_pyvista(tree, miss_length: float = 1.0):
    """The ray tree as a pyvista PolyData of segments (see :mod:`tracer.export`)."""
    from tracer.export import to_pyvista as convert  # noqa: PLC0415 -- pyvista only when called

    return convert(tree, miss_length)


def scene_to_pyvista(scene, plane_size: float | None = None):
    """The scene's objects as a pyvista MultiBlock of meshes (see :mod:`tracer.export`)."""
    from tracer.export import scene_to_pyvista as convert  # noqa: PLC0415

    return convert(scene, plane_size)

__all__ = [
    "Camera", "CameraError", "DEFAULT_SCENE", "PixelTree", "Ray", "RenderResult", "Scene",
    "SceneError", "format_tree", "load_scene", "parse_scene", "render", "render_image", "scene_to_pyvista",
    "to_pyvista", "trace_pixel",
]
