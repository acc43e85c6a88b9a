"""Analysis of run ledgers: loading, metrics, tables, figures and reports.

`analysis.load(run_dirs)` gives one DataFrame row per episode; `metrics`,
`tables` and `figures` turn such frames into the study's numbers, tables and
matplotlib figures; `report.build` writes them all. Importing this package
loads pandas only: matplotlib is imported by the figure functions.
"""

from analysis.loading import load

__all__ = ["load"]
