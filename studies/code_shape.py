"""Longest functions and largest positional signatures of the installed packages (read from the AST).

``python -m studies.code_shape [ROOT]`` prints the ten longest functions (lines), the twelve largest
positional signatures (positional / all parameters; ``self`` and ``cls`` not counted) with compiled
kernels marked, and how many functions outside compiled kernels take more than eight positional
parameters.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

PACKAGES = ("scenarios", "steering", "vehicle", "firing", "foma_control", "hil")
COMPILED = ("njit", "kernel", "intrinsic")


def functions(root: Path):
    """(lines, positional, all parameters, compiled, 'path:line name') of every function of the packages."""
    for pkg in PACKAGES:
        for path in sorted((root / pkg).rglob("*.py")):
            for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
                if not isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                    continue
                names = [ast.unparse(d).split("(")[0].split(".")[-1] for d in node.decorator_list]
                a = node.args
                bound = 1 if a.args and a.args[0].arg in ("self", "cls") else 0
                positional = len(a.posonlyargs) + len(a.args) - bound
                yield (node.end_lineno - node.lineno + 1, positional, positional + len(a.kwonlyargs),
                       any(n in COMPILED for n in names), f"{path.relative_to(root)}:{node.lineno} {node.name}")


def main(argv: list[str]) -> int:
    root = Path(argv[0]) if argv else Path(__file__).resolve().parents[1]
    rows = list(functions(root))
    print("longest functions (lines):")
    for r in sorted(rows, reverse=True)[:10]:
        print(f"  {r[0]:4d}  {r[4]}{' [compiled]' if r[3] else ''}")
    print("largest positional signatures (positional / all parameters):")
    for r in sorted(rows, key=lambda r: (r[1], r[2]), reverse=True)[:12]:
        print(f"  {r[1]:3d} / {r[2]:3d}  {r[4]}{' [compiled]' if r[3] else ''}")
    print("outside compiled kernels, more than 8 positional:", sum(1 for r in rows if r[1] > 8 and not r[3]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
