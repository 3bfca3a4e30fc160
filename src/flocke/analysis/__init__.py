"""Reading runs and sweeps for analysis (`open_run`, `open_sweep`), programmatic runs (`run`), NWB export.

pandas is needed only by the DataFrames (the ``analysis`` extra), pynwb only by the export
(the ``nwb`` extra); both are imported when first used.
"""

from flocke.analysis.api import run
from flocke.analysis.rundata import RunData, RunDirError, open_run
from flocke.analysis.sweep import open_sweep

__all__ = ["RunData", "RunDirError", "open_run", "open_sweep", "run"]
