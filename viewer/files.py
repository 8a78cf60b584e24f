"""The viewer's file work, off the frame: opening a scene or a session, saving a session,
the image or a frame as PNG.

Reading a large scene or writing a PNG can take longer than a frame, so the frame only
asks (:meth:`viewer.state.ViewerState.ask_open`, ``ask_save_session`` ...) and a later
poll applies what finished, as for the ray trees (:mod:`viewer.requests`). The jobs run
one at a time on one thread: a save is never dropped, and a newer "open" replaces an
older one not yet started (the answer to one already running is dropped when taken).

The reading functions here are plain functions of their arguments, safe on any thread.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tracer import Scene, load_scene
from tracer.output import write_image
from viewer.session import Session, load_session
from viewer.worker import LatestWorker, Result


@dataclass(frozen=True)
class Opened:
    """What :func:`read_path` read: a ``scene`` or a ``session``, from ``path``."""

    path: Path
    scene: Scene | None = None
    session: Session | None = None


@dataclass(frozen=True)
class Refused:
    """A file that could not be opened, and why (the message names the file)."""

    path: Path
    error: BaseException


@dataclass(frozen=True)
class Saved:
    """A file written: the status line says where."""

    path: Path


def read_path(path, current: Scene | None = None) -> Opened:
    """A scene file (.toml) or a session (.json; ``current`` is its default scene).
    Raises SceneError (a session: SessionError, one of them) with the file in its message."""
    path = Path(path).expanduser()
    if path.suffix.lower() == ".json":
        return Opened(path, session=load_session(path, current))
    return Opened(path, scene=load_scene(path))


def try_read_path(path, current: Scene | None = None) -> Opened | Refused:
    """:func:`read_path`, a refusal returned rather than raised: whatever a file holds,
    opening it never closes the window."""
    try:
        return read_path(path, current)
    except ValueError as error:                  # SceneError, SessionError; a path with a NUL in it
        return Refused(Path(path), error)
    except Exception as error:  # noqa: BLE001 -- anything else a file provokes is still its refusal
        return Refused(Path(path), RuntimeError(f"{path}: cannot open it: {type(error).__name__}: {error}"))


def write_png(path, rgb: np.ndarray) -> Saved:
    """An (H, W, 3) uint8 frame as PNG."""
    from PIL import Image  # noqa: PLC0415 -- only the frame's PNG needs it

    Image.fromarray(rgb).save(path)
    return Saved(Path(path))


def write_traced_image(path, image: np.ndarray, gamma) -> Saved:
    """The traced image (linear, float) as PNG, as ``raytree render`` writes it."""
    write_image(path, image, gamma)
    return Saved(Path(path))


class FileJobs:
    """The file jobs asked for and not yet applied."""

    def __init__(self):
        self._worker = LatestWorker("raytree-files")
        self._open_ticket: int | None = None     # the newest open: only its answer counts
        self._outstanding: set[int] = set()

    def open(self, job) -> None:
        self._open_ticket = self._submit("open", job)

    def save(self, path, job) -> None:
        self._submit(f"save {Path(path)}", job)      # a newer save of the same file replaces a waiting one

    def _submit(self, kind: str, job) -> int:
        ticket = self._worker.submit(kind, job)
        self._outstanding.add(ticket)
        return ticket

    @property
    def pending(self) -> bool:
        """A job asked for has not been taken yet (a replaced one does not count)."""
        return bool(self._outstanding) or self._open_ticket is not None

    @property
    def opening(self) -> bool:
        return self._open_ticket is not None

    def take(self) -> list[Result]:
        """The finished jobs, oldest first; an open superseded by a newer one is dropped."""
        fresh = []
        for result in self._worker.take_results():
            self._outstanding.discard(result.ticket)
            if result.kind == "open":
                if result.ticket != self._open_ticket:
                    continue
                self._open_ticket = None
            fresh.append(result)
        if not self._worker.busy:
            self._outstanding.clear()            # replaced before they ran: no answer will come
        return fresh

    def wait_idle(self, timeout: float | None = None) -> bool:
        return self._worker.wait_idle(timeout)

    def close(self) -> None:
        self._worker.close()
