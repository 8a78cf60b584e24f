"""Undo and redo of scene edits: two stacks of frozen scenes, the undo stack capped.

Edits of one *gesture* (one slider being dragged) that come less than ``merge_seconds``
apart are one undo step: undo returns to the scene before the drag began.
"""

from __future__ import annotations

import time

#: Edits of one gesture closer than this (a dragged slider) are one undo step.
MERGE_SECONDS = 0.4
#: Undo steps kept; the oldest go first.
UNDO_LIMIT = 200


class History:
    def __init__(self, limit: int = UNDO_LIMIT, merge_seconds: float = MERGE_SECONDS, clock=time.monotonic):
        self.limit, self.merge_seconds, self.clock = limit, merge_seconds, clock
        self.undo_stack: list = []
        self.redo_stack: list = []
        self._gesture: tuple[str | None, float] = (None, -1e9)    # the last edit's gesture and time

    def remember(self, previous, gesture: str | None = None) -> None:
        """``previous`` is being replaced by an edit: make it an undo step, unless the edit
        continues the same gesture (same name, within ``merge_seconds``) as the last one."""
        now = self.clock()
        last, when = self._gesture
        self._gesture = (gesture, now)
        if gesture is not None and gesture == last and now - when < self.merge_seconds and self.undo_stack:
            return
        self.undo_stack = self.undo_stack[-(self.limit - 1):] + [previous]
        self.redo_stack.clear()

    def undo(self, current):
        """The scene to go back to (``current`` goes on the redo stack), or None."""
        if not self.undo_stack:
            return None
        self.redo_stack.append(current)
        self._gesture = (None, -1e9)
        return self.undo_stack.pop()

    def redo(self, current):
        if not self.redo_stack:
            return None
        self.undo_stack.append(current)
        self._gesture = (None, -1e9)
        return self.redo_stack.pop()
