"""Other tools' formats: exporting a scenario (libcosim's OSP system structure, an SSP 1.0 archive,
some of its FMUs as one container FMU) and reading libcosim's logs into a result table.

May import: ``cosim.scenario``, ``cosim.analysis``, ``cosim.fmu``, ``cosim.errors``,
``cosim.problems``, ``cosim.files``.
"""
