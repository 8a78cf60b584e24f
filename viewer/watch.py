"""Watching the scene file: the viewer reloads it when it changes on disk."""

from __future__ import annotations

import time
from pathlib import Path

#: How often (seconds) :meth:`FileWatch.due` lets the frame look at the file.
EVERY_SECONDS = 0.5


class FileWatch:
    def __init__(self, path: Path | None = None):
        self.watch(path)

    def watch(self, path: Path | None) -> None:
        """Watch ``path`` from its modification time now (None, or a missing file: nothing)."""
        self._checked = time.monotonic()
        self.path = Path(path) if path is not None and Path(path).exists() else None
        self._mtime = self.path.stat().st_mtime if self.path else None

    def due(self) -> bool:
        return time.monotonic() - self._checked >= EVERY_SECONDS

    def changed(self) -> bool:
        """Whether the file changed since :meth:`watch` (a file gone missing has not)."""
        self._checked = time.monotonic()
        if self.path is None:
            return False
        try:
            return self.path.stat().st_mtime != self._mtime
        except OSError:
            return False
