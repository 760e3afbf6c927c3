"""Many runs: sweep files (grids, samples, named cases), their runners (a local pool, Dask),
one case in a process of its own, the sweep's summary table and figure, the robustness
scorecard, and studies (several runs of one scenario and their figures).

May import: every layer below (``cosim.master``, ``cosim.interop``, ``cosim.scenario``,
``cosim.analysis``, ``cosim.fmu``, ``cosim.errors``, ``cosim.problems``, ``cosim.files``). Imported by: ``cosim.cli``.
"""
