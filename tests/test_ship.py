import json
import math
import tomllib

import numpy as np
import pytest

from shipid import InputError, load_coefficients, load_ship
from shipid.model import ABKOWITZ_REFERENCE
from shipid.ship import RudderLimits, parse_ship
from shipid.terms import COEFFICIENT_NAMES


def test_mariner_particulars_and_coefficients(mariner):
    assert mariner.L == 160.93 and mariner.U0 == 7.7175
    assert (mariner.m, mariner.Iz, mariner.xG) == (798e-5, 39.2e-5, -0.023)
    # the values the paper misprints (Table IV/V) are the true ones here
    assert mariner.coefficients["Yvvv"] == pytest.approx(-8078e-5)
    assert mariner.coefficients["Yvvr"] == pytest.approx(15356e-5)
    assert mariner.coefficients["Nvvv"] == pytest.approx(1636e-5)
    assert mariner.rudder.max_angle == pytest.approx(math.radians(40))
    assert mariner.rudder.max_rate == pytest.approx(math.radians(5))
    assert len(mariner.coefficient_vector()) == 40


def test_mariner_file_loads_exactly_its_prime_values(mariner):
    document = tomllib.loads(_mariner_text())
    assert (mariner.m, mariner.Iz, mariner.xG) == tuple(document["mass"].values())
    assert dict(mariner.added_mass) == document["added_mass"]
    assert dict(mariner.coefficients) == document["coefficients"]
    assert dict(mariner.particulars) == document["particulars"]
    assert mariner.rudder == RudderLimits(math.radians(40), math.radians(5), 1.0)
    assert (mariner.model.name, mariner.starboard_sign) == ("abkowitz-40", None)
    assert mariner.has_coefficients
    # the same values with the units and the sign stated explicitly
    explicit = parse_ship(
        _mariner_text()
        .replace("[mass]", '[mass]\nunits = "prime"')
        .replace("[added_mass]", '[added_mass]\nunits = "prime"')
        .replace("time_constant_s = 1.0", "time_constant_s = 1.0\nstarboard_sign = -1")
    )
    np.testing.assert_array_equal(explicit.mass_matrix, mariner.mass_matrix)
    assert explicit.starboard_rudder_sign() == mariner.starboard_rudder_sign() == -1.0


def test_mass_matrix_gives_the_paper_table_two_combinations(mariner):
    # Table II prints m'-Xudot etc. with flipped signs: 840, 1546, -9, -23, 83 (1e-5)
    mass = mariner.mass_matrix / 1e-5
    assert mass[0, 0] == pytest.approx(840)
    assert mass[1, 1] == pytest.approx(1546)
    assert mass[1, 2] == pytest.approx(-9.0)
    assert mass[2, 1] == pytest.approx(-23.0)
    assert mass[2, 2] == pytest.approx(83)


def test_starboard_needs_negative_delta_on_the_mariner(mariner):
    assert mariner.starboard_rudder_sign() == -1.0


def _mariner_text() -> str:
    from importlib import resources

    return (resources.files("shipid.ships") / "mariner.toml").read_text()


def test_user_ship_file_loads_by_path(tmp_path, mariner):
    path = tmp_path / "myship.toml"
    path.write_text(_mariner_text().replace('name = "Mariner"', 'name = "Copy"'))
    ship = load_ship(path)
    assert ship.name == "Copy" and ship.model.speed_scaling == "instantaneous"
    np.testing.assert_array_equal(ship.coefficient_vector(), mariner.coefficient_vector())


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda s: s.replace("Xuu = -110e-5\n", ""), "missing key(s) in [coefficients]: Xuu"),
        (
            lambda s: s.replace("Xuu = -110e-5", "Xuu = -110e-5\nXqq = 1.0"),
            "unknown key(s) in [coefficients]: Xqq",
        ),
        (
            lambda s: s.replace("Xuu = -110e-5", "Xuu = -110e-5\nXuu = 2.0"),
            "duplicated key 'coefficients.Xuu'",
        ),
        (
            lambda s: s.replace("Xuu = -110e-5", 'Xuu = "big"'),
            "coefficients.Xuu must be a finite number",
        ),
        (
            lambda s: s.replace("Xuu = -110e-5", "Xuu = true"),
            "coefficients.Xuu must be a finite number",
        ),
        (
            lambda s: s.replace("Xuu = -110e-5", "Xuu = nan"),
            "coefficients.Xuu must be a finite number",
        ),
        (lambda s: s.replace("L = 160.93", "L = -160.93"), "particulars.L must be positive"),
        (lambda s: s.replace("m = 798e-5", "mass = 798e-5"), "unknown key(s) in [mass]: mass"),
        (lambda s: s.replace("[rudder]", "[rudders]"), "unknown key(s) rudders"),
        (
            lambda s: s.replace(
                "[particulars]", '[model]\nspeed_scaling = "nominal"\n\n[particulars]'
            ),
            "speed_scaling 'nominal' is not one of instantaneous, reference",
        ),
    ],
)
def test_bad_ship_files_name_the_key_and_the_file(tmp_path, edit, message):
    path = tmp_path / "bad.toml"
    path.write_text(edit(_mariner_text()))
    with pytest.raises(InputError) as err:
        load_ship(path)
    assert message in str(err.value)
    assert str(path) in str(err.value)


def test_model_table_sets_the_speed_scaling(tmp_path):
    path = tmp_path / "reference.toml"
    path.write_text(
        _mariner_text().replace(
            "[particulars]", '[model]\nspeed_scaling = "reference"\n\n[particulars]'
        )
    )
    ship = load_ship(path)
    assert ship.model.speed_scaling == "reference"
    assert ship.model.coefficient_names == ship.model.coefficient_names[:40]


def test_missing_table_and_unknown_ship_name():
    with pytest.raises(InputError, match=r"missing table \[particulars\]"):
        parse_ship('name = "x"\nsource = "y"\n', origin="mem")
    with pytest.raises(InputError, match="neither a built-in ship"):
        load_ship("no_such_ship")


def test_with_coefficients_replaces_only_named_values(mariner):
    ship = mariner.with_coefficients({"Nd": -100e-5})
    assert ship.coefficients["Nd"] == -100e-5
    assert ship.coefficients["Yd"] == mariner.coefficients["Yd"]
    assert ship.mass_matrix.tolist() == mariner.mass_matrix.tolist()
    with pytest.raises(InputError, match="Nq"):
        mariner.with_coefficients({"Nq": 1.0})


def test_coefficient_json(tmp_path):
    good = tmp_path / "c.json"
    good.write_text(json.dumps({"coefficients": {name: 0.0 for name in COEFFICIENT_NAMES}}))
    assert load_coefficients(good)["Nd"] == 0.0
    for content, message in [
        ('{"coefficients": {"Nq": 1}}', "unknown coefficient name"),
        ('{"coefficients": {"Nd": "x"}}', "coefficient Nd must be a finite number"),
        ('{"values": {}}', "needs a member 'coefficients'"),
        ("{not json", "invalid JSON"),
    ]:
        bad = tmp_path / "bad.json"
        bad.write_text(content)
        with pytest.raises(InputError, match=message):
            load_coefficients(bad)
    with pytest.raises(InputError, match="does not exist"):
        load_coefficients(tmp_path / "missing.json")


def test_load_ship_with_replaces_coefficients_and_warns_of_those_kept(tmp_path):
    from shipid.ship import load_ship_with

    path = tmp_path / "c.json"
    path.write_text(json.dumps({"coefficients": {"Nd": -200e-5}}))
    mariner = load_ship("mariner")
    np.testing.assert_array_equal(
        load_ship_with("mariner").coefficient_vector(), mariner.coefficient_vector()
    )
    with pytest.warns(UserWarning, match=r"lacks Xu, .*; kept the ship's values"):
        ship = load_ship_with("mariner", path, partial=True)
    assert ship.coefficients["Nd"] == -200e-5
    assert ship.coefficients["Xu"] == mariner.coefficients["Xu"]
    with pytest.raises(InputError, match="Xu"):
        load_ship_with("mariner", path)


def test_another_model_drops_the_coefficients_of_the_old_one(mariner):
    other = mariner.with_model(ABKOWITZ_REFERENCE)
    assert other.model is ABKOWITZ_REFERENCE and not other.has_coefficients
    assert other.starboard_rudder_sign() == mariner.starboard_rudder_sign() == -1  # from Nd
    assert other.mass_matrix.tolist() == mariner.mass_matrix.tolist()
    assert mariner.with_model(mariner.model) is mariner


def test_coefficients_of_another_ship_warn_when_simulated(tmp_path):
    from shipid.ship import load_ship_with

    mariner = load_ship("mariner")
    path = tmp_path / "bravo.json"
    path.write_text(json.dumps({"ship": "Bravo", "coefficients": dict(mariner.coefficients)}))
    with pytest.warns(UserWarning, match=r"identified for ship 'Bravo', not 'Mariner'"):
        load_ship_with("mariner", path)
