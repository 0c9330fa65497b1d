"""Ship files given dimensionally (mass, LCG, kzz, MMG added masses) and without coefficients."""

from importlib import resources

import numpy as np
import pytest
from typer.testing import CliRunner

from shipid import InputError, Turning, load_ship, simulate
from shipid.cli import app
from shipid.ship import parse_ship


def _packaged(name: str) -> str:
    return (resources.files("shipid.ships") / f"{name}.toml").read_text()


KVLCC2 = _packaged("kvlcc2")
MODEL_LINE = next(line for line in KVLCC2.splitlines() if line.startswith("model ="))
KVLCC2_40 = KVLCC2.replace(MODEL_LINE, 'model = "abkowitz-40"')
MARINER = _packaged("mariner")

# A small made-up ship for the conversions, computed by hand below:
# 0.5 rho L^3 = 0.5 * 1000 * 100^3 = 5e8 kg, so m' = 5e5 / 5e8 = 1e-3; 0.5 rho L^5 = 5e12 kg m^2.
SMALL = """
name = "Small"
source = "hand-computed test ship"
[particulars]
L = 100.0
U0 = 5.0
draft = 5.0
[mass]
units = "dimensional"
rho = 1000.0
mass = 5e5
xG = 2.0
kzz = 25.0
[added_mass]
units = "mmg"
mx = 0.02
my = 0.2
Jz = 0.01
[rudder]
max_angle_deg = 35.0
max_rate_deg_s = 2.0
time_constant_s = 0.1
starboard_sign = 1
"""


def test_kvlcc2_prime_masses_match_the_hand_computed_values():
    ship = load_ship("kvlcc2")
    # m' = rho V / (0.5 rho L^3) = 2 * 312622 / 320^3
    assert ship.m == pytest.approx(0.01908093, rel=1e-6)
    assert ship.xG == pytest.approx(11.1 / 320)  # 0.0346875
    # I'z about G = m' (kzz/L)^2 = 0.01908093 * 0.0625 = 0.00119256;
    # about midship + m' x'G^2 = 0.01908093 * 0.0346875^2 = 2.29587e-5
    assert ship.Iz == pytest.approx(0.00121552, rel=1e-5)
    # MMG to prime: -m'x d/L with d/L = 20.8/320 = 0.065
    assert ship.added_mass == {
        "Xudot": pytest.approx(-0.00143),
        "Yvdot": pytest.approx(-0.014495),
        "Yrdot": 0.0,
        "Nvdot": 0.0,
        "Nrdot": pytest.approx(-0.000715),
    }
    assert (ship.L, ship.U0, ship.rudder.max_angle) == (320.0, 7.97, pytest.approx(np.radians(35)))
    assert ship.rudder.max_rate == pytest.approx(np.radians(2.34))
    assert ship.starboard_rudder_sign() == -1.0
    assert ship.model.name == "abkowitz-asymmetric"


def test_small_ship_conversions_by_hand():
    ship = parse_ship(SMALL)
    assert ship.m == pytest.approx(1e-3)
    assert ship.xG == pytest.approx(0.02)
    # Iz_G = 5e5 * 25^2 = 3.125e8, + m xG^2 = 5e5 * 4 = 2e6 -> 3.145e8 kg m^2 about midship
    assert ship.Iz == pytest.approx(3.145e8 / 5e12)
    # d/L = 0.05: Xudot = -0.001, Yvdot = -0.01, Nrdot = -0.0005
    assert [ship.added_mass[k] for k in ("Xudot", "Yvdot", "Nrdot")] == pytest.approx(
        [-0.001, -0.01, -0.0005]
    )
    assert ship.starboard_rudder_sign() == 1.0 and not ship.has_coefficients


@pytest.mark.parametrize(
    "inertia",
    [
        "kzz = 25.0",
        "kzz_over_L = 0.25",
        "Iz = 3.125e8",  # m kzz^2 about G
        'Iz = 3.145e8\ninertia_about = "midship"',  # Iz_G + m xG^2, parallel axis theorem
    ],
)
def test_every_form_of_the_yaw_inertia_gives_the_same_prime_iz(inertia):
    ship = parse_ship(SMALL.replace("kzz = 25.0", inertia))
    assert ship.Iz == pytest.approx(3.145e8 / 5e12, rel=1e-12)


def _small_with_displacement(mass_line: str) -> str:
    """SMALL with particulars.displacement = 500 m^3 (rho V = 5e5 kg) and ``mass_line``."""
    return SMALL.replace("mass = 5e5", mass_line).replace("U0", "displacement = 500.0\nU0")


def test_mass_from_displacement_or_kilograms_within_the_tolerance():
    assert parse_ship(_small_with_displacement("")).m == pytest.approx(1e-3)
    # 0.08 % from rho V: accepted, and the given mass is kept
    assert parse_ship(_small_with_displacement("mass = 5.004e5")).m == pytest.approx(1.0008e-3)
    with pytest.raises(InputError, match="disagrees with mass"):
        parse_ship(_small_with_displacement("mass = 5.006e5"))  # 0.12 %


def test_prime_and_dimensional_units_can_be_mixed_across_tables():
    # dimensional mass with prime added-mass derivatives (no draft needed)
    text = SMALL.replace("draft = 5.0\n", "").replace(
        'units = "mmg"\nmx = 0.02\nmy = 0.2\nJz = 0.01',
        "Xudot = -0.001\nYvdot = -0.01\nYrdot = -0.0001\nNvdot = 0.0002\nNrdot = -0.0005",
    )
    ship = parse_ship(text)
    assert ship.added_mass["Yrdot"] == -0.0001 and ship.added_mass["Nvdot"] == 0.0002
    assert ship.m == pytest.approx(1e-3)


def _without(text: str, line: str) -> str:
    assert line in text
    return text.replace(line, "")


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (
            lambda s: s.replace("rho = 1025.0", "rho = 1025.0\nm = 0.019"),
            "unknown key(s) in [mass]: m (keys of units = 'prime': both dimensional and prime",
        ),
        (
            lambda s: s.replace("xG = 11.1", "xG = 11.1\nmass = 3.0e8"),
            "key mass.mass = 3e+08 kg disagrees with mass.rho times particulars.displacement",
        ),
        (
            lambda s: _without(s, "displacement = 312622.0"),
            "needs mass.mass (kg) or particulars.displacement",
        ),
        (lambda s: s.replace("kzz_over_L = 0.25", "kzz = -80.0"), "mass.kzz must be positive"),
        (lambda s: s.replace("kzz_over_L = 0.25", "kzz_over_L = 0"), "kzz_over_L must be positive"),
        (
            lambda s: s.replace("kzz_over_L = 0.25", "kzz_over_L = 0.25\nkzz = 80.0"),
            "exactly one of mass.kzz (m), mass.kzz_over_L or mass.Iz (kg m^2), got kzz, kzz_over_L",
        ),
        (lambda s: _without(s, "kzz_over_L = 0.25"), "exactly one of mass.kzz"),
        (
            lambda s: s.replace("kzz_over_L = 0.25", "kzz_over_L = 80.0"),  # metres in the ratio
            "key mass.kzz_over_L gives a yaw radius of gyration about G of 80 L",
        ),
        (
            lambda s: s.replace("kzz_over_L = 0.25", "kzz = 0.25"),  # the ratio as metres
            "key mass.kzz gives a yaw radius of gyration about G of 0.000781 L (0.25 m)",
        ),
        (
            lambda s: s.replace('inertia_about = "G"', 'inertia_about = "CG"'),
            'mass.inertia_about must be "G" or "midship"',
        ),
        (
            lambda s: s.replace('inertia_about = "G"', 'inertia_about = "midship"').replace(
                "kzz_over_L = 0.25", "kzz = 1.0"
            ),
            "key mass.kzz about midship gives Iz",
        ),
        (
            lambda s: _without(s, "draft = 20.8"),
            '[added_mass] units = "mmg" needs particulars.draft',
        ),
        (lambda s: _without(s, "rho = 1025.0"), "missing key(s) in [mass]: rho"),
        (lambda s: s.replace("xG = 11.1", "xG = 200.0"), "centre of gravity outside the ship"),
        (lambda s: s.replace("xG = 11.1", "LCG = 11.1"), "unknown key(s) in [mass]: LCG"),
        (
            lambda s: s.replace('units = "dimensional"', 'units = "kg"'),
            'mass.units must be "prime" or "dimensional", got \'kg\'',
        ),
        (lambda s: s.replace('units = "dimensional"', "units = 1"), "mass.units must be"),
        (
            lambda s: s.replace("mx = 0.022", "Xudot = -0.00143"),
            "unknown key(s) in [added_mass]: Xudot (keys of units = 'prime'",
        ),
        (lambda s: s.replace("mx = 0.022", "mx = -0.022"), "added_mass.mx must not be negative"),
        (
            lambda s: s.replace("starboard_sign = -1", "starboard_sign = 0.5"),
            "rudder.starboard_sign must be 1 or -1, got 0.5",
        ),
        (
            lambda s: s.replace("starboard_sign = -1", "#"),
            "give [rudder] starboard_sign (1 or -1",
        ),
        (lambda s: s.replace(MODEL_LINE, 'model = ""'), "unknown model ''"),
        (lambda s: s.replace(MODEL_LINE, "model = 40"), "model must be a name"),
        (lambda s: s + "\n[coefficients]\nNd = -1e-3\n", "missing key(s) in [coefficients]: Xu"),
        (lambda s: s.replace("rho = 1025.0", 'rho = "sea"'), "mass.rho must be a finite number"),
    ],
)
def test_bad_dimensional_inputs_name_the_key_and_the_file(tmp_path, edit, message):
    path = tmp_path / "bad.toml"
    path.write_text(edit(KVLCC2))
    with pytest.raises(InputError) as err:
        load_ship(path)
    assert message in str(err.value)
    assert str(path) in str(err.value)


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (
            lambda s: s.replace("m = 798e-5", "m = 798e-5\nrho = 1025.0"),
            "unknown key(s) in [mass]: rho (keys of units = 'dimensional': both prime and",
        ),
        (
            lambda s: s.replace(
                "time_constant_s = 1.0", "time_constant_s = 1.0\nstarboard_sign = 1"
            ),
            "rudder.starboard_sign = 1 contradicts coefficients.Nd = -0.00139",
        ),
        (lambda s: s.replace("Nd = -139e-5", "Nd = 0.0"), "give [rudder] starboard_sign"),
        (
            lambda s: s.replace("Yv = -1160e-5", "Yv = -1160"),  # in units of 1e-5
            "key coefficients.Yv = -1160 is beyond 5: prime coefficients are nondimensional",
        ),
        (
            lambda s: s.replace("Yvdot = -748e-5", "Yvdot = 748e-5"),
            "key added_mass.Yvdot = 0.00748 is positive",
        ),
        (
            lambda s: s.replace("Iz = 39.2e-5", "Iz = 39.2"),
            "key mass.Iz gives a yaw radius of gyration about G of 70.1 L",
        ),
    ],
)
def test_bad_prime_inputs_name_the_key(edit, message):
    with pytest.raises(InputError) as err:
        parse_ship(edit(MARINER), origin="mariner copy")
    assert message in str(err.value) and "mariner copy" in str(err.value)


def test_ship_without_coefficients_refuses_to_simulate_but_takes_a_full_set(mariner):
    kvlcc2 = parse_ship(KVLCC2_40, "kvlcc2 with the 40-term model")
    assert not kvlcc2.has_coefficients and dict(kvlcc2.coefficients) == {}
    expected = "ship 'KVLCC2' has no coefficients; identify them or give --coefficients"
    with pytest.raises(InputError, match=expected):
        kvlcc2.coefficient_vector()
    turn = Turning(np.radians(35), "starboard")
    with pytest.raises(InputError, match=expected):
        simulate(kvlcc2, turn, duration=10)
    with pytest.raises(InputError, match="give all 40, missing Xu, Xuu"):
        kvlcc2.with_coefficients({"Nd": -1e-3})
    given = kvlcc2.with_coefficients(mariner.coefficients)
    np.testing.assert_array_equal(given.coefficient_vector(), mariner.coefficient_vector())
    # explicit coefficient sets need no coefficients of the ship's own
    trial = simulate(kvlcc2, turn, duration=60, coefficients=mariner.coefficient_vector())
    assert trial.psi[-1] > 0.1  # a starboard turn: heading increasing


def test_simulate_cli_on_a_ship_without_coefficients_exits_2_and_writes_nothing(tmp_path):
    out = tmp_path / "t.csv"
    args = ["simulate", "--ship", "kvlcc2", "--rudder", "35", "--duration", "10", "--out", str(out)]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 2
    assert "has no coefficients; identify them or give --coefficients" in result.stderr
    assert list(tmp_path.iterdir()) == []


def test_model_key_selects_the_model():
    assert parse_ship(KVLCC2).model.name == "abkowitz-asymmetric"
    assert parse_ship(KVLCC2_40).model.name == "abkowitz-40"
    assert parse_ship(KVLCC2.replace(MODEL_LINE, "")).model.name == "abkowitz-40"  # default
    with pytest.raises(InputError, match="unknown model 'abkowitz-thrust'"):
        parse_ship(KVLCC2.replace(MODEL_LINE, 'model = "abkowitz-thrust"'))


def test_starboard_sign_without_file_value_or_nd_is_an_error(mariner):
    with pytest.raises(InputError, match="starboard rudder sign is unknown"):
        mariner.with_coefficients({"Nd": 0.0}).starboard_rudder_sign()


def test_simulate_cli_names_a_partial_coefficient_file(tmp_path):
    partial = tmp_path / "partial.json"
    partial.write_text('{"coefficients": {"Nd": -0.001}}')
    out = tmp_path / "t.csv"
    args = ["simulate", "--ship", "kvlcc2", "--rudder", "35", "--coefficients", str(partial)]
    result = CliRunner().invoke(app, [*args, "--out", str(out)])
    assert result.exit_code == 2
    message = " ".join(result.stderr.split())  # the console wraps long lines
    assert f"{partial}: coefficient(s) missing: Xu, Xuu" in message
    assert "give all 54" in message  # the KVLCC2's model
    assert not out.exists()
