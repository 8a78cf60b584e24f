"""Writing images (docs/model.md, output values).

``.npy`` keeps the linear float64 values as they are; ``.png`` clamps to [0, 1]
(NaN to 0), applies the scene's gamma if it has one, and stores round(255·x),
so a value never wraps around as a bare ``astype(uint8)`` would (hard case 23).

The path is checked before any tracing (:func:`check_output`), and the image is
written to a temporary file beside it and renamed over it, so a failed write
leaves an earlier file of that name as it was. The name is used as given:
``out.NPY`` is written as ``out.NPY`` (a .npy file), never ``out.NPY.npy``.
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from pathlib import Path

import numpy as np

from tracer.kernel.vec import jit

FORMATS = (".png", ".npy")


class OutputError(ValueError):
    """An output path that cannot be written (wrong suffix, missing folder)."""


def to_8bit(image: np.ndarray, gamma: float | None = None) -> np.ndarray:
    """Linear values → uint8: nan → 0, clamp to [0, 1], x^(1/γ) if γ, round(255·x) (to even
    at a half): numpy's ``rint(255 * clip(nan_to_num(x, nan=0, posinf=1, neginf=0), 0, 1) ** (1/γ))``
    in float64, a float32 image widened first.

    One compiled loop with no temporaries, which LLVM vectorises when there is no γ: the
    viewer converts each new image of a progressive render on its frame thread (640x480:
    12 ms in numpy, 0.3 ms here; with a γ the scalar power makes it 17 ms, against 27)."""
    image = np.asarray(image)
    if image.dtype not in (np.float32, np.float64):
        image = image.astype(np.float64)
    out = np.empty(image.shape, np.uint8)
    _to_8bit(np.ascontiguousarray(image).reshape(-1), 1.0 / gamma if gamma else 1.0, out.reshape(-1))
    return out


@jit
def _to_8bit(values, inverse_gamma, out):
    for k in range(values.shape[0]):
        x = np.float64(values[k])
        x = min(x, 1.0) if x > 0.0 else 0.0     # NaN and -inf to 0, +inf to 1
        if inverse_gamma != 1.0:
            x = x ** inverse_gamma
        out[k] = np.uint8(np.rint(255.0 * x))


def _name_max(folder: Path) -> int:
    try:
        return os.pathconf(folder, "PC_NAME_MAX")
    except (OSError, ValueError):
        return 255


def check_output(path: str | Path, formats: tuple[str, ...] = FORMATS) -> Path:
    """Refuse an output path that cannot be written, before any work is spent on it:
    a suffix not in ``formats``, a name too long, a missing folder, a folder or device in
    its place, a folder that takes no new file (read-only, /proc)."""
    path = Path(path)
    example = f"out{formats[0]}"
    with contextlib.suppress(OSError):
        if path.is_dir():
            raise OutputError(f"{path}: is a folder; name the file, e.g. {path / example}")
    if path.suffix.lower() not in formats:
        raise OutputError(f"{path}: output must end in {' or '.join(formats)}, got '{path.suffix or path.name}'")
    folder = path.parent
    try:
        if not folder.is_dir():
            raise OutputError(f"{path}: the folder {folder} does not exist")
        limit = _name_max(folder)
        if len(os.fsencode(path.name)) > limit:
            raise OutputError(f"{folder / (path.name[:40] + '...')}: the file name is {len(os.fsencode(path.name))} "
                              f"bytes long, longer than the {limit} this file system allows")
        if path.exists() or path.is_symlink():
            mode = path.stat().st_mode
            if stat.S_ISDIR(mode):
                raise OutputError(f"{path}: is a folder; name the file, e.g. {path / example}")
            if not stat.S_ISREG(mode):
                raise OutputError(f"{path}: is not a regular file: the image is written as a new file")
            if not os.access(path, os.W_OK):
                raise OutputError(f"{path}: the file exists and is read-only")
    except OSError as error:
        raise OutputError(f"{str(path)[:200]}: cannot be written: {error.strerror}") from None
    try:                                        # the one sure test: make a file there
        fd, probe = tempfile.mkstemp(dir=folder, prefix=".raytree-", suffix=".tmp")
        os.close(fd)
        os.unlink(probe)
    except OSError as error:
        raise OutputError(f"{path}: cannot create a file in {folder}: {error.strerror}") from None
    return path


def write_image(path: str | Path, image: np.ndarray, gamma: float | None = None) -> Path:
    path = check_output(path)
    try:
        fd, temporary = tempfile.mkstemp(dir=path.parent, prefix=".raytree-", suffix=".tmp")
    except OSError as error:
        raise OutputError(f"{path}: cannot be written: {error.strerror}") from None
    try:
        with os.fdopen(fd, "wb") as f:
            if path.suffix.lower() == ".npy":
                np.save(f, np.asarray(image, dtype=np.float64))
            else:
                from PIL import Image  # noqa: PLC0415 -- only when a PNG is written

                Image.fromarray(to_8bit(image, gamma), mode="RGB").save(f, format="PNG")
        os.chmod(temporary, _mode(path))
        os.replace(temporary, path)
    except BaseException as error:
        with contextlib.suppress(OSError):
            os.unlink(temporary)
        if isinstance(error, OSError):
            raise OutputError(f"{path}: cannot be written: {error.strerror or error}") from None
        raise
    return path


def _mode(path: Path) -> int:
    """An existing file's permissions, or those a new file gets (0o666 less the umask)."""
    try:
        return stat.S_IMODE(path.stat().st_mode)
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask
