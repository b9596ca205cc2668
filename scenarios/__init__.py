"""Scenarios: four of the framework's layers (README, layout): ``core`` (numba entry point, vector math,
sourced parameters), ``runtime`` (scenario schema and resolution, composition root, compiled loop),
``outputs`` (run files, recordings, report) and ``apps`` (the ``foma`` command line)."""
