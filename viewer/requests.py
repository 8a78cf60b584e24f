"""The viewer's requests to its background worker, and which answer counts.

Each kind of request ("tree": the selected pixel's ray tree, "primaries": its row or
column of primary rays) has one answer wanted: the newest request's. An answer to an
older one (it was running when the newer came) is dropped when taken, and counted.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

from tracer import Scene, parse_scene, trace_pixel
from viewer.jobs import primary_rays, trace_tree
from viewer.worker import LatestWorker, Result

#: The longest the ray-tree kernel's warm-up waits for the first image before it loads anyway.
WARM_UP_WAIT = 120.0


class RayRequests:
    def __init__(self, warm_up_after: Callable[[], bool] = lambda: True):
        self._worker = LatestWorker()
        self._wanted: dict[str, int] = {}        # kind -> ticket of the request whose answer counts
        self._primaries_asked: tuple | None = None
        self.dropped = 0                         # stale answers thrown away
        self._closed = threading.Event()
        # The first click would otherwise wait for the ray-tree kernel to load (on a new
        # machine: compile); the worker loads it before any tree, once ``warm_up_after()``.
        self._worker.submit("warm-up", lambda: self._load_ray_tree_kernel(warm_up_after))

    def _load_ray_tree_kernel(self, after: Callable[[], bool]) -> None:
        """Load (on a new machine: compile) the ray-tree kernel once ``after()`` holds, or a
        tree or rays are asked for (they need it now). numba compiles one function at a
        time, and the viewer's first image waits for the image kernel: compiled first, the
        ray-tree kernel held the first image back ~10 s (40 s instead of 29 on the 2-core
        machine, from an empty cache)."""
        deadline = time.monotonic() + WARM_UP_WAIT
        while not after() and not self._wanted and time.monotonic() < deadline:
            if self._closed.wait(0.05):
                return
        trace_pixel(parse_scene({"image": {"width": 2, "height": 2}}, "warm-up"), 0, 0)

    def ask_tree(self, scene: Scene, pixel: tuple[int, int], extent: float) -> None:
        self._wanted["tree"] = self._worker.submit("tree", lambda: trace_tree(scene, pixel, extent))

    def ask_primaries(self, scene: Scene, pixel: tuple[int, int], mode: str, extent: float, key: tuple) -> None:
        if "primaries" in self._wanted and self._primaries_asked == (scene, key):
            return                                   # the same rays are on their way
        self._primaries_asked = (scene, key)
        self._wanted["primaries"] = self._worker.submit(
            "primaries", lambda: primary_rays(scene, pixel, mode, extent))

    def forget(self, kind: str) -> None:
        """No answer of ``kind`` is wanted any more (one on its way is dropped)."""
        self._wanted.pop(kind, None)
        self._worker.withdraw(kind)

    @property
    def pending(self) -> bool:
        """An answer is wanted that has not been taken yet."""
        return bool(self._wanted)

    def take(self) -> list[Result]:
        """The wanted answers that have arrived; stale ones are dropped (and counted)."""
        fresh = []
        for result in self._worker.take_results():
            if result.kind == "warm-up":
                continue
            if self._wanted.get(result.kind) != result.ticket:
                self.dropped += 1                    # a newer request superseded it
                continue
            del self._wanted[result.kind]
            fresh.append(result)
        return fresh

    def wait_idle(self, timeout: float | None = None) -> bool:
        return self._worker.wait_idle(timeout)

    def close(self) -> None:
        self._closed.set()
        self._worker.close()
