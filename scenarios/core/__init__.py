"""Foundation: the numba entry point, vector math, the sourced-parameter loader (imports nothing else of the project)."""
