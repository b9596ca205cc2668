"""The project's one numba entry point: cached compilation that cannot go stale.

numba's on-disk cache is invalidated only by changes to the decorated function's own
file, not to the jitted functions it calls in other modules. Keying the cache folder
by a digest of the source files that compiled code depends on (:func:`compiled_sources`) makes any
edit of them start a fresh cache, while an edit of the command line or the outputs does not; the digest
also covers :func:`scenarios.core.vecmath.backend`, which cached machine code embeds.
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
import re
from pathlib import Path

import numba

from scenarios.core import vecmath

_ROOT = Path(__file__).resolve().parents[2]
_PACKAGES = ("steering", "vehicle", "firing", "foma_control", "hil", "scenarios")
#: a module holds compiled code when it decorates a function with one of these (or calls them)
_COMPILED = re.compile(r"^\s*@(?:\w+\.)?(?:njit|kernel|intrinsic)\b|\b(?:njit|kernel)\(\w", re.M)
#: ``from a.b import c, d`` (also parenthesised over several lines) or ``import a.b, c``
_IMPORT = re.compile(r"^\s*(?:from\s+([\w.]+)\s+import\s+(\([^)]*\)|[\w ,]+)|import\s+([\w., ]+))", re.M)


def _project_files() -> dict[str, Path]:
    """Dotted module name -> source file, for every module of the project's packages."""
    files = {}
    for package in _PACKAGES:
        for path in sorted((_ROOT / package).rglob("*.py")):
            parts = list(path.relative_to(_ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            files[".".join(parts)] = path
    return files


def _bare(name: str) -> str:
    """``a.b`` of ``a.b as c``."""
    return re.split(r"\s+as\s+", name.strip())[0]


def _imported_modules(text: str, files: dict[str, Path]) -> set[str]:
    found = set()
    for m in _IMPORT.finditer(text):
        if m.group(3) is not None:
            names = [_bare(n) for n in m.group(3).split(",") if n.strip()]
        else:
            base = m.group(1)
            listed = re.sub(r"#[^\n]*", "", m.group(2)).strip(" ()\n")
            subs = [f"{base}.{_bare(n)}" for n in listed.split(",") if n.strip()]
            # ``from pkg import mod`` depends on pkg.mod; on pkg itself only for names that are not modules
            needs_base = not subs or any(s not in files for s in subs)
            names = [s for s in subs if s in files] + ([base] if needs_base else [])
        for name in names:
            parts = name.split(".")
            for i in range(len(parts), 0, -1):
                candidate = ".".join(parts[:i])
                if candidate in files:
                    found.add(candidate)
                    break
    return found


def compiled_sources() -> list[Path]:
    """The modules with compiled code and every project module they import, transitively.

    Compiled code freezes the globals it reads (constants of other modules) into machine code, so a
    change in any of them must recompile; the command line, outputs and studies are left out.
    """
    files = _project_files()
    texts = {name: path.read_text(encoding="utf-8") for name, path in files.items()}
    todo = [name for name, text in texts.items() if _COMPILED.search(text)]
    seen = set(todo)
    while todo:
        for dep in _imported_modules(texts[todo.pop()], files):
            if dep not in seen:
                seen.add(dep)
                todo.append(dep)
    return sorted(files[name] for name in seen)


def _digest(paths) -> str:
    digest = hashlib.sha256(vecmath.backend().encode())
    for path in paths:
        digest.update(str(path.relative_to(_ROOT)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def compiled_digest() -> str:
    """Short SHA-256 over :func:`compiled_sources` (path and content) and the vector-math backend."""
    return _digest(compiled_sources())


def source_digest() -> str:
    """Short SHA-256 over every Python source of the project and the vector-math backend (code version)."""
    return _digest(sorted(_project_files().values()))


if os.environ.get("NUMBA_CACHE_DIR"):
    _base = Path(os.environ["NUMBA_CACHE_DIR"])
else:
    _base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "foma" / "numba"
numba.config.CACHE_DIR = str(_base / compiled_digest())


def njit(*args, **kwargs):
    """``numba.njit`` with ``cache=True`` by default, cached under the source digest."""
    kwargs.setdefault("cache", True)
    return numba.njit(*args, **kwargs)


def kernel(*args, **kwargs):
    """:func:`njit` without numba's reference-counting runtime, for functions that allocate nothing."""
    kwargs["_nrt"] = False
    return njit(*args, **kwargs)
