"""Keeping the link alive: heartbeats for the board's watchdog, and this host's own watch on the board's silence."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

HEARTBEAT_S = 0.1  # a fifth of the board's 500 ms watchdog


class Heartbeats:
    """Calls ``beat()`` every ``period_s`` from a background thread while ``alive`` is set."""

    def __init__(self, beat: Callable[[], object], alive: threading.Event, period_s: float) -> None:
        self.beat, self.alive, self.period_s = beat, alive, period_s
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def start(self) -> None:
        self._stop.clear()
        self._thread = threading.Thread(target=self._loop, name="bridge-heartbeat", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        """Stop beating (a no-op when stopped): the board's watchdog then turns its output off."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
            self._thread = None

    def _loop(self) -> None:
        while not self._stop.wait(self.period_s):
            if self.alive.is_set():
                self.beat()


class Silence:
    """When the board was last heard, and since when the link has been lost (monotonic seconds)."""

    def __init__(self, silence_s: float, give_up_s: float) -> None:
        self.silence_s, self.give_up_s = silence_s, give_up_s
        self.last_heard = time.monotonic()
        self.lost_since: float | None = None

    def heard(self) -> None:
        """A frame of our session arrived: the link is well."""
        self.last_heard, self.lost_since = time.monotonic(), None

    def restart(self) -> None:
        """A port has just opened: the board's silence counts from now."""
        self.last_heard = time.monotonic()

    def too_long(self) -> bool:
        """The board has been silent for more than ``silence_s``."""
        return time.monotonic() - self.last_heard > self.silence_s

    def lost(self) -> None:
        """The link is lost; the first loss since the board was last heard starts the give-up clock."""
        if self.lost_since is None:
            self.lost_since = time.monotonic()

    def given_up(self) -> bool:
        """Nothing has been heard for ``give_up_s`` since the loss."""
        return time.monotonic() - self.lost_since > self.give_up_s
