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


def children(boxes, items, node):
    """(lo (3,), hi (3,), ref, count) of each non-empty child of ``node``."""
    planes = boxes[node].reshape(6, bvh.WIDTH).astype(np.float64)
    for k in range(bvh.WIDTH):
        if planes[0, k] <= planes[3, k]:
            yield planes[:3, k], planes[3:, k], int(items[node, k]) >> 32, int(items[node, k]) & bvh.COUNT_BITS


def spans(boxes, items):
    """(first, end) of the triangles below each node: children come after their parent,
    so the nodes are summed up last to first. A subtree's triangles are contiguous."""
    span = {}
    for node in range(len(items) - 1, -1, -1):
        parts = [(ref, ref + count) if count else span[ref] for _, _, ref, count in children(boxes, items, node)]
        span[node] = (min(a for a, _ in parts), max(b for _, b in parts))
        assert sum(b - a for a, b in parts) == span[node][1] - span[node][0]
    return span


@pytest.mark.parametrize("n", [1, 5, 300, 5000])
def test_the_hierarchy_is_well_formed(n):
    triangles = random_mesh(n, n)
    boxes, items, order = bvh.build(triangles)
    assert boxes.dtype == np.float32 and boxes.shape == (len(items), 6 * bvh.WIDTH)
    assert sorted(order) == list(range(n))                    # every face once
    leaves = sorted((ref, count) for node in range(len(items))
                    for _, _, ref, count in children(boxes, items, node) if count)
    assert [a for a, _ in leaves] == list(np.cumsum([0] + [c for _, c in leaves])[:-1])   # leaves tile the table
    assert sum(c for _, c in leaves) == n
    tris = triangles[order]
    inner = [ref for node in range(len(items)) for _, _, ref, count in children(boxes, items, node) if not count]
    assert sorted(inner) == list(range(1, len(items)))         # each node but the root is one node's child
    assert all(node < ref for node in range(len(items))       # numbered depth first: a child after its parent
               for _, _, ref, count in children(boxes, items, node) if not count)
    span = spans(boxes, items)
    assert span[0] == (0, n)
    for node in range(len(items)):
        for lo, hi, ref, count in children(boxes, items, node):
            first, end = (ref, ref + count) if count else span[ref]
            corners = tris[first:end].reshape(-1, 3)
            # float32 planes rounded outward: never inside the float64 box of the triangles
            assert (lo <= corners.min(0)).all() and (hi >= corners.max(0)).all()
            assert (corners.min(0) - lo <= 1e-6 * (1 + np.abs(lo))).all()       # but only just outside
            assert (hi - corners.max(0) <= 1e-6 * (1 + np.abs(hi))).all()


def test_the_compiled_slab_test_gives_the_plain_function_s_numbers():
    """tracer.kernel.slabs tests a node's boxes at once with LLVM vectors; the readable
    tracer runs the plain formula. Random boxes, empty slots, rays along an axis (some in
    a child's face plane), from inside and outside: the same entries to the bit."""
    from numba import njit

    from tracer.kernel import slabs
    from tracer.kernel.vec import OPTIONS
    rng = np.random.default_rng(11)

    @njit(**{**OPTIONS, "cache": False})
    def compiled(box, o, inv, near, far, t_max):
        return slabs.entries(box, o, inv, near, far, t_max)

    for _ in range(2000):
        lo = rng.uniform(-2, 1, (3, bvh.WIDTH))
        planes = np.concatenate([lo, lo + rng.uniform(0, 2, (3, bvh.WIDTH))]).astype(np.float32)
        planes[:3, 0], planes[3:, 0] = np.inf, -np.inf                     # an empty slot
        box = np.ascontiguousarray(planes.reshape(-1))
        o = tuple(rng.uniform(-3, 3, 3))
        d = tuple(rng.normal(size=3) if rng.random() < 0.8 else np.eye(3)[rng.integers(3)] * rng.choice([-1, 1]))
        if rng.random() < 0.4:                          # through a corner: enters where it leaves
            k = rng.integers(1, bvh.WIDTH)
            d = tuple(np.where(rng.random(3) < 0.5, planes[:3, k], planes[3:, k]).astype(np.float64) - o)
        if rng.random() < 0.1:                          # along an axis, in a child's face plane
            axis, k = rng.integers(3), rng.integers(1, bvh.WIDTH)
            d = tuple(np.where(np.arange(3) == axis, rng.choice([-1.0, 1.0]), rng.choice([0.0, -0.0])))
            o = tuple(np.where(np.arange(3) == axis, o, planes[3 * rng.integers(2):, k][:3]).astype(np.float64))
        inv, near, far = mesh.ray_boxes.py_func(d)
        t_max = math.inf if rng.random() < 0.5 else float(rng.uniform(0, 5))
        assert compiled(box, o, inv, near, far, t_max) == slabs.entries(box, o, inv, near, far, t_max)


def brute_force(triangles, o, d, t_max):
    ts = np.array([watertight.py_func(*map(tuple, t), o, d)[0] for t in triangles])
    ahead = (ts > 0) & (ts < t_max)
    return ts, ahead


def assert_walks_match(f, tris, nodes_f, nodes_i, o, d, t_max) -> bool:
    """The three walks (nearest hit, crossings, any hit) give what testing every triangle
    gives for the segment 0 < t < t_max; returns whether it meets a triangle."""
    flat = np.zeros((0, 3, 3))                                   # a flat mesh: no normal table
    ts, ahead = brute_force(tris, o, d, t_max)
    t, part = mesh.hit(f, tris, nodes_f, nodes_i, flat, o, d, t_max)
    if ahead.any():
        assert t == ts[ahead].min() and ts[part] == t, (o, d, t_max)   # the same t, a triangle at it
    else:
        assert (t, part) == (math.inf, -1), (o, d, t_max)
    count, first = mesh.crossings(f, tris, nodes_f, nodes_i, flat, o, d, t_max)
    assert count == ahead.sum() and first == (ts[ahead].min() if ahead.any() else math.inf), (o, d, t_max)
    assert mesh.occludes(f, tris, nodes_f, nodes_i, flat, o, d, t_max) == bool(ahead.any()), (o, d, t_max)
    return bool(ahead.any())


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
        assert_walks_match(f, tris, nodes_f, nodes_i, o, d, t_max)
    assert sorted(faces) == list(range(400))


def test_rays_grazing_the_mesh_s_bounds_get_what_testing_every_triangle_gives():
    """Rays aimed at the corners and edges of the triangles that make a mesh's bounds
    (vertices on a 1/64 grid, so its boxes' float32 planes lie on them exactly), from
    every side, a quarter of them along an axis and lying in a plane through the point
    aimed at (1/d is ±inf there, and a plane's t 0·inf): the walks give what testing
    every triangle gives."""
    triangles = np.round(random_mesh(60, 7, size=0.3) * 64) / 64     # planes a float32 holds exactly
    row, tables = mesh.pack(mesh.Mesh(triangles.reshape(-1, 3), np.arange(180).reshape(-1, 3)))
    tris, (nodes_f, nodes_i) = tables["triangles"], tables["bvh"]
    f = np.array(row, float)
    lo, hi = f[:3], f[3:6]
    extreme = [v for v in tris.reshape(-1, 3) if np.any(v == lo) or np.any(v == hi)]
    assert len(extreme) >= 6
    rng = np.random.default_rng(7)
    met = 0
    for v in extreme:
        for _ in range(40):
            target = v if rng.random() < 0.5 else v + rng.uniform(-0.3, 0.3) * (tris[rng.integers(len(tris)), 0] - v)
            o = tuple(target + rng.normal(size=3) * 3.0)
            d = tuple(np.subtract(target, o))
            if rng.random() < 0.25:              # along an axis: 1/d is ±inf on the others
                axis = rng.integers(3)
                d = tuple(np.where(np.arange(3) == axis, np.sign(d[axis]) or 1.0, 0.0))
                o = tuple(np.where(np.arange(3) == axis, o, target))
            for t_max in (math.inf, float(np.linalg.norm(np.subtract(target, o))) * (1 + 1e-12)):
                met += assert_walks_match(f, tris, nodes_f, nodes_i, o, d, t_max)
    assert met > 100


def test_a_tie_goes_to_the_smallest_index_whatever_order_the_walk_meets_them():
    """Rays through a closed ball's shared vertices and edges meet several triangles at the
    very same t: the walk returns the first of them in the table, as testing every
    triangle in order does, so a change of walk order cannot change the hit."""
    vertices, faces = coarse_ball()
    row, tables = mesh.pack(mesh.Mesh(vertices, faces))
    tris, (nodes_f, nodes_i) = tables["triangles"], tables["bvh"]
    f, flat = np.array(row, float), np.zeros((0, 3, 3))
    rng = np.random.default_rng(5)
    ties = 0
    for _ in range(400):
        k, corner = rng.integers(len(tris)), rng.integers(3)
        target = tris[k, corner] if rng.random() < 0.5 else (tris[k, corner] + tris[k, (corner + 1) % 3]) / 2
        o = tuple(rng.uniform(-3.0, 3.0, 3) + [0.0, 0.0, 3.0])
        d = tuple(np.subtract(target, o))
        ts, ahead = brute_force(tris, o, d, math.inf)
        t, part = mesh.hit(f, tris, nodes_f, nodes_i, flat, o, d, math.inf)
        if not ahead.any():                 # grazing the silhouette: nothing to break
            assert part == -1
            continue
        nearest = np.flatnonzero(ahead & (ts == ts[ahead].min()))
        assert part == nearest[0]
        ties += len(nearest) > 1
    assert ties > 50, "too few exact ties to test the rule"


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


def coarse_ball(slices=10, stacks=6):
    """A UV sphere of radius 0.9 at (0, 0, 3) with few facets: (vertices, faces), CCW from outside."""
    phi, theta = np.meshgrid(np.linspace(0, np.pi, stacks + 1), np.linspace(0, 2 * np.pi, slices + 1), indexing="ij")
    n = np.stack([np.sin(phi) * np.cos(theta), np.cos(phi), np.sin(phi) * np.sin(theta)], -1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(stacks), np.arange(slices), indexing="ij")
    a, b = (i * (slices + 1) + j).ravel(), (i * (slices + 1) + j + 1).ravel()
    c, d = a + slices + 1, b + slices + 1
    faces = np.concatenate([np.stack([a, b, c], -1)[i.ravel() > 0], np.stack([b, d, c], -1)[i.ravel() < stacks - 1]])
    return 0.9 * n + [0.0, 0.0, 3.0], faces


def smooth_ball(smooth: bool, kt: float = 0.0):
    vertices, faces = coarse_ball()
    return make_scene({
        "camera": {"vpn": [0, 0, 1], "eye": [0, 0, -3], "window": [-0.8, 0.8, -0.6, 0.6]},
        "image": {"width": 48, "height": 36}, "render": {"max_depth": 2},
        "light": [{"position": [2, 3, -3]}],
        "material": {"m": {"kr": 0.3, "kt": kt, "ior": 1.4, "ks": 0.4, "shininess": 20}},
        "object": [{"shape": "mesh", "material": "m", "smooth": smooth,
                    "vertices": vertices.tolist(), "faces": faces.tolist()},
                   {"shape": "plane", "point": [0, -1, 0], "normal": [0, 1, 0]}]})


def test_a_smooth_mesh_shades_with_interpolated_normals():
    flat, smooth = tracer.render(smooth_ball(False)).image, tracer.render(smooth_ball(True)).image
    assert np.isfinite(smooth).all()
    # flat facets are flat patches with creases between them (large second differences);
    # interpolated normals shade the ball smoothly
    creases = [np.abs(np.diff(im.sum(-1)[8:28, 12:36], 2, axis=1)).mean() for im in (flat, smooth)]
    assert creases[1] < 0.6 * creases[0], creases


def test_a_smooth_normal_never_sends_a_ray_through_the_geometric_surface():
    """Reflected rays leave above the hit triangle's plane and transmitted ones below it,
    even at the silhouette, where reflecting about the interpolated normal alone would
    point into the surface (that happens here, so the guard is exercised)."""
    vertices, faces = coarse_ball()
    scene = smooth_ball(True, kt=0.5)
    bent = 0
    for i in range(48):
        for j in range(36):
            for ray in tracer.trace_pixel(scene, i, j).walk():
                if ray.hit is None or ray.hit.object != 0:
                    continue
                a, b, c = vertices[faces[ray.hit.triangle]]
                ng = np.cross(b - a, c - a)
                ng *= -np.sign(ng @ ray.direction) / np.linalg.norm(ng)      # facing the ray
                n, d = np.array(ray.hit.normal), np.array(ray.direction)
                bent += (d - 2 * (d @ n) * n) @ ng <= 0
                for child in ray.children:
                    side = np.array(child.direction) @ ng
                    assert side > 0 if child.kind == "reflected" else side < 0, (i, j, child.kind)
    assert bent > 0, "no silhouette ray where the smooth normal alone would have gone wrong"


def test_the_readable_tracer_follows_the_smooth_normals_too():
    import tracer.reference
    small = smooth_ball(True, kt=0.5).with_settings(width=16, height=12)
    assert np.abs(tracer.reference.render(small) - tracer.render(small).image).max() < 1e-12
