"""A mesh's hierarchy walk, timed alone and inside the whole kernel, beside Embree.

``python -m benchmarks.mesh_walk [--repeats N] [--size W]`` on the knot scene
(assets/scenes/knot.toml, 95,936 triangles):

* **walk alone, 1 thread**: the knot's primary rays and the shadow rays of their hits
  (computed here with numpy from the kernel's nearest hits), carried into the mesh's
  object space, each handed to ``mesh.hit`` / ``mesh.occludes`` in a compiled loop:
  ns per ray, and (from the plain-Python walk on a sample of the rays) the boxes and
  triangles each ray tests;
* **whole kernel, all threads** (wall clock, and the CPU time all threads took): the knot scene at W×W, max_depth 0 (primary + shadow
  rays, knot and floor) and the knot alone cast with primary rays only
  (:func:`benchmarks.peers.cast_scene`), in Mrays/s;
* **Embree** (embreex, float32, 1 thread), in the same run: the knot's primary rays,
  and the same primary + shadow workload with the floor as two large triangles.

Medians of ``--repeats`` runs; the walk alone is timed in CPU time of its thread (what
other processes take of the core is left out); the load average is printed before and after, since a
shared machine's timings move with what else runs.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
import types
from pathlib import Path

import numpy as np
from numba import njit

import tracer
from benchmarks import numpy_peer, peers
from benchmarks.sweep import SceneTracer, Setting
from tracer.kernel import dispatch
from tracer.layout import O_BVH_COUNT, O_BVH_START, O_TRI_COUNT, O_TRI_START, OFFSET_SCALE
from tracer.pack import pack
from tracer.shapes import mesh

KNOT = Path(__file__).resolve().parents[1] / "assets" / "scenes" / "knot.toml"


def mesh_tables(packed, obj: int) -> tuple:
    """The arguments the kernel hands object ``obj``'s mesh functions: its row and tables."""
    names = {"packed": packed, "obj": obj, "O_TRI_START": O_TRI_START, "O_TRI_COUNT": O_TRI_COUNT,
             "O_BVH_START": O_BVH_START, "O_BVH_COUNT": O_BVH_COUNT}
    tables = [eval(a, names) for table in mesh.TABLES for a in dispatch._TABLE_ARGUMENTS[table]]  # noqa: S307
    return (np.ascontiguousarray(packed.obj_f[obj]), *tables)


@njit(cache=False, nogil=True)
def _nearest_all(args, o, d, t_max, t_out, part_out):
    for k in range(o.shape[0]):
        t, part = mesh.hit(args[0], args[1], args[2], args[3], args[4], (o[k, 0], o[k, 1], o[k, 2]), (d[k, 0], d[k, 1], d[k, 2]), t_max[k])
        t_out[k], part_out[k] = t, part


@njit(cache=False, nogil=True)
def _occluded_all(args, o, d, t_max, out):
    for k in range(o.shape[0]):
        out[k] = mesh.occludes(args[0], args[1], args[2], args[3], args[4], (o[k, 0], o[k, 1], o[k, 2]), (d[k, 0], d[k, 1], d[k, 2]), t_max[k])


def to_object(packed, obj, o, d):
    m = packed.obj_inv[obj]
    return np.ascontiguousarray(o @ m[:, :3].T + m[:, 3]), np.ascontiguousarray(d @ m[:, :3].T)


def workload(scene, width: int):
    """World-space (primary o, d) and (shadow o, d, t_max) of the knot scene at width²
    pixels: primary rays hit the knot (object 0) or the floor (y = 0, object 1); each hit
    sends one shadow ray to each light it faces, from just off the surface."""
    scene = scene.with_settings(width=width, height=width, max_depth=0)
    packed = pack(scene)
    args = mesh_tables(packed, 0)
    o, d, _ = numpy_peer.primary_rays(scene)
    o, d = np.ascontiguousarray(o, np.float64), np.ascontiguousarray(d)
    oo, dd = to_object(packed, 0, o, d)
    t, part = np.empty(len(o)), np.empty(len(o), np.int64)
    _nearest_all(args, oo, dd, np.full(len(o), np.inf), t, part)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_floor = np.where(d[:, 1] < 0.0, -o[:, 1] / d[:, 1], np.inf)
    on_floor = t_floor < t
    t = np.minimum(t, t_floor)
    hit = np.isfinite(t)
    p = o[hit] + t[hit, None] * d[hit]
    tris = args[1] if args[1].ndim == 3 else None
    n = np.tile([0.0, 1.0, 0.0], (len(p), 1))
    knot = ~on_floor[hit]
    if tris is not None:
        a, b, c = (tris[part[hit][knot], k] for k in range(3))
        n[knot] = np.cross(b - a, c - a) @ packed.obj_nrm[0].T
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    n *= np.where((n * d[hit]).sum(1) < 0.0, 1.0, -1.0)[:, None]          # facing the ray
    eps = OFFSET_SCALE * (np.abs(p).max(1) + np.abs(o[hit]).max(1) + t[hit])
    so, sd, st = [], [], []
    for light in scene.lights:
        to_light = np.asarray(light.position) - p
        dist = np.linalg.norm(to_light, axis=1)
        L = to_light / dist[:, None]
        faces = (n * L).sum(1) > 0.0
        so.append((p + eps[:, None] * n)[faces])
        sd.append(L[faces])
        st.append(dist[faces])
    return packed, (o, d), (np.concatenate(so), np.concatenate(sd), np.concatenate(st))


def median_time(fn, repeats: int, clock=time.perf_counter) -> float:
    """Median seconds of ``repeats`` calls of ``fn`` after one warm-up. ``time.thread_time``
    as the clock counts only this thread's CPU time: on a shared machine, the time other
    processes hold the core is left out."""
    fn()
    runs = []
    for _ in range(repeats):
        start = clock()
        fn()
        runs.append(clock() - start)
    return statistics.median(runs)


#: The walk's helpers counted by :func:`counted_walk`, where the walk has them: a node
#: opened (its WIDTH boxes tested at once), a box tested alone, a triangle tested.
COUNTED = {"open_node": "nodes", "box_entry": "boxes", "sheared": "triangles"}


def counted_walk(function, sample, t_max, args):
    """Nodes opened and triangles tested per ray by the plain-Python ``function`` (the
    helpers COUNTED names swapped for counting ones) over the rays ``sample``."""
    namespace = {name: getattr(value, "py_func", value) for name, value in vars(mesh).items()}
    counted = {name: what for name, what in COUNTED.items() if name in namespace}
    counts = dict.fromkeys(counted.values(), 0)
    for name, what in counted.items():
        def counting(*a, _inner=namespace[name], _what=what):
            counts[_what] += 1
            return _inner(*a)
        namespace[name] = counting
    for name, value in list(namespace.items()):        # the module's functions, calling the counters
        if isinstance(value, types.FunctionType) and value.__module__ == mesh.__name__ and name not in counted:
            namespace[name] = types.FunctionType(value.__code__, namespace, name)
    plain = namespace[function.__name__]
    o, d = sample
    for k in range(len(o)):
        plain(*args, tuple(o[k]), tuple(d[k]), t_max[k])
    return {key: value / len(o) for key, value in counts.items()}


def embree_times(scene, primary, shadow, repeats: int):
    try:
        import embreex.rtcore_scene as rtcs  # noqa: PLC0415
        from embreex.mesh_construction import TriangleMesh  # noqa: PLC0415
    except ImportError:
        return None
    f32 = lambda a: np.ascontiguousarray(a, np.float32)  # noqa: E731
    knot = peers.world_triangles(scene.objects[0])
    alone = rtcs.EmbreeScene()
    TriangleMesh(alone, f32(knot))
    po, pd = f32(primary[0]), f32(primary[1])
    alone.run(po, pd)                                         # builds its BVH
    cast = median_time(lambda: alone.run(po, pd), repeats)
    floor = np.array([[[-1e3, 0, -1e3], [1e3, 0, -1e3], [1e3, 0, 1e3]], [[-1e3, 0, -1e3], [1e3, 0, 1e3], [-1e3, 0, 1e3]]])
    both = rtcs.EmbreeScene()
    TriangleMesh(both, f32(np.concatenate([knot, floor])))
    so, sd, st = f32(shadow[0]), f32(shadow[1]), f32(shadow[2])
    both.run(po, pd)
    run = lambda: (both.run(po, pd), both.run(so, sd, dists=st, query="OCCLUDED"))  # noqa: E731
    return {"cast_primary": len(po) / cast / 1e6, "primary_shadow": (len(po) + len(so)) / median_time(run, repeats) / 1e6}


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--size", type=int, default=512)
    parser.add_argument("--sample", type=int, default=3000, help="rays walked in Python to count tests")
    parser.add_argument("--no-kernel", action="store_true")
    a = parser.parse_args(argv)
    print("load before:", " ".join(f"{x:.2f}" for x in os.getloadavg()))
    scene = tracer.load_scene(KNOT)
    pack(scene.with_settings(width=8, height=8))            # compiles the builder
    mesh.pack.cache_clear()
    start = time.perf_counter()
    packed = pack(scene.with_settings(width=8, height=8))
    seconds = time.perf_counter() - start
    n = len(scene.objects[0].shape.faces)
    per = {name: getattr(packed, name).nbytes / n for name in ("tris", "tri_face", "bvh_f", "bvh_i", "tri_normals")}
    print(f"pack (BVH build included) {seconds:.3f} s; bytes per triangle: triangles {per['tris']:.1f}, "
          f"face map {per['tri_face']:.1f}, hierarchy {per['bvh_f'] + per['bvh_i']:.1f} "
          f"({len(packed.bvh_f)} nodes), smooth normals {per['tri_normals']:.1f}")
    packed, primary, shadow = workload(scene, a.size)
    args = mesh_tables(packed, 0)
    po, pd = to_object(packed, 0, *primary)
    so, sd = to_object(packed, 0, shadow[0], shadow[1])
    n_p, n_s = len(po), len(so)
    t, part = np.empty(n_p), np.empty(n_p, np.int64)
    inf = np.full(n_p, np.inf)
    blocked = np.empty(n_s, np.bool_)
    hit_ns = median_time(lambda: _nearest_all(args, po, pd, inf, t, part), a.repeats, time.thread_time) / n_p * 1e9
    occ_ns = median_time(lambda: _occluded_all(args, so, sd, shadow[2], blocked), a.repeats,
                         time.thread_time) / n_s * 1e9
    rng = np.random.default_rng(0)
    ps, ss = rng.choice(n_p, min(a.sample, n_p), replace=False), rng.choice(n_s, min(a.sample, n_s), replace=False)
    ch = counted_walk(mesh.hit, (po[ps], pd[ps]), inf[ps], args)
    co = counted_walk(mesh.occludes, (so[ss], sd[ss]), shadow[2][ss], args)
    tested = lambda c: ", ".join(f"{v:.1f} {k}" for k, v in c.items())  # noqa: E731
    print(f"walk alone, 1 thread (CPU time): primary {n_p} rays, {hit_ns:.0f} ns/ray "
          f"({tested(ch)} per ray; {np.isfinite(t).mean():.1%} hit the knot)")
    print(f"                                 shadow {n_s} rays, {occ_ns:.0f} ns/ray "
          f"({tested(co)} per ray; {blocked.mean():.1%} blocked by the knot)")
    if not a.no_kernel:
        import numba  # noqa: PLC0415
        whole = SceneTracer(scene, a.size, a.size)
        runs, rays = [], 0
        cpu = []
        for _ in range(a.repeats + 1):
            start = time.process_time()
            _, rays, seconds = whole.render(Setting(max_depth=0))
            runs.append(seconds)
            cpu.append(time.process_time() - start)
        cast = SceneTracer(peers.cast_scene(scene, [0], a.size, a.size), a.size, a.size)
        cast_runs = [cast.render(Setting(max_depth=0))[2] for _ in range(a.repeats + 1)]
        print(f"whole kernel, {numba.get_num_threads()} threads: knot scene {a.size}x{a.size} depth 0, {rays} rays "
              f"(primary + shadow): {rays / statistics.median(runs[1:]) / 1e6:.2f} Mrays/s "
              f"({statistics.median(cpu[1:]) / rays * 1e9:.0f} ns of CPU per ray); "
              f"knot alone, primary only: {a.size ** 2 / statistics.median(cast_runs[1:]) / 1e6:.2f} Mrays/s")
    embree = embree_times(scene, primary, shadow, a.repeats)
    if embree:
        print(f"Embree (embreex, float32, 1 thread): knot alone, primary only: {embree['cast_primary']:.2f} Mrays/s; "
              f"knot + floor, primary + {n_s} shadow: {embree['primary_shadow']:.2f} Mrays/s")
    print("load after:", " ".join(f"{x:.2f}" for x in os.getloadavg()))


if __name__ == "__main__":
    main()
