"""Progress of a study: a one-line bar on a terminal, plain log lines otherwise."""

from __future__ import annotations

import sys
import time
from typing import TextIO


class Progress:
    """Counts finished trials and cells; writes to ``stream`` (default stderr).

    On a terminal the bar is redrawn in place (``\\r``); otherwise each update is
    a log line (at most one every ``log_every`` s, and always the last one).
    """

    def __init__(self, stream: TextIO | None = None, *, bar: bool | None = None,
                 log_every: float = 2.0, width: int = 30):
        self.stream = sys.stderr if stream is None else stream
        isatty = getattr(self.stream, "isatty", lambda: False)
        self.bar = bool(isatty()) if bar is None else bar
        self.log_every = log_every
        self.width = width
        self.total_trials = self.total_cells = 0
        self.trials = self.cells = 0
        self._t0 = time.perf_counter()
        self._last = -1e9
        self._open = False  # a bar line is on screen, not yet ended
        self._done_at_start = 0

    def log(self, message: str) -> None:
        if self._open:  # end the bar's line first
            self.stream.write("\n")
            self._open = False
        self.stream.write(f"study: {message}\n")
        self.stream.flush()

    def start(self, total_cells: int, total_trials: int, done_cells: int = 0,
              done_trials: int = 0) -> None:
        self.total_cells, self.total_trials = total_cells, total_trials
        self.cells, self.trials = done_cells, done_trials
        self._t0 = time.perf_counter()
        self._done_at_start = done_trials
        self._draw(force=True)

    def advance(self, cells: int, trials: int) -> None:
        self.cells += cells
        self.trials += trials
        self._draw(force=self.trials >= self.total_trials)

    def finish(self) -> None:
        if self._open:
            self.stream.write("\n")
            self.stream.flush()
            self._open = False

    def _draw(self, force: bool = False) -> None:
        now = time.perf_counter()
        elapsed = now - self._t0
        frac = self.trials / self.total_trials if self.total_trials else 1.0
        new = self.trials - self._done_at_start
        rate = new / elapsed if elapsed > 0 and new else 0.0
        left = (self.total_trials - self.trials) / rate if rate else float("nan")
        eta = f", ~{left:.0f} s left" if rate and self.trials < self.total_trials else ""
        text = (f"{self.cells}/{self.total_cells} cells, {self.trials:,}/{self.total_trials:,} "
                f"trials ({100 * frac:.0f}%), {elapsed:.1f} s{eta}")
        if self.bar:
            filled = int(round(self.width * frac))
            self.stream.write(f"\r[{'#' * filled}{'.' * (self.width - filled)}] {text}\x1b[K")
            self.stream.flush()
            self._open = True
        elif force or now - self._last >= self.log_every:
            self.stream.write(f"study: {text}\n")
            self.stream.flush()
            self._last = now


class Silent(Progress):
    """A progress reporter that writes nothing."""

    def __init__(self):
        super().__init__(stream=None, bar=False)

    def log(self, message: str) -> None:
        pass

    def _draw(self, force: bool = False) -> None:
        pass

    def finish(self) -> None:
        pass
