from shipid.terms import COEFFICIENT_NAMES, TERMS, terms_of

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


def test_compiled_polynomial_is_the_one_the_table_generates():
    import ast
    import inspect

    from shipid import dynamics
    from shipid.terms import force_polynomial_source

    def body(source):
        function = ast.parse(source).body[0]
        function.decorator_list = []
        return ast.dump(function)

    compiled = inspect.getsource(dynamics.polynomial_forces.py_func)
    assert body(compiled) == body(force_polynomial_source())


def test_compiled_polynomial_evaluates_the_table():
    import numpy as np

    from shipid.dynamics import polynomial_forces

    rng = np.random.default_rng(0)
    coef, (up, vp, rp, delta) = rng.standard_normal(40), rng.standard_normal(4)
    values = dict(zip("uvrd", (up, vp, rp, delta), strict=True))
    expected = {"X": 0.0, "Y": 0.0, "N": 0.0}
    for c, term in zip(coef, TERMS, strict=True):
        expected[term.equation] += c * np.prod(
            [values[k] ** p for k, p in zip("uvrd", term.powers, strict=True)]
        )
    np.testing.assert_allclose(
        polynomial_forces(up, vp, rp, delta, coef), list(expected.values()), rtol=1e-13
    )
