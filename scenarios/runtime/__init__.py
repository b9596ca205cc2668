"""Model runtime: scenario schema and resolution, the composition root, the compiled loop, metrics."""
