"""Temporary files that become the user's files: created beside their target (so the final rename
is atomic) with the mode the user's umask gives any new file, as ``open`` would, not the 0600 of
``tempfile.mkstemp``."""
from __future__ import annotations

import os
import tempfile
from pathlib import Path


def _umask() -> int:
    mask = os.umask(0)  # the only portable way to read it: set and restore at once
    os.umask(mask)
    return mask


def temporary_beside(target: Path, suffix: str = ".part") -> tuple[int, str]:
    """(open descriptor, path) of a new file in ``target``'s folder, mode 0666 less the umask."""
    target = Path(target)
    fd, path = tempfile.mkstemp(prefix=f".{target.name}.", suffix=suffix, dir=target.parent)
    os.fchmod(fd, 0o666 & ~_umask())
    return fd, path
