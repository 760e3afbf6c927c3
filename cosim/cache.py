"""The user's cache folder: what a run keeps for the next one, each entry named by the hash of
what it was made from, so a stale entry is never found (docs/architecture.md, "What a run keeps").

``$COSIM_CACHE``, else ``$XDG_CACHE_HOME/readhesion-cosim``, else ``~/.cache/readhesion-cosim``.
Kept there: the master's compiled C helpers (``cosim.master.native_library``), what each FMU
file's model description declares (``cosim.fmu.fmu_info``), the scenario documents the
schema has accepted (``cosim.scenario.document``) and the package versions of a run's metadata
(``cosim.master.results``). Deleting the folder loses nothing but time.
"""
from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Optional


def cache_folder() -> Path:
    given = os.environ.get("COSIM_CACHE")
    if given:
        return Path(given)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "readhesion-cosim"


def read_entry(kind: str, key: str) -> Optional[bytes]:
    """The entry ``kind/key`` kept by ``write_entry``, or None (never kept, or unreadable)."""
    try:
        return (cache_folder() / kind / key).read_bytes()
    except OSError:
        return None


def write_entry(kind: str, key: str, content: bytes) -> None:
    """Keep ``content`` as ``kind/key``, written whole or not at all; a cache that cannot be
    written (a read-only home) is no error: the next run does the work again."""
    folder = cache_folder() / kind
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, partial = tempfile.mkstemp(prefix=f".{key}.", dir=folder)
        try:
            with os.fdopen(fd, "wb") as stream:
                stream.write(content)
            os.replace(partial, folder / key)
        except BaseException:
            Path(partial).unlink(missing_ok=True)
            raise
    except OSError:
        pass
