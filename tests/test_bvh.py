"""The mesh's bounding volume hierarchy: well formed, and the kernel's walks through it
(nearest hit, crossings, any hit) give exactly what testing every triangle gives."""

import math

import numpy as np
import pytest

import tracer
from tracer.shapes import bvh, mesh
from tracer.shapes.triangle import watertight

from conftest import make_scene


def random_mesh(n, seed, size=0.08):
    rng = np.random.default_rng(seed)
    centres = rng.uniform(-1.0, 1.0, (n, 1, 3))
    return np.ascontiguousarray(centres + rng.normal(scale=size, size=(n, 3, 3)))


def subtree(ints, node):
    return range(node, ints[node, bvh.N_SKIP])


@pytest.mark.parametrize("n", [1, 5, 300, 5000])
def test_the_hierarchy_is_well_formed(n):
    triangles = random_mesh(n, n)
    bounds, ints, order = bvh.build(triangles)
    assert sorted(order) == list(range(n))                    # every face once
    leaves = ints[:, bvh.N_COUNT] > 0
    assert ints[leaves, bvh.N_COUNT].sum() == n and ints[0, bvh.N_SKIP] == len(bounds)
    spans = sorted((ints[k, bvh.N_FIRST], ints[k, bvh.N_COUNT]) for k in np.flatnonzero(leaves))
    assert [a for a, _ in spans] == list(np.cumsum([0] + [c for _, c in spans])[:-1])   # leaves tile the table
    tris = triangles[order]
    for node in range(len(bounds)):
        inside = [k for m in subtree(ints, node) if ints[m, bvh.N_COUNT]
                  for k in range(ints[m, bvh.N_FIRST], ints[m, bvh.N_FIRST] + ints[m, bvh.N_COUNT])]
        corners = tris[inside].reshape(-1, 3)
        assert (corners >= bounds[node, :3]).all() and (corners <= bounds[node, 3:]).all()
        if not ints[node, bvh.N_COUNT]:                       # inner: two children, the next and its skip
            left, right = node + 1, ints[node + 1, bvh.N_SKIP]
            assert ints[right, bvh.N_SKIP] == ints[node, bvh.N_SKIP]


def brute_force(triangles, o, d, t_max):
    ts = np.array([watertight.py_func(*map(tuple, t), o, d)[0] for t in triangles])
    ahead = (ts > 0) & (ts < t_max)
    return ts, ahead


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_the_walks_give_what_testing_every_triangle_gives(seed):
    triangles = random_mesh(400, seed)
    row, tables = mesh.pack(mesh.Mesh(triangles.reshape(-1, 3), np.arange(1200).reshape(-1, 3)))
    tris, (nodes_f, nodes_i), faces = tables["triangles"], tables["bvh"], tables["faces"]
    f = np.array(row, float)
    rng = np.random.default_rng(seed)
    for _ in range(300):
        o = tuple(rng.uniform(-3, 3, 3))
        d = tuple(np.subtract(rng.uniform(-1, 1, 3), o))
        if rng.random() < 0.2:                                  # axis-parallel rays: the d = 0 branches
            d = tuple(np.where(np.arange(3) == rng.integers(3), np.sign(rng.normal()) or 1.0, 0.0))
        t_max = math.inf if rng.random() < 0.5 else float(rng.uniform(0.5, 6))
        ts, ahead = brute_force(tris, o, d, t_max)
        t, part = mesh.hit(f, tris, nodes_f, nodes_i, o, d, t_max)
        if ahead.any():
            assert t == ts[ahead].min() and ts[part] == t       # the same t, a triangle at it
        else:
            assert (t, part) == (math.inf, -1)
        count, first = mesh.crossings(f, tris, nodes_f, nodes_i, o, d, t_max)
        assert count == ahead.sum() and first == (ts[ahead].min() if ahead.any() else math.inf)
        assert mesh.occludes(f, tris, nodes_f, nodes_i, o, d, t_max) == bool(ahead.any())
    assert sorted(faces) == list(range(400))


def test_a_mesh_renders_as_its_triangles_one_by_one():
    """The same 60 triangles as one mesh (walked through its hierarchy) and as 60 triangle
    objects: the same picture, lit and shadowed."""
    triangles = random_mesh(60, 7, size=0.35) * [1.2, 1.0, 1.0] + [0.0, 0.0, 4.0]
    common = {"camera": {"vpn": [0, 0, 1], "eye": [0, 0, -3], "window": [-1.5, 1.5, -1.2, 1.2]},
              "image": {"width": 48, "height": 36}, "light": [{"position": [2, 3, -2]}],
              "render": {"max_depth": 2}, "material": {"m": {"kr": 0.3}}}
    as_mesh = make_scene({**common, "object": [{"shape": "mesh", "material": "m",
                                                "vertices": triangles.reshape(-1, 3).tolist(),
                                                "faces": np.arange(180).reshape(-1, 3).tolist()}]})
    one_by_one = make_scene({**common, "object": [{"shape": "triangle", "material": "m", "vertices": t.tolist()}
                                                  for t in triangles]})
    a, b = tracer.render(as_mesh).image, tracer.render(one_by_one).image
    assert (a.sum(-1) > 0).mean() > 0.05                        # the mesh is in the picture
    assert np.abs(a - b).max() < 1e-12


def test_a_ray_tree_names_the_face_it_hit():
    vertices = [[-1, -1, 3], [1, -1, 3], [1, 1, 3], [-1, 1, 3]]
    scene = make_scene({"camera": {"vpn": [0, 0, 1], "window": [-0.3, 0.3, -0.3, 0.3]}, "image": {"width": 5, "height": 5},
                        "object": [{"shape": "mesh", "vertices": vertices, "faces": [[0, 1, 2], [0, 2, 3]]}]})
    # u = n × v points to −x here (the VCS is left-handed): column 0 looks at +x
    lower = tracer.trace_pixel(scene, 0, 4).samples[0].hit          # world (+x, −y): the first face
    upper = tracer.trace_pixel(scene, 4, 0).samples[0].hit          # world (−x, +y): the second
    assert (lower.triangle, upper.triangle) == (0, 1)
    assert tracer.trace_pixel(scene, 2, 0).to_json()["samples"][0]["hit"]["triangle"] in (0, 1)
