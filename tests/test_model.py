"""The model object: term sets parsed from names, the registry, speed scalings."""

import math
from dataclasses import replace

import numpy as np
import pytest

from shipid.errors import InputError
from shipid.manoeuvres import Turning
from shipid.model import (
    ABKOWITZ_40,
    ABKOWITZ_ASYMMETRIC,
    ABKOWITZ_REFERENCE,
    ASYMMETRY_TERMS,
    get_model,
    model_from_spec,
    term_from_name,
)
from shipid.simulate import simulate
from shipid.terms import TERMS
from support import asymmetric_mariner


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


ASYMMETRY = [name for names in ASYMMETRY_TERMS.values() for name in names]


def test_the_asymmetric_model_adds_the_terms_symmetry_removes():
    assert get_model("abkowitz-asymmetric") is ABKOWITZ_ASYMMETRIC
    assert ABKOWITZ_ASYMMETRIC.speed_scaling == "reference"
    names = ABKOWITZ_ASYMMETRIC.coefficient_names
    assert [n for n in names if n not in ASYMMETRY] == list(ABKOWITZ_REFERENCE.coefficient_names)
    assert len(names) == 39 + 15
    for name in ASYMMETRY:  # X odd, Y and N even in (v, r, delta), up to second order
        term = term_from_name(name)
        degree = sum(term.powers[1:])
        assert term.powers[0] == 0 and 1 <= degree <= 2
        assert degree % 2 == (1 if term.equation == "X" else 0), name


TURNS = [Turning(math.radians(20), "starboard"), Turning(math.radians(20), "port")]


def _mirror_gap(starboard, port):
    """Largest departure from mirror images: heading (rad), surge speed and yaw rate (SI)."""
    return max(
        np.abs(starboard.psi + port.psi).max(),
        np.abs(starboard.u - port.u).max(),
        np.abs(starboard.r + port.r).max(),
    )


def test_asymmetry_terms_zero_simulate_exactly_as_the_reference_model_and_mirror():
    asymmetric = asymmetric_mariner()
    reference = replace(
        asymmetric,
        model=ABKOWITZ_REFERENCE,
        coefficients={k: v for k, v in asymmetric.coefficients.items() if k not in ASYMMETRY},
    )
    ours = simulate(asymmetric, TURNS, duration=200)
    theirs = simulate(reference, TURNS, duration=200)
    for a, b in zip(ours, theirs, strict=True):
        np.testing.assert_array_equal(a.data, b.data)
    assert _mirror_gap(*ours) < 1e-12


def test_each_asymmetry_term_breaks_the_mirror_and_a_starboard_moment_tightens_that_turn():
    ship = asymmetric_mariner()
    base = ship.coefficient_vector()
    sets = []
    for name in ASYMMETRY:
        vector = base.copy()
        vector[ship.model.coefficient_names.index(name)] = 2e-4
        sets += [vector, vector]
    trials = simulate(ship, TURNS * len(ASYMMETRY), coefficients=np.array(sets), duration=200)
    gaps = {name: _mirror_gap(trials[2 * k], trials[2 * k + 1]) for k, name in enumerate(ASYMMETRY)}
    assert min(gaps.values()) > 1e-4, gaps
    starboard, port = trials[2 * ASYMMETRY.index("Ndd") : 2 * ASYMMETRY.index("Ndd") + 2]
    assert starboard.r[-1] > -port.r[-1] > 0  # Ndd delta^2 > 0 yaws to starboard either way
