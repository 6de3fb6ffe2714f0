"""Progress bars and stage timing for the pipelines' edges."""

from __future__ import annotations

import contextlib
import sys
import time
from typing import Callable, Iterator, Sequence


class Clock:
    """Seconds per named stage: ``clock("slices")`` closes the lap that began at the previous call."""

    def __init__(self):
        self.laps: dict[str, float] = {}
        self._t = time.perf_counter()

    def __call__(self, name: str) -> None:
        now = time.perf_counter()
        self.laps[name] = round(now - self._t, 4)
        self._t = now


@contextlib.contextmanager
def stage_bar(stages: Sequence[str], enabled: bool = True) -> Iterator[Callable[[str], None]]:
    """A progress bar over named stages; yields ``step(name)`` to call as each stage begins.

    The bar goes to stderr, only when it is a terminal, and disappears when done.
    """
    if not enabled or not sys.stderr.isatty():  # no bar: tqdm is not even imported (a script's start-up)
        yield lambda _: None
        return
    from tqdm import tqdm

    with tqdm(total=len(stages), leave=False, unit="step") as bar:
        def step(name: str) -> None:
            bar.set_description(name)
            bar.n = list(stages).index(name)
            bar.refresh()

        yield step
