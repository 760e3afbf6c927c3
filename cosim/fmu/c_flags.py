"""The C compiler flags of every C build of the project: the native FMUs (``native_build``, also
cross-compiled, ``cross_build``), the master's C helpers (``cosim.master.native_library``, which
adds ``-pthread`` for the CSV writer's thread) and the tests' builds of the physics
(``tests/native_lib.py``). One tuple, so the twins are compiled alike everywhere."""

#: -ffp-contract=off: no fused multiply-add, so the C arithmetic rounds as Python's does;
#: -Wall -Wextra: the sources compile without warnings, and a build that warns is refused
CFLAGS = ("-std=c99", "-O2", "-fPIC", "-shared", "-fvisibility=hidden", "-ffp-contract=off",
          "-Wall", "-Wextra")
