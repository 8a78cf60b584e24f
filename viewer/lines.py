"""Line segments as data: what the 3D pane draws, built and tested without GL.

A :class:`LineSet` is plain arrays, so the overlay (axes, the view window, the
eye, ray trees) can be compared numerically in tests and uploaded to one GL
buffer in the viewer: many segments, one draw call.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

# Dash patterns (the fragment shader's pattern numbers): meaning never rests on colour alone.
SOLID, DASHED, DOTTED, DASH_DOT = range(4)


@dataclass
class LineSet:
    starts: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))   # (N, 3) world
    ends: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))     # (N, 3) world
    colors: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))   # (N, 4) RGBA in [0, 1]
    dash: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int32))  # (N,) pattern
    width: np.ndarray = field(default_factory=lambda: np.zeros(0))          # (N,) pixels
    kinds: list[str] = field(default_factory=list)                         # (N,) what each segment is
    tags: list = field(default_factory=list)                               # (N,) e.g. the ray's index in its tree

    def __len__(self) -> int:
        return len(self.starts)

    @staticmethod
    def of(starts, ends, color, kind: str, dash: int = SOLID, width: float = 1.5, tag=None) -> LineSet:
        starts = np.asarray(starts, dtype=np.float64).reshape(-1, 3)
        ends = np.asarray(ends, dtype=np.float64).reshape(-1, 3)
        n = len(starts)
        colors = np.broadcast_to(np.asarray(color, dtype=np.float64).reshape(-1, 4), (n, 4)).copy()
        return LineSet(starts, ends, colors, np.full(n, dash, np.int32), np.full(n, float(width)),
                       [kind] * n, [tag] * n)

    @staticmethod
    def join(parts) -> LineSet:
        parts = [p for p in parts if len(p)]
        if not parts:
            return LineSet()
        return LineSet(
            np.concatenate([p.starts for p in parts]), np.concatenate([p.ends for p in parts]),
            np.concatenate([p.colors for p in parts]), np.concatenate([p.dash for p in parts]),
            np.concatenate([p.width for p in parts]),
            [k for p in parts for k in p.kinds], [t for p in parts for t in p.tags])

    def scaled(self, factor: float) -> LineSet:
        """The same segments, ``factor`` times as wide (projector mode)."""
        if factor == 1.0:
            return self
        return LineSet(self.starts, self.ends, self.colors, self.dash, self.width * factor, self.kinds, self.tags)

    def select(self, mask) -> LineSet:
        mask = np.asarray(mask, bool)
        idx = np.flatnonzero(mask)
        return LineSet(self.starts[mask], self.ends[mask], self.colors[mask], self.dash[mask],
                       self.width[mask], [self.kinds[i] for i in idx], [self.tags[i] for i in idx])
