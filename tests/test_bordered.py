"""The LU of sparse matrices with a dense border (octrans.solvers.bordered), against dense
numpy solves."""
import numpy as np
import scipy.sparse as sp

from octrans.solvers.bordered import BorderedLU, dense_indices, factorise, solve_normal_equations


def kkt_with_final_time(n_nodes: int, seed: int = 0):
    """A KKT matrix [[H, J'], [J, -1e-11 I]] of a chain of nodes (states coupled to their
    neighbours) whose last variable, like a free final time, enters every constraint row."""
    rng = np.random.default_rng(seed)
    n = 3 * n_nodes + 1
    m = 2 * (n_nodes - 1)
    H = sp.diags(rng.uniform(0.5, 2.0, n)).tolil()
    J = sp.lil_matrix((m, n))
    for k in range(n_nodes - 1):
        for r in range(2):
            row = 2 * k + r
            J[row, 3 * k:3 * k + 6] = rng.normal(size=6)
            J[row, n - 1] = rng.normal()
    J = sp.csr_matrix(J)
    K = sp.bmat([[H, J.T], [J, -1e-11 * sp.identity(m)]], format="csc")
    return K, J


def test_the_final_time_is_the_border_and_the_solve_matches_numpy():
    K, _ = kkt_with_final_time(300)
    dense = dense_indices(K)
    assert dense.tolist() == [3 * 300]  # the final time's row and column, nothing else
    lu = factorise(K)
    assert isinstance(lu, BorderedLU)
    rhs = np.random.default_rng(1).normal(size=K.shape[0])
    expected = np.linalg.solve(K.toarray(), rhs)
    assert np.allclose(lu.solve(rhs), expected, rtol=1e-8, atol=1e-8 * np.abs(expected).max())


def test_a_singular_sparse_part_falls_back_to_the_plain_lu():
    """With the final time's column the only one that makes the system regular (every row's
    other entries zero), the border cannot be eliminated, and SuperLU of the whole matrix
    solves it."""
    n = 80
    K = sp.lil_matrix((n, n))
    K[np.arange(n - 1), np.arange(n - 1)] = 1.0
    K[0, 0] = 0.0
    K[0, n - 1] = K[n - 1, 0] = 1.0
    K[np.arange(1, n - 1), n - 1] = 1.0
    K[n - 1, np.arange(1, n - 1)] = 1.0
    K = sp.csc_matrix(K)
    assert dense_indices(K).tolist() == [n - 1]
    lu = factorise(K)
    assert not isinstance(lu, BorderedLU)
    rhs = np.arange(n, dtype=float)
    assert np.allclose(K @ lu.solve(rhs), rhs)


def test_normal_equations_with_a_dense_column_match_numpy():
    _, J = kkt_with_final_time(200, seed=2)
    rhs = np.random.default_rng(3).normal(size=J.shape[0])
    delta = 1e-8
    JJ = (J @ J.T).toarray() + delta * np.eye(J.shape[0])
    expected = np.linalg.solve(JJ, rhs)
    got = solve_normal_equations(J, rhs, delta)
    assert np.allclose(got, expected, rtol=1e-7, atol=1e-9 * np.abs(expected).max())
