"""The sweep's progress bar (tqdm): cells done, failed and running, and the time left."""
from __future__ import annotations

import sys

from tqdm import tqdm


class Progress:
    """A bar over the cells to run; ``quiet`` draws nothing."""

    def __init__(self, total: int, description: str, quiet: bool = False):
        self.done = self.failed = self.running = 0
        self._bar = None if quiet else tqdm(total=total, desc=description, unit="cell", file=sys.stderr,
                                            dynamic_ncols=True, smoothing=0.1)

    def update(self, finished: int = 0, failed: int = 0, running: int | None = None) -> None:
        self.done += finished
        self.failed += failed
        if running is not None:
            self.running = running
        if self._bar is not None:
            self._bar.set_postfix_str(f"done {self.done}, failed {self.failed}, running {self.running}",
                                      refresh=not finished)  # update() redraws when cells finish
            self._bar.update(finished)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
