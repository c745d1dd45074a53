"""Work the app runs on a thread of its own (an animation export, automatic weights), so the
window keeps drawing, polls the progress once a frame and can cancel. Plain Python (no Dear
PyGui; tested headless).

A job's ``work()`` runs on the thread and calls ``progress(done, total)`` as it goes, which
raises ``Cancelled`` once ``cancel()`` was asked for (so work stops at its next step). When it
ends, ``finished`` is True and ``error`` is None (it worked), "cancelled", or the message.
"""
from __future__ import annotations

import threading
from typing import Optional

__all__ = ["BackgroundJob", "Cancelled"]


class Cancelled(Exception):
    """Raised inside a job's work when it was cancelled."""


class BackgroundJob:
    name = "pyskin-job"

    def __init__(self) -> None:
        self.done = 0
        self.total = 0
        self.finished = False
        self.error: Optional[str] = None
        self._cancel = threading.Event()
        self._thread = threading.Thread(target=self._run, name=self.name, daemon=True)

    def work(self) -> None:  # pragma: no cover - every job defines it
        raise NotImplementedError

    def start(self):
        self._thread.start()
        return self

    def progress(self, done: int, total: int) -> None:
        self.done, self.total = done, total
        if self._cancel.is_set():
            raise Cancelled

    def _run(self) -> None:
        try:
            self.work()
            if self._cancel.is_set():
                raise Cancelled
        except Cancelled:
            self.error = "cancelled"
        except Exception as e:  # shown to the user: a bad path, a missing package, a full disk
            self.error = f"{type(e).__name__}: {e}"
        finally:
            self.finished = True

    def cancel(self) -> None:
        self._cancel.set()

    @property
    def cancelled(self) -> threading.Event:
        return self._cancel

    def wait(self, timeout: Optional[float] = None) -> bool:
        """Block until the job ends (tests and shutdown); True if it did."""
        self._thread.join(timeout)
        return self.finished

    @property
    def fraction(self) -> float:
        return self.done / self.total if self.total else 0.0
