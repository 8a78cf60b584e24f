"""The kernel beside its peers, measured in the same run and quoted as ratios.

* The numpy wavefront peer (benchmarks/numpy_peer.py) renders the same Whitted model:
  the same image to rounding, so the whole render is compared.
* Embree (embreex) and Mitsuba 3 (``llvm_ad_rgb``) do not implement this shading model:
  they only cast rays. They are compared on casting alone: the same primary rays on the
  same geometry, no lights, no secondary rays (the kernel then adds only an ambient term
  per hit). Both work in float32, the kernel in float64. Where one does not install, or
  cannot hold a shape, it is skipped and the report says why.
"""

from __future__ import annotations

import dataclasses
import functools
import time

import numpy as np

import tracer
from benchmarks import numpy_peer
from benchmarks.machine import Timing
from benchmarks.sweep import SceneTracer, Setting
from tracer.scene import Material

#: The numpy peer loops over a mesh's triangles in Python: past this many it is skipped.
PEER_MAX_TRIANGLES = 2_000


#: Seconds of small renders before each timed kernel run of the headline: on a KVM guest a
#: vCPU left idle through the single-threaded peer's run came back up to 25 ms late for
#: the kernel's second thread (the hypervisor's delay, not the kernel's).
WAKE_SECONDS = 0.02


def wake_threads(scene, seconds: float = WAKE_SECONDS) -> None:
    """Keep the kernel's threads busy on a small image of ``scene`` for ``seconds``."""
    small = scene.with_settings(width=64, height=48)
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        tracer.render(small)


#: The speed probe timed before and after each part of a run (machine.LoadMeter): the
#: fastest of PROBE_RENDERS renders of the default scene at PROBE_SIZE on all the kernel's
#: threads, after they are woken (about 5.7 ms each on this project's 2-core machine).
PROBE_SIZE, PROBE_RENDERS = (160, 120), 5


@functools.cache
def _probe_scene():
    return tracer.load_scene().with_settings(width=PROBE_SIZE[0], height=PROBE_SIZE[1])


def speed_probe() -> float:
    """Seconds of the probe's fastest render: a slowed stretch slows every one of them, a
    core that comes back late only some."""
    small = _probe_scene()
    wake_threads(small)
    times = []
    for _ in range(PROBE_RENDERS):
        start = time.perf_counter()
        tracer.render(small)
        times.append(time.perf_counter() - start)
    return min(times)


def headline(scene, repeats: int) -> dict:
    """Kernel (a whole ``tracer.render`` call) against the numpy peer on ``scene``, alternating,
    after one warm-up each (and the kernel's threads woken before each of its runs); the
    ratio of medians carries, each pair's ratio gives its spread."""
    impls = {"kernel": lambda: tracer.render(scene), "peer": lambda: numpy_peer.render(scene)}
    warm = {}
    for name, fn in impls.items():
        start = time.perf_counter()
        fn()
        warm[name] = time.perf_counter() - start
    times = {name: Timing() for name in impls}
    trace_only = Timing()
    for _ in range(repeats):
        for name, fn in impls.items():
            if name == "kernel":
                wake_threads(scene)
            start = time.perf_counter()
            out = fn()
            times[name].runs.append(time.perf_counter() - start)
            if name == "kernel":
                trace_only.runs.append(out.seconds)
                kernel_image, kernel_rays = out.image, out.rays.total
            else:
                peer_image, peer_rays = out[0], sum(out[1].values())
    pairs = [p / k for k, p in zip(times["kernel"].runs, times["peer"].runs)]
    return {"kernel": times["kernel"], "peer": times["peer"], "trace_only": trace_only, "warm": warm,
            "rays": kernel_rays, "peer_rays": peer_rays, "ratio": times["peer"].median / times["kernel"].median,
            "ratio_low": min(pairs), "ratio_high": max(pairs),
            "max_abs_diff": float(np.abs(kernel_image - peer_image).max())}


# --- casting only ------------------------------------------------------------------------

CAST = "cast"


def cast_scene(scene, keep: list[int], width: int, height: int):
    """Only objects ``keep`` of ``scene``, every one white with ka = 1 and no other term,
    no lights, max_depth 0, a black background: a pixel is 1 where its ray hits."""
    objects = tuple(dataclasses.replace(scene.objects[k], material=CAST) for k in keep)
    scene = dataclasses.replace(scene, objects=objects, lights=(), materials={
        CAST: Material(color=(1.0, 1.0, 1.0), ka=1.0, kd=0.0, ks=0.0)})
    return scene.with_settings(width=width, height=height, max_depth=0, samples_per_pixel=1,
                               background=(0.0, 0.0, 0.0), ambient=(1.0, 1.0, 1.0))


def world_triangles(obj) -> np.ndarray | None:
    """(F, 3, 3) world-space corners of a mesh or triangle object, else None."""
    if obj.kind == "mesh":
        tris = np.asarray(obj.shape.vertices, np.float64)[np.asarray(obj.shape.faces)]
    elif obj.kind == "triangle":
        tris = np.asarray(obj.shape.vertices, np.float64).reshape(1, 3, 3)
    else:
        return None
    if obj.transform is not None:
        m = obj.transform.array
        tris = tris @ m[:3, :3].T + m[:3, 3]
    return tris


def _time(fn, repeats: int, warmups: int) -> tuple[Timing, object]:
    for _ in range(warmups):
        out = fn()
    timing = Timing()
    for _ in range(repeats):
        start = time.perf_counter()
        out = fn()
        timing.runs.append(time.perf_counter() - start)
    return timing, out


def kernel_cast(scene, repeats: int):
    tr = SceneTracer(scene, scene.image.width, scene.image.height)
    setting = Setting(max_depth=0)
    timing = Timing()
    for _ in range(repeats):
        image, rays, seconds = tr.render(setting)
        timing.runs.append(seconds)
    import numba  # noqa: PLC0415
    return timing, image[..., 0].ravel() > 0.5, numba.get_num_threads()


def peer_cast(scene, repeats: int):
    timing, (image, _) = _time(lambda: numpy_peer.render(scene), repeats, 1)
    return timing, image[..., 0].ravel() > 0.5, 1


def embree_cast(scene, repeats: int):
    try:
        import embreex.rtcore_scene as rtcs  # noqa: PLC0415
        from embreex.mesh_construction import TriangleMesh  # noqa: PLC0415
    except ImportError:
        raise Skip("not installed (pip install embreex)") from None
    tris = [world_triangles(obj) for obj in scene.objects]
    if any(t is None for t in tris):
        raise Skip("embreex holds triangle meshes only (no analytic spheres, boxes or planes)")
    embree = rtcs.EmbreeScene()
    TriangleMesh(embree, np.ascontiguousarray(np.concatenate(tris), np.float32))
    o, d, _ = numpy_peer.primary_rays(scene)
    o, d = np.ascontiguousarray(o, np.float32), np.ascontiguousarray(d, np.float32)
    timing, hit = _time(lambda: embree.run(o, d), repeats, 2)   # the first run builds its BVH
    return timing, np.asarray(hit) != -1, 1


def mitsuba_cast(scene, repeats: int):
    try:
        import drjit as dr  # noqa: PLC0415
        import mitsuba as mi  # noqa: PLC0415
        mi.set_variant("llvm_ad_rgb")
    except (ImportError, AttributeError) as error:
        raise Skip(f"not installed or no llvm_ad_rgb variant (pip install mitsuba): {error}") from None
    shapes = {"type": "scene"}
    for k, obj in enumerate(scene.objects):
        tris = world_triangles(obj)
        if tris is not None:
            mesh = mi.Mesh(f"mesh{k}", vertex_count=3 * len(tris), face_count=len(tris),
                           has_vertex_normals=False, has_vertex_texcoords=False)
            params = mi.traverse(mesh)
            params["vertex_positions"] = dr.ravel(mi.Point3f(np.ascontiguousarray(tris.reshape(-1, 3).T, np.float32)))
            params["faces"] = dr.ravel(mi.Vector3u(np.arange(3 * len(tris), dtype=np.uint32).reshape(-1, 3).T.copy()))
            params.update()
            shapes[f"s{k}"] = mesh
        elif obj.transform is not None:
            raise Skip(f"object {k} ({obj.kind}) has a transform: not converted")
        elif obj.kind == "sphere":
            shapes[f"s{k}"] = {"type": "sphere", "center": list(obj.shape.center), "radius": obj.shape.radius}
        elif obj.kind == "box":
            lo, hi = np.array(obj.shape.min), np.array(obj.shape.max)
            shapes[f"s{k}"] = {"type": "cube", "to_world": mi.ScalarTransform4f().translate(
                ((lo + hi) / 2).tolist()).scale(((hi - lo) / 2).tolist())}
        else:
            raise Skip(f"object {k} ({obj.kind}): not converted")
    mscene = mi.load_dict(shapes)
    o, d, _ = numpy_peer.primary_rays(scene)
    ray = mi.Ray3f(mi.Point3f(np.ascontiguousarray(o.T, np.float32)), mi.Vector3f(np.ascontiguousarray(d.T, np.float32)))
    dr.eval(ray)

    def cast():
        si = mscene.ray_intersect(ray)
        valid = si.is_valid()
        dr.eval(si.t, valid)
        dr.sync_thread()
        return valid
    timing, valid = _time(cast, repeats, 3)       # the first calls compile and cache the LLVM kernel
    return timing, np.array(valid), int(dr.thread_count())


class Skip(Exception):
    """A peer that cannot run here, with the reason."""


PEERS = {"raytree kernel (numba, float64)": kernel_cast, "numpy wavefront peer (float64)": peer_cast,
         "Embree 4 via embreex (float32)": embree_cast, "Mitsuba 3 llvm_ad_rgb (float32)": mitsuba_cast}


def casting(name: str, scene, repeats: int, peers=PEERS) -> list[dict]:
    """Each peer casting the primary rays of ``scene`` (a :func:`cast_scene`): time, Mrays/s,
    ratio to the kernel, and the share of rays whose hit or miss agrees with the kernel's."""
    rows, kernel_hits, kernel_median = [], None, None
    rays = scene.image.width * scene.image.height
    triangles = sum(len(t) for t in map(world_triangles, scene.objects) if t is not None)
    for peer, fn in peers.items():
        row = {"case": name, "peer": peer, "rays": rays}
        try:
            if fn is peer_cast and triangles > PEER_MAX_TRIANGLES:
                raise Skip(f"tests each of the {triangles:,} triangles in a Python loop: far too slow")
            timing, hits, threads = fn(scene, repeats)
        except Skip as why:
            rows.append({**row, "skipped": str(why)})
            continue
        if kernel_hits is None:
            kernel_hits, kernel_median = hits, timing.median
        rows.append({**row, "timing": timing, "threads": threads, "mrays_per_s": rays / timing.median / 1e6,
                     "vs_kernel": kernel_median / timing.median, "agree": float(np.mean(hits == kernel_hits))})
    return rows
