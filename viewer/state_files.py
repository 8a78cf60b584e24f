"""The :class:`viewer.state.ViewerState`'s files: the scene file, sessions, pictures.

Each has a script's way, done at once (``open_path``, ``save_session`` ...), and the
frame's, done on the file worker (:mod:`viewer.files`) and applied by a later ``poll``
(``ask_open``, ``ask_save_session`` ...): reading a large scene or writing a PNG never
holds a frame. Whatever a file holds, opening it is either taken or refused with a
message naming the file and the key; it never raises.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from viewer import session
from viewer.files import Opened, Refused, Saved, try_read_path, write_png, write_traced_image
from viewer.options import KINDS
from viewer.session import Session

SESSION_FILE = Path("raytree-session.json")
STATUS_SECONDS = 6.0                         # the menu bar's "saved ..." goes after this long


class FileMethods:
    """Mixed into ViewerState: it uses the state's ``scene``, ``_take``, ``_files``, ``_watch``."""

    @property
    def status(self) -> str:
        """What the last file operation did, for STATUS_SECONDS (then it goes)."""
        text, since = self._status
        return text if time.monotonic() - since < STATUS_SECONDS else ""

    @status.setter
    def status(self, text: str) -> None:
        self._status = (text, time.monotonic())

    def reload_if_changed(self) -> None:
        """Reload the scene file now if it changed on disk (a broken file keeps the scene and says why)."""
        if self._watch.changed():
            self.open_scene(self._watch.path)

    def open_path(self, path) -> bool:
        """Open a scene file (.toml) or a session (.json) now; False (and why, in
        ``message``) if it was refused: the state on show stays."""
        return self._apply_opened(try_read_path(path, self.scene))

    def open_scene(self, path) -> bool:
        """Open a scene file: it becomes what "Reset all" returns to."""
        return self.open_path(path)

    def open_session(self, path=SESSION_FILE) -> bool:
        """Open a session: its scene (one undo step), pixel, view, what is shown, the theme."""
        return self.open_path(path)

    def ask_open(self, path) -> None:
        """The frame's open: read on the file worker; a later :meth:`poll` shows it."""
        path, current = Path(path).expanduser(), self.scene
        self.status = f"opening {path}..."
        self._files.open(lambda: try_read_path(path, current))

    def reload(self) -> None:
        if self.scene.source is not None:
            self.ask_open(self.scene.source)

    def _apply_file(self, result) -> None:
        if result.error is not None:                 # a save that failed (a full disk, no such folder)
            self.message, self.status = f"not saved: {result.error}", ""
        elif isinstance(result.value, Saved):
            self.status = f"saved {result.value.path.resolve()}"
        else:
            self._apply_opened(result.value)

    def _apply_opened(self, opened: Opened | Refused) -> bool:
        path = opened.path
        if isinstance(opened, Refused):
            self.message, self.status = str(opened.error), ""
            if path.suffix.lower() != ".json" and path.is_file():
                self._watch.watch(path)              # a broken scene file: saving it fixed loads it
            return False
        if opened.scene is not None:
            self.initial_scene = opened.scene
            self._take(opened.scene, remember=True, refit=True)
            self._watch.watch(path)                  # from this version of the file on
        else:
            self._apply_session(opened.session)
        note = "; ".join(opened.session.notes) if opened.session is not None else ""
        self.message, self.status = "", f"opened {path}" + (f" ({note})" if note else "")
        return True

    def _apply_session(self, s: Session) -> None:
        if s.scene is not self.scene:
            self._take(s.scene, remember=True, refit=True)
        else:
            self.reset_view()
        self.select_pixel(s.pixel)
        view = s.view
        if "yaw" in view and "pitch" in view:      # sessions before "target" saved the angles only
            self.orbit.yaw, self.orbit.pitch = view["yaw"], view["pitch"]
        if "target" in view:
            self.orbit.target, self.orbit.distance = np.array(view["target"], np.float64), view["distance"]
        self._keep_view()
        for kind in KINDS:
            self.set_visible(kind, kind in s.visible)
        self.set_min_weight(s.min_weight)
        self.set_line_mode(s.line_mode)
        self.set_theme(s.theme)
        self.font_scale = s.text_size
        self.panes.load(s.arrangement, s.hidden)

    def _session_fields(self) -> dict:
        view = {"yaw": self.orbit.yaw, "pitch": self.orbit.pitch,
                "target": [float(x) for x in self.orbit.target], "distance": self.orbit.distance}
        return {"scene": self.scene, "pixel": self.pixel, "view": view, "visible": tuple(self.visible),
                "min_weight": self.min_weight, "line_mode": self.line_mode, "theme": self.theme,
                "text_size": self.font_scale, "arrangement": self.panes.arrangement, "hidden": self.panes.hidden}

    def save_session(self, path=SESSION_FILE) -> Path:
        """Save the session now (viewer.session): the scene as edited, the pixel, the view,
        what is shown, the theme and text size."""
        path = session.save_session(path, **self._session_fields())
        self.status = f"saved {path.resolve()}"
        return path

    def ask_save_session(self, path=SESSION_FILE) -> None:
        """The frame's save (Ctrl+S): written on the file worker."""
        fields = self._session_fields()
        self._files.save(path, lambda: Saved(session.save_session(path, **fields)))

    def save_image(self, path) -> None:
        """The image as traced so far, as PNG, now."""
        self.status = f"saved {write_traced_image(path, self.progressive.image, self.scene.render.gamma).path}"

    def ask_save_image(self, path) -> None:
        image, gamma = self.progressive.image, self.scene.render.gamma    # the image is never changed once handed out
        self._files.save(path, lambda: write_traced_image(path, image, gamma))

    def ask_frame_shot(self, path) -> None:
        """Ask for the next frame drawn with no menu open, as PNG: the window loop reads its
        framebuffer and hands it to :meth:`save_frame`."""
        self.frame_shot = Path(path)

    def save_frame(self, rgb: np.ndarray) -> None:
        """Write the frame asked for (an (H, W, 3) uint8 array read by the window loop)."""
        path, self.frame_shot = self.frame_shot, None
        if path is not None:
            self._files.save(path, lambda: write_png(path, rgb))
