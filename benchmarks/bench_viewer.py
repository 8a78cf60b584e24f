"""Viewer timings (issue: the viewer), offscreen through EGL so it runs with no display.

    .venv/bin/python benchmarks/bench_viewer.py [--runs 3]

- frame time of the whole 1600x900 frame while the tracer works in the background;
- after a change: time until a frame shows the new image's coarse pass (UI idle: until
  it is out), and to the full 1-sample pass, at 640x480 on the default scene (the UI
  drawing frames meanwhile as the window does, woken by the coarse image; and idle);
- a click: the frame it happens in (the tree is traced on the viewer's worker), and the
  time until a frame shows the tree (frames drawn back to back meanwhile);
- 10,000 ray segments: upload and draw, with the camera still (the line layers drawn once and
  composited from a texture) and moving (drawn anew each frame).
Medians of several runs; the machine's other load is part of what is measured.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import threading
import time

import numpy as np

import tracer
from viewer.app import Viewer
from viewer.gl.context import Offscreen
from viewer.lines import LineSet
from viewer.state import ViewerState


def frame_ms(target, viewer) -> float:
    start = time.perf_counter()
    target.draw_frame(viewer.frame)
    target.ctx.finish()
    return 1e3 * (time.perf_counter() - start)


#: The image generation the last frame ``until`` drew began with: the image that frame shows.
DRAWN = {"generation": None}


def until(predicate, target=None, viewer=None, timeout=30.0, paced=True) -> float:
    """Seconds until predicate() holds; with a target, frames are drawn meanwhile, paced
    as `raytree view` paces them (Viewer.frame_interval) unless ``paced`` is False, and
    woken as the window is (the tracer's ``wake``); predicate() is asked after each frame too."""
    start = time.perf_counter()
    woken = threading.Event()
    if viewer is not None:
        viewer.state.progressive.wake = woken.set          # as the window's post_empty_event
    while not predicate():
        if time.perf_counter() - start > timeout:
            raise TimeoutError
        if target is not None:
            drawn = time.perf_counter()
            woken.clear()
            DRAWN["generation"] = viewer.state.progressive.image_generation   # the image this frame shows
            target.draw_frame(viewer.frame)
            target.ctx.finish()
            if predicate():                                  # this frame showed it
                break
            if paced:
                woken.wait(max(0.0, viewer.frame_interval() - (time.perf_counter() - drawn)))
        else:
            time.sleep(0.001)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args()
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cpus, python {platform.python_version()}")
    scene = tracer.load_scene()
    tracer.render(scene.with_settings(width=8, height=6))       # compile / load the kernels first: a
    tracer.trace_pixel(scene.with_settings(width=8, height=6), 4, 3)   # compile in the run would outlast the render

    with Offscreen((1600, 900)) as target:
        print(f"GL: {target.ctx.info['GL_RENDERER']}")
        busy = scene.with_settings(width=640, height=480, samples_per_pixel=16)
        state = ViewerState(busy)
        viewer = Viewer(state)
        state.wait_idle(60)                                     # the ray-tree kernel is loaded
        for _ in range(3):
            target.draw_frame(viewer.frame)
        times = []
        start = time.perf_counter()
        while time.perf_counter() - start < 4.0 and not state.progressive.progress.done:
            times.append(frame_ms(target, viewer))
        print(f"frame 1600x900 while tracing (640x480, 16 spp): median {statistics.median(times):.1f} ms, "
              f"p95 {np.percentile(times, 95):.1f} ms over {len(times)} frames")

        for label, drawing in (("UI drawing at its paced rate", True), ("UI idle", False)):
            coarse, full = [], []
            for run in range(args.runs):
                edited = scene.with_settings(width=640, height=480, max_depth=5 if run % 2 else 4)
                state.set_scene(edited)
                p = state.progressive
                job = p.progress.generation
                kwargs = {"target": target, "viewer": viewer} if drawing else {}
                # the coarse image is out, and (UI drawing) a frame has shown it
                DRAWN["generation"] = None
                coarse.append(until(lambda: p.image_generation == job
                                    and (not drawing or DRAWN["generation"] == job), **kwargs))
                full.append(coarse[-1] + until(lambda: p.progress.pass_index >= 2 or p.progress.done, **kwargs))
            print(f"after a change, {label}: first coarse image {1e3 * statistics.median(coarse):.0f} ms, "
                  f"full 1-sample pass {1e3 * statistics.median(full):.0f} ms (640x480, medians of {args.runs})")
        state.wait_image(60)

        clicks, shown = [], []
        for k in range(max(args.runs, 5)):
            pixel = (100 + 37 * k, 150 + 11 * k)
            start = time.perf_counter()
            state.select_pixel(pixel)
            target.draw_frame(viewer.frame)
            target.ctx.finish()
            clicks.append(1e3 * (time.perf_counter() - start))
            arrived = until(lambda: state.tree is not None and state.tree.pixel == pixel, target, viewer, paced=False)
            shown.append(clicks[-1] + 1e3 * arrived)
        print(f"click a pixel -> the frame it is in: median {statistics.median(clicks):.1f} ms; "
              f"-> a frame showing its tree: median {statistics.median(shown):.1f} ms")

        rng = np.random.default_rng(0)
        c, r = state.center, state.radius
        lines = LineSet.of(c + r * rng.uniform(-0.5, 0.5, (10_000, 3)), c + r * rng.uniform(-0.5, 0.5, (10_000, 3)),
                           (0.34, 0.71, 0.91, 1.0), "primary", 0, 1.5)
        start = time.perf_counter()
        viewer.renderer.set_lines("bench", lines, see_through=True)
        upload = 1e3 * (time.perf_counter() - start)

        def frames(moving: bool) -> float:
            """Median frame; ``moving``: the camera turns a little before each (the cached
            line layer is drawn anew), as while a student drags the 3D pane."""
            times = []
            for _ in range(5):
                if moving:
                    state.rotate_view(2.0, 0.0)
                times.append(frame_ms(target, viewer))
            return statistics.median(times)

        still, moving = frames(False), frames(True)
        viewer.renderer.set_lines("bench", None)
        still_without, moving_without = frames(False), frames(True)
        print(f"10,000 segments: upload {upload:.1f} ms; frame {still:.1f} ms with them, {still_without:.1f} ms "
              f"without (+{still - still_without:.1f} ms: drawn once, then composited); with the camera moving, "
              f"{moving:.1f} against {moving_without:.1f} ms (+{moving - moving_without:.1f} ms, llvmpipe "
              f"rasterising them on the CPU each frame)")
        viewer.close()
        state.close()


if __name__ == "__main__":
    main()
