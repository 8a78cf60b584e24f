"""One background thread for the viewer's small tracing jobs (a clicked pixel's ray tree,
a row or column of primary rays), so that no frame waits for the tracer.

Jobs come in *kinds*; each kind has one slot. A newer request of a kind replaces the
older one still waiting in its slot, so a burst of arrow-key presses traces the pixel
in flight and then only the newest one, never a queue of stale pixels. Every request
gets a ticket; its result comes back with that ticket, and the UI thread takes the
results when it polls (:meth:`take_results`) and drops those whose ticket is no longer
the one it wants.

    worker = LatestWorker()
    ticket = worker.submit("tree", lambda: tracer.trace_pixel(scene, i, j))
    ... each frame: for kind, ticket, value, error in worker.take_results(): ...
    worker.close()

GL-free. The jobs here are serial numba kernels (``tracer.trace_pixel``); numba's
parallel image kernel keeps its own launcher thread (``tracer.progressive``).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import Any, Callable


@dataclass(frozen=True)
class Result:
    """What a job returned (``value``) or raised (``error``), tagged with its request."""

    kind: str
    ticket: int
    value: Any = None
    error: BaseException | None = None


class LatestWorker:
    """Runs submitted jobs one at a time on one daemon thread, newest request per kind only."""

    def __init__(self, name: str = "raytree-trees"):
        self._name = name
        self._cond = threading.Condition()
        self._tickets = 0
        self._waiting: dict[str, tuple[int, Callable[[], Any]]] = {}   # kind -> (ticket, job)
        self._running: str | None = None
        self._done: list[Result] = []
        self._closing = False
        self._thread: threading.Thread | None = None

    def submit(self, kind: str, job: Callable[[], Any]) -> int:
        """Ask for ``job()`` to run; it replaces a request of the same kind not yet started.
        Returns the request's ticket at once."""
        with self._cond:
            if self._closing:
                raise RuntimeError("LatestWorker.submit after close()")
            self._tickets += 1
            self._waiting[kind] = (self._tickets, job)
            if self._thread is None:
                self._thread = threading.Thread(target=self._work, name=self._name, daemon=True)
                self._thread.start()
            self._cond.notify_all()
            return self._tickets

    def withdraw(self, kind: str) -> None:
        """Forget a request of ``kind`` that has not started (one running finishes unseen
        if the caller drops its ticket)."""
        with self._cond:
            self._waiting.pop(kind, None)
            self._cond.notify_all()

    def take_results(self) -> list[Result]:
        """The results finished since the last call, oldest first."""
        with self._cond:
            done, self._done = self._done, []
            return done

    @property
    def busy(self) -> bool:
        """A job is running or waiting."""
        with self._cond:
            return self._running is not None or bool(self._waiting)

    def wait_idle(self, timeout: float | None = None) -> bool:
        """Block until no job runs or waits; False if ``timeout`` seconds ran out first."""
        with self._cond:
            return self._cond.wait_for(lambda: self._running is None and not self._waiting, timeout)

    def close(self) -> None:
        """Drop the waiting jobs and wait for the running one (a tree: milliseconds; the
        kernel's first compile, if under way: ~30 s); safe to call twice."""
        with self._cond:
            self._closing = True
            self._waiting.clear()
            self._cond.notify_all()
            thread = self._thread
        if thread is not None and thread is not threading.current_thread():
            thread.join()

    def _work(self) -> None:
        while True:
            with self._cond:
                self._cond.wait_for(lambda: self._closing or self._waiting)
                if self._closing:
                    return
                kind = next(iter(self._waiting))       # kinds in the order first asked for
                ticket, job = self._waiting.pop(kind)
                self._running = kind
            try:
                result = Result(kind, ticket, value=job())
            except Exception as error:  # noqa: BLE001 -- the job's failure is its result, shown by the UI
                result = Result(kind, ticket, error=error)
            with self._cond:
                self._done.append(result)
                self._running = None
                self._cond.notify_all()
