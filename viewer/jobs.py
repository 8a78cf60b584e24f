"""What the viewer traces off the frame (on :class:`viewer.worker.LatestWorker`): the ray
tree of the selected pixel, and the primary rays of its row or column.

Both are plain functions of their arguments (the scene is frozen), so a result can be
traced on the worker thread and applied on the UI thread later, or dropped if stale.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from tracer import PixelTree, Ray, Scene, trace_pixel
from viewer.overlay import TreeSegments, numbered, tree_segments

#: At most this many primary rays are drawn for a row or a column (every k-th pixel).
MAX_PRIMARIES = 64


@dataclass(frozen=True)
class TracedTree:
    """A pixel's ray tree, its rays numbered in tree order, the scene it was traced in,
    and its segments for the 3D pane (sky rays ``segments.extent`` long)."""

    scene: Scene
    tree: PixelTree
    rays: list[Ray]
    segments: TreeSegments


@dataclass(frozen=True)
class Primaries:
    """Primary rays from the eye: segment k runs from ``starts[k]`` to ``ends[k]``, the
    first hit (or ``extent`` along the ray, where it leaves for the sky)."""

    scene: Scene
    key: tuple
    starts: np.ndarray
    ends: np.ndarray


def trace_tree(scene: Scene, pixel: tuple[int, int], extent: float) -> TracedTree:
    """The tree (at most ``tracer.tracing.MAX_RECORDED_RAYS`` rays recorded) and its
    segments: a deep glass tree has thousands, too many to build on a frame."""
    tree = trace_pixel(scene, *pixel)
    return TracedTree(scene, tree, numbered(tree), tree_segments(tree, scene, extent))


def primaries_key(pixel: tuple[int, int], mode: str) -> tuple:
    """Which row (column) the rays belong to: moving along the row keeps them."""
    return (mode, pixel[1] if mode == "row" else pixel[0])


def primary_rays(scene: Scene, pixel: tuple[int, int], mode: str, extent: float) -> Primaries:
    """The primary rays of the row (``mode`` "row") or column ("column") through ``pixel``,
    traced to their first hit only: depth 0, one sample, no lights (no shadow rays)."""
    W, H = scene.image.width, scene.image.height
    i, j = pixel
    pixels = [(k, j) for k in range(W)] if mode == "row" else [(i, k) for k in range(H)]
    step = max(1, len(pixels) // MAX_PRIMARIES)
    casting = dataclasses.replace(scene.with_settings(max_depth=0, samples_per_pixel=1), lights=())
    starts, ends = [], []
    for p in pixels[::step]:
        root = trace_pixel(casting, *p).samples[0]
        starts.append(root.origin)
        ends.append(root.hit.point if root.hit else np.add(root.origin, np.multiply(root.direction, extent)))
    return Primaries(scene, primaries_key(pixel, mode), np.array(starts, np.float64), np.array(ends, np.float64))
