"""The FMU boundary: building the project's FMUs (pythonfmu: ``fmu_build``; native C, FMI 2.0
and 3.0: ``native_build``, ``fmi3_description``, ``cross_build``, with the project's one set of C
flags, ``c_flags``; the ``cosim build`` command:
``command``), reading what an FMU file declares (``fmu_info``: variables, model facts, the
file's hash), and the runtime quirk of pythonfmu's binary that every host of our FMUs works
around (``pythonfmu_exit``).

May import: ``cosim.errors``, ``cosim.cache``, ``cosim.files``; the physics layer
(``traction_physics``) and the FMU source trees (``fmu_sources``, ``fmu_native``) only to find
their folders. Imported by: ``cosim.analysis``, ``cosim.scenario``, ``cosim.master``,
``cosim.interop``, ``cosim.sweep``, ``cosim.cli``.
"""
