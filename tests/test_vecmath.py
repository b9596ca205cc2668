"""Four-lane elementary functions (scenarios.core.vecmath) and the steering plant that uses them."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numba
import numpy as np
import pytest

from scenarios.core import vecmath
from scenarios.core.jit import compiled_digest
from scenarios.core.vecmath import atan4, cos4, exp4, log1p4, sin4, tanh4

ROOT = Path(__file__).resolve().parent.parent
#: glibc states libmvec's results within 4 ulp of the exact value; libm's are within 1 ulp, so the
#: two may differ by up to 5 ulp. Measured on this machine: tanh 2, exp 3, log1p 2, atan 1, sin 3, cos 3 (ulp of
#: libm's result).
ULP_BOUND = 5
_OVERFLOW = [np.inf, -np.inf, 800.0, 0.0]
CASES = [
    (tanh4, np.tanh, np.concatenate([np.linspace(-25.0, 25.0, 40_000), 10.0 ** np.linspace(-300.0, 2.0, 40_000)]),
     _OVERFLOW),
    (exp4, np.exp, np.linspace(-745.0, 709.0, 80_000), _OVERFLOW),
    (log1p4, np.log1p, np.concatenate([np.linspace(-0.999, 10.0, 40_000), 10.0 ** np.linspace(-300.0, 300.0, 40_000)]),
     [np.inf, 0.0, -0.0, 1e-300]),
    (atan4, np.arctan, np.concatenate([np.linspace(-50.0, 50.0, 40_000), 10.0 ** np.linspace(-300.0, 300.0, 40_000)]),
     [np.inf, -np.inf, 0.0, 1e-300]),
    (sin4, np.sin, np.concatenate([np.linspace(-3.0, 3.0, 40_000), 10.0 ** np.linspace(-300.0, 0.0, 40_000)]),
     [0.0, -0.0, 1e-300, 1e-20]),
    (cos4, np.cos, np.linspace(-1.5, 1.5, 80_000), [0.0, -0.0, 1e-300, 1e-20]),
]
IDS = ["tanh", "exp", "log1p", "atan", "sin", "cos"]


def _lanes(function):
    """Compiled ``xs -> function applied four lanes at a time`` (``xs.size`` a multiple of 4)."""

    @numba.njit
    def apply(xs):
        out = np.empty_like(xs)
        for i in range(0, xs.size, 4):
            out[i], out[i + 1], out[i + 2], out[i + 3] = function((xs[i], xs[i + 1], xs[i + 2], xs[i + 3]))
        return out

    return apply


def _ulps(got: np.ndarray, ref: np.ndarray) -> np.ndarray:
    return np.abs(got - ref) / np.spacing(np.abs(ref))


@pytest.mark.parametrize(("function", "reference", "xs", "edges"), CASES, ids=IDS)
def test_lanes_agree_with_libm(function, reference, xs, edges):
    ref = reference(xs)
    got = _lanes(function)(xs)
    nonzero = ref != 0.0
    assert np.all(got[~nonzero] == 0.0)
    assert _ulps(got[nonzero], ref[nonzero]).max() <= ULP_BOUND
    with np.errstate(over="ignore"):
        np.testing.assert_array_equal(_lanes(function)(np.array(edges)), reference(np.array(edges)))


def backend_outputs(path: str) -> None:
    """Write this process's backend, cache digest, the lanes of :data:`CASES` and plant derivatives
    at random states to ``path`` (npz). Run in subprocesses: the backend is fixed at import."""
    from steering import plant as SP
    from steering.parameters import load_plant_preset

    rng = np.random.default_rng(5)
    p = load_plant_preset("paper")[0].numeric()
    x0 = SP.neutral_state(p)
    dx = []
    for _ in range(400):
        x = x0 + rng.normal(0.0, 0.3, SP.N_STATES) * np.maximum(np.abs(x0), 1e-2)
        u = np.array([rng.normal(0.0, 12.0), 0.0, rng.normal(0.0, 2.0), rng.normal(0.0, 50.0), 0.0])
        dx.append(SP.derivatives(0.0, x, u, p))
    lanes = {name: _lanes(function)(xs) for name, (function, _, xs, _) in zip(IDS, CASES, strict=True)}
    np.savez(path, backend=vecmath.backend(), digest=compiled_digest(), plant=np.array(dx), **lanes)


def _outputs_in_subprocess(tmp_path: Path, name: str, env_extra: dict[str, str]) -> dict[str, np.ndarray]:
    path = tmp_path / f"{name}.npz"
    code = f"from tests.test_vecmath import backend_outputs; backend_outputs({str(path)!r})"
    env = {key: value for key, value in os.environ.items() if key != "FOMA_VECMATH"}
    env.update(env_extra, PYTHONPATH=str(ROOT))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=ROOT,
                         timeout=600, check=False)
    assert out.returncode == 0, out.stderr
    with np.load(path) as data:
        return {k: data[k] for k in data.files}


@pytest.fixture(scope="module")
def scalar_backend(tmp_path_factory) -> dict[str, np.ndarray]:
    return _outputs_in_subprocess(tmp_path_factory.mktemp("libm"), "libm", {"FOMA_VECMATH": "libm"})


def test_forcing_the_scalar_backend_gives_libm_bit_for_bit_and_its_own_cache(scalar_backend):
    assert str(scalar_backend["backend"]) == "libm"
    for name, (_, _, xs, _) in zip(IDS, CASES, strict=True):
        scalar = {"tanh": math.tanh, "exp": math.exp, "log1p": math.log1p, "atan": math.atan, "sin": math.sin,
                  "cos": math.cos}[name]
        np.testing.assert_array_equal(scalar_backend[name], [scalar(x) for x in xs])
    if vecmath.backend() == "libmvec":
        assert str(scalar_backend["digest"]) != compiled_digest()


@pytest.mark.skipif(vecmath.backend() != "libmvec", reason="libmvec (glibc >= 2.35, AVX2) not available here")
def test_the_plant_agrees_across_backends(scalar_backend, tmp_path):
    vector = _outputs_in_subprocess(tmp_path, "libmvec", {})
    assert str(vector["backend"]) == "libmvec"
    a, b = scalar_backend["plant"], vector["plant"]
    # each derivative is a sum of terms with at most two elementary functions of <= ULP_BOUND ulp:
    # round-off, 1e-13 of the largest magnitude of that component over the set (sums of terms that
    # cancel lose the relative figure, so the scale is per component, not per value)
    scale = np.abs(a).max(axis=0) + 1e-300
    assert np.all(np.abs(a - b) <= 1e-13 * scale)
    assert not np.array_equal(a, b)  # the vector path was taken
