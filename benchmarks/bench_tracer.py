"""Time the numba kernel against the plain-numpy wavefront peer on the Whitted scene.

    .venv/bin/python benchmarks/bench_tracer.py [--runs 5] [--width 512 --height 384] [--json out.json]

Both render the default scene (1 sample per pixel, max_depth 5, float64) in this
process: one warm-up call each (the kernel compiles or loads its cache), then
``--runs`` timed calls, alternating kernel / peer so drift hits both alike.
Reported: the median (and min) wall time of a whole ``render`` call, Mrays/s over
all rays traced (primary + reflected + transmitted + shadow), the speed-up, and
how far the two images are apart.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time

import numba
import numpy as np

import numpy_peer  # benchmarks/ is this script's folder, so it is on sys.path
import tracer


def machine() -> dict:
    affinity = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None
    return {"python": platform.python_version(), "platform": platform.platform(),
            "processor": platform.processor() or platform.machine(),
            "cpu_count": os.cpu_count(), "cpus_usable": affinity,
            "numba_threads": numba.get_num_threads(), "numpy": np.__version__, "numba": numba.__version__}


def run_kernel(scene):
    start = time.perf_counter()
    result = tracer.render(scene)
    return time.perf_counter() - start, result.image, result.rays.as_dict(), result.seconds


def run_peer(scene):
    start = time.perf_counter()
    image, rays = numpy_peer.render(scene)
    return time.perf_counter() - start, image, {**rays, "total": sum(rays.values())}, None


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5, help="timed runs of each (default 5)")
    parser.add_argument("--width", type=int, default=512)
    parser.add_argument("--height", type=int, default=384)
    parser.add_argument("--json", metavar="OUT", help="also write the results to this JSON file")
    args = parser.parse_args(argv)

    scene = tracer.load_scene().with_settings(
        width=args.width, height=args.height, samples_per_pixel=1, max_depth=5)
    info = machine()
    print("machine: " + ", ".join(f"{k} {v}" for k, v in info.items()))
    print(f"scene: {scene.source.name} {args.width}x{args.height}, 1 spp, max_depth 5, float64; "
          f"{args.runs} timed runs each, alternating, after one warm-up each")

    impls = {"numba kernel": run_kernel, "numpy peer": run_peer}
    warm = {name: fn(scene) for name, fn in impls.items()}  # compile / cache load, first-touch
    times = {name: [] for name in impls}
    trace_only = []
    last = {}
    for _ in range(args.runs):
        for name, fn in impls.items():
            seconds, image, rays, inner = fn(scene)
            times[name].append(seconds)
            last[name] = (image, rays)
            if inner is not None:
                trace_only.append(inner)

    kernel_image, kernel_rays = last["numba kernel"]
    peer_image, peer_rays = last["numpy peer"]
    diff = np.abs(kernel_image - peer_image)
    rows = {}
    for name in impls:
        rays = last[name][1]["total"]
        median = statistics.median(times[name])
        rows[name] = {"median_s": median, "min_s": min(times[name]), "runs_s": times[name],
                      "warmup_s": warm[name][0], "rays": last[name][1], "mrays_per_s": rays / median / 1e6}
    speedup = rows["numpy peer"]["median_s"] / rows["numba kernel"]["median_s"]

    print()
    print(f"{'implementation':<16}{'median s':>10}{'min s':>10}{'warm-up s':>11}{'Mrays/s':>10}{'speed-up':>10}")
    for name, row in rows.items():
        ratio = speedup if name == "numba kernel" else 1.0
        print(f"{name:<16}{row['median_s']:>10.4f}{row['min_s']:>10.4f}{row['warmup_s']:>11.3f}"
              f"{row['mrays_per_s']:>10.2f}{ratio:>9.1f}x")
    print(f"kernel tracing only (RenderResult.seconds, no packing): median {statistics.median(trace_only):.4f} s")
    print(f"rays per image: kernel {kernel_rays}")
    print(f"                peer   {peer_rays}" + ("" if peer_rays == kernel_rays else "   <-- differ"))
    print(f"image difference |kernel - peer|: max {diff.max():.3g}, mean {diff.mean():.3g}")

    if args.json:
        with open(args.json, "w", encoding="utf-8") as out:
            json.dump({"machine": info, "width": args.width, "height": args.height, "runs": args.runs,
                       "results": rows, "kernel_trace_only_median_s": statistics.median(trace_only),
                       "speedup_kernel_vs_peer": speedup,
                       "max_abs_diff": float(diff.max()), "mean_abs_diff": float(diff.mean())}, out, indent=2)
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
