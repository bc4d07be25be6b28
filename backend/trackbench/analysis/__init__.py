"""Offline analysis of runs: error E per channel (physics.md §5), equivalent inertia.

Pure numpy/scipy on whole series; the worker, reports and the load-simulation runner share it.
"""

from trackbench.analysis.error import RelativeError, hampel, lowpass, relative_error
from trackbench.analysis.inertia import equivalent_inertia

__all__ = ["RelativeError", "equivalent_inertia", "hampel", "lowpass", "relative_error"]
