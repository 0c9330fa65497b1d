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
