"""Four-lane elementary functions (scenarios.vecmath) and the four-tyre Magic Formula built on them."""

from __future__ import annotations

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
from scenarios.vecmath import atan4, exp4, log1p4, sin4, tanh4
from vehicle import load_preset
from vehicle.tyre import MF_PDY1, mf_force, mf_force4

ROOT = Path(__file__).resolve().parent.parent
#: glibc states libmvec's results within 4 ulp of the exact value; libm's are within 1 ulp, so two
#: implementations may differ by up to 5 ulp. Measured on this machine: atan 2, sin 3 (ulp of libm's result).
ULP_BOUND = 5


def _lanes(function):
    """Compiled ``xs -> function applied four lanes at a time`` (``xs.size`` a multiple of 4)."""

    @numba.njit
    def apply(xs):
        out = np.empty_like(xs)
        for i in range(0, xs.size, 4):
            out[i], out[i + 1], out[i + 2], out[i + 3] = function((xs[i], xs[i + 1], xs[i + 2], xs[i + 3]))
        return out

    return apply


_atan_lanes = _lanes(atan4)
_sin_lanes = _lanes(sin4)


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


_OVERFLOW = [np.inf, -np.inf, 800.0, 0.0]


@pytest.mark.parametrize(("function", "reference", "xs", "edges"), [
    (tanh4, np.tanh, np.concatenate([np.linspace(-25.0, 25.0, 40_000), 10.0 ** np.linspace(-300.0, 2.0, 40_000)]),
     _OVERFLOW),
    (exp4, np.exp, np.linspace(-745.0, 709.0, 80_000), _OVERFLOW),
    (log1p4, np.log1p, np.concatenate([np.linspace(-0.999, 10.0, 40_000), 10.0 ** np.linspace(-300.0, 300.0, 40_000)]),
     [np.inf, 0.0, -0.0, 1e-300]),
], ids=["tanh", "exp", "log1p"])
def test_plant_lanes_agree_with_libm(function, reference, xs, edges):
    ref = reference(xs)
    got = _lanes(function)(xs)
    nonzero = ref != 0.0
    assert np.all(got[~nonzero] == 0.0)
    assert _ulps(got[nonzero], ref[nonzero]).max() <= ULP_BOUND
    with np.errstate(over="ignore"):
        np.testing.assert_array_equal(_lanes(function)(np.array(edges)), reference(np.array(edges)))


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


def backend_outputs(path: str) -> None:
    """Write this process's backend, cache digest and a set of model evaluations to ``path`` (npz).

    Run in subprocesses with and without ``FOMA_VECMATH=libm`` (the backend is fixed at import).
    """
    from steering import plant as SP
    from steering.parameters import load_plant_preset
    from vehicle import model as VM

    rng = np.random.default_rng(5)
    xs = np.concatenate([np.linspace(-20.0, 20.0, 4000), rng.normal(0.0, 30.0, 4000)])
    vehicle_p = load_preset("8x8_boxer_like").numeric()
    plant_p = load_plant_preset("paper")[0].numeric()
    x0 = SP.neutral_state(plant_p)
    plant_dx, vehicle_dx = [], []
    for _ in range(200):
        xp = x0 + rng.normal(0.0, 1.0, SP.N_STATES) * np.maximum(np.abs(x0), 1e-2) * 0.3
        up = np.array([rng.normal(0.0, 12.0), 0.0, rng.normal(0.0, 2.0), rng.normal(0.0, 50.0), 0.0])
        plant_dx.append(SP.derivatives(0.0, xp, up, plant_p))
        xv = VM.initial_state(12.0)
        xv[:VM.FORWARD_SPEED] += rng.normal(0.0, [0.5, 0.1, 1.0, 1.0, 1.0])
        xv[VM.ROLL_ANGLE:] = rng.normal(0.0, 0.03, VM.N_STATES - VM.ROLL_ANGLE)
        uv = rng.normal(0.0, [0.05, 1e4, 2e4, 1e4, 3e4, 0.5])
        vehicle_dx.append(np.concatenate(VM.evaluate(0.0, xv, uv, vehicle_p)))
    al = np.linspace(-0.3, 0.3, 400)
    fz = np.linspace(-1e3, 5e4, 400)
    lanes, scalar = _forces(al, fz, vehicle_p.mf_coefficients, 1.0)
    np.savez(path, backend=vecmath.backend(), digest=source_digest(), xs=xs, atan=_atan_lanes(xs),
             sin=_sin_lanes(xs), tyre_lanes=lanes, tyre_scalar=scalar, plant=np.array(plant_dx),
             vehicle=np.array(vehicle_dx))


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
    xs = scalar_backend["xs"]
    np.testing.assert_array_equal(scalar_backend["atan"], [math.atan(x) for x in xs])
    np.testing.assert_array_equal(scalar_backend["sin"], [math.sin(x) for x in xs])
    np.testing.assert_array_equal(scalar_backend["tyre_lanes"], scalar_backend["tyre_scalar"])
    if vecmath.backend() == "libmvec":
        assert str(scalar_backend["digest"]) != source_digest()


@pytest.mark.skipif(vecmath.backend() != "libmvec", reason="libmvec (glibc >= 2.35, AVX2) not available here")
def test_the_models_agree_across_backends(scalar_backend, tmp_path):
    vector = _outputs_in_subprocess(tmp_path, "libmvec", {})
    assert str(vector["backend"]) == "libmvec"
    # each derivative is a sum of terms with a few elementary functions of <= ULP_BOUND ulp each:
    # the difference is round-off, 1e-13 of the largest magnitude of that component over the set
    for key in ("plant", "vehicle"):
        a, b = scalar_backend[key], vector[key]
        scale = np.abs(a).max(axis=0) + 1e-300
        assert np.all(np.abs(a - b) <= 1e-13 * scale), key
        assert not np.array_equal(a, b)  # the vector path was taken


@pytest.mark.parametrize(("env", "message"), [
    ({"FOMA_VECMATH": "lbm"}, "FOMA_VECMATH: 'lbm' is not one of auto, libm, libmvec"),
    ({"FOMA_VECMATH": "libmvec", "NUMBA_CPU_NAME": "generic"}, "FOMA_VECMATH=libmvec: numba does not compile for"),
])
def test_a_bad_or_unmet_backend_choice_is_refused(env, message):
    """An unknown FOMA_VECMATH, or libmvec required where it cannot be called, is a ParameterError (no silent fallback)."""
    code = ("from scenarios.parameters import ParameterError\n"
            "try:\n    import scenarios.vecmath\nexcept ParameterError as exc:\n    print(exc)\n")
    base = {key: value for key, value in os.environ.items() if not key.startswith(("FOMA_VECMATH", "NUMBA_CPU"))}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120,
                         env={**base, **env, "PYTHONPATH": str(ROOT)}, check=True)
    assert out.stdout.startswith(message), out.stdout
