"""The project's one numba entry point: cached compilation that cannot go stale.

numba's on-disk cache is invalidated only by changes to the decorated function's own
file, not to the jitted functions it calls in other modules. Keying the cache folder
by a digest of every source file of the project makes any edit start a fresh cache; the digest
also covers :func:`scenarios.vecmath.backend`, which cached machine code embeds.
``NUMBA_CACHE_DIR`` replaces the base folder (``~/.cache/foma/numba``); the digest's subfolder
stays, so a cache there cannot go stale either (numba's own key holds neither the other modules'
sources nor the backend).

Two decorators:

- :func:`njit` for functions that may allocate (arrays, copies): numba's reference-counting
  runtime (NRT) manages those allocations;
- :func:`kernel` for the per-tick functions that allocate nothing. They are compiled without the
  NRT (numba's ``_nrt=False`` flag), because numba emits an NRT incref/decref call per array in a
  tuple argument on each call that LLVM does not inline: ``recoil_force`` between shots took 60-130
  ns per call with it and about 1 ns without (``scenarios/NOTES.md``, speed). A kernel may only
  borrow arrays its caller owns; creating an array in one fails at compilation.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba

from scenarios import vecmath

_ROOT = Path(__file__).resolve().parent.parent
_PACKAGES = ("steering", "vehicle", "firing", "foma_control", "hil", "scenarios")


def source_digest() -> str:
    """Short SHA-256 over the project's Python sources (path and content) and the vector-math backend."""
    digest = hashlib.sha256(vecmath.backend().encode())
    for package in _PACKAGES:
        for path in sorted((_ROOT / package).rglob("*.py")):
            digest.update(str(path.relative_to(_ROOT)).encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


if os.environ.get("NUMBA_CACHE_DIR"):
    _base = Path(os.environ["NUMBA_CACHE_DIR"])
else:
    _base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "foma" / "numba"
numba.config.CACHE_DIR = str(_base / source_digest())


def njit(*args, **kwargs):
    """``numba.njit`` with ``cache=True`` by default, cached under the source digest."""
    kwargs.setdefault("cache", True)
    return numba.njit(*args, **kwargs)


def kernel(*args, **kwargs):
    """:func:`njit` without numba's reference-counting runtime, for functions that allocate nothing."""
    kwargs["_nrt"] = False
    return njit(*args, **kwargs)
