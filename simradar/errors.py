"""The simulator's own error for input it cannot honour, found after the config has loaded (deep in traffic,
camera, radar or export): an output folder in the wrong state, sensor rates that form no samples, a run too large
for the truth formats. The CLI reports these (and typedyaml.ConfigError) as one line with exit code 2; any other
exception is a bug and keeps its traceback."""
from __future__ import annotations


class SimulationInputError(ValueError):
    """Bad input detected while simulating or writing; the message names the setting or path at fault."""
