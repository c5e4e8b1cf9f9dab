"""Finite-time Lyapunov exponents: the running estimate and the block standard error against
direct sums, against a known scatter, and on the engine's period-by-period tangent."""

import math

import numpy as np
import pytest

from gearctl.engine import engine
from gearctl.errors import InputError
from gearctl.sweeps import finite_time_lyapunov, lyapunov_spectrum, sweep

SEC32 = {"eps": 2.51, "Fm": 0.063, "Fah": 0.02, "zeta": 0.34, "Omega": 1.2}


def test_against_direct_sums():
    rng = np.random.default_rng(3)
    ell, T = rng.normal(0.1, 0.5, 101), rng.uniform(1.0, 3.0, 101)
    r = finite_time_lyapunov(ell, T, blocks=7)
    running = [sum(ell[: m + 1]) / sum(T[: m + 1]) for m in range(101)]
    np.testing.assert_allclose(r.running, running, rtol=1e-12)
    assert r.value == pytest.approx(sum(ell) / sum(T), rel=1e-13)
    assert r.value == pytest.approx(lyapunov_spectrum([sum(ell)], T)[0], rel=1e-13)
    edges = [0, 15, 30, 45, 59, 73, 87, 101]  # 101 = 3 x 15 + 4 x 14, the longer blocks first
    blocks = [sum(ell[a:b]) / sum(T[a:b]) for a, b in zip(edges, edges[1:])]
    np.testing.assert_allclose(r.block_values, blocks, rtol=1e-12)
    mean = sum(blocks) / 7
    sd = math.sqrt(sum((v - mean) ** 2 for v in blocks) / 6)
    assert r.stderr == pytest.approx(sd / math.sqrt(7), rel=1e-12)
    half = running[50:]
    assert r.spread == pytest.approx(max(half) - min(half), rel=1e-12)
    assert r.periods == 101 and r.blocks == 7 and r.time[-1] == pytest.approx(sum(T))


def test_stderr_is_the_scatter_of_the_mean():
    # independent periods: the standard error of the mean is sigma / (T sqrt(M))
    rng = np.random.default_rng(11)
    M, T, sigma = 20000, 2.0, 0.4
    ell = rng.normal(0.06 * T, sigma, M)
    r = finite_time_lyapunov(ell, np.full(M, T), blocks=40)
    expected = sigma / (T * math.sqrt(M))
    assert 0.7 * expected < r.stderr < 1.3 * expected
    assert abs(r.value - 0.06) < 4 * expected
    assert math.isnan(finite_time_lyapunov(ell, np.full(M, T), blocks=1).stderr)


def test_bad_input():
    with pytest.raises(InputError, match="segments"):
        finite_time_lyapunov([0.1, 0.2], [1.0])
    with pytest.raises(InputError, match="blocks = 3"):
        finite_time_lyapunov([0.1, 0.2], [1.0, 1.0], blocks=3)


def test_period_by_period_tangent_on_the_engine(wang):
    """Carrying the orthonormal frame from one engine call to the next gives each period's
    logarithms; their sum is the one-call exponent and the two exponents add to -2 zeta."""
    p = wang.parameter_values(dict(wang.defaults, **SEC32))[None, :]
    eng, N, K, T = engine(wang), 144, 60, 2 * math.pi / 1.2
    x = eng.run(np.zeros((1, 2)), p, steps_per_period=N, count=300 * N).x
    one = eng.run(x, p, steps_per_period=N, count=K * N, k0=300 * N, tangent="x", lyapunov=True)
    S, logs = np.eye(2)[None], []
    for k in range(K):
        r = eng.run(
            x, p, steps_per_period=N, count=N, k0=(300 + k) * N, tangent="x", S0=S, lyapunov=True
        )
        x, S = r.x, r.tangent
        logs.append(r.logs[0])
    logs = np.array(logs)
    est = [finite_time_lyapunov(logs[:, i], np.full(K, T), blocks=6) for i in (0, 1)]
    np.testing.assert_allclose(logs.sum(axis=0), one.logs[0], rtol=1e-12)
    assert est[0].value + est[1].value == pytest.approx(-2 * 0.34, abs=1e-6)  # Liouville
    swept = sweep(
        wang,
        "eps",
        [2.51],
        {k: v for k, v in SEC32.items() if k != "eps"},
        start="fresh",
        transient=300,
        periods=K,
    )
    assert est[0].value == pytest.approx(swept.points[0].lyapunov, rel=1e-12)
    assert est[0].stderr > 0 and est[0].spread > 0
