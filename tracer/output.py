"""Writing images (docs/model.md, output values).

``.npy`` keeps the linear float64 values as they are; ``.png`` clamps to [0, 1]
(NaN to 0), applies the scene's gamma if it has one, and stores round(255·x),
so a value never wraps around as a bare ``astype(uint8)`` would (hard case 23).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

FORMATS = (".png", ".npy")


class OutputError(ValueError):
    """An output path that cannot be written (wrong suffix, missing folder)."""


def to_8bit(image: np.ndarray, gamma: float | None = None) -> np.ndarray:
    """Linear values → uint8: nan → 0, clamp to [0, 1], x^(1/γ) if γ, round(255·x)."""
    x = np.clip(np.nan_to_num(image, nan=0.0, posinf=1.0, neginf=0.0), 0.0, 1.0)
    if gamma:
        x = x ** (1.0 / gamma)
    return np.rint(255.0 * x).astype(np.uint8)


def check_output(path: str | Path) -> Path:
    """Refuse an output path that cannot be written, before any work is spent on it."""
    path = Path(path)
    if path.suffix.lower() not in FORMATS:
        raise OutputError(f"{path}: output must end in .png or .npy, got '{path.suffix or path.name}'")
    if not path.parent.is_dir():
        raise OutputError(f"{path}: the folder {path.parent} does not exist")
    return path


def write_image(path: str | Path, image: np.ndarray, gamma: float | None = None) -> Path:
    path = check_output(path)
    if path.suffix.lower() == ".npy":
        np.save(path, np.asarray(image, dtype=np.float64))
    else:
        from PIL import Image  # noqa: PLC0415 -- only when a PNG is written

        Image.fromarray(to_8bit(image, gamma), mode="RGB").save(path)
    return path
