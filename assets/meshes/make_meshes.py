"""Make the generated meshes in this folder (run from the project folder):

    .venv/bin/python assets/meshes/make_meshes.py

``knot.ply``: a (2, 3) torus knot as a closed tube, about 96,000 triangles: a mesh big
enough to need the hierarchy (tracer.shapes.bvh), small enough for the repository.
``ant.ply`` is pyvista's bundled example mesh, copied as it is (pyvista, MIT licence).
"""

from pathlib import Path

import numpy as np
import pyvista

HERE = Path(__file__).resolve().parent


def torus_knot(p: int = 2, q: int = 3, samples: int = 1500, radius: float = 0.35, sides: int = 32):
    t = np.linspace(0.0, 2.0 * np.pi, samples)
    r = 2.0 + np.cos(q * t)
    points = np.c_[np.cos(p * t) * r, np.sin(p * t) * r, np.sin(q * t)][:-1]   # t = 2π is t = 0 again
    knot = pyvista.PolyData(points)
    knot.lines = np.concatenate([[len(points) + 1], np.arange(len(points)), [0]])   # one closed polyline
    # one tube around the whole curve (a tube per segment would put a cap inside at every joint)
    return knot.tube(radius=radius, n_sides=sides, capping=False).triangulate().clean()


if __name__ == "__main__":
    torus_knot().save(HERE / "knot.ply", binary=True)
    from pyvista import examples
    pyvista.read(Path(examples.__file__).parent / "ant.ply").save(HERE / "ant.ply", binary=True)
    for name in ("knot.ply", "ant.ply"):
        mesh = pyvista.read(HERE / name)
        print(f"{name}: {mesh.n_cells} triangles, {(HERE / name).stat().st_size} bytes")
