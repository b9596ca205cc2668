"""The project's one numba entry point: cached compilation that cannot go stale.

numba's on-disk cache is invalidated only by changes to the decorated function's own
file, not to the jitted functions it calls in other modules. Keying the cache folder
by a digest of every source file of the project makes any edit start a fresh cache.
Set ``NUMBA_CACHE_DIR`` to override the location.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba

_ROOT = Path(__file__).resolve().parent.parent
_PACKAGES = ("steering", "vehicle", "firing", "foma_control", "hil", "scenarios")


def source_digest() -> str:
    """Short SHA-256 over the project's Python sources (path and content)."""
    digest = hashlib.sha256()
    for package in _PACKAGES:
        for path in sorted((_ROOT / package).rglob("*.py")):
            digest.update(str(path.relative_to(_ROOT)).encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


if "NUMBA_CACHE_DIR" not in os.environ:
    _base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    numba.config.CACHE_DIR = str(_base / "foma" / "numba" / source_digest())


def njit(*args, **kwargs):
    """``numba.njit`` with ``cache=True`` by default, cached under the source digest."""
    kwargs.setdefault("cache", True)
    return numba.njit(*args, **kwargs)
