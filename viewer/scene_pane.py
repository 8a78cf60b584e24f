"""What the 3D pane shows for a viewer state (and a lesson), as data: no GL, no drawing.

The :class:`viewer.app.Viewer` uploads and draws these; a snapshot records the very same
numbers (:mod:`viewer.snapshot`), so a test compares what is drawn without a GL context:

- :func:`frame_layer`: the lecture's frame (axes, u v n, window, grid, eye, frustum) with its
  labels, less what a lesson step hides;
- :func:`marker_layer`: the lights and the eye as points, with their labels;
- :func:`shown_labels`: the labels the pane writes (a lesson may hide them all);
- :func:`matrices`: the observer's view and projection for a pane of that shape.
"""

from __future__ import annotations

import numpy as np

from viewer.lines import LineSet
from viewer.overlay import Label, frame_lines, lights_and_eye


def frame_layer(state, lesson=None) -> tuple[LineSet, list[Label]]:
    """``viewer.overlay.frame_lines`` for the state's scene, radius and theme; a lesson's
    step removes the parts it hides."""
    frame, labels = frame_lines(state.scene, state.radius, state.theme)
    if lesson is not None:
        frame, labels = lesson.filter_frame(frame, labels)
    return frame, labels


def marker_layer(state) -> tuple[np.ndarray, np.ndarray, list[Label]]:
    """Positions (N, 3), colours (N, 4) and labels of the light and eye markers."""
    return lights_and_eye(state.scene, state.theme)


def shown_labels(labels: list[Label], lesson=None) -> list[Label]:
    """The frame's and the markers' labels as the pane writes them."""
    if lesson is not None and "labels" in lesson.hidden:
        return []
    return labels


def matrices(state, rect) -> tuple[np.ndarray, np.ndarray]:
    """The observer's view and projection for a pane ``rect`` = (x, y, w, h); near and far
    follow the scene's bounding radius, so nothing of the scene is clipped."""
    _, _, w, h = rect
    radius = state.radius
    return state.orbit.view_matrix(), state.orbit.projection_matrix(w / max(h, 1), 0.01 * radius, 50 * radius)
