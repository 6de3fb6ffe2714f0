"""Atomic output: every file is written beside its target and renamed into place."""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from pathlib import Path
from typing import Iterator

import cv2
import numpy as np

from meshmap.errors import MeshmapError


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` on success.

    On any exception the temporary file is removed, so no half-written output
    is ever left behind.
    """
    tmp = _reserve(Path(path))
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


@contextlib.contextmanager
def atomic_group() -> Iterator[list[tuple[Path, Path]]]:
    """Commit several files together: collect ``(tmp, final)`` pairs, rename all at the end.

    Use :func:`stage` to add a file; if anything fails before the block ends
    every staged temporary is removed and no final path is touched. The
    renames come last, one after another; only a failure between two of them
    (a full disk cannot cause one: every byte is already written) would leave
    part of the group in place.
    """
    staged: list[tuple[Path, Path]] = []
    try:
        yield staged
        for tmp, final in staged:
            os.replace(tmp, final)
    finally:
        for tmp, _ in staged:
            tmp.unlink(missing_ok=True)


def stage(staged: list[tuple[Path, Path]], path: str | Path) -> Path:
    """Reserve a temporary file for ``path`` inside an :func:`atomic_group`."""
    path = Path(path)
    if path.is_dir():  # else the rename fails at the end, naming the temporary file
        raise MeshmapError(path, "is a directory; give the file's path")
    tmp = _reserve(path)
    staged.append((tmp, path))
    return tmp


def _reserve(path: Path) -> Path:
    """An empty temporary file beside ``path``, with the permissions a plain open() would give."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    chmod_as_created(Path(tmp), 0o666)
    return Path(tmp)


def chmod_as_created(path: Path, mode: int) -> None:
    """Give ``path`` the permissions a plain open() (0o666) or mkdir() (0o777) would: ``mode`` less the umask.

    ``tempfile`` makes private (0o600, 0o700) files and folders; renamed into place they would stay so.
    """
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(path, mode & ~umask)


def write_image(path: Path, image: np.ndarray) -> None:
    """Write an image with OpenCV, raising if the encoder refuses it."""
    try:
        written = cv2.imwrite(str(path), image)
    except cv2.error:  # no encoder for the file's extension
        written = False
    if not written:
        raise MeshmapError(path, "could not write image")


def read_image(path: str | Path, flags: int = cv2.IMREAD_UNCHANGED) -> np.ndarray:
    """Read an image, with a one-line error for a missing or unreadable file."""
    path = Path(path)
    if not path.is_file():
        raise MeshmapError(path, "no such file")
    image = cv2.imread(str(path), flags)
    if image is None or image.size == 0:
        raise MeshmapError(path, "not a readable image")
    return image


def write_json(path: Path, data: object) -> None:
    path.write_text(json.dumps(data, indent=2) + "\n")


def read_json(path: str | Path) -> dict:
    path = Path(path)
    if not path.is_file():
        raise MeshmapError(path, "no such file")
    try:
        return json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise MeshmapError(path, f"not valid JSON ({exc})") from None
