"""The one exception type the command line turns into a one-line message."""

from __future__ import annotations

from pathlib import Path


class MeshmapError(Exception):
    """Bad input or an impossible request, reported as ``PATH: problem``."""

    def __init__(self, path: str | Path | None, problem: str):
        self.path = None if path is None else str(path)
        self.problem = problem
        super().__init__(problem if path is None else f"{path}: {problem}")
