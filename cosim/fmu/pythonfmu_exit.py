"""Release pythonfmu's global interpreter state before the process exits.

pythonfmu 0.7's binary keeps a global ``std::shared_ptr<PyState>`` and resets it in
an ``__attribute__((destructor))`` function (``finalizePythonInterpreter``). Its
STB_GNU_UNIQUE symbols make glibc treat the library as NODELETE, so ``dlclose``
never unloads it and both run only at process exit, in the wrong order: the C++
static destructor frees the PyState first, then the library destructor assigns to
the destroyed ``shared_ptr`` and frees it again. The heap corruption this leaves
aborted about 7 in 100 ``cosim run`` processes at exit ("corrupted double-linked
list", seen by valgrind as an invalid read in finalizePythonInterpreter).

The function is exported, so it is called while the state is still valid: by
``Simulator.close`` through the library's handle before fmpy closes it, and, for
libraries others loaded (``fmpy.simulate_fmu``), from a Python ``atexit`` handler,
which runs before the C exit handlers, through a fresh ``RTLD_NOLOAD`` handle
(never a kept one: a closed handle may be gone). Both later resets then find the
state empty. A library instantiated again afterwards recreates its state
(pythonfmu does so on demand).
"""
from __future__ import annotations

import atexit
import ctypes
import os

_SYMBOL = "finalizePythonInterpreter"
_DELETED = " (deleted)"
_registered = False


def loaded_fmu_libraries() -> list[str]:
    """Paths of the shared libraries of extracted FMUs mapped into this process (Linux).

    The folder an FMU was extracted to may be gone already; the library stays mapped
    (the kernel marks it "(deleted)") and dlopen still finds it by its name.
    """
    try:
        with open("/proc/self/maps") as maps:
            names = {line.rstrip().split(maxsplit=5)[-1] for line in maps if ".so" in line}
    except OSError:
        return []
    paths = {n[:-len(_DELETED)] if n.endswith(_DELETED) else n for n in names}
    return sorted(p for p in paths if p.endswith(".so") and f"{os.sep}binaries{os.sep}" in p)


def release(library: ctypes.CDLL) -> bool:
    """Release the global state of one open pythonfmu library; False if it has none."""
    function = getattr(library, _SYMBOL, None)
    if function is None:
        return False
    function.restype = None
    function()
    return True


def release_pythonfmu_states() -> int:
    """Release the state of every pythonfmu library still loaded; returns how many."""
    released = 0
    for path in loaded_fmu_libraries():
        try:  # RTLD_NOLOAD: a handle only if the library is still loaded, never a load
            library = ctypes.CDLL(path, mode=getattr(os, "RTLD_NOLOAD", 0) | os.RTLD_NOW)
        except OSError:
            continue
        released += release(library)
    return released


def register() -> None:
    """Install the atexit handler once per process."""
    global _registered
    if not _registered:
        atexit.register(release_pythonfmu_states)
        _registered = True
