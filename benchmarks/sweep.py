"""Speed against error: each render setting timed, its rays counted and its image compared
with a converged reference (many samples, deep recursion, no threshold).

A scene is packed once (a mesh's hierarchy built once); a setting changes only the
settings rows of the packed arrays, and the image is traced by the same kernel call as
``tracer.render`` (one band, every pixel), so it is that function's image to the bit.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass

import numpy as np

from benchmarks.errors import STEP, error_map, image_error, truncation_bound
from benchmarks.machine import Timing
from tracer import tracing
from tracer.pack import pack


@dataclass(frozen=True)
class Setting:
    """What a teacher can turn: samples per pixel (k×k grid, centred or jittered), max_depth,
    min_contribution (slides 24, 30–31); and the kernel's precision (float64, the model's,
    or the float32 build of tracer.float32)."""

    spp: int = 1
    sampler: str = "grid"
    max_depth: int = 5
    min_contribution: float = 0.0
    seed: int = 0
    precision: str = "float64"

    @property
    def label(self) -> str:
        samples = "1 spp" if self.spp == 1 else f"{self.spp} spp {self.sampler}"
        threshold = f", c {self.min_contribution:g}" if self.min_contribution else ""
        single = f", {self.precision}" if self.precision != "float64" else ""
        return f"{samples}, depth {self.max_depth}{threshold}{single}"

    def changes(self) -> dict:
        return {"samples_per_pixel": self.spp, "sampler": self.sampler if self.spp > 1 else "grid",
                "max_depth": self.max_depth, "min_contribution": self.min_contribution, "seed": self.seed}


class SceneTracer:
    """One scene at one image size, packed once (per precision): ``render(setting)`` →
    (image, rays, seconds)."""

    def __init__(self, scene, width: int, height: int):
        self.scene = scene.with_settings(width=width, height=height)
        self.pixels, self.rows = tracing.tiled_pixels(width, height)   # as tracer.render traces them
        self._geometry, self._pack_seconds = {}, {}
        self.geometry("float64")
        self.pack_seconds = self._pack_seconds["float64"]    # the mesh's hierarchy built included

    def geometry(self, precision: str):
        """The scene packed for ``precision``, once (timed); its kernel compiled (or loaded) off the clock."""
        if precision not in self._geometry:
            start = time.perf_counter()
            self._geometry[precision] = pack(self.scene, precision=precision)
            self._pack_seconds[precision] = time.perf_counter() - start
            tracing.render_pixels(self._geometry[precision], self.pixels[:0], 0, 0)
        return self._geometry[precision]

    def scene_for(self, setting: Setting):
        return self.scene.with_settings(**setting.changes())

    def packed_for(self, setting: Setting):
        settings_only = pack(dataclasses.replace(self.scene_for(setting), objects=()), precision=setting.precision)
        return self.geometry(setting.precision)._replace(fp=settings_only.fp, ip=settings_only.ip)

    def render(self, setting: Setting) -> tuple[np.ndarray, int, float]:
        packed = self.packed_for(setting)
        start = time.perf_counter()
        sums, counts = tracing.render_pixels(packed, self.pixels, 0, setting.spp, self.rows)
        seconds = time.perf_counter() - start
        h, w = self.scene.image.height, self.scene.image.width
        return sums.reshape(h, w, 3) / setting.spp, int(counts.sum()), seconds


def sweep_settings(base_depth: int, spps=(1, 4, 16, 64), depths=range(11),
                   thresholds=(0.0, 1e-3, 1e-2, 1e-1), cross=True, single=True) -> list[tuple[str, Setting]]:
    """(group, setting) pairs: samples at the scene's own depth, depth at 1 sample, the
    threshold at the deepest depth (where it has rays to cut), and a small cross of the three;
    with ``single``, :func:`single_settings` traced by the float32 kernel as well."""
    out = []
    for spp in spps:
        for sampler in (("grid",) if spp == 1 else ("grid", "jitter")):
            out.append(("samples", Setting(spp=spp, sampler=sampler, max_depth=base_depth)))
    out += [("depth", Setting(max_depth=d)) for d in depths]
    out += [("threshold", Setting(max_depth=max(depths), min_contribution=c)) for c in thresholds]
    if cross:
        for spp in [s for s in spps if 1 < s <= 16]:
            for d in sorted({1, 2, 3, base_depth}):
                for c in (0.0, 1e-2):
                    out.append(("cross", Setting(spp=spp, max_depth=d, min_contribution=c)))
    if single:
        out += [("precision", dataclasses.replace(s, precision="float32"))
                for s in single_settings(base_depth, spps, depths, thresholds)]
    seen, unique = set(), []
    for group, s in out:
        if s not in seen:
            seen.add(s)
            unique.append((group, s))
    return unique


def single_settings(base_depth: int, spps, depths, thresholds) -> list[Setting]:
    """The float64 settings also traced in float32: one sample, the most grid samples, and
    the deepest tree with the largest threshold but one (the viewer's kind of setting)."""
    cut = sorted(thresholds)[-2] if len(thresholds) > 1 else thresholds[0]
    return [Setting(max_depth=base_depth), Setting(spp=max(spps), max_depth=base_depth),
            Setting(max_depth=max(depths), min_contribution=cut)]


def reference_depth(tracer: SceneTracer, start: int = 16, tolerance: float = STEP / 4, cap: int = 256):
    """The depth past which the image no longer changes: the first D in start, 2·start, …
    whose 1-sample image is within ``tolerance`` of the one at 2D (largest linear
    difference), or whose :func:`truncation_bound` is below it; ``cap`` at most.
    Returns (D, the difference measured between D and 2D or None if the bound sufficed,
    the bound at D)."""
    depth = start
    while True:
        bound = truncation_bound(tracer.scene_for(Setting(max_depth=depth)))
        if bound <= tolerance:
            return depth, None, bound
        shallow = tracer.render(Setting(max_depth=depth))[0]
        deep = tracer.render(Setting(max_depth=2 * depth))[0]
        change = float(np.abs(deep - shallow).max())
        if change <= tolerance or 2 * depth > cap:
            return depth, change, bound
        depth *= 2


@dataclass
class Reference:
    image: np.ndarray
    setting: Setting
    rays: int
    seconds: float
    depth_change: float | None   # largest change from max_depth to twice it, at 1 sample (None: not needed)
    bound: float             # truncation_bound at its max_depth
    self_check: dict         # error of the same reference with a quarter of the samples


def reference(tracer: SceneTracer, spp: int) -> Reference:
    """Many jittered samples (a seed none of the swept settings uses), the converged depth,
    no threshold; and how far a quarter of its samples is from it (its own noise, at most)."""
    depth, change, bound = reference_depth(tracer)
    setting = Setting(spp=spp, sampler="jitter", max_depth=depth, seed=1)
    image, rays, seconds = tracer.render(setting)
    quarter = tracer.render(dataclasses.replace(setting, spp=max(1, spp // 4)))[0]
    gamma = tracer.scene.render.gamma
    return Reference(image, setting, rays, seconds, change, bound, image_error(quarter, image, gamma))


#: A setting that traces faster than this is repeated more often (up to MAX_REPEATS),
#: so that its median rests on this much tracing: short runs scatter most.
MIN_SECONDS = 0.1
MAX_REPEATS = 15


def run_sweep(tracer: SceneTracer, settings: list[tuple[str, Setting]], ref: Reference, repeats: int,
              maps: tuple[Setting, ...] = ()) -> tuple[list[dict], dict]:
    """Each setting traced ``repeats`` times or more, in rounds over all settings (a burst
    of other work hits all alike); the first round also counts rays and measures the error.
    Returns (rows, error maps by label)."""
    gamma = tracer.scene.render.gamma
    timings = [Timing() for _ in settings]
    rows, error_maps = [], {}
    for group, setting in settings:
        image, rays, seconds = tracer.render(setting)
        rows.append({"group": group, "label": setting.label, **dataclasses.asdict(setting), "rays": rays,
                     **image_error(image, ref.image, gamma)})
        timings[len(rows) - 1].runs.append(seconds)
        if setting in maps:
            error_maps[setting.label] = error_map(image, ref.image, gamma)
    wanted = [min(MAX_REPEATS, max(repeats, math.ceil(MIN_SECONDS / max(t.runs[0], 1e-6)))) for t in timings]
    for round_ in range(1, max(wanted, default=0)):
        for k, (_, setting) in enumerate(settings):
            if round_ < wanted[k]:
                timings[k].runs.append(tracer.render(setting)[2])
    for row, timing in zip(rows, timings):
        row.update(seconds=timing.median, low=timing.low, high=timing.high, spread=timing.spread,
                   runs=timing.runs, mrays_per_s=row["rays"] / timing.median / 1e6 if timing.median else 0.0)
    return rows, error_maps
