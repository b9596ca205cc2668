"""Four-lane elementary functions for compiled code, from glibc's vector math library (libmvec).

numba calls libm once per scalar. The steering plant needs three ``tanh`` and four ``exp``/``log1p``
per derivative (a fifth pair for its relief valve only where it opens), 16 derivatives per tick; the
vehicle's Magic Formula tyres two ``atan`` and a ``sin`` per tyre force (24 forces per evaluation on the
8x8) and three ``atan`` and two ``cos`` per aligning moment. glibc (2.35+) ships AVX2 variants that
evaluate four doubles in one call (``_ZGVdN4v_tanh`` etc., x86-64 vector function ABI: argument and
result in one ymm register). :func:`tanh4`,
:func:`exp4`, :func:`log1p4`, :func:`atan4`, :func:`sin4` and :func:`cos4` take and return a 4-tuple
of floats and call those when :func:`backend` is ``"libmvec"``, else libm lane by lane (``"libm"``).
On the 2-core AMD EPYC VM the tyre's four-lane ``atan``, ``atan``, ``sin`` take 70 instead of 180 ns
per four tyres (on an Intel Xeon the scalar calls were once measured faster: ``scenarios/NOTES.md``).
libmvec's results are within a few ulp of libm's, not bit-equal (``tests/test_vecmath.py`` bounds
the difference).

The backend is chosen once per process (``FOMA_VECMATH``): ``auto`` (or unset) takes libmvec when
the library has the three functions, the CPU has AVX2 and numba compiles for the host CPU with its own
features (``NUMBA_CPU_NAME`` and ``NUMBA_CPU_FEATURES`` unset: the caller must pass the four lanes in
one ymm register, which needs AVX code) and the JIT is on; ``libm`` forces the scalar lanes;
``libmvec`` requires the vector calls (a :class:`~scenarios.core.parameters.ParameterError` naming what is
missing); any other value is refused. The choice is part of the numba cache key
(:func:`scenarios.core.jit.compiled_digest`), since cached machine code embeds it.
"""

from __future__ import annotations

import ctypes.util
import functools
import math
import os

import numba
from llvmlite import binding as ll
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from scenarios.core.parameters import ParameterError

_LANES = 4
_SYMBOLS = {name: f"_ZGVdN4v_{name}" for name in ("tanh", "exp", "log1p", "atan", "sin", "cos")}


#: values of ``FOMA_VECMATH`` (unset or empty: ``auto``)
CHOICES = ("auto", "libm", "libmvec")


def _libmvec_missing() -> str | None:
    """Why libmvec's AVX2 variants cannot be called from compiled code here; None when they can (and are loaded)."""
    if numba.config.DISABLE_JIT:
        return "numba's JIT is disabled (NUMBA_DISABLE_JIT)"
    if numba.config.CPU_NAME not in (None, "host") or numba.config.CPU_FEATURES is not None:
        return "numba does not compile for this host's CPU and features (NUMBA_CPU_NAME or NUMBA_CPU_FEATURES is set)"
    if not ll.get_host_cpu_features().get("avx2", False):
        return "the CPU has no AVX2"
    path = ctypes.util.find_library("mvec")
    if path is None:
        return "glibc's libmvec was not found"
    try:
        lib = ctypes.CDLL(path)
        absent = [symbol for symbol in _SYMBOLS.values() if not hasattr(lib, symbol)]
        if absent:
            return f"{path} lacks {', '.join(absent)} (glibc >= 2.35 has them)"
        ll.load_library_permanently(path)
    except OSError as exc:
        return f"{path}: {exc}"
    return None


@functools.cache
def backend() -> str:
    """``"libmvec"`` (AVX2 vector calls) or ``"libm"`` (one scalar call per lane) for this process."""
    choice = os.environ.get("FOMA_VECMATH", "").strip().lower() or "auto"
    if choice not in CHOICES:
        raise ParameterError(f"FOMA_VECMATH: {choice!r} is not one of {', '.join(CHOICES)}")
    if choice == "libm":
        return "libm"
    missing = _libmvec_missing()
    if missing is None:
        return "libmvec"
    if choice == "libmvec":
        raise ParameterError(f"FOMA_VECMATH=libmvec: {missing}")
    return "libm"


def _vector_call(symbol: str):
    """numba intrinsic: ``symbol`` (``<4 x double> -> <4 x double>``) applied to a 4-tuple of floats."""

    @intrinsic
    def call(typingctx, lanes):
        if not (isinstance(lanes, types.UniTuple) and lanes.count == _LANES and lanes.dtype == types.float64):
            return None
        signature = types.UniTuple(types.float64, _LANES)(lanes)

        def codegen(context, builder, sig, args):
            vector = ir.VectorType(ir.DoubleType(), _LANES)
            function = cgutils.get_or_insert_function(builder.module, ir.FunctionType(vector, [vector]), symbol)
            packed = ir.Constant(vector, ir.Undefined)
            for i in range(_LANES):
                packed = builder.insert_element(packed, builder.extract_value(args[0], i), ir.IntType(32)(i))
            result = builder.call(function, [packed])
            values = [builder.extract_element(result, ir.IntType(32)(i)) for i in range(_LANES)]
            return context.make_tuple(builder, sig.return_type, values)

        return signature, codegen

    return call


def _scalar_lanes(function):
    """``function`` (a libm function numba knows) applied lane by lane to a 4-tuple of floats."""

    @numba.njit(inline="always")
    def lanes(x):
        return function(x[0]), function(x[1]), function(x[2]), function(x[3])

    return lanes


if backend() == "libmvec":
    tanh4 = _vector_call(_SYMBOLS["tanh"])
    exp4 = _vector_call(_SYMBOLS["exp"])
    log1p4 = _vector_call(_SYMBOLS["log1p"])
    atan4 = _vector_call(_SYMBOLS["atan"])
    sin4 = _vector_call(_SYMBOLS["sin"])
    cos4 = _vector_call(_SYMBOLS["cos"])
else:
    tanh4 = _scalar_lanes(math.tanh)
    exp4 = _scalar_lanes(math.exp)  # overflow gives inf, as libmvec's
    log1p4 = _scalar_lanes(math.log1p)
    atan4 = _scalar_lanes(math.atan)
    sin4 = _scalar_lanes(math.sin)
    cos4 = _scalar_lanes(math.cos)
