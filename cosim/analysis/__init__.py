"""Analysis of result tables: the key figures (one module, read through instance roles), the
robustness criteria, comparison of two results, plots and the paper's report.

May import: ``cosim.errors``, ``cosim.problems``, ``cosim.files``, ``cosim.fmu`` (only an FMU's
variable descriptions and units, for ``cosim plot``'s axis labels); nothing of the master or the
scenario: it works on result tables, so any run's CSV, ours or another tool's, can be analysed.
"""
