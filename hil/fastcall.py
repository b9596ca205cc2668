"""Per-tick calls of compiled kernels without numba's per-call type dispatch.

Calling a numba dispatcher types every argument on each call (a fingerprint of each value, then
an overload lookup), field by field through named records. For :func:`scenarios.runtime.loop.loop_tick`
(parameter namedtuples of up to 57 fields, the workspace's arrays) a dispatched call costs about 60 us
against 11 us on the bound entry point (``python -m studies.dispatch_cost``).

:func:`bind_trailing` types the arguments that stay the same over a run once, selects (or
compiles) the matching overload and returns a call on its compiled entry point: the same
machine code the dispatcher would run, so results are bit-identical. Contract: the bound
objects are passed unchanged on every call (arrays may change in content, never be replaced),
and the leading arguments keep the Python types of the example given at binding (``int`` for a
tick, ``float``, ``bool``); the entry point does not check types again.
"""

from __future__ import annotations

from collections.abc import Callable


def bind_trailing(dispatcher, leading_example: tuple, *trailing) -> Callable:
    """``f(*leading)`` = ``dispatcher(*leading, *trailing)`` on the compiled overload of these types."""
    sig = tuple(dispatcher.typeof_pyval(a) for a in (*leading_example, *trailing))
    cres = dispatcher.overloads.get(sig)
    if cres is None:
        dispatcher.compile(sig)
        cres = dispatcher.overloads[sig]
    entry = cres.entry_point

    def call(*leading):
        return entry(*leading, *trailing)

    return call
