"""Scenario files: reading (safe YAML, the JSON schema), the FMU files they name, resolution
against the FMUs' model descriptions into the data the master runs (``model.Scenario``), and the
time signals and schedules that drive inputs.

May import: ``cosim.analysis`` (CSV tables for csv signals), ``cosim.fmu``, ``cosim.errors``,
``cosim.problems``, ``cosim.cache``, ``cosim.files``. Imported by: ``cosim.master``, ``cosim.interop``, ``cosim.sweep``, ``cosim.cli``.
"""
