"""Key events coalesced per frame, so that a burst of presses never queues up.

ImGui applies at most one change of a key per frame (its "trickle" input queue), so 135
fast presses of Up are 270 changes: on frames slowed to a few per second by a large ray
tree, the pixel went on stepping for about 50 s after the keys stopped. The window's
callbacks put key events here instead, and each frame :meth:`KeyQueue.flush` sends
at most one change per key: a burst of presses is one press (a tap, down and up within
one poll, still counts: down this frame, up the next); a held key is ImGui's own repeat.
While a text field has the keyboard, every event goes through in order (ten fast
Backspaces delete ten characters).

No GLFW and no GL here: the window (viewer.gl.glfw_input) and the tests' input driver
use the same queue.
"""

from __future__ import annotations

from typing import Callable, Hashable


class KeyQueue:
    def __init__(self):
        self._events: list[tuple[Hashable, bool]] = []   # as they came, since the last flush
        self._sent: dict[Hashable, bool] = {}           # key -> down, as the frame knows it
        self._down: dict[Hashable, bool] = {}           # key -> down, as the keyboard has it
        self._pressed: set = set()                      # keys pressed since the last flush

    def add(self, key: Hashable, down: bool) -> None:
        self._events.append((key, down))
        self._down[key] = down
        if down:
            self._pressed.add(key)

    def flush(self, send: Callable[[Hashable, bool], None], typing: bool = False) -> int:
        """Send this frame's key changes through ``send(key, down)``: every event in order
        when ``typing``, else at most one change per key. Returns how many were sent."""
        events, self._events = self._events, []
        if typing:
            for key, down in events:
                send(key, down)
                self._sent[key] = down
            self._pressed.clear()
            return len(events)
        sent = 0
        for key in dict.fromkeys(k for k, _ in events) | dict.fromkeys(self._pending()):
            was = self._sent.get(key, False)
            if not was and (self._down.get(key, False) or key in self._pressed):
                send(key, True)
                self._sent[key] = True
                self._pressed.discard(key)
                sent += 1
            elif was and not self._down.get(key, False):
                send(key, False)
                self._sent[key] = False
                self._pressed.discard(key)      # presses during the burst were this one
                sent += 1
        return sent

    def _pending(self):
        """Keys whose sent state lags the keyboard (a tap's release goes out a frame later)."""
        return [k for k, down in self._sent.items() if down != self._down.get(k, False)]
