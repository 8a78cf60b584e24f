"""Comparing a snapshot with its goldens in tests/snapshots/ (docs/snapshots.md).

Tier 1, the numbers a frame shows (``viewer.snapshot.record``), on every machine: every
float within ``ATOL + RTOL·|golden|``, the 8-bit image within ±``U8``, the rest (texts,
kinds, tags, counts, shapes) exactly. Tier 2, the pixels, only on Mesa llvmpipe: every
channel of every pixel within ±``PIXEL``. Each comparison returns its reasons, empty when
it passes; a failed picture is written beside its golden with a diff (:func:`write_failure`).
"""

from __future__ import annotations

import collections
import dataclasses
import functools
import os
from pathlib import Path

import numpy as np

GOLDEN = Path(__file__).resolve().parent / "snapshots"
FAILED = GOLDEN / "failed"
RTOL = ATOL = 1e-9
U8 = 1
PIXEL = 1
PANES = ("scene", "image", "controls", "inspector", "diagram", "lesson")   # the rows of data["layout"]


# ---- which tier this machine can check ----------------------------------------------------

@dataclasses.dataclass
class Backend:
    renderer: str | None             # GL_RENDERER of an EGL context, or None
    why: str = ""                    # ... why there is none

    @property
    def tier(self) -> str | None:
        """"pixels" (tier 2, Mesa llvmpipe), "smoke" (tier 3, any other driver) or None (no
        EGL: tier 1 only). RAYTREE_SNAPSHOT_TIER=smoke forces tier 3 (to try it on llvmpipe),
        RAYTREE_SNAPSHOT_TIER=numbers tier 1 alone, drawing nothing (as with no EGL)."""
        if self.renderer is None:
            return None
        if os.environ.get("RAYTREE_SNAPSHOT_TIER") == "smoke" or "llvmpipe" not in self.renderer:
            return "smoke"
        return "pixels"


@functools.cache
def backend() -> Backend:
    """The EGL context this machine gives, asked once."""
    if os.environ.get("RAYTREE_SNAPSHOT_TIER") == "numbers":
        return Backend(None, "RAYTREE_SNAPSHOT_TIER=numbers")
    try:
        from viewer.gl.context import Offscreen

        with Offscreen((64, 64)) as target:
            return Backend(target.ctx.info["GL_RENDERER"])
    except Exception as exc:  # noqa: BLE001 -- no EGL, no libEGL: tier 1 only
        return Backend(None, f"no EGL context: {exc}")


# ---- tier 1: the numbers -----------------------------------------------------------------

def compare_data(actual: dict, golden: dict) -> list[str]:
    """Why ``actual`` is not ``golden`` (see the module docstring), one reason per array."""
    reasons = []
    for key in sorted(set(actual) | set(golden)):
        if key not in golden:
            reasons.append(f"{key}: new (the golden has no {key})")
        elif key not in actual:
            reasons.append(f"{key}: missing (the golden has {np.shape(golden[key])})")
        else:
            reason = _compare(key, np.asarray(actual[key]), np.asarray(golden[key]))
            if reason:
                reasons.append(f"{key}: {reason}")
    return reasons


def _compare(key: str, a: np.ndarray, g: np.ndarray) -> str:
    if a.shape != g.shape:
        more = ""
        if a.dtype.kind == g.dtype.kind == "U" and a.ndim == 1:      # which kinds of segment or text
            diff = collections.Counter(a.tolist())
            diff.subtract(g.tolist())
            more = "; " + ", ".join(f"{n:+d} {k!r}" for k, n in sorted(diff.items()) if n)
        return f"shape {a.shape}, golden {g.shape}{more}"
    if a.dtype.kind == "f" or g.dtype.kind == "f":
        a, g = a.astype(np.float64), g.astype(np.float64)
        error = np.abs(a - g)
        bad = ~(error <= ATOL + RTOL * np.abs(g)) & ~(np.isnan(a) & np.isnan(g))
        if bad.any():
            where = np.unravel_index(np.nanargmax(np.where(bad, error, -1)), a.shape)
            return (f"{bad.sum()} of {bad.size} values differ, largest |Δ| {np.nanmax(error[bad]):.3g} at "
                    f"{tuple(int(k) for k in where)} ({a[where]:.9g}, golden {g[where]:.9g})")
        return ""
    if a.dtype == np.uint8:
        error = np.abs(a.astype(np.int16) - g.astype(np.int16))
        if error.max(initial=0) > U8:
            bad = error.max(axis=-1) > U8 if a.ndim == 3 else error > U8
            rows, cols = np.nonzero(bad) if bad.ndim == 2 else (np.nonzero(bad)[0], [0])
            return (f"{int(bad.sum())} values beyond ±{U8}, largest {int(error.max())}, rows {rows.min()}..{rows.max()}, "
                    f"columns {min(cols)}..{max(cols)}")
        return ""
    bad = a != g
    if bad.any():
        where = tuple(int(k) for k in np.argwhere(bad)[0])
        return f"{int(bad.sum())} of {bad.size} differ, first at {where}: {a[where]!r}, golden {g[where]!r}"
    return ""


def load_data(path: Path) -> dict:
    with np.load(path, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def save_data(path: Path, data: dict) -> bool:
    """Write ``data`` unless the golden there already matches it within the tolerances (a
    golden that still passes keeps its bytes). Returns whether it wrote."""
    if path.exists() and not compare_data(data, load_data(path)):
        return False
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, **data)
    return True


# ---- tier 2: the pixels ------------------------------------------------------------------

@dataclasses.dataclass
class PixelDiff:
    count: int                       # pixels with a channel beyond ±PIXEL
    largest: int                     # the largest channel difference
    box: tuple | None                # (x0, y0, x1, y1) of those pixels, frame pixels
    panes: dict                      # pane -> how many of them lie in it
    shape: tuple = ()

    def __bool__(self) -> bool:
        return self.count > 0 or bool(self.shape)

    def reason(self) -> str:
        if self.shape:
            return f"frame {self.shape[1]}x{self.shape[0]}, golden {self.shape[3]}x{self.shape[2]}"
        where = ", ".join(f"{n} in the {pane}" for pane, n in self.panes.items() if n)
        return (f"{self.count} pixels beyond ±{PIXEL} (largest {self.largest}), in x {self.box[0]}..{self.box[2]}, "
                f"y {self.box[1]}..{self.box[3]}: {where or 'outside every pane'}")


def compare_pixels(actual: np.ndarray, golden: np.ndarray, layout=None, scale: float = 1.0,
                   tolerance: int = PIXEL) -> PixelDiff:
    """Pixels of ``actual`` beyond ±tolerance of ``golden``; ``layout`` (data["layout"], in
    points, ``scale`` pixels each) says in which pane they lie."""
    if actual.shape != golden.shape:
        return PixelDiff(0, 0, None, {}, actual.shape[:2] + golden.shape[:2])
    error = np.abs(actual.astype(np.int16) - golden.astype(np.int16)).max(axis=2)
    bad = error > tolerance
    if not bad.any():
        return PixelDiff(0, int(error.max(initial=0)), None, {})
    ys, xs = np.nonzero(bad)
    panes = {}
    for name, (x, y, w, h) in zip(PANES, np.asarray(layout if layout is not None else [], float) * scale):
        panes[name] = int(bad[int(y):int(y + h), int(x):int(x + w)].sum())
    return PixelDiff(int(bad.sum()), int(error.max()), (int(xs.min()), int(ys.min()), int(xs.max()), int(ys.max())), panes)


def read_png(path: Path) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(path).convert("RGB"))


def save_png(path: Path, rgb: np.ndarray) -> bool:
    """Write ``rgb`` unless the golden there has exactly these pixels. Returns whether it wrote."""
    from PIL import Image

    if path.exists() and np.array_equal(read_png(path), rgb):
        return False
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(rgb).save(path, optimize=True)
    return True


def diff_image(actual: np.ndarray, golden: np.ndarray, tolerance: int = PIXEL) -> np.ndarray:
    """The golden dimmed to grey, with every pixel beyond ±tolerance in magenta."""
    grey = (golden.astype(np.float64).mean(axis=2, keepdims=True) * 0.35).astype(np.uint8).repeat(3, axis=2)
    bad = np.abs(actual.astype(np.int16) - golden.astype(np.int16)).max(axis=2) > tolerance
    grey[bad] = (255, 0, 255)
    return grey


def write_failure(name: str, actual: np.ndarray, golden: np.ndarray | None, folder: Path = FAILED) -> list[Path]:
    """``NAME.actual.png``, ``NAME.golden.png``, ``NAME.diff.png`` and ``NAME.side-by-side.png``
    (golden | actual | diff) under ``folder``; the paths written."""
    from PIL import Image

    folder.mkdir(parents=True, exist_ok=True)
    paths = {"actual": folder / f"{name}.actual.png"}
    Image.fromarray(actual).save(paths["actual"])
    if golden is not None and golden.shape == actual.shape:
        diff = diff_image(actual, golden)
        paths["golden"], paths["diff"] = folder / f"{name}.golden.png", folder / f"{name}.diff.png"
        paths["side-by-side"] = folder / f"{name}.side-by-side.png"
        Image.fromarray(golden).save(paths["golden"])
        Image.fromarray(diff).save(paths["diff"])
        gap = np.full((actual.shape[0], 8, 3), 255, np.uint8)
        Image.fromarray(np.hstack([golden, gap, actual, gap, diff])).save(paths["side-by-side"])
    elif golden is not None:
        paths["golden"] = folder / f"{name}.golden.png"
        Image.fromarray(golden).save(paths["golden"])
    return list(paths.values())


# ---- tier 3: a smoke render on any other driver -------------------------------------------

def smoke(rgb: np.ndarray, size: tuple[int, int], without_tree: np.ndarray | None = None, rect=None) -> list[str]:
    """A frame of the right size that is not blank; with ``without_tree`` (the same frame
    with no pixel selected), the tree's pixels differ from it inside ``rect`` (pixels)."""
    reasons = []
    if rgb.shape != (size[1], size[0], 3):
        reasons.append(f"frame {rgb.shape[1]}x{rgb.shape[0]}, asked for {size[0]}x{size[1]}")
    if rgb.astype(np.float64).std() < 8 or len(np.unique(rgb.reshape(-1, 3)[::97], axis=0)) < 16:
        reasons.append(f"the frame is blank (std {rgb.std():.1f})")
    if without_tree is not None:
        x, y, w, h = (int(v) for v in rect)
        changed = (np.abs(rgb[y:y + h, x:x + w].astype(np.int16) - without_tree[y:y + h, x:x + w]).max(axis=2) > 24).sum()
        if changed < 100:
            reasons.append(f"only {changed} pixels of the scene pane change when the ray tree is drawn")
    return reasons
