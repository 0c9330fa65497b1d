"""The importer on synthetic source files made from a simulated zig-zag: every feature, every
bad input (errors naming the file, line, column or channel)."""

from __future__ import annotations

import math
import warnings
from datetime import datetime, timedelta, timezone

import numpy as np
import pymap3d
import pytest

from shipid.errors import InputError
from shipid.io import TrialConsistencyWarning, import_trial, import_trials, load_format
from shipid.io.importer import north_east
from shipid.manoeuvres import ZigZag
from shipid.ship import load_ship
from shipid.simulate import simulate
from shipid.trial import COLUMNS, Trial
from support import (
    SOURCE_NAMES,
    lacking_format,
    lacking_source,
    mariner,
    source_columns,
    turn,
    write_format,
    write_source,
    zigzag,
)


def _import(tmp_path, data, source_options=None, **tables):
    path = write_source(tmp_path / "run1.txt", data, **(source_options or {}))
    return import_trial(path, write_format(tmp_path / "lab.toml", **tables))


def _same(imported: Trial, reference: Trial, skip=()) -> None:
    for column in COLUMNS:
        if column not in skip:
            np.testing.assert_allclose(
                getattr(imported, column), getattr(reference, column), atol=1e-9, err_msg=column
            )


def test_si_body_fixed_file_reproduces_the_trial(tmp_path):
    trial = _import(tmp_path, source_columns(zigzag()))
    _same(trial, zigzag())
    assert trial.name == "run1" and trial.n is None


def test_whitespace_header_row_degrees_knots_rpm_and_cp1252(tmp_path):
    ref = zigzag()
    deg = np.degrees
    names = ["Zeit", "X", "Y", "Kurs", "Fahrt", "Drift", "Gier", "Ruder", "Befehl", "Drehzahl"]
    columns = dict(
        zip(
            names,
            [
                ref.t,
                ref.x,
                ref.y,
                deg(ref.psi),
                ref.u * 3600 / 1852,
                ref.v * 3600 / 1852,
                deg(ref.r),
                deg(ref.delta),
                deg(ref.delta_c),
                np.full(len(ref), 90.0),
            ],
            strict=True,
        )
    )
    header = ("Versuch 1 (Ruder in °)", "  ".join(names))
    path = write_source(
        tmp_path / "run1.dat", columns, delimiter="  ", header=header, encoding="cp1252"
    )
    fmt = write_format(
        tmp_path / "lab.toml",
        source={"delimiter": "whitespace", "encoding": "cp1252", "columns": None, "header_row": 2},
        columns={
            "t": "Zeit",
            "x": "X",
            "y": "Y",
            "psi": "Kurs",
            "u": "Fahrt",
            "v": "Drift",
            "r": "Gier",
            "delta": "Ruder",
            "delta_c": "Befehl",
            "n": "Drehzahl",
        },
        units={
            "psi": "deg",
            "u": "knots",
            "v": "knots",
            "r": "deg/s",
            "delta": "deg",
            "delta_c": "deg",
            "n": "rpm",
        },
    )
    trial = import_trial(path, fmt)
    _same(trial, ref)
    np.testing.assert_allclose(trial.n, 1.5)
    with pytest.raises(InputError, match=r"run1.dat: not decodable as utf-8 \(line 1"):
        import_trial(
            path,
            write_format(
                tmp_path / "utf8.toml",
                source={"delimiter": "whitespace", "columns": None, "header_row": 2},
            ),
        )


def test_propeller_speed_survives_csv_and_parquet(tmp_path):
    trial = Trial(zigzag().data, name="zz", n=np.linspace(1, 2, len(zigzag())))
    for suffix in (".csv", ".parquet"):
        trial.write(tmp_path / f"zz{suffix}")
        back = Trial.read(tmp_path / f"zz{suffix}")
        np.testing.assert_array_equal(back.n, trial.n)
        np.testing.assert_array_equal(back.data, trial.data)
    zigzag().write(tmp_path / "plain.csv")
    assert Trial.read(tmp_path / "plain.csv").n is None
    frame = trial.to_dataframe()
    frame.loc[3, "n"] = np.nan
    with pytest.raises(InputError, match="column 'n' has 1 NaN"):
        Trial.from_dataframe(frame)


def test_rounded_stamps_are_rebuilt_and_checked(tmp_path):
    ref = zigzag()
    columns = source_columns(ref)
    path = write_source(tmp_path / "run1.txt", columns, numbers={"time": "{:.2E}"})
    rebuilt = import_trial(path, write_format(tmp_path / "ok.toml", time={"rebuild": 4.0}))
    np.testing.assert_allclose(rebuilt.t, ref.t, atol=1e-12)
    with pytest.raises(InputError, match=r"run1.txt, line \d+: time stamp .* 4.1 Hz"):
        import_trial(path, write_format(tmp_path / "fast.toml", time={"rebuild": 4.1}))
    with pytest.raises(InputError, match=r"run1.txt, line \d+: time is not strictly .* rebuild"):
        import_trial(path, write_format(tmp_path / "none.toml"))
    joined = columns | {"time": np.where(ref.t > 100, ref.t - 50, ref.t)}
    path = write_source(tmp_path / "run2.txt", joined)
    with pytest.raises(InputError, match=r"run2.txt, line 404: .* goes back by 49.75 s"):
        import_trial(path, write_format(tmp_path / "none.toml"))


def test_rebuild_needs_the_rounding_the_stamps_show(tmp_path):
    ref = zigzag()
    columns = source_columns(ref)
    columns["time"] = ref.t + np.where(np.arange(len(ref)) == 100, 0.05, 0.0)
    path = write_source(tmp_path / "run1.txt", columns, numbers={"time": "{:.4f}"})
    assert import_trial(path, write_format(tmp_path / "ok.toml")).t[100] == 25.05
    with pytest.raises(InputError, match=r"line 103: time stamp 25.0500"):
        import_trial(path, write_format(tmp_path / "lab.toml", time={"rebuild": 4.0}))


def test_earth_fixed_velocities_are_turned_to_body_fixed(tmp_path):
    ref = zigzag()
    columns = source_columns(ref)
    cos, sin = np.cos(ref.psi), np.sin(ref.psi)
    columns["UU"] = ref.u * cos - ref.v * sin
    columns["VV"] = ref.u * sin + ref.v * cos
    _same(_import(tmp_path, columns, frame={"velocities": "earth"}), ref)
    # the importer names the format key, and the converted trial is refused
    with (
        pytest.warns(TrialConsistencyWarning, match="channels u, v are declared body-fixed"),
        pytest.raises(InputError, match="columns 'u', 'v' look earth-fixed"),
    ):
        _import(tmp_path, columns)


def _over_ground(columns: dict[str, np.ndarray], axes: str = "z-down") -> dict[str, np.ndarray]:
    """Source ``columns`` with speed (knots) and course over ground (deg, 0-360 clockwise from
    north; counter-clockwise with z-up axes, whose y, psi, r are negated too) for u, v."""
    columns = dict(columns)
    psi, u, v = columns["HDG"], columns.pop("UU"), columns.pop("VV")
    north, east = u * np.cos(psi) - v * np.sin(psi), u * np.sin(psi) + v * np.cos(psi)
    course = np.arctan2(east, north)
    if axes == "z-up":
        course = -course
        for name in ("Y", "HDG", "R"):
            columns[name] = -columns[name]
    speed = np.hypot(north, east) / (1852.0 / 3600.0)
    return columns | {"SOG": speed, "COG": np.mod(np.degrees(course), 360.0)}


GROUND_NAMES = [n for n in SOURCE_NAMES if n not in ("UU", "VV")] + ["SOG", "COG"]
GROUND = {
    "source": {"columns": GROUND_NAMES},
    "columns": {"u": None, "v": None, "sog": "SOG", "cog": "COG"},
    "units": {"u": None, "v": None, "sog": "knots", "cog": "deg"},
    "frame": {"velocities": None},
}


@pytest.mark.parametrize("axes", ["z-down", "z-up"])
def test_speed_and_course_over_ground_become_body_fixed_u_and_v(tmp_path, axes):
    """A GPS's SOG (knots) and COG (deg, a compass course wrapped at 360) instead of u, v:
    the same trial, and resampled from uneven stamps too (the course unwrapped first)."""
    ref = zigzag()
    tables = GROUND | {"frame": {"velocities": None, "axes": axes}}
    trial = _import(tmp_path, _over_ground(source_columns(ref), axes), **tables)
    _same(trial, ref, skip=("u", "v", "U"))
    for channel in ("u", "v", "U"):  # via knots printed to 12 digits
        np.testing.assert_allclose(getattr(trial, channel), getattr(ref, channel), atol=1e-8)
    resampled = _import(
        tmp_path, _over_ground(_jittered_source()), **GROUND, time={"resample": 4.0}
    )
    np.testing.assert_allclose(resampled.v, ref.v[:-1], atol=1e-3)
    fmt = load_format(tmp_path / "lab.toml")
    assert "u, v from sog, cog (over ground) -> body-fixed" in fmt.transformations()
    assert fmt.estimated == ()


def test_velocities_in_a_wrong_unit_are_refused_against_the_track(tmp_path):
    """Velocities that follow the track in no frame: a course over ground in rad declared deg
    (a zig-zag about north: 7 % of the track off), a speed over ground in m/s declared knots,
    and body-fixed u, v in knots declared m/s."""
    ground = _over_ground(source_columns(zigzag()))
    radians = ground | {"COG": np.radians(ground["COG"])}
    metres = ground | {"SOG": ground["SOG"] * 1852.0 / 3600.0}
    for columns in (radians, metres):
        with pytest.raises(InputError, match="channels sog, cog integrate to a track up to"):
            _import(tmp_path, columns, **GROUND)
    knots = source_columns(zigzag())
    knots |= {name: knots[name] * 3600.0 / 1852.0 for name in ("UU", "VV")}
    with pytest.raises(InputError, match=r"channels u, v integrate .* check the units of u, v"):
        _import(tmp_path, knots)


def test_over_ground_velocities_are_earth_fixed_and_come_in_pairs(tmp_path):
    with pytest.raises(InputError, match="maps sog, cog: over ground they are earth-fixed"):
        load_format(write_format(tmp_path / "b.toml", **(GROUND | {"frame": {}})))
    only_speed = GROUND | {"columns": {"u": None, "v": None, "sog": "SOG"}}
    with pytest.raises(InputError, match="maps one of sog, cog"):
        load_format(write_format(tmp_path / "c.toml", **only_speed))


def test_body_fixed_velocities_declared_earth_fixed_warn(tmp_path):
    with pytest.warns(
        TrialConsistencyWarning, match="declared earth-fixed, but integrated as body"
    ):
        _import(tmp_path, source_columns(zigzag()), frame={"velocities": "earth"})
    with pytest.raises(InputError, match=r'miss them by .* set \[frame\] velocities = "body"'):
        _import(tmp_path, source_columns(turn()), frame={"velocities": "earth"})  # far off


def test_correct_frames_do_not_warn(tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _import(tmp_path, source_columns(zigzag()))


@pytest.mark.parametrize("velocities", ["body", "earth"])
def test_z_up_axes_import_as_z_down(tmp_path, velocities):
    ref = zigzag()
    columns = source_columns(ref)
    if velocities == "earth":
        cos, sin = np.cos(ref.psi), np.sin(ref.psi)
        columns["UU"], columns["VV"] = ref.u * cos - ref.v * sin, ref.u * sin + ref.v * cos
    for name in ("Y", "VV", "HDG", "R"):  # y to port, psi and r counter-clockwise
        columns[name] = -columns[name]
    trial = _import(tmp_path, columns, frame={"velocities": velocities, "axes": "z-up"})
    _same(trial, ref)


SOURCE_UNITS = [
    ("time", "t", "ms", 1e3),
    ("time", "t", "min", 1 / 60),
    ("X", "x", "mm", 1e3),
    ("Y", "y", "cm", 1e2),
    ("X", "x", "km", 1e-3),
    ("UU", "u", "km/h", 3.6),
    ("VV", "v", "cm/s", 1e2),
    ("UU", "u", "mm/s", 1e3),
    ("R", "r", "deg/min", 60 * 180 / math.pi),
    ("R", "r", "rad/min", 60.0),
]


@pytest.mark.parametrize(("name", "channel", "unit", "per_si"), SOURCE_UNITS)
def test_units_convert(tmp_path, name, channel, unit, per_si):
    columns = source_columns(zigzag())
    columns[name] = columns[name] * per_si  # the SI value expressed in the unit
    _same(_import(tmp_path, columns, units={channel: unit}), zigzag())


def test_propeller_speed_in_hz(tmp_path):
    trial = _import(
        tmp_path,
        {**source_columns(zigzag()), "REV": np.full(len(zigzag()), 1.5)},
        source={"columns": [*SOURCE_NAMES, "REV"]},
        columns={"n": "REV"},
        units={"n": "Hz"},
    )
    np.testing.assert_array_equal(trial.n, 1.5)


def test_model_scale_file_is_froude_scaled(tmp_path):
    ref, scale = zigzag(), 25.0
    root = math.sqrt(scale)
    model = source_columns(ref)
    for name, factor in zip(
        SOURCE_NAMES, [root, scale, scale, 1, root, root, 1 / root, 1, 1], strict=True
    ):
        model[name] = model[name] / factor
    trial = _import(
        tmp_path,
        {**model, "REV": np.full(len(ref), 10.0)},
        source={"columns": [*SOURCE_NAMES, "REV"]},
        columns={"n": "REV"},
        units={"n": "rps"},
        scale={"froude_factor": scale},
    )
    for column in COLUMNS:
        np.testing.assert_allclose(
            getattr(trial, column), getattr(ref, column), rtol=1e-9, atol=1e-12, err_msg=column
        )
    np.testing.assert_allclose(trial.n, 10.0 / root)
    clock = {**model, "time": model["time"] + 36000.0}  # a model-scale clock at 10:00
    later = _import(tmp_path, clock, scale={"froude_factor": scale})
    np.testing.assert_allclose(later.t, 36000.0 + ref.t, rtol=1e-12)  # its start, then full scale


@pytest.mark.parametrize(
    ("sign", "positive", "starboard", "factor"),
    [
        ("model", "starboard", 1.0, 1.0),
        ("physical", "starboard", -1.0, -1.0),
        ("physical", "port", -1.0, 1.0),
        ("physical", "port", 1.0, -1.0),
    ],
)
def test_rudder_sign(tmp_path, sign, positive, starboard, factor):
    path = write_source(tmp_path / "run1.txt", source_columns(zigzag()))
    fmt = write_format(tmp_path / "lab.toml", rudder={"sign": sign, "positive": positive})
    trial = import_trial(path, fmt, starboard_rudder=starboard)
    np.testing.assert_allclose(trial.delta, factor * zigzag().delta)
    np.testing.assert_allclose(trial.delta_c, factor * zigzag().delta_c)


def test_starboard_sign_from_a_ship_or_rejected(tmp_path):
    mariner = load_ship("mariner")
    physical = source_columns(zigzag())  # positive to starboard, the format's default
    for name in ("RUD", "CMD"):
        physical[name] = mariner.starboard_rudder_sign() * physical[name]
    path = write_source(tmp_path / "run1.txt", physical)
    fmt = write_format(tmp_path / "lab.toml", rudder={"sign": "physical"})
    by_ship = import_trial(path, fmt, starboard_rudder=mariner)
    np.testing.assert_allclose(by_ship.delta, zigzag().delta)
    with pytest.raises(InputError, match=r"must be \+1 or -1, got 0.5"):
        import_trial(path, fmt, starboard_rudder=0.5)


def test_command_is_reconstructed_when_absent(tmp_path):
    ref = zigzag()
    columns = source_columns(ref)
    del columns["CMD"]
    trial = _import(
        tmp_path,
        columns,
        source={"columns": SOURCE_NAMES[:-1]},
        columns={"delta_c": None},
        units={"delta_c": None},
    )
    steps = np.flatnonzero(np.diff(trial.delta_c)) + 1
    true_steps = np.flatnonzero(np.diff(ref.delta_c)) + 1
    assert np.all(np.abs(steps - true_steps) <= 1)
    np.testing.assert_allclose(trial.delta_c[steps], ref.delta_c[true_steps], atol=1e-3)


def test_straight_run_without_command_has_no_rudder_activity(tmp_path):
    n = 200
    t = np.arange(n) * 0.5
    columns = {
        "time": t,
        "X": 7.0 * t,
        "Y": np.zeros(n),
        "HDG": np.zeros(n),
        "UU": np.full(n, 7.0),
        "VV": np.zeros(n),
        "R": np.zeros(n),
        "RUD": np.full(n, 0.01),
    }
    with pytest.raises(InputError, match=r"run1.txt: no rudder activity"):
        _import(
            tmp_path,
            columns,
            source={"columns": SOURCE_NAMES[:-1]},
            columns={"delta_c": None},
            units={"delta_c": None},
        )


def test_yaw_rate_in_degrees_declared_radians(tmp_path):
    columns = source_columns(zigzag())
    columns["R"] = np.degrees(columns["R"])
    with pytest.raises(InputError, match=r"channel 'r' is 57.3 times dpsi/dt of channel 'psi'"):
        _import(tmp_path, columns)
    with pytest.raises(InputError, match=r"57.3 times .* or psi in rad declared deg"):
        _import(tmp_path, source_columns(zigzag()), units={"psi": "deg"})
    with pytest.raises(InputError, match=r"channel 'r' is 0.0175 times .*rad/s declared deg/s"):
        _import(tmp_path, source_columns(zigzag()), units={"r": "deg/s"})


def test_yaw_rate_disagreeing_warns(tmp_path):
    columns = source_columns(zigzag())
    columns["R"] = 0.7 * columns["R"]  # within the readers' [1/2, 2], beyond 25 %
    with pytest.warns(TrialConsistencyWarning, match="channel 'r' disagrees with dpsi/dt"):
        _import(tmp_path, columns)


def test_blank_rows_are_dropped(tmp_path):
    options = {"blank_rows": (0, 5, 5, len(zigzag()))}
    _same(_import(tmp_path, source_columns(zigzag()), options), zigzag())


def test_bad_rows_name_file_and_line(tmp_path):
    columns = source_columns(zigzag())
    path = write_source(tmp_path / "run1.txt", columns)
    fmt = write_format(tmp_path / "lab.toml")
    lines = path.read_text().splitlines()
    lines[6] = lines[6].rsplit("\t", 1)[0]
    (tmp_path / "short.txt").write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match=r"short.txt, line 7: 8 fields, expected 9"):
        import_trial(tmp_path / "short.txt", fmt)
    lines = path.read_text().splitlines()
    fields = lines[9].split("\t")
    fields[3] = "n/a"
    lines[9] = "\t".join(fields)
    (tmp_path / "text.txt").write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match=r"text.txt, line 10: column 'HDG': 'n/a' is not a number"):
        import_trial(tmp_path / "text.txt", fmt)


def test_missing_mapped_column_in_header(tmp_path):
    columns = source_columns(zigzag())
    header = ("trial", "\t".join(columns))
    path = write_source(tmp_path / "run1.txt", columns, header=header)
    fmt = write_format(
        tmp_path / "lab.toml", source={"columns": None, "header_row": 2}, columns={"r": "YAWRATE"}
    )
    with pytest.raises(InputError, match=r"run1.txt: column\(s\) missing .*r = 'YAWRATE'"):
        import_trial(path, fmt)


def test_missing_file_and_repeated_stems(tmp_path):
    fmt = write_format(tmp_path / "lab.toml")
    with pytest.raises(InputError, match=r"nothere.txt' does not exist"):
        import_trial(tmp_path / "nothere.txt", fmt)
    (tmp_path / "a").mkdir()
    first = write_source(tmp_path / "run1.txt", source_columns(zigzag()))
    second = write_source(tmp_path / "a" / "run1.txt", source_columns(zigzag()))
    with pytest.raises(InputError, match="share the name"):
        import_trials([first, second], fmt)


def test_with_the_ship_a_rudder_of_the_wrong_sign_is_refused(tmp_path):
    path = write_source(tmp_path / "run1.txt", source_columns(zigzag()))  # model sign ...
    fmt = write_format(tmp_path / "lab.toml", rudder={"sign": "physical"})  # ... read physical
    import_trial(path, fmt, starboard_rudder=-1.0)  # a sign alone cannot tell which way it turns
    with pytest.raises(InputError, match=r"run1\.txt: format .* physical sign .* give the ship"):
        import_trial(path, fmt)
    with pytest.raises(InputError, match=r"run1\.txt: the ship turns away from its rudder"):
        import_trial(path, fmt, starboard_rudder=load_ship("mariner"))


def test_with_the_ship_a_rudder_beyond_its_limit_is_refused(tmp_path):
    columns = source_columns(zigzag())
    columns |= {name: 6 * columns[name] for name in ("RUD", "CMD")}  # 60 deg orders
    path = write_source(tmp_path / "run1.txt", columns)
    fmt = write_format(tmp_path / "lab.toml")
    import_trial(path, fmt)  # below 90 deg: some ship's rudder turns this far
    with pytest.raises(InputError, match=r"run1\.txt: column 'delta' reaches .* rudder limit"):
        import_trial(path, fmt, starboard_rudder=load_ship("mariner"))


def test_spreadsheet_csv_with_decimal_commas_quotes_and_comments(tmp_path):
    """A European spreadsheet export: ';' between fields, decimal commas, quoted names in its
    header row, comment lines and a comment footer: the same trial as the plain file."""
    columns = source_columns(zigzag())
    names = ";".join(f'"{name}"' for name in columns)
    path = write_source(tmp_path / "run1.csv", columns, delimiter=";", header=("# exported", names))
    text = path.read_text().replace(".", ",")
    lines = text.splitlines()
    lines.insert(40, "# the log was paused here")
    (tmp_path / "run1.csv").write_text("\n".join([*lines, "# end of log"]) + "\n")
    fmt = write_format(
        tmp_path / "lab.toml",
        source={
            "delimiter": ";",
            "decimal": ",",
            "comment": "#",
            "columns": None,
            "header_row": 2,
        },
    )
    _same(import_trial(tmp_path / "run1.csv", fmt), zigzag())


def test_a_comment_preamble_of_any_length_before_the_header(tmp_path):
    """A logger writing each run's metadata as comments: 1 or 4 of them, and a blank line,
    before the header; ``comment_preamble`` leaves them out of the header counts."""
    names = "\t".join(SOURCE_NAMES)
    preamble = {
        "short": ("# run 1",),
        "long": ("# run 2", "# operator: A. N. Other", "", "# wind 3 m/s", "# basin 2"),
    }
    fmt = write_format(
        tmp_path / "lab.toml",
        source={
            "columns": None,
            "header_row": 1,
            "header_lines": 1,
            "comment": "#",
            "comment_preamble": True,
        },
    )
    for name, lines in preamble.items():
        path = write_source(
            tmp_path / f"{name}.txt", source_columns(zigzag()), header=(*lines, names)
        )
        _same(import_trial(path, fmt), zigzag())
    for bad, message in [
        ({"comment_preamble": "yes"}, "source.comment_preamble must be true or false"),
        (
            {"comment": None, "comment_preamble": True},
            "source.comment_preamble needs source.comment",
        ),
    ]:
        with pytest.raises(InputError, match=message):
            load_format(write_format(tmp_path / "bad.toml", source={"comment": "#", **bad}))


@pytest.mark.parametrize(
    ("source", "message"),
    [
        ({"decimal": ","}, r"source.decimal ',' is also the delimiter"),
        ({"decimal": "·"}, r"source.decimal must be one of \., ,"),
        ({"comment": " "}, r"source.comment must be a non-blank text"),
    ],
)
def test_bad_decimal_marks_and_comments_are_named(tmp_path, source, message):
    fmt = write_format(tmp_path / "lab.toml", source={"delimiter": ",", **source})
    with pytest.raises(InputError, match=message):
        import_trial(write_source(tmp_path / "run1.txt", source_columns(zigzag())), fmt)


@pytest.mark.parametrize("header_too", [True, False])
def test_lines_ended_by_a_delimiter_import_as_without(tmp_path, header_too):
    columns = source_columns(zigzag())
    header = ("synthetic trial", "\t".join(columns) + ("\t" if header_too else ""))
    path = write_source(tmp_path / "run1.txt", columns, header=header)
    lines = path.read_text().splitlines()
    ended = lines[:2] + [line + "\t" for line in lines[2:]]
    path.write_text("\n".join(ended) + "\n")
    fmt = write_format(tmp_path / "lab.toml", source={"columns": None, "header_row": 2})
    _same(import_trial(path, fmt), zigzag())


def _clock_text(seconds: float) -> str:
    seconds %= 86400.0
    hours, rest = divmod(seconds, 3600.0)
    minutes, rest = divmod(rest, 60.0)
    return f"{int(hours):02d}:{int(minutes):02d}:{rest:06.3f}"


def test_clock_stamps_across_midnight(tmp_path):
    """A logger's hh:mm:ss.fff stamps, the record passing midnight: the same trial, its time
    continuous (seconds since the first day's midnight)."""
    ref = zigzag()
    start = 86400.0 - 100.0  # 23:58:20, midnight 100 s into the 200 s record
    path = write_source(tmp_path / "run1.txt", source_columns(ref))
    lines = path.read_text().splitlines()
    rows = [line.split("\t") for line in lines[2:]]
    for row, t in zip(rows, ref.t, strict=True):
        row[0] = _clock_text(start + t)
    path.write_text("\n".join(lines[:2] + ["\t".join(row) for row in rows]) + "\n")
    trial = import_trial(path, write_format(tmp_path / "lab.toml", units={"t": "hh:mm:ss"}))
    np.testing.assert_allclose(trial.t, start + ref.t, atol=1e-6)
    _same(trial, ref, skip=("t",))
    rows[7][0] = "23:61:00"
    path.write_text("\n".join(lines[:2] + ["\t".join(row) for row in rows]) + "\n")
    with pytest.raises(InputError, match=r"line 10: column 'time': '23:61:00' is not a clock"):
        import_trial(path, tmp_path / "lab.toml")


@pytest.mark.parametrize(
    ("zone", "separator", "midnight_at"),
    [(timezone(timedelta(hours=2)), "T", 79100.0), (None, " ", 86300.0)],
)
def test_iso_date_time_stamps(tmp_path, zone, separator, midnight_at):
    """ISO 8601 stamps from 23:58:20 on New Year's Eve, local time 2 h ahead of UTC or UTC
    (no offset, a space for the T, passing midnight): seconds since the first stamp's UTC
    midnight, continuous."""
    ref = zigzag()
    start = datetime(2026, 12, 31, 23, 58, 20, tzinfo=zone)
    path = write_source(tmp_path / "run1.txt", source_columns(ref))
    lines = path.read_text().splitlines()
    rows = [line.split("\t") for line in lines[2:]]
    for row, t in zip(rows, ref.t, strict=True):
        stamp = start + timedelta(seconds=float(t))
        row[0] = stamp.isoformat(sep=separator, timespec="milliseconds")
    path.write_text("\n".join(lines[:2] + ["\t".join(row) for row in rows]) + "\n")
    trial = import_trial(path, write_format(tmp_path / "lab.toml", units={"t": "iso8601"}))
    np.testing.assert_allclose(trial.t, midnight_at + ref.t, atol=1e-6)
    _same(trial, ref, skip=("t",))
    rebuilt = write_format(tmp_path / "at4.toml", units={"t": "iso8601"}, time={"rebuild": 4.0})
    np.testing.assert_allclose(import_trial(path, rebuilt).t, trial.t, atol=1e-6)
    off = r"line 8: time stamp .* does not fit .* 4\.1 Hz .*allows 0\.0249 s"  # 0.5 ms + 0.1/4.1
    with pytest.raises(InputError, match=off):
        import_trial(
            path, write_format(tmp_path / "off.toml", units={"t": "iso8601"}, time={"rebuild": 4.1})
        )
    rows[7][0] = "2026-13-01T00:00:00"
    path.write_text("\n".join(lines[:2] + ["\t".join(row) for row in rows]) + "\n")
    with pytest.raises(InputError, match=r"line 10: column 'time': '2026-13-01T00:00:00' is not"):
        import_trial(path, tmp_path / "lab.toml")


def _jittered_source(rows_dropped: int = 0) -> dict[str, np.ndarray]:
    """The 10/10 zig-zag sampled every 0.25 s +- up to 0.05 s (a logger's uneven clock), exact
    samples of the trajectory (simulated at 40 Hz); ``rows_dropped`` rows lost after 100 s."""
    fine = simulate(
        mariner(),
        ZigZag(math.radians(10), math.radians(10), execute_time=10.0),
        duration=200,
        rate=40,
    )
    picks = 10 * np.arange(800) + np.random.default_rng(3).integers(-2, 3, 800)
    picks[0] = 0
    picks = picks[(picks >= 0) & (picks < len(fine))]
    picks = np.delete(picks, np.arange(400, 400 + rows_dropped))
    return {name: values[picks] for name, values in source_columns(fine).items()}


def test_uneven_stamps_are_resampled(tmp_path):
    ref = zigzag()  # the same zig-zag at 4 Hz
    source = _jittered_source()
    trial = _import(tmp_path, source, time={"resample": 4.0})
    assert len(trial) == len(ref) - 1  # the last jittered stamp is before 199.75 s
    for column, tolerance in {
        "x": 0.02,
        "y": 0.02,
        "psi": 1e-4,
        "u": 1e-4,
        "v": 1e-4,
        "r": 1e-5,
        "delta": 5e-3,  # linear across a ramp's corner: rudder rate x the jitter
    }.items():
        np.testing.assert_allclose(
            getattr(trial, column), getattr(ref, column)[:-1], atol=tolerance, err_msg=column
        )
    late = np.abs(trial.delta_c - ref.delta_c[:-1]) > 1e-9  # a step held one jitter longer
    assert late.sum() <= 3
    assert set(np.round(trial.delta_c, 9)) == set(np.round(source["CMD"], 9))  # held, not blended


def test_gaps_and_rebuild_with_resample_are_refused(tmp_path):
    with pytest.raises(
        InputError,
        match=r"line 403: 0\.975 s since the previous sample, "
        r"3\.9 times the median interval 0\.25 s",
    ):
        _import(tmp_path, _jittered_source(rows_dropped=3), time={"resample": 4.0})
    with pytest.raises(InputError, match=r"\[time\] gives both rebuild .* and resample"):
        _import(tmp_path, source_columns(zigzag()), time={"resample": 4.0, "rebuild": 4.0})
    with pytest.raises(InputError, match=r"resample = 8 Hz is above the source's rate, 4 Hz"):
        _import(tmp_path, _jittered_source(), time={"resample": 8.0})  # would invent samples


WGS84_A, WGS84_E2 = 6378137.0, 6.69437999014e-3  # semi-major axis (m), first eccentricity^2
GEODETIC_NAMES = ["LAT", "LON", *(n for n in SOURCE_NAMES if n not in ("X", "Y"))]


def _geodetic_columns(ref: Trial, axes: str) -> dict[str, np.ndarray]:
    """``ref``'s channels with its track as latitude and longitude (deg) about 57.7 N 11.9 E;
    in z-up axes the other channels of y, v, psi, r are negated."""
    columns = source_columns(ref)
    lat, lon, _ = pymap3d.ned2geodetic(
        columns.pop("X") - ref.x[0], columns.pop("Y") - ref.y[0], 0.0, 57.7, 11.9, 0.0
    )
    if axes == "z-up":
        for name in ("VV", "HDG", "R"):
            columns[name] = -columns[name]
    return {"LAT": lat, "LON": lon} | columns


@pytest.mark.parametrize("axes", ["z-down", "z-up"])
def test_latitude_and_longitude_become_north_and_east_of_the_first_fix(tmp_path, axes):
    ref = zigzag()
    trial = _import(
        tmp_path,
        _geodetic_columns(ref, axes),
        source={"columns": GEODETIC_NAMES},
        columns={"x": None, "y": None, "lat": "LAT", "lon": "LON"},
        units={"x": None, "y": None, "lat": "deg", "lon": "deg"},
        frame={"axes": axes},
    )
    np.testing.assert_allclose(trial.x, ref.x - ref.x[0], atol=1e-3)
    np.testing.assert_allclose(trial.y, ref.y - ref.y[0], atol=1e-3)
    _same(trial, ref, skip=("x", "y"))


def test_north_and_east_follow_the_ellipsoids_radii_of_curvature():
    """1 km along a meridian and along a parallel at 57.7 deg N: the meridional radius M and
    the prime-vertical radius N (WGS84) give the arcs; in the tangent plane the parallel curves
    north by d^2 tan(lat) / (2 N), 0.124 m."""
    lat0 = math.radians(57.7)
    w = 1 - WGS84_E2 * math.sin(lat0) ** 2
    meridional, prime_vertical = WGS84_A * (1 - WGS84_E2) / w**1.5, WGS84_A / w**0.5
    lat = np.array([lat0, lat0 + 1000 / meridional, lat0])
    lon = np.array([0.2, 0.2, 0.2 + 1000 / (prime_vertical * math.cos(lat0))])
    north, east = north_east(lat, lon, "test")
    curving = 1000**2 * math.tan(lat0) / (2 * prime_vertical)
    np.testing.assert_allclose(north, [0.0, 1000.0, curving], atol=1e-3)
    np.testing.assert_allclose(east, [0.0, 0.0, 1000.0], atol=1e-3)


def test_bad_geodetic_positions_are_named(tmp_path):
    columns = _geodetic_columns(zigzag(), "z-down")
    names = {"columns": GEODETIC_NAMES}
    with pytest.raises(InputError, match="maps both x, y and lat, lon"):
        _import(
            tmp_path,
            columns,
            source=names,
            columns={"lat": "LAT", "lon": "LON"},
            units={"lat": "deg", "lon": "deg"},
        )
    with pytest.raises(InputError, match=r"lacks channel\(s\) lon"):
        _import(
            tmp_path,
            columns,
            source=names,
            columns={"x": None, "y": None, "lat": "LAT"},
            units={"x": None, "y": None, "lat": "deg"},
        )
    with pytest.raises(InputError, match=r"column .lat. is 3305\.97 deg at row 0, beyond \+-90"):
        _import(
            tmp_path,
            columns,
            source=names,
            columns={"x": None, "y": None, "lat": "LAT", "lon": "LON"},
            units={"x": None, "y": None, "lat": "rad", "lon": "rad"},
        )


def test_with_the_ship_a_wrong_froude_factor_warns_and_a_wrong_unit_is_refused(tmp_path):
    ship, model = load_ship("mariner"), source_columns(zigzag())
    root = math.sqrt(25.0)
    for name, factor in zip(
        SOURCE_NAMES, [root, 25, 25, 1, root, root, 1 / root, 1, 1], strict=True
    ):
        model[name] = model[name] / factor  # the trial at model scale 1:25
    path = write_source(tmp_path / "run1.txt", model)
    right = write_format(tmp_path / "right.toml", scale={"froude_factor": 25.0})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        import_trial(path, right, starboard_rudder=ship)
    wrong = write_format(tmp_path / "wrong.toml", scale={"froude_factor": 20.0})
    with pytest.warns(TrialConsistencyWarning, match=r"run1\.txt: the approach speed is 6\.9"):
        import_trial(path, wrong, starboard_rudder=ship)  # speeds sqrt(20 / 25) = 0.89 times
    positions = lacking_source(zigzag(), "uv")
    millimetres = write_source(tmp_path / "run2.txt", positions | {"X": 1e3 * positions["X"]})
    track = lacking_format(tmp_path / "track.toml", "uv")
    with pytest.raises(InputError, match=r"run2\.txt: column 'u' is 7718 m/s .* no ship sails"):
        import_trial(millimetres, track, starboard_rudder=ship)  # x in mm declared m


def test_with_the_ship_an_approach_drifting_sideways_is_refused(tmp_path):
    positions = lacking_source(zigzag(), "uv")
    swapped = positions | {"X": positions["Y"], "Y": positions["X"]}
    path = write_source(tmp_path / "run1.txt", swapped)
    track = lacking_format(tmp_path / "track.toml", "uv")
    with pytest.raises(InputError, match=r"run1\.txt: the approach .* drifts at 89\.9 deg"):
        import_trial(path, track, starboard_rudder=load_ship("mariner"))


def test_velocities_missing_the_track_by_a_tenth_warn(tmp_path):
    ref = zigzag()
    drifted = source_columns(ref) | {"Y": ref.y + 1.5 * (ref.t - ref.t[0])}  # a 1.5 m/s current
    path = write_source(tmp_path / "run1.txt", drifted)
    with pytest.warns(TrialConsistencyWarning, match=r"run1\.txt: .* a current of about 1.5 m/s"):
        import_trial(path, write_format(tmp_path / "lab.toml"))


@pytest.mark.parametrize("lacks", ["", "uv"])
def test_positions_and_velocities_of_an_antenna_are_moved_to_midship(tmp_path, lacks):
    """A GPS antenna 50 m aft of midship and 2 m to starboard: its track and velocities,
    declared with [frame] measured_at, import as midship's (u, v given, or estimated)."""
    ref = turn()
    forward, starboard = -50.0, 2.0
    cos, sin = np.cos(ref.psi), np.sin(ref.psi)
    antenna = source_columns(ref) | {
        "X": ref.x + forward * cos - starboard * sin,
        "Y": ref.y + forward * sin + starboard * cos,
        "UU": ref.u - ref.r * starboard,
        "VV": ref.v + ref.r * forward,
    }
    if lacks:
        antenna = {k: v for k, v in antenna.items() if k not in ("UU", "VV")}
        fmt = lacking_format(tmp_path / "lab.toml", lacks, frame={"measured_at": [-50, 2]})
    else:
        fmt = write_format(tmp_path / "lab.toml", frame={"measured_at": [forward, starboard]})
    trial = import_trial(write_source(tmp_path / "run1.txt", antenna), fmt)
    np.testing.assert_allclose(trial.x, ref.x, atol=1e-6)
    np.testing.assert_allclose(trial.y, ref.y, atol=1e-6)
    tolerance = 0.02 if lacks else 1e-9  # estimated, or exact
    np.testing.assert_allclose(trial.v[20:-20], ref.v[20:-20], atol=tolerance)
    assert "moved to midship from the point measured, -50 m forward" in " ".join(
        load_format(fmt).transformations()
    )
    bad = write_format(tmp_path / "bad.toml", frame={"measured_at": "aft"})
    with pytest.raises(InputError, match=r"bad\.toml: frame\.measured_at must be"):
        load_format(bad)
