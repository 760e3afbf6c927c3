"""The master: runs a resolved scenario. Owns the master algorithms (Gauss-Seidel, Jacobi),
the FMU simulators behind one interface (``slave``: in process, or in a process of their own),
the run (``execution``), its step loop in Python and in C (``step_loop``, ``compiled_loop``), the
scenario events (``events``), the result files (CSV, metadata, progress), the run summary and
``run_scenario``.

May import: ``cosim.scenario``, ``cosim.analysis``, ``cosim.fmu``, ``cosim.errors``,
``cosim.problems``, ``cosim.cache``, ``cosim.files``. Imported by: ``cosim.sweep``, ``cosim.cli``.
"""
