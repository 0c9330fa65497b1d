"""The model object: term sets parsed from names, the registry, speed scalings."""

import numpy as np
import pytest

from shipid.errors import InputError
from shipid.model import (
    ABKOWITZ_40,
    ABKOWITZ_REFERENCE,
    get_model,
    model_from_spec,
    term_from_name,
)
from shipid.terms import TERMS


def test_every_abkowitz_name_parses_to_its_own_monomial():
    for term in TERMS:
        parsed = term_from_name(term.name)
        assert (parsed.equation, parsed.powers) == (term.equation, term.powers)


@pytest.mark.parametrize(
    ("name", "powers"),
    [
        ("Xuvr", (1, 1, 1, 0)),
        ("Nrrr", (0, 0, 3, 0)),
        ("Y0uuu", (3, 0, 0, 0)),
        ("Nvrd", (0, 1, 1, 1)),
    ],
)
def test_names_outside_the_table_parse(name, powers):
    term = term_from_name(name)
    assert term.powers == powers
    assert term.equation == name[0]


@pytest.mark.parametrize("name", ["Zv", "X", "Yq", "Nz1", "Y"])
def test_bad_names_are_refused_by_name(name):
    with pytest.raises(InputError, match=repr(name).replace("'", ".")):
        term_from_name(name)


def test_registry():
    assert get_model("abkowitz-40") is ABKOWITZ_40
    assert ABKOWITZ_40.n_coefficients == 40
    assert ABKOWITZ_REFERENCE.speed_scaling == "reference"
    assert "Xuuu" not in ABKOWITZ_REFERENCE.coefficient_names
    with pytest.raises(InputError, match="unknown model 'mmg'"):
        get_model("mmg")


def test_table_spec_drops_terms_and_sets_the_scaling():
    model = model_from_spec({"drop": ["Y0", "Y0u", "Y0uu", "N0", "N0u", "N0uu"]})
    assert model.n_coefficients == 34
    assert model.speed_scaling == "instantaneous"
    listed = model_from_spec(
        {"terms": ["Nr", "Xu", "Yv", "Nv", "Yr"], "speed_scaling": "reference"}
    )
    assert listed.coefficient_names == ("Xu", "Yv", "Yr", "Nr", "Nv")
    assert listed.kernel_tables()[1].tolist() == [0, 1, 1, 2, 2]


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ({"drop": ["Xq"]}, "not in the model"),
        ({"terms": ["Xu", "Xu"]}, "repeats"),
        ({"terms": ["Xu", "Yv"]}, "no term in the N equation"),
        ({"terms": ["Xu", "Yv", "Nv", "Yvu", "Y0vu"]}, "same monomial"),
        ({"speed_scaling": "froude"}, "speed_scaling 'froude'"),
        ({"bse": "abkowitz-40"}, "unknown key"),
        ({"terms": "Xu"}, "list of coefficient names"),
    ],
)
def test_bad_table_specs_name_the_problem(spec, message):
    with pytest.raises(InputError, match=message):
        model_from_spec(spec)


def test_vector_names_missing_and_unknown():
    values = dict.fromkeys(ABKOWITZ_REFERENCE.coefficient_names, 1.0)
    assert ABKOWITZ_REFERENCE.vector(values).shape == (39,)
    with pytest.raises(InputError, match="missing Xuuu"):
        ABKOWITZ_40.vector(values)
    with pytest.raises(InputError, match="not in the model: Xuuu"):
        ABKOWITZ_REFERENCE.vector({**values, "Xuuu": 0.0})


def test_primes_of_both_scalings():
    u, v, r = np.array([4.0, 8.0]), np.array([3.0, 0.0]), np.array([0.1, 0.0])
    up, vp, rp, speed = ABKOWITZ_40.primes(u, v, r, U0=8.0, L=100.0)
    np.testing.assert_allclose(speed, [5.0, 8.0])
    np.testing.assert_allclose(up, [-0.8, 0.0])
    up, vp, rp, speed = ABKOWITZ_REFERENCE.primes(u, v, r, U0=8.0, L=100.0)
    np.testing.assert_allclose(up, [-0.5, 0.0])
    np.testing.assert_allclose(vp, [3 / 8, 0.0])
    np.testing.assert_allclose(rp, [10 / 8, 0.0])


def test_spec_round_trip_gives_the_registered_or_an_equal_custom_model():
    assert model_from_spec(ABKOWITZ_REFERENCE.to_spec()) is ABKOWITZ_REFERENCE
    custom = model_from_spec({"drop": ["Xuuu", "Y0"], "speed_scaling": "reference"})
    again = model_from_spec(custom.to_spec())
    assert again.coefficient_names == custom.coefficient_names
    assert again.speed_scaling == "reference"
