"""The fast AFT Jacobian (Fourier coefficients of df/dx and a gather) against the plain product."""

import numpy as np
import pytest

from gearctl.model.files import load_model
from gearctl.orbits import HarmonicBalance
from gearctl.orbits.harmonic import HarmonicBalanceProblem


@pytest.mark.parametrize("H", [1, 2, 5, 16])
def test_jacobian_blocks_equal_the_synthesis_product(H):
    """omega D - (P x I) blockdiag(A_j) (E x I) for random A_j, the plain way, to round-off."""
    model = load_model("wang2017")
    disc = HarmonicBalanceProblem(model, 1, HarmonicBalance(harmonics=H), H)
    A = np.random.default_rng(H).standard_normal((disc.N, disc.n, disc.n))
    p = model.parameter_values(None)
    n, n_c = disc.n, disc.n_c
    big_P, big_E = np.kron(disc.P, np.eye(n)), np.kron(disc.E, np.eye(n))
    blocks = np.zeros((disc.N * n, disc.N * n))
    for j in range(disc.N):
        blocks[j * n : (j + 1) * n, j * n : (j + 1) * n] = A[j]
    expected = disc.omega(p) * np.kron(disc.D, np.eye(n)) - big_P @ blocks @ big_E
    J = disc._jacobian_plain(p, A)
    assert J.shape == (n_c * n, n_c * n)
    assert np.abs(J - expected).max() < 1e-12 * np.abs(expected).max()


def test_grid_evaluation_shared_between_kinds():
    """A Jacobian evaluation at a point serves the residual there (same values, no new call)."""
    model = load_model("wang2017")
    disc = HarmonicBalanceProblem(model, 1, HarmonicBalance(harmonics=4), 4)
    p = model.parameter_values(None)
    u = np.zeros(1)
    w = np.random.default_rng(0).standard_normal(disc.n_c * disc.n) * 1e-3
    full = disc._grid(2, w, p, u)
    fresh = HarmonicBalanceProblem(model, 1, HarmonicBalance(harmonics=4), 4)
    assert disc._grid(0, w, p, u)[0] is full[0]
    np.testing.assert_allclose(disc.residual(w, p, u), fresh.residual(w, p, u), rtol=0, atol=0)
