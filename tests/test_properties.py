"""Property-based checks of the small pieces everything rests on (hypothesis)."""
import numpy as np
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from octrans.nlp import Layout
from octrans.sparse import FixedPattern


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 4), st.integers(1, 5)), min_size=1, max_size=5), st.integers(0, 2**31 - 1))
def test_layout_pack_unpack_round_trip(shapes, seed):
    rng = np.random.default_rng(seed)
    L = Layout()
    values = {}
    for k, (r, c) in enumerate(shapes):
        scale = rng.uniform(0.1, 10.0, size=(r, 1))
        L.add(f"b{k}", (r, c), scale)
        values[f"b{k}"] = rng.normal(size=(r, c))
    z = L.pack(values)
    assert z.size == L.size == sum(r * c for r, c in shapes)
    for name, v in values.items():
        np.testing.assert_allclose(L.unpack(z, name), v, rtol=1e-12, atol=1e-12)
    user = np.concatenate([values[n].ravel(order="F") for n in values])
    np.testing.assert_allclose(z * L.scale_vector(), user, rtol=1e-12, atol=1e-12)  # z is scaled


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 30), st.integers(1, 30), st.floats(0.05, 0.8), st.integers(0, 2**31 - 1))
def test_fixed_pattern_scatters_any_sub_pattern(m, n, density, seed):
    rng = np.random.default_rng(seed)
    pattern = sp.random(m, n, density=density, random_state=seed, format="csc")
    pattern.data[:] = 1.0
    fp = FixedPattern(pattern)
    sub = pattern.multiply(rng.uniform(size=(m, n)) < 0.5).tocsc()
    sub.data = rng.normal(size=sub.nnz)
    back = fp.matrix(fp.values(sub))
    np.testing.assert_allclose(back.toarray(), sub.toarray())
    assert back.nnz == fp.nnz  # the pattern is kept whole (OSQP's fixed sparsity)


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(["lg", "lgr", "lgl"]), st.integers(2, 40), st.integers(0, 2**31 - 1))
def test_quadrature_integrates_random_polynomials_to_its_degree(kind, n, seed):
    from numpy.polynomial import legendre

    from octrans.nodes import quadrature_rule

    x, w = quadrature_rule(kind, n)
    degree = {"lg": 2 * n - 1, "lgr": 2 * n - 2, "lgl": 2 * n - 3}[kind]
    coef = np.random.default_rng(seed).normal(size=degree + 1)
    exact = 2 * coef[0]  # only P0 has a nonzero integral over [-1, 1]
    assert abs(w @ legendre.legval(x, coef) - exact) < 1e-11 * max(1.0, np.abs(coef).sum())
