import numpy as np
import pytest

from shipid.terms import COEFFICIENT_NAMES, TERMS, kernel_tables, terms_of

# The names of ../shared/notes/mariner.md, typed independently of the package's table.
MARINER_NAMES = [
    *"Xu Xuu Xuuu Xvv Xrr Xrv Xdd Xudd Xvd Xuvd".split(),
    *"Yv Yr Yvvv Yvvr Yvu Yru Yd Yddd Yud Yuud Yvdd Yvvd Y0 Y0u Y0uu".split(),
    *"Nv Nr Nvvv Nvvr Nvu Nru Nd Nddd Nud Nuud Nvdd Nvvd N0 N0u N0uu".split(),
]


def test_forty_terms_with_the_reference_names_in_paper_order():
    assert list(COEFFICIENT_NAMES) == MARINER_NAMES
    assert [len(terms_of(eq)) for eq in "XYN"] == [10, 15, 15]


def test_columns_follow_the_paper_equations():
    columns = {t.name: t.column for t in TERMS}
    assert columns["Xrv"] == "v*r"
    assert columns["Xudd"] == "u*delta^2"
    assert columns["Xuvd"] == "u*v*delta"
    assert columns["Yvvr"] == "v^2*r"
    assert columns["Nuud"] == "u^2*delta"
    assert columns["Yvdd"] == "v*delta^2"
    assert columns["N0"] == "1"
    assert all(t.meaning for t in TERMS)


def test_kernel_tables_follow_the_term_table():
    powers, equation = kernel_tables(TERMS)
    assert powers.shape == (40, 4) and equation.shape == (40,)
    assert powers.dtype == equation.dtype == np.int64
    k = COEFFICIENT_NAMES.index("Nvvr")
    assert list(powers[k]) == [0, 2, 1, 0] and equation[k] == 2


def monomial_forces(terms, coef, primed):
    """X', Y', N' by numpy: each term's coefficient times its monomial of (u', v', r', d)."""
    expected = {"X": 0.0, "Y": 0.0, "N": 0.0}
    for c, term in zip(coef, terms, strict=True):
        expected[term.equation] += c * np.prod(np.power(primed, term.powers))
    return list(expected.values())


@pytest.mark.parametrize("keep", [slice(None), slice(0, 40, 3)])
def test_compiled_polynomial_evaluates_the_table(keep):
    from shipid.dynamics import polynomial_forces

    terms = TERMS[keep]  # the full set and a smaller one with other exponents' mix
    rng = np.random.default_rng(0)
    for _ in range(5):
        coef, primed = rng.standard_normal(len(terms)), rng.standard_normal(4)
        np.testing.assert_allclose(
            polynomial_forces(*primed, coef, *kernel_tables(terms)),
            monomial_forces(terms, coef, primed),
            rtol=1e-13,
        )
