"""Applications: the ``foma`` command line and its commands (run, sweep, tune, bench, hil, validate)."""
