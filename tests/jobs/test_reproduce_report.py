"""The report's parts on small inputs: numbering, number formats, the paper's error column,
the words for manoeuvres and criteria, and the noisy identification's graded flags."""

import math

import numpy as np
import pandas as pd
import pytest

from shipid.document import Document, fixed
from shipid.identification import IdentifiedCoefficients
from shipid.identification.results import Uncertainty
from shipid.jobs.reproduce.report import (
    UNCERTAIN_PCT,
    displayed_table,
    manoeuvre_name,
    percent_text,
)
from shipid.jobs.reproduce.report import _noisy_cells as noisy_cells
from shipid.jobs.reproduce.report import _setting as setting
from shipid.jobs.reproduce.report import _trust_text as trust_text
from shipid.jobs.reproduce.tables import TABLES, comparison_table, published_error_consistent
from shipid.terms import COEFFICIENT_NAMES


def test_tables_and_figures_are_numbered_in_order_and_titled(tmp_path):
    document = Document("t")
    frame = pd.DataFrame({"a": ["x"], "b": [1.5]})
    assert document.table(frame, "first") == 1 and document.table(frame, "second") == 2
    (tmp_path / "f.png").write_bytes(b"\x89PNG")
    assert document.figure("f.png", "a picture") == 1
    text = document.markdown()
    assert "**Table 1: first**" in text and "**Table 2: second**" in text
    assert "*Figure 1: a picture*" in text
    page = document.html(tmp_path)
    assert page.count('<div class="scroll"><table>') == 2 and page.count("</table></div>") == 2


@pytest.mark.parametrize(
    ("value", "decimals", "shown"),
    [
        (None, 2, "—"),
        (math.nan, 2, "—"),
        (0.0, 2, "0.00"),
        (4e-10, 2, "< 0.01"),
        (-0.004, 2, "< 0.01"),
        (0.006, 2, "0.01"),
        (-4250.0, 2, "-4250.00"),
        (0.02, 1, "< 0.1"),
    ],
)
def test_fixed_gives_one_format_and_no_noise_digits(value, decimals, shown):
    assert fixed(value, decimals) == shown


@pytest.mark.parametrize(
    ("value", "shown"),
    [(4.2e-10, "below 1e-9 %"), (6.6e-8, "below 1e-7 %"), (6.88, "6.88 %"), (1510.4, "1510 %")],
)
def test_percent_text_quotes_floating_point_noise_as_a_bound(value, shown):
    assert percent_text(value) == shown


def test_manoeuvre_names_are_words():
    assert manoeuvre_name("turning_35_port") == "35 deg turning circle to port"
    assert manoeuvre_name("zigzag_20_10_starboard") == "20/10 zig-zag, first execute to starboard"
    assert manoeuvre_name("sequence") == "sequence"


@pytest.fixture(scope="module")
def paper(mariner):
    return pd.concat([comparison_table(t, mariner, {}) for t in TABLES], ignore_index=True)


def test_the_papers_printed_errors_that_follow_from_no_formula_are_found(paper):
    odd = paper.loc[~published_error_consistent(paper), "coefficient"]
    # e.g. Xuu: PMM -110 and SVR -114 give 3.6 %, printed -10.9 %; Nvdd (-653.8 %) is
    # consistent with the true PMM value 13 behind the misprinted -13
    table_iii = ["Xu", "Xuu", "Xuuu", "Xvv", "Xrr", "Xrv", "Xudd", "Xvd", "Xuvd"]
    assert list(odd) == [*table_iii, "Yvdd", "Nuud"]
    xuu = paper.set_index("coefficient").loc["Xuu", "paper_recomputed_pct"]
    assert xuu == pytest.approx(-100 * 4 / 110)  # (SVR - PMM) / |PMM|: our sign convention


def test_displayed_table_has_one_format_per_column_and_marks(mariner):
    values = mariner.coefficient_vector() * (1 + 1e-12)
    shown = displayed_table(comparison_table("IV", mariner, {"ours": values}), ["ours"])
    assert set(shown["ours error %"]) == {"< 0.01"}
    assert all(cell.count(".") == 1 and len(cell.split(".")[1]) == 2 for cell in shown["ours"])
    marked = shown.set_index("coefficient")
    assert marked.loc["Yvvr", "PMM (paper)"].endswith("†")
    assert marked.loc["Yvdd", "paper error % (printed)"] == "-4250.00 ‡"


def _noisy(mariner, relative_std_pct):
    truth = dict(zip(COEFFICIENT_NAMES, mariner.coefficient_vector(), strict=True))
    values = {name: 1.1 * value for name, value in truth.items()}  # every error +10 %
    vector = np.array([values[name] for name in COEFFICIENT_NAMES])
    std = np.abs(vector) * np.array([relative_std_pct[n] for n in COEFFICIENT_NAMES]) / 100
    uncertainty = Uncertainty(vector, std, np.eye(len(vector)), 1.0)
    return IdentifiedCoefficients(values, truth, uncertainty=uncertainty)


def test_noisy_identification_grades_standard_errors_and_checks_them_against_the_truth(mariner):
    relative = dict.fromkeys(COEFFICIENT_NAMES, 1.0)
    relative.update(Yvdd=150.0, Y0uu=99.0, N0uu=60.0, Nv=UNCERTAIN_PCT)
    example = _noisy(mariner, relative)
    frame = example.to_frame()
    cells = noisy_cells(frame[frame["equation"] == "Y"], example.uncertainty.to_dict())
    flags = dict(zip(cells["coefficient"], cells["flag"], strict=True))
    assert flags["Yvdd"] == "**undetermined**" and flags["Y0uu"] == "*uncertain*"
    assert flags["Yv"] == ""
    text = trust_text(frame, 100.0)
    assert "**undetermined**: Yvdd;" in text and "*uncertain*: Y0uu, N0uu." in text
    # true errors are 10 % of the value: within two standard errors only where those are >= 5 %
    assert "within two standard errors for 4 of the 40" in text
    ratio = cells.set_index("coefficient").loc["Yv", "error in std. errors"]
    assert float(ratio) == pytest.approx(10 / 1.1 / 1.0, rel=1e-3)


def test_hyperparameters_read_as_powers_of_ten():
    assert setting(1e8) == "1e8" and setting(0.0) == "0" and setting(2.5) == "2.5"
    assert setting({"X": 1e3, "Y": 1e-10}) == "X: 1e3, Y: 1e-10"
