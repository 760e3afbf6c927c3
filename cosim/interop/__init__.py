"""Other tools' formats: exporting a scenario (libcosim's OSP system structure) and reading
libcosim's logs into a result table.

May import: ``cosim.scenario``, ``cosim.analysis``, ``cosim.errors``, ``cosim.problems``.
"""
