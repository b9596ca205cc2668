"""Scenarios: parameter loading, firing-scenario YAML, the composition root and the ``foma`` command line."""
