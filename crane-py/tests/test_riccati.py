"""crane.riccati.hinf against scipy's CARE solver and the equation itself."""

import numpy as np
import pytest
import scipy.linalg

import crane


def _system(n, m, seed):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n))
    B = rng.normal(size=(n, m))
    C = rng.normal(size=(n, n))
    Q = C @ C.T + n * np.eye(n)
    return A, B, Q


@pytest.mark.parametrize("n, m, seed", [(2, 1, 1), (4, 2, 2), (8, 2, 3), (6, 3, 4)])
def test_lqr_limit_equals_scipy_care(n, m, seed):
    """At rho = inf, A'P + PA + Q - (2/r) P B B' P = 0: the CARE with R = r/2."""
    A, B, Q = _system(n, m, seed)
    r = 0.3
    P, K = crane.riccati.hinf(A, B, np.eye(n), Q, r, np.inf)
    ref = scipy.linalg.solve_continuous_are(A, B, Q, (r / 2) * np.eye(m))
    assert np.allclose(P, ref, rtol=1e-9, atol=1e-9 * np.abs(ref).max())
    assert np.allclose(K, B.T @ P / r, rtol=1e-12, atol=1e-12)
    # A very large rho is the same limit.
    P2, _ = crane.riccati.hinf(A, B, np.eye(n), Q, r, 1e12)
    assert np.allclose(P2, ref, rtol=1e-8, atol=1e-8 * np.abs(ref).max())


def test_hinf_solves_its_equation_and_stabilizes():
    A, B, Q = _system(4, 2, 7)
    L = np.eye(4)
    r, rho = 0.5, 20.0
    P, K = crane.riccati.hinf(A, B, L, Q, r, rho)
    S = (2 / r) * B @ B.T - (1 / rho**2) * L @ L.T
    res = A.T @ P + P @ A + Q - P @ S @ P
    assert np.abs(res).max() < 1e-8 * np.abs(P).max()
    assert np.all(np.linalg.eigvalsh(P) > 0)
    assert np.all(np.linalg.eigvals(A - S @ P).real < 0)
    # The bound costs: P is larger than the LQR one.
    P0, _ = crane.riccati.hinf(A, B, L, Q, r, np.inf)
    assert np.all(np.linalg.eigvalsh(P - P0) > 0)


def test_rho_below_rho_min_is_a_computation_error():
    A, B, Q = _system(4, 2, 8)
    with pytest.raises(crane.ComputationError):
        crane.riccati.hinf(A, B, np.eye(4), Q, 0.5, 1e-3)


def test_bad_input():
    A, B, Q = _system(3, 1, 9)
    with pytest.raises(crane.InputError):
        crane.riccati.hinf(A[:2], B, None, Q, 1.0, 2.0)
    with pytest.raises(crane.InputError):
        crane.riccati.hinf(A, B[:2], None, Q, 1.0, 2.0)
    with pytest.raises(crane.InputError):
        crane.riccati.hinf(A, B, None, Q, -1.0, 2.0)
    with pytest.raises(crane.InputError):
        crane.riccati.hinf(A, B, None, np.full((3, 3), np.nan), 1.0, 2.0)
    with pytest.raises(crane.InputError):
        crane.riccati.hinf(A.astype(complex), B, None, Q, 1.0, 2.0)
    with pytest.raises(crane.InputError):
        crane.riccati.hinf(np.eye(crane.riccati.MAX_N + 1), np.ones((crane.riccati.MAX_N + 1, 1)), None,
                           np.eye(crane.riccati.MAX_N + 1), 1.0, 2.0)
