"""Four-lane elementary functions (scenarios.vecmath) and the four-tyre Magic Formula built on them."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numba
import numpy as np
import pytest

from scenarios import vecmath
from scenarios.jit import source_digest
from scenarios.vecmath import atan4, sin4
from vehicle import load_preset
from vehicle.tyre import MF_PDY1, mf_force, mf_force4

ROOT = Path(__file__).resolve().parent.parent
#: glibc states libmvec's results within 4 ulp of the exact value; libm's are within 1 ulp, so two
#: implementations may differ by up to 5 ulp. Measured on this machine: atan 2, sin 3 (ulp of libm's result).
ULP_BOUND = 5


@numba.njit
def _atan_lanes(xs):
    out = np.empty_like(xs)
    for i in range(0, xs.size, 4):
        out[i], out[i + 1], out[i + 2], out[i + 3] = atan4((xs[i], xs[i + 1], xs[i + 2], xs[i + 3]))
    return out


@numba.njit
def _sin_lanes(xs):
    out = np.empty_like(xs)
    for i in range(0, xs.size, 4):
        out[i], out[i + 1], out[i + 2], out[i + 3] = sin4((xs[i], xs[i + 1], xs[i + 2], xs[i + 3]))
    return out


@numba.njit
def _forces(alpha, fz, c, mu):
    lanes = np.empty_like(alpha)
    scalar = np.empty_like(alpha)
    for i in range(0, alpha.size, 4):
        lanes[i], lanes[i + 1], lanes[i + 2], lanes[i + 3] = mf_force4(
            (alpha[i], alpha[i + 1], alpha[i + 2], alpha[i + 3]), (fz[i], fz[i + 1], fz[i + 2], fz[i + 3]), c, mu)
        for j in range(4):
            scalar[i + j] = mf_force(alpha[i + j], fz[i + j], c, mu)
    return lanes, scalar


def _ulps(got: np.ndarray, ref: np.ndarray) -> np.ndarray:
    return np.abs(got - ref) / np.spacing(np.abs(ref))


def test_atan_lanes_agree_with_libm():
    rng = np.random.default_rng(0)
    xs = np.concatenate([
        rng.uniform(-10.0, 10.0, 100_000),
        10.0 ** rng.uniform(-300.0, 300.0, 100_000) * rng.choice([-1.0, 1.0], 100_000),
        [0.0, -0.0, np.inf, -np.inf, 1e-320, -1e-320, 1.0, -1.0],
    ])
    got = _atan_lanes(xs)
    assert _ulps(got, np.arctan(xs)).max() <= ULP_BOUND
    assert np.isnan(_atan_lanes(np.array([np.nan, 0.0, 1.0, 2.0]))[0])


def test_sin_lanes_agree_with_libm():
    rng = np.random.default_rng(1)
    # the tyre's arguments are |C_y atan(.)| < 2.4; far arguments check the range reduction
    xs = np.concatenate([rng.uniform(-4.0, 4.0, 100_000), rng.uniform(-1e5, 1e5, 100_000),
                         [0.0, -0.0, 1e-310, math.pi, -math.pi / 2]])
    xs = np.concatenate([xs, np.zeros(-xs.size % 4)])
    ref = np.sin(xs)
    got = _sin_lanes(xs)
    # absolute at the scale of the argument's ulp near the zeros of sin (pi): 5 ulp of |ref| or 1e-16
    assert np.all(np.abs(got - ref) <= np.maximum(ULP_BOUND * np.spacing(np.abs(ref)), 1e-16))


def test_four_tyre_force_equals_the_scalar_force():
    p = load_preset("8x8_boxer_like").numeric()
    c = p.mf_coefficients
    rng = np.random.default_rng(2)
    n = 40_000
    alpha = rng.normal(0.0, 0.15, n)
    fz = rng.uniform(-5e3, 6e4, n)  # includes lifted wheels (fz <= 0: force exactly 0)
    fz[::7] = 0.0
    for mu in (1.0, 0.4):
        lanes, scalar = _forces(alpha, fz, c, mu)
        assert np.all(lanes[fz <= 0.0] == 0.0)
        # three elementary functions within ULP_BOUND each, on a force of at most the peak
        # D_y ~ mu F_z PDY1 (twice that bounds the load sensitivity): a few 1e-16 of that peak
        peak = 2.0 * abs(c[MF_PDY1]) * mu * np.maximum(fz, 0.0) + 1.0
        assert np.all(np.abs(lanes - scalar) <= 1e-14 * peak)


def _probe(env_extra: dict[str, str]) -> dict:
    code = (
        "import json, math; import numpy as np; from scenarios import vecmath; from scenarios.jit import source_digest;"
        "from tests.test_vecmath import _atan_lanes, _forces; from vehicle import load_preset;"
        "xs = np.linspace(-20.0, 20.0, 4000); a = _atan_lanes(xs);"
        "p = load_preset('8x8_boxer_like').numeric(); al = np.linspace(-0.3, 0.3, 400); fz = np.linspace(-1e3, 5e4, 400);"
        "l, s = _forces(al, fz, p.mf_coefficients, 1.0);"
        "print(json.dumps({'backend': vecmath.backend(), 'digest': source_digest(),"
        " 'atan_exact': bool(np.array_equal(a, [math.atan(x) for x in xs])), 'tyre_exact': bool(np.array_equal(l, s))}))"
    )
    env = {**os.environ, **env_extra, "PYTHONPATH": str(ROOT)}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=ROOT, timeout=600, check=False)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_forcing_the_scalar_backend_gives_libm_bit_for_bit_and_its_own_cache():
    scalar = _probe({"FOMA_VECMATH": "libm"})
    assert scalar["backend"] == "libm"
    assert scalar["atan_exact"] and scalar["tyre_exact"]
    if vecmath.backend() == "libmvec":
        assert scalar["digest"] != source_digest()


@pytest.mark.skipif(vecmath.backend() != "libmvec", reason="libmvec (glibc >= 2.35, AVX2) not available here")
def test_the_vector_backend_is_used_where_available():
    assert _probe({})["backend"] == "libmvec"
