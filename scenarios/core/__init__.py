"""Foundation: the numba entry point, vector math, the sourced-parameter loader.

Imports nothing else of the project (``tests/test_import_contract.py``).
"""
